"""The application layer: scenes, the model registry, the ``cellnet`` command, sweeps, run
storage and the figures of runs.

It sits above every model: it imports ``cellnet``'s models, ``continuum`` and
``homogenisation`` (each through its adapter in :mod:`cellnet.app.models`, only when that
model is used), and none of them imports it.

Modules: :mod:`~cellnet.app.schema` (value checkers, :class:`SceneError`),
:mod:`~cellnet.app.registry` (model name -> adapter; how to add a model),
:mod:`~cellnet.app.validate` (validation, TOML files, sweeps' grids),
:mod:`~cellnet.app.builtin` (built-in scenes), :mod:`~cellnet.app.runs` (run, store,
summarise), :mod:`~cellnet.app.outcome`, :mod:`~cellnet.io.storage` (HDF5 files),
:mod:`~cellnet.app.sweep` (Dask sweeps), :mod:`~cellnet.app.plots`,
:mod:`~cellnet.app.cli`; :mod:`~cellnet.app.scene` gathers the scene functions in one
namespace (``cellnet.app.scene``).
"""
