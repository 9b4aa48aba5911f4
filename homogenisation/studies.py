"""The table of validity studies: one entry per study that ``cellnet compare STUDY``, a
``model = "comparison"`` scene and the documentation run or list.

Each :class:`Study` holds its name, the function that runs it (an import path, so that this
table imports nothing), its knobs with their defaults (and the quicker defaults of
``quick=True``), the command-line flags that set knobs, and one line of help.
:func:`homogenisation.run_validity_study` runs any of them; the command line
(:mod:`cellnet.app.cli`), the comparison adapter (:mod:`cellnet.app.models.comparison`) and the
guide read the table, so a study added here appears in all of them.

Every function is called as ``function(out_dir, quick, **knobs)`` with the knobs completed
from the defaults, and returns a report dict with at least ``name``, ``rows`` and ``files``
(and ``orders`` and ``summary``, the fitted orders and the answer in words, or ``answers``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Study", "STUDIES", "STUDY_NAMES", "study"]


@dataclass(frozen=True)
class Study:
    """One validity study.

    Attributes
    ----------
    name : str
    function : str
        ``"module:function"``, called ``function(out_dir, quick, **knobs)``.
    knobs : dict
        knob -> default (None: the study's own default, or absent).
    quick : dict
        knob -> default with ``quick=True`` (over ``knobs``).
    flags : dict
        command-line flag -> knob it sets (``"--h"``: ``"hs"``, ...).
    required : tuple of str
        Knobs that must be given.
    help : str
        One line: what it compares.
    """

    name: str
    function: str
    knobs: dict
    help: str
    quick: dict = field(default_factory=dict)
    flags: dict = field(default_factory=dict)
    required: tuple = ()

    def knob_values(self, quick, given) -> dict:
        """The knobs of one run: the defaults (quick ones with ``quick``) under ``given``.

        Raises
        ------
        ValueError
            ``"params: unknown [...]"`` for a knob the study does not take, or a missing
            required knob.
        """
        unknown = set(given) - set(self.knobs)
        if unknown:
            raise ValueError(f"params: unknown {sorted(unknown)} (known: {sorted(self.knobs)})")
        for name in self.required:
            if given.get(name) is None:
                raise ValueError(f"{name}: the {self.name!r} study needs {name}=...")
        out = dict(self.knobs)
        if quick:
            out.update(self.quick)
        out.update(given)
        return out

    def run(self, out_dir=".", quick=False, **given):
        """Run the study (:meth:`knob_values`, then its function)."""
        import importlib

        module, function = self.function.split(":")
        knobs = self.knob_values(quick, given)
        return getattr(importlib.import_module(module), function)(out_dir, quick, **knobs)

    @property
    def line(self) -> str:
        """The help line with the knobs (``cellnet compare --help``)."""
        return f"{self.help}; knobs: {', '.join(self.knobs) or 'none'}"


_HS = (2.0, 1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125)

#: name -> :class:`Study` (the order of ``cellnet compare --help``)
STUDIES = {s.name: s for s in (
    Study("competition", "homogenisation.compare:competition_report",
          dict(etas=(0.05, 0.3), hs=_HS, k=1.0, p_star=0.1, eps_star=0.1, half_length=16.0),
          "stiffness step on a chain vs the exact continuum (paper Sec. 3.2)",
          quick=dict(etas=(0.3,), hs=(1.0, 0.5, 0.25)), flags={"--h": "hs", "--eta": "etas"}),
    Study("tip", "homogenisation.compare:tip_report",
          dict(hs=(1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125), k=1.0, eta=0.3, sigma=1.0,
               eps_star=0.105, p_star=0.1, s_max=None),
          "apical growth zone on chains vs continuum.tip_growth (Sec. 3.3)",
          quick=dict(hs=(1.0, 0.5, 0.25)), flags={"--h": "hs", "--eta": "eta"}),
    Study("disc", "homogenisation.compare:disc_report",
          dict(ratios=(1 / 4, 1 / 8, 1 / 16, 1 / 32, 1 / 64), radius=None, q=None, p_a=None,
               cylinder=None, rims=("cut", "wall")),
          "2D disc of cells fed at its rim vs the stem's parabola (Sec. 4)",
          quick=dict(ratios=(1 / 4, 1 / 8, 1 / 16)), flags={"--h": "ratios"}),
    Study("tissue", "homogenisation.compare:tissue_report",
          dict(tissue=None, axis=None, K=None, stiffness=None, n_continuum=None),
          "your own cellnet.Tissue (network and stiffness field) vs the 1D continuum along an "
          "axis", flags={"--tissue": "tissue", "--axis": "axis"}, required=("tissue",)),
    Study("vertex", "homogenisation.vertex_comparison:validity_report",
          dict(lh_values=(0.5, 1.0, 2.0), mechanics=True),
          "one honeycomb in the vertex model, the mapped network model, the continuum and the "
          "continuum with mechanics (stiffness step, soft patch, fast-growing region; "
          "homogenisation.vertex_comparison)"),
    Study("field", "homogenisation.field_validity:run_field_study",
          dict(studies=None, seeds=None, n=None, dim=2),
          "2D/3D tissues (rectangles, hexagons, Voronoi, a label image; dim = 3: bricks, 3D "
          "Voronoi) vs continuum.HydraulicField with the cell problem's K "
          "(homogenisation.field_validity); --tissue SCENE: a network scene's own tissue, "
          "parameters and boundary conditions (homogenisation.tissue_validity; a vertex or "
          "field scene's tissue: the soft patch)",
          flags={"--dim": "dim"}),
)}

#: the study names, in table order
STUDY_NAMES = tuple(STUDIES)


def study(name) -> Study:
    """The :class:`Study` called ``name``; ValueError listing the studies otherwise."""
    if name not in STUDIES:
        raise ValueError(f"name: unknown validity study {name!r} (available: "
                         f"{', '.join(STUDY_NAMES)})")
    return STUDIES[name]
