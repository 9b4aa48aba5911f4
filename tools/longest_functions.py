"""Print the longest functions of the project (lines from ``def`` to the last line).

Usage::

    python tools/longest_functions.py [--root DIR] [-n 10] [PATH ...]

Reads the source with :mod:`ast`; methods and nested functions count on their own (a nested
function's lines also count in the function around it). Default paths: the three packages.
"""
from __future__ import annotations

import argparse
import ast
import os


def functions_of(path, root):
    """``(lines, "file:line name")`` of every function in the file."""
    tree = ast.parse(open(path, encoding="utf-8").read(), filename=path)
    rel = os.path.relpath(path, root)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            out.append((node.end_lineno - node.lineno + 1, f"{rel}:{node.lineno} {node.name}"))
    return out


def python_files(paths):
    for top in paths:
        if top.endswith(".py"):
            yield top
            continue
        for folder, _, files in os.walk(top):
            yield from (os.path.join(folder, f) for f in sorted(files) if f.endswith(".py"))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*")
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))), help="the checkout (default: this one)")
    parser.add_argument("-n", type=int, default=10, help="how many (default 10)")
    args = parser.parse_args(argv)
    paths = [os.path.join(args.root, p) for p in
             (args.paths or ["cellnet", "continuum", "homogenisation"])]
    found = sorted((f for path in python_files(paths) for f in functions_of(path, args.root)),
                   reverse=True)
    for lines, where in found[:args.n]:
        print(f"{lines:5d}  {where}")


if __name__ == "__main__":
    main()
