"""Print the import graph of the project's packages and any import cycles.

Usage::

    python tools/import_graph.py [--root DIR] [--modules] [PACKAGE ...]

Reads the source with :mod:`ast` (nothing is imported), so it runs on any checkout. Every
``import`` and ``from ... import`` counts, at module level or inside a function (a lazy
import is still a dependency); only imports of the project's own packages are kept.
``cellnet.app`` (the application layer) is shown as a package of its own, so that the
layering reads off the package graph: ``cellnet`` <- ``continuum`` <- ``homogenisation`` <-
``cellnet.app``.

A module that replaces itself by another (``sys.modules[__name__] = other``: the old import
paths ``cellnet.app.scene``, ``cellnet.app.cli``, ``cellnet.app.sweep``, ``cellnet.io.storage``) *is* that
other module at run time, and is counted as it.

Prints the package-level edges (with the number of import statements behind each and how
many of them are inside functions), the package-level cycles, and the module-level cycles
(strongly connected groups of modules and their count of simple cycles).
"""
from __future__ import annotations

import argparse
import ast
import itertools
import os
from collections import Counter

import networkx as nx

PACKAGES = ("cellnet", "continuum", "homogenisation")
# subpackages shown as packages (layers) of their own; the rest of cellnet (cell.py,
# tissue.py) is the layer of the cell models
LAYERS = ("cellnet.numerics", "cellnet.tissues", "cellnet.vertex", "cellnet.io", "cellnet.app")


def modules_of(root, packages):
    """``module name -> file path`` of every ``.py`` file under the packages."""
    found = {}
    for package in packages:
        for folder, _, files in os.walk(os.path.join(root, package)):
            for name in files:
                if name.endswith(".py"):
                    path = os.path.join(folder, name)
                    rel = os.path.relpath(path, root)[:-3].replace(os.sep, ".")
                    found[rel[:-len(".__init__")] if rel.endswith(".__init__") else rel] = path
    return found


def _resolve(module, node, is_package):
    """The absolute module named by a ``from ... import`` node inside ``module``."""
    if node.level == 0:
        return node.module or ""
    parts = module.split(".")
    base = parts if is_package else parts[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(module, path, known):
    """``(target module, inside a function)`` for every project import in the file."""
    tree = ast.parse(open(path, encoding="utf-8").read(), filename=path)
    is_package = path.endswith("__init__.py")
    out = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            nested = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                       ast.Lambda))
            if isinstance(child, ast.Import):
                out.extend((alias.name, nested) for alias in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = _resolve(module, child, is_package)
                targets = []  # one per module named ("from pkg import submodule": that one)
                for alias in child.names:
                    sub = f"{base}.{alias.name}"
                    target = sub if sub in known else base
                    if target not in targets:
                        targets.append(target)
                out.extend((target, nested) for target in targets)
            visit(child, nested)

    visit(tree, False)
    return [(_known_prefix(t, known), lazy) for t, lazy in out if _known_prefix(t, known)]


def _known_prefix(name, known):
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name


def _is_alias(tree):
    """True when the module replaces itself in ``sys.modules`` (an old import path)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign):
            for target in node.targets:
                if isinstance(target, ast.Subscript) and ast.unparse(target) == \
                        "sys.modules[__name__]":
                    return True
    return False


def aliases_of(known):
    """``alias module -> the module it stands for`` (its one project import)."""
    out = {}
    for module, path in known.items():
        if _is_alias(ast.parse(open(path, encoding="utf-8").read())):
            targets = {t for t, _ in imports_of(module, path, known)} - {module}
            targets = {t for t in targets if t.split(".")[0] in PACKAGES}
            if len(targets - {module.rpartition(".")[0]}) == 1:
                out[module] = (targets - {module.rpartition(".")[0]}).pop()
    return out


def package_of(module):
    """The package (or layer) a module belongs to."""
    for layer in LAYERS:
        if module == layer or module.startswith(layer + "."):
            return layer
    return module.split(".")[0]


def build_graphs(root, packages):
    """The module graph (edges weighted by statement count) and the package edge counts."""
    known = modules_of(root, packages)
    alias = aliases_of(known)
    modules = nx.DiGraph()
    modules.add_nodes_from(m for m in known if m not in alias)
    edges, lazy = Counter(), Counter()
    statements = Counter()  # project imports: all, inside functions
    for module, path in known.items():
        if module in alias:
            continue
        for target, in_function in imports_of(module, path, known):
            target = alias.get(target, target)
            if target == module:
                continue
            statements["all"] += 1
            statements["inside functions"] += in_function
            modules.add_edge(module, target)
            key = (package_of(module), package_of(target))
            if key[0] != key[1]:
                edges[key] += 1
                lazy[key] += in_function
    return modules, edges, lazy, statements


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("packages", nargs="*", default=list(PACKAGES))
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))), help="the checkout (default: this one)")
    parser.add_argument("--modules", action="store_true", help="also list module edges")
    args = parser.parse_args(argv)
    modules, edges, lazy, statements = build_graphs(args.root, args.packages)
    print("package edges (import statements, of which inside functions):")
    for (a, b), n in sorted(edges.items()):
        print(f"  {a} -> {b}: {n} ({lazy[(a, b)]} inside functions)")
    packages = nx.DiGraph(list(edges))
    cycles = sorted(sorted(c) for c in nx.simple_cycles(packages))
    print(f"package cycles: {len(cycles)}")
    for c in cycles:
        print("  " + " <-> ".join(c))
    groups = [sorted(g) for g in nx.strongly_connected_components(modules) if len(g) > 1]
    n_cycles = sum(1 for g in groups
                   for _ in itertools.islice(nx.simple_cycles(modules.subgraph(g)), 10000))
    print(f"module cycles: {n_cycles} simple cycles in {len(groups)} strongly connected "
          f"groups")
    for g in sorted(groups):
        print("  " + ", ".join(g))
    if args.modules:
        print("module edges:")
        for a, b in sorted(modules.edges):
            print(f"  {a} -> {b}")
    print(f"{modules.number_of_nodes()} modules, {modules.number_of_edges()} module edges, "
          f"{statements['all']} project import statements ({statements['inside functions']} "
          f"inside functions)")


if __name__ == "__main__":
    main()
