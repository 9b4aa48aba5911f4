"""Running a validated scene, storing its outcome and summarising it, for every model
through its adapter (:mod:`cellnet.app.registry`)."""
from __future__ import annotations

from .outcome import Outcome, RunContext
from .registry import adapter
from .validate import prepare


def simulated_time(scene: dict):
    """The end of the simulated time span of a scene's run (for a progress line), or None
    for the models without one (steady solutions, validity studies)."""
    return adapter(scene["model"]).simulated_time(scene)


def _callbacks(callbacks, progress, checkpoint, checkpoint_steps):
    """The trackers of a run: the given ones, the progress (as a callback), a checkpoint."""
    from cellnet.numerics.trackers import CheckpointTracker, checked_callbacks

    out = checked_callbacks(callbacks)
    if progress is not None and progress not in out:
        takes_state = hasattr(progress, "steps")  # a tracker: progress(t, state)
        out.append(progress if takes_state else (lambda t, state: progress(t)))
    if checkpoint is not None:
        out.append(CheckpointTracker(checkpoint, checkpoint_steps))
    return out


def compute(scene: dict, *, prepared=None, checkpoint=None, checkpoint_steps=100,
            restart=None, progress=None, out_dir=None, callbacks=None) -> Outcome:
    """Run a validated scene; nothing is written except checkpoints (and, for a comparison,
    its tables and figures in ``out_dir``).

    Parameters
    ----------
    prepared : object, optional
        The result of :func:`cellnet.app.validate.prepare` (built again when omitted).
    checkpoint, checkpoint_steps
        A :class:`cellnet.numerics.trackers.CheckpointTracker` writing ``checkpoint`` every
        ``checkpoint_steps`` accepted steps (chain and network models).
    restart : str, optional
        Continue a chain or network run from its checkpoint.
    progress : callable, optional
        ``progress(t)`` with the simulated time (a :class:`cellnet.numerics.trackers.ProgressTracker`
        or any callable): at the output times and pauses of chain, network, sphere and
        dynamic cylinder runs, as the rod reports it. The result is the same with and
        without it. Steady models take none.
    out_dir : str, optional
        Folder of a validity study's tables and figures (default: the current folder).
    callbacks : sequence of callable, optional
        More trackers (``cb(t, state)``, :mod:`cellnet.numerics.trackers`).
    """
    if prepared is None:
        prepared = prepare(scene)
    context = RunContext(callbacks=_callbacks(callbacks, progress, checkpoint,
                                              checkpoint_steps),
                         restart=restart, progress=progress, out_dir=out_dir or ".")
    return adapter(scene["model"]).compute(scene, prepared, context)


def save_outcome(path, scene: dict, outcome: Outcome):
    """Write an :class:`Outcome` to one HDF5 file (atomically), storing only the requested
    fields at the requested times."""
    from cellnet.io import storage

    ad = adapter(outcome.model)
    stored = dict(scene, summary=outcome.summary)
    if ad.own_save is not None:
        return ad.own_save(path, scene, stored, outcome)
    datasets, groups = ad.datasets(scene, outcome, stored)
    units = None
    if ad.units:  # computed in the scene's [units]
        from .models._tissue import run_units

        units = run_units(scene, outcome.tissue)
    return storage.save_datasets(path, datasets, scene=stored, model=outcome.model,
                                 success=outcome.ok, message=outcome.message, groups=groups,
                                 units=units)


def summary_lines(scene: dict, outcome: Outcome) -> list:
    """Human-readable lines of a run's summary (the chain keeps its classic report)."""
    return adapter(outcome.model).summary_lines(scene, outcome)
