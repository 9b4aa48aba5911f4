"""The model registry: one table from model name to the import path of its adapter.

An adapter is a module that tells the application layer everything it needs about one
model; the models themselves never import the application layer. Adapters are imported
only when their model is used, so a chain run loads the chain adapter and, through it, only
the chain kernels (no continuum, no homogenisation).

**Adding a model** (a note for developers):

1. Write the adapter, e.g. ``cellnet/app/models/vertex.py``, importing the model lazily
   (inside the functions), never at module level::

       from cellnet.app.schema import POSITIVE, number, run_table, output_table
       from cellnet.app.outcome import Outcome

       SCHEMA = {                              # table -> key -> (checker, default)
           "vertex": {"nx": (number(*POSITIVE), 6)},
           "run": run_table(t_end=1.0, n_output=11),
           "output": output_table(("pressure", "volume")),
       }

       def build(scene):                       # the model object; ValueErrors of the
           from cellnet.vertex import VertexTissue   # constructor -> schema.model_error
           return VertexTissue(...)

       def simulated_time(scene):              # None for steady models
           return scene["run"]["t_end"]

       def compute(scene, model, context):     # -> Outcome(model, ok, message, summary,
           res = model.simulate(...,           #               result)
                                callbacks=context.callbacks)
           return Outcome("vertex", True, "reached the end of t_span", {...}, res)

       def datasets(scene, outcome, stored):   # name -> (array, units, description,
           return {...}, {}                    #          time_first); groups of scalars

       def plot(data, png):                    # the standard figure of a stored run
           ...                                 # (data: dataset name -> array); False if
           return True                         # there is nothing to draw

       def final_profiles(result):             # sweeps: the last pressure/volume profile
           return {"pressure": ..., "volume": ...}

   Optional: every other hook of :class:`Adapter` (its docstring lists them with their
   defaults); the layer asks the :class:`Adapter`, never the module, so a hook a module
   leaves out takes its default in one place.
2. Add one line to :data:`ADAPTERS` below.

That is all: validation, ``cellnet run``, ``cellnet sweep``, ``cellnet plot`` and the stored
file follow from the adapter. Tests of the adapter go beside the model's tests.
"""
from __future__ import annotations

from functools import lru_cache
from importlib import import_module
from typing import Protocol

#: model name -> import path of its adapter (the order is the order of ``--list`` and errors)
ADAPTERS = {
    "chain": "cellnet.app.models.chain",
    "network": "cellnet.app.models.network",
    "rod": "cellnet.app.models.rod",
    "cylinder": "cellnet.app.models.cylinder",
    "comparison": "cellnet.app.models.comparison",
    "self-similar": "cellnet.app.models.self_similar",
    "tip": "cellnet.app.models.tip",
    "sphere": "cellnet.app.models.sphere",
    "vertex": "cellnet.app.models.vertex",
    "field": "cellnet.app.models.field",
    "morphoelastic": "cellnet.app.models.morphoelastic",
}

MODELS = tuple(ADAPTERS)


class AdapterModule(Protocol):
    """What an adapter module must define (the optional hooks: :class:`Adapter`)."""

    SCHEMA: dict

    def compute(self, scene, prepared, context): ...

    def simulated_time(self, scene): ...

    def plot(self, data, png): ...


#: the required parts of an adapter module
REQUIRED = ("SCHEMA", "compute", "simulated_time", "plot")


class Adapter:
    """One model's adapter module behind one interface: its required parts and every
    optional hook with its default, so that the application layer asks here and never
    probes the module.

    Required in the module (:class:`AdapterModule`): ``SCHEMA``, ``compute``,
    ``simulated_time``, ``plot``, and ``save`` or ``datasets``. Optional, with the default
    the layer uses when the module leaves it out:

    ==========================  =================================================  ==========
    hook                        what                                               default
    ==========================  =================================================  ==========
    ``DEFAULTS``                a base scene over the schema's defaults             ``{}``
    ``OPTIONAL_TABLES``         tables that stay absent unless given                ``()``
    ``cross_check(given, out)`` checks across keys                                  none
    ``build(scene)``            the model object (the last part of validation)     ``None``
    ``check_sweep(name, sc)``   refuse a swept key                                  none
    ``NO_SWEEP``                why the model cannot be swept                       ``None``
    ``CHECKPOINTS``             the run takes ``--checkpoint-every``                ``False``
    ``UNITS``                   computed in the scene's ``[units]``                 ``False``
    ``save(...)``               write the run itself (``own_save``; else the        datasets
                                ``datasets`` through ``runs.save_outcome``)
    ``summary_lines(sc, out)``  the printed summary                                 generic
    ``plot_run(png, sc, out)``  a figure drawn from the live result                 the file's
    ``final_profiles(res)``     sweeps: the last profiles                           none
    ``vtk_frames(sc, data)``    ``cellnet export`` (with ``vtk_extra``)             refused
    ``cell_fields(data)``       ``cellnet plot --field``                            refused
    ``build_network(sc, ...)``  the scene's tissue (``compare field --tissue``)     refused
    ==========================  =================================================  ==========
    """

    def __init__(self, model, module):
        missing = [name for name in REQUIRED if not hasattr(module, name)]
        if not (hasattr(module, "save") or hasattr(module, "datasets")):
            missing.append("save or datasets")
        if missing:
            raise TypeError(f"adapter {module.__name__} of model {model!r} lacks "
                            f"{', '.join(missing)}")
        self.model, self.module = model, module
        m = module
        self.SCHEMA = m.SCHEMA
        self.defaults = getattr(m, "DEFAULTS", {})
        self.optional_tables = tuple(getattr(m, "OPTIONAL_TABLES", ()))
        self.no_sweep = getattr(m, "NO_SWEEP", None)
        self.checkpoints = bool(getattr(m, "CHECKPOINTS", False))
        self.units = bool(getattr(m, "UNITS", False))
        self.compute = m.compute
        self.simulated_time = m.simulated_time
        self.plot = m.plot
        self.final_profiles = getattr(m, "final_profiles", None)
        #: the module's own writer of a run (``save``), or None: its ``datasets`` are
        #: written by :func:`cellnet.app.runs.save_outcome`
        self.own_save = getattr(m, "save", None)
        self.datasets = getattr(m, "datasets", None)
        self.vtk_frames = getattr(m, "vtk_frames", None)
        self.vtk_extra = getattr(m, "vtk_extra", None)
        self.cell_fields = getattr(m, "cell_fields", None)
        self.build_network = getattr(m, "build_network", None)

    def __repr__(self):
        return f"Adapter({self.model!r}, {self.module.__name__})"

    def build(self, scene):
        """The model object of a validated scene (None for models that build none)."""
        build = getattr(self.module, "build", None)
        return build(scene) if build is not None else None

    def cross_check(self, given, out):
        """The module's checks across keys (none by default)."""
        check = getattr(self.module, "cross_check", None)
        if check is not None:
            check(given, out)

    def check_sweep(self, name, scene):
        """Refuse a swept key (the module's ``check_sweep``; none by default)."""
        check = getattr(self.module, "check_sweep", None)
        if check is not None:
            check(name, scene)


    def summary_lines(self, scene, outcome):
        """The printed lines of a run's summary (the generic ``key value`` lines unless the
        module has its own)."""
        own = getattr(self.module, "summary_lines", None)
        if own is not None:
            return own(scene, outcome)
        from .outcome import generic_summary_lines

        return generic_summary_lines(outcome)

    def plot_run(self, png, scene, outcome):
        """The figure drawn from the live result (True/False), or None when the module draws
        from the stored file only."""
        own = getattr(self.module, "plot_run", None)
        return own(png, scene, outcome) if own is not None else None


def models_with(hook):
    """The models whose adapter has ``hook`` (an optional one: ``vtk_frames``, ...)."""
    return [m for m in MODELS if getattr(adapter(m), hook) is not None]


@lru_cache(maxsize=None)
def adapter(model: str) -> Adapter:
    """The :class:`Adapter` of ``model`` (its module imported on first use, once).

    Raises
    ------
    KeyError
        For a model that is not registered (scenes check the name first).
    """
    return Adapter(model, import_module(ADAPTERS[model]))
