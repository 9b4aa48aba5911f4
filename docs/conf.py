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


class Studies(Directive):
    """``.. cellnet-studies::``: the table of validity studies
    (:data:`homogenisation.studies.STUDIES`): each study, what it compares, its knobs with
    their defaults (and quick defaults) and the command-line flags that set them."""

    def run(self):
        from homogenisation.studies import STUDIES

        lines = [".. list-table::", "   :header-rows: 1", "   :widths: 14 86", "",
                 "   * - study", "     - what it compares; knobs (default, quick default)"]
        for study in STUDIES.values():
            lines += [f"   * - ``{study.name}``", f"     - {_escape(study.help)}", ""]
            flags = {knob: flag for flag, knob in study.flags.items()}
            for knob, default in study.knobs.items():
                text = ("required" if knob in study.required else "the study's own"
                        if default is None else f"``{default!r}``")
                if knob in study.quick:
                    text += f", quick ``{study.quick[knob]!r}``"
                if knob in flags:
                    text += f"; ``{flags[knob]}``"
                lines.append(f"       * ``{knob}``: {text}")
        container = nodes.container()
        self.state.nested_parse(StringList(lines), self.content_offset, container)
        return container.children


class SceneReference(Directive):
    """``.. cellnet-scene-reference::``: every key of every model's scene, read from the
    adapters' schemas (:mod:`cellnet.app.registry`): default and what a value must be."""

    def run(self):
        import json

        from cellnet.app.registry import MODELS, adapter

        lines = []
        for model in MODELS:
            ad = adapter(model)
            lines += [f".. rubric:: model = \"{model}\"", "", ".. list-table::",
                      "   :header-rows: 1", "   :widths: 26 22 52", "",
                      "   * - key", "     - default", "     - value"]
            for table, keys in ad.SCHEMA.items():
                given = ad.defaults.get(table, {})
                absent = ("absent unless given" if table in ad.optional_tables
                          else "")
                for key, (check, default) in keys.items():
                    default = given.get(key, default)
                    shown = (f"``{json.dumps(default)}``" if default is not None
                             else "required" if getattr(check, "required", False)
                             else "absent unless given")
                    what = getattr(check, "expected", "") or getattr(check, "__doc__", "") \
                        or ""
                    what = " ".join(what.split()).split(". ")[0]
                    if absent:
                        what = f"{what} (the table: {absent})" if what else absent
                    lines += [f"   * - ``{table}.{key}``", f"     - {shown}",
                              f"     - {_escape(what)}"]
            lines.append("")
        container = nodes.container()
        self.state.nested_parse(StringList(lines), self.content_offset, container)
        return container.children


def setup(app):
    app.add_directive("cellnet-scenes", BuiltinScenes)
    app.add_directive("cellnet-help", CommandHelp)
    app.add_directive("cellnet-tissue-sources", TissueSources)
    app.add_directive("cellnet-studies", Studies)
    app.add_directive("cellnet-scene-reference", SceneReference)
