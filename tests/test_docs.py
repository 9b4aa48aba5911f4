"""The documentation in docs/ stays in step with the code (the Sphinx build itself runs in CI).

* every public name of the three packages has an entry in the API reference;
* every example script has a page in the gallery (``docs/examples/``);
* every documentation page the code cites (``:doc:`/theory/rod``` in docstrings,
  ``docs/theory/rod.rst`` in comments) exists;
* the code of the Python guide runs;
* nothing in the repository cites a file outside it (the design notes of the project's
  workspace are not part of a clone).
"""
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SOURCES = [p for folder in ("cellnet", "continuum", "homogenisation", "examples", "benchmarks",
                            "tests", "docs", ".ci")
           for p in (ROOT / folder).rglob("*")
           if p.is_file() and p.suffix in (".py", ".rst", ".md", ".toml", "")
           and "_build" not in p.parts and "__pycache__" not in p.parts]
SOURCES.append(ROOT / "README.md")


@pytest.mark.parametrize("package", ["cellnet", "continuum", "homogenisation"])
def test_every_public_name_is_in_the_api_reference(package):
    module = __import__(package)
    text = (DOCS / "api" / f"{package}.rst").read_text()
    documented = set(re.findall(rf"^\.\. auto\w+:: {package}\.(\w+)$", text, re.M))
    missing = sorted(set(module._PUBLIC) - documented)
    assert not missing, (f"add these public names of {package} to docs/api/{package}.rst "
                         f"(autoclass/autofunction/autodata): {missing}")


def test_every_example_has_a_gallery_page():
    scripts = sorted(p.stem for p in (ROOT / "examples").glob("*.py"))
    pages = sorted(p.stem for p in (DOCS / "examples").glob("*.rst") if p.stem != "index")
    assert scripts == pages, "add a page per example in docs/examples/ (and to its index)"
    index = (DOCS / "examples" / "index.rst").read_text()
    assert all(f"   {name}" in index for name in scripts)


def test_cited_documentation_pages_exist():
    cited = {}
    for path in SOURCES:
        text = path.read_text(errors="replace")
        for page in re.findall(r":doc:`(?:[^`<]*<)?/([\w/\-]+)>?`", text):
            cited.setdefault(f"{page}.rst", set()).add(path.relative_to(ROOT).as_posix())
        for page in re.findall(r"\bdocs/([\w/\-]+\.rst)\b", text):
            cited.setdefault(page, set()).add(path.relative_to(ROOT).as_posix())
    assert cited, "the code cites no documentation page at all"
    missing = {page: sorted(where) for page, where in cited.items()
               if not (DOCS / page).is_file()}
    assert not missing, f"cited documentation pages that do not exist: {missing}"


def test_nothing_cites_a_file_outside_the_repository():
    pattern = re.compile("DESIGN" + r"\.md|\.\./" + "shared")  # split: this file must pass too
    offenders = [path.relative_to(ROOT).as_posix() for path in SOURCES
                 if pattern.search(path.read_text(errors="replace"))]
    assert not offenders, f"cite the docs/ pages instead of files outside the repository: " \
                          f"{offenders}"


def test_the_python_guide_runs():
    """The code blocks of docs/guide/python.rst, run in order as one script."""
    import matplotlib

    matplotlib.use("Agg")
    text = (DOCS / "guide" / "python.rst").read_text()
    blocks = re.findall(r"\.\. code-block:: python\n\n((?:   .*\n|\n)+)", text)
    assert len(blocks) >= 4
    code = "".join(re.sub(r"^   ", "", block, flags=re.M) for block in blocks)
    namespace = {}
    exec(compile(code, "docs/guide/python.rst", "exec"), namespace)
    assert namespace["res"].pressure.shape == (11, 1000)
    assert abs(namespace["res"].stats["water_balance_error"]) < 1e-12
    assert 0.0 < namespace["steady"].pressure.min() < namespace["steady"].pressure.max() < 0.1
    assert abs(namespace["K"] - __import__("numpy").eye(2)).max() < 1e-12
