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


# from the bottom up: shared numerics, tissues, the cell models (cell.py, tissue.py), the vertex
# model, input/output of runs, the continuum, homogenisation, the application layer
LAYER_ORDER = ["cellnet.numerics", "cellnet.tissues", "cellnet", "cellnet.vertex", "cellnet.io",
               "continuum", "homogenisation", "cellnet.app"]


def test_no_package_imports_the_layer_above_it():
    graph = _import_graph()
    _, edges, _, _ = graph.build_graphs(str(ROOT), graph.PACKAGES)
    layers = {a for a, _ in edges} | {b for _, b in edges}
    assert layers <= set(LAYER_ORDER), f"layers without a place: {layers - set(LAYER_ORDER)}"
    upward = sorted(f"{a} -> {b} ({n} imports)" for (a, b), n in edges.items()
                    if LAYER_ORDER.index(b) > LAYER_ORDER.index(a))
    assert not upward, f"models import a layer above them: {upward}"


def test_the_old_import_paths_are_gone_and_the_entry_point_is_the_cli_module():
    import importlib
    import tomllib

    import pytest

    for old in ("cellnet.cli", "cellnet.scene", "cellnet.storage", "cellnet.sweep",
                "cellnet.network", "cellnet.integrate", "cellnet._kernels"):
        with pytest.raises(ModuleNotFoundError):
            importlib.import_module(old)
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["cellnet"] == "cellnet.app.cli:main"
