"""The packages depend on each other one way: cellnet <- continuum <- homogenisation <-
cellnet.app (the application layer), read from the source by tools/import_graph.py."""
import importlib.util
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _import_graph():
    spec = importlib.util.spec_from_file_location("import_graph",
                                                  ROOT / "tools" / "import_graph.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_no_package_imports_the_layer_above_it():
    graph = _import_graph()
    _, edges, _, _ = graph.build_graphs(str(ROOT), graph.PACKAGES)
    order = ["cellnet", "continuum", "homogenisation", "cellnet.app"]
    upward = sorted(f"{a} -> {b} ({n} imports)" for (a, b), n in edges.items()
                    if order.index(b) > order.index(a))
    assert not upward, f"models import a layer above them: {upward}"


def test_the_old_import_paths_are_the_application_modules():
    import cellnet.app.cli
    import cellnet.app.scene
    import cellnet.app.storage
    import cellnet.app.sweep
    import cellnet.cli
    import cellnet.scene
    import cellnet.storage
    import cellnet.sweep

    assert cellnet.scene is cellnet.app.scene and cellnet.cli is cellnet.app.cli
    assert cellnet.sweep is cellnet.app.sweep and cellnet.storage is cellnet.app.storage
