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


#: the private modules of cellnet.numerics: the rest of the project imports their public
#: faces (cellnet.numerics.loop for the loop, its parameter rows and kernels;
#: cellnet.numerics.files for the atomic writes)
NUMERICS_PRIVATE = ("_kernels", "_ldl", "_amg", "_reference", "_files")
#: who may import them anyway, and why
PRIVATE_ALLOWED = {
    "cellnet/app/bench.py": "the benchmarks time the kernels themselves",
}


def _private_numerics_imports(root=ROOT):
    """``(file, line, module)`` of every import of a private cellnet.numerics module from a
    file of cellnet (outside cellnet/numerics), continuum or homogenisation under ``root``."""
    import ast
    import os

    found = []
    for package in ("cellnet", "continuum", "homogenisation"):
        for folder, _, names in os.walk(root / package):
            for name in names:
                if not name.endswith(".py"):
                    continue
                path = pathlib.Path(folder) / name
                rel = path.relative_to(root).as_posix()
                module = rel[:-3].replace("/", ".")
                if module.startswith("cellnet.numerics"):
                    continue
                for node in ast.walk(ast.parse(path.read_text())):
                    if isinstance(node, ast.Import):
                        targets = [a.name for a in node.names]
                    elif isinstance(node, ast.ImportFrom):
                        base = module.split(".")[:None if name == "__init__.py" else -1]
                        if node.level:
                            base = base[:len(base) - (node.level - 1)]
                            mod = ".".join(base + ([node.module] if node.module else []))
                        else:
                            mod = node.module or ""
                        targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
                    else:
                        continue
                    for target in targets:
                        parts = target.split(".")
                        if parts[:2] == ["cellnet", "numerics"] and len(parts) > 2 \
                                and parts[2] in NUMERICS_PRIVATE:
                            found.append((rel, node.lineno, ".".join(parts[:3])))
                            break  # one finding per import statement
    return found


def test_nothing_outside_numerics_imports_its_private_modules():
    found = _private_numerics_imports()
    outside = [f"{rel}:{line} imports {target}" for rel, line, target in found
               if rel not in PRIVATE_ALLOWED]
    assert not outside, outside


def test_the_private_import_scan_finds_every_form_of_import(tmp_path):
    """The scan sees absolute, from-package and relative imports (a rule that cannot fail
    checks nothing)."""
    (tmp_path / "cellnet").mkdir()
    for text in ("from cellnet.numerics import _kernels as K\n",
                 "import cellnet.numerics._ldl\n",
                 "from cellnet.numerics._files import atomic_h5\n"):
        (tmp_path / "cellnet" / "m.py").write_text(text)
        assert [r for r, _, _ in _private_numerics_imports(tmp_path)] == ["cellnet/m.py"], text
    (tmp_path / "cellnet" / "tissue.py").write_text("from .numerics import _amg\n")
    (tmp_path / "cellnet" / "m.py").write_text("from cellnet.numerics import loop\n")
    assert [t for _, _, t in _private_numerics_imports(tmp_path)] == ["cellnet.numerics._amg"]
