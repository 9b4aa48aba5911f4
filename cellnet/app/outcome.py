"""What a run of a scene returns, what it is given, and the helpers adapters share."""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Outcome:
    """What :func:`cellnet.app.runs.compute` returns: the raw result, the summary and how to
    store it.

    Attributes
    ----------
    model : str
    ok : bool
        False after a numerical failure (the partial result is still stored).
    message : str
    summary : dict
        Scalars of the run (printed, stored, gathered by sweeps).
    result : object
        The model's own result object.
    tissue : object
        The model object of chain and network runs.
    extra : dict
        Whatever else the adapter stores (e.g. the cylinder's map).
    """

    model: str
    ok: bool
    message: str
    summary: dict
    result: object = None
    tissue: object = None
    extra: dict = field(default_factory=dict)


@dataclass
class RunContext:
    """How a scene is run (beyond the scene itself): what the adapters' ``compute`` gets.

    Attributes
    ----------
    callbacks : list
        Trackers (:mod:`cellnet.numerics.trackers`) for the models' ``simulate(callbacks=...)``:
        progress, checkpoints.
    restart : str, optional
        Checkpoint to continue from (chain and network runs).
    progress : callable, optional
        ``progress(t)`` with the simulated time, for models that take a ``progress``
        argument instead of callbacks (the rod).
    out_dir : str
        Folder of the tables and figures of a validity study.
    """

    callbacks: list = field(default_factory=list)
    restart: object = None
    progress: object = None
    out_dir: str = "."


#: what a model's solve raises for a numerical reason (caught into a failed Outcome)
SOLVE_ERRORS = (RuntimeError, ValueError, FloatingPointError, np.linalg.LinAlgError)


def caught(fn):
    """``fn()`` with its RuntimeWarnings caught: (value, list of warning texts)."""
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always", RuntimeWarning)
        value = fn()
    return value, [str(w.message) for w in seen if issubclass(w.category, RuntimeWarning)]


def generic_summary_lines(outcome) -> list:
    """One ``name value`` line per summary entry, and the step count when the result has
    one."""
    lines = [f"{k:16s} {v:.6g}" if isinstance(v, float) else f"{k:16s} {v}"
             for k, v in outcome.summary.items()]
    stats = getattr(outcome.result, "stats", None)
    if isinstance(stats, dict) and "steps" in stats:
        lines.append(f"integration      {stats['steps']} steps, "
                     f"{stats.get('run_seconds', float('nan')):.3g} s run")
    return lines

