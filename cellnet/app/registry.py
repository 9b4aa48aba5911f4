"""The model registry: one table from model name to the import path of its adapter.

An adapter is a module that tells the application layer everything it needs about one
model; the models themselves never import the application layer. Adapters are imported
only when their model is used, so a chain run loads the chain adapter and, through it, only
the chain kernels (no continuum, no homogenisation).

**Adding a model** (a note for developers):

1. Write the adapter, e.g. ``cellnet/app/models/vertex.py``, importing the model lazily
   (inside the functions), never at module level::

       from cellnet.schema import POSITIVE, number, run_table, output_table
       from cellnet.outcome import Outcome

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

   Optional: ``OPTIONAL_TABLES`` (tables that stay absent unless given), ``DEFAULTS`` (a base
   scene whose values override the schema defaults), ``cross_check(given, out)`` (checks
   across keys, ``given`` the scene as written, ``out`` the completed one),
   ``check_sweep(name, scene)`` (refuse a swept key), ``NO_SWEEP`` (a reason: the model
   cannot be swept), ``summary_lines(scene, outcome)``, ``save(path, scene, stored,
   outcome)`` (instead of ``datasets``), ``plot_run(png, scene, outcome)`` (a figure drawn
   from the live result), ``CHECKPOINTS = True`` (the run takes ``--checkpoint-every``) and
   ``vtk_frames(scene, data)`` (``cellnet export --vtk``: the tissue, times, per-cell fields
   and per-time vertex positions or None, as :func:`cellnet.write_vtk` takes them; a
   ValueError saying why a stored run cannot be exported), ``vtk_extra(scene, data, out)``
   (with ``vtk_frames``: further series that ``cellnet export`` writes beside the cells'
   ``.pvd`` ``out``, e.g. a vertex run's walls; called before the cells are written, it
   returns ``[(files written, .pvd last; field names), ...]``, listed in the message, or a
   ValueError before writing anything) and ``cell_fields(data)`` (``cellnet plot
   --field/--times``: the stored 2D cells, as :class:`cellnet.app.plots.StoredCells`, or a
   list of one per stored output for cells that move, and the drawable per-cell fields,
   name -> ``(n_t, n_cells)``; a :class:`cellnet.app.plots.FieldPlotError` saying why a run
   has no cells to draw).
2. Add one line to :data:`ADAPTERS` below.

That is all: validation, ``cellnet run``, ``cellnet sweep``, ``cellnet plot`` and the stored
file follow from the adapter. Tests of the adapter go beside the model's tests.
"""
from __future__ import annotations

from importlib import import_module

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
}

MODELS = tuple(ADAPTERS)


def adapter(model: str):
    """The adapter module of ``model`` (imported on first use).

    Raises
    ------
    KeyError
        For a model that is not registered (scenes check the name first).
    """
    return import_module(ADAPTERS[model])
