"""Sphinx configuration of the cellnet documentation.

Build (as CI does, warnings are errors)::

    python -m sphinx -W -b html docs docs/_build/html
"""
import os
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, ROOT)  # the packages and examples/ of this checkout

import cellnet  # noqa: E402

project = "cellnet"
author = "the cellnet developers"
copyright = "the cellnet developers"
version = release = cellnet.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
]
exclude_patterns = ["_build"]
root_doc = "index"
default_role = "code"        # `x` in docstrings is code, as in the rest of the project
nitpicky = False

# autodoc / numpydoc: the docstrings are numpy style; class members are listed explicitly
autodoc_member_order = "bysource"
autodoc_default_options = {"members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()

html_theme = "alabaster"
html_static_path = []
html_title = f"cellnet {release}"
html_theme_options = {"description": "Hydromechanics of plant growth", "fixed_sidebar": True}


# -- directives that keep the user guide in step with the code ---------------------------
import contextlib  # noqa: E402
import io  # noqa: E402

from docutils import nodes  # noqa: E402
from docutils.parsers.rst import Directive  # noqa: E402
from docutils.statemachine import StringList  # noqa: E402


def _escape(text):
    """Plain text for reStructuredText: no inline markup from ``*``, ``_``, ``|`` or backquotes."""
    for char in "\\*_|`":
        text = text.replace(char, "\\" + char)
    return text


class BuiltinScenes(Directive):
    """``.. cellnet-scenes::``: a table of the built-in scenes (``cellnet run --list``)."""

    def run(self):
        from cellnet.app.builtin import BUILTIN_SCENES

        lines = [".. list-table::", "   :header-rows: 1", "   :widths: 20 12 68", "",
                 "   * - name", "     - model", "     - what it runs"]
        for name, scene in BUILTIN_SCENES.items():
            lines += [f"   * - ``{name}``", f"     - ``{scene.get('model', 'chain')}``",
                      f"     - {_escape(scene['description'])}"]
        container = nodes.container()
        self.state.nested_parse(StringList(lines), self.content_offset, container)
        return container.children


class CommandHelp(Directive):
    """``.. cellnet-help:: run``: the ``--help`` text of a ``cellnet`` subcommand."""

    required_arguments = 0
    optional_arguments = 1

    def run(self):
        from cellnet.app.cli import main

        argv = ([self.arguments[0]] if self.arguments else []) + ["--help"]
        out = io.StringIO()
        os.environ["COLUMNS"] = "92"
        with contextlib.redirect_stdout(out):
            main(argv)
        text = out.getvalue().rstrip()
        block = nodes.literal_block(text, text)
        block["language"] = "text"
        return [block]


class TissueSources(Directive):
    """``.. cellnet-tissue-sources::``: the table of tissue sources
    (:data:`cellnet.tissues.sources.SOURCES`): each kind, its options with default and
    bound, as every scene's ``[network]`` (and a field's ``tissue``) takes them."""

    def run(self):
        from cellnet.tissues.sources import SOURCES

        lines = [".. list-table::", "   :header-rows: 1", "   :widths: 14 86", "",
                 "   * - ``kind``", "     - options (default; what a value must be)"]
        for source in SOURCES.values():
            lines += [f"   * - ``{source.kind}``", f"     - {_escape(source.help)}", ""]
            for key in source.keys:
                default = ("required" if key.required else "absent unless given"
                           if key.default is None else f"default ``{key.default!r}``")
                lines.append(f"       * ``{key.name}``: {_escape(key.help)} ({default}; "
                             f"{_escape(key.expected)})")
        container = nodes.container()
        self.state.nested_parse(StringList(lines), self.content_offset, container)
        return container.children


def setup(app):
    app.add_directive("cellnet-scenes", BuiltinScenes)
    app.add_directive("cellnet-help", CommandHelp)
    app.add_directive("cellnet-tissue-sources", TissueSources)
