"""Trackers: callbacks that follow a running model (a progress line, checkpoints).

Every time-dependent model's ``simulate(..., callbacks=None)`` takes a sequence of
callables. Each is called as ``cb(t, state)``:

- at every output time ``t`` (in order, once the result's row there is computed), with
  ``state["kind"] == "output"``;
- at the model's pauses, with ``state["kind"] == "pause"`` and ``t`` the time reached.
  :meth:`cellnet.Tissue.simulate` pauses its compiled loop every ``steps`` accepted steps,
  the smallest ``steps`` attribute among the callbacks (none: no pauses), and so does the
  sphere's compiled loop (its former nested path pauses at each accepted step of its
  integrator); the dynamic cylinder has no pauses (its outputs
  are computed after the integration).

``state`` is a dict of the model's current arrays (read only: copy what you keep), e.g.
``{"volume": V, "grown_volume": G, "steps": n}`` for a tissue, where ``steps`` counts the
accepted steps so far; a tissue's pauses also carry ``state["checkpoint"]``, a function
returning the ``(arrays, attributes)`` from which the run can be continued bit for bit.
Pauses never change a chain's trajectory, nor a network's on the compiled LDL^T path:
with and without trackers the results agree bit for bit (only ``rhs_evaluations`` counts
the one evaluation each resumed segment repeats).

A callback that raises stops the run cleanly: the model raises
:class:`cellnet.IntegrationError` from the callback's exception, its ``partial`` the result
up to the last completed output time. No integrator writes files: checkpoints are written by
:class:`CheckpointTracker`.
"""
from __future__ import annotations

import json
import math
import sys
import time

import numpy as np

from .files import atomic_h5, json_default
from .errors import IntegrationError


def checked_callbacks(callbacks):
    """The callbacks as a list, each checked to be callable (``ValueError`` naming it)."""
    if callbacks is None:
        return []
    if callable(callbacks):
        callbacks = [callbacks]
    try:
        out = list(callbacks)
    except TypeError:
        raise ValueError(f"callbacks: expected a sequence of callables cb(t, state), got "
                         f"{callbacks!r}") from None
    for i, cb in enumerate(out):
        if not callable(cb):
            raise ValueError(f"callbacks[{i}]: expected a callable cb(t, state), got {cb!r}")
    return out


def pause_steps(callbacks) -> int:
    """Accepted steps between pauses the callbacks ask for (their smallest ``steps``
    attribute); 0 for none."""
    wanted = [int(cb.steps) for cb in callbacks if getattr(cb, "steps", None)]
    return max(min(wanted), 1) if wanted else 0


def notify(callbacks, t, state):
    """Call every callback with ``(t, state)``; the exception one of them raised, or None."""
    for cb in callbacks:
        try:
            cb(t, state)
        except Exception as exc:  # noqa: BLE001 - any tracker failure stops the run
            return exc
    return None


def stopped(exc, t, partial):
    """The :class:`IntegrationError` of a run stopped at ``t`` by a callback's ``exc``
    (``partial`` the result so far; raise it ``from exc``)."""
    message = (f"integration stopped at t={t:.6g}: a callback raised "
               f"{type(exc).__name__}: {exc}")
    if hasattr(partial, "success"):  # results that carry a status say why they stopped
        partial.success = False
        partial.message = message
    return IntegrationError(message, partial=partial)


class ProgressTracker:
    """A one-line progress bar over simulated time, redrawn in place on ``stream``.

    Parameters
    ----------
    t_end : float
        The end of the simulated time span (the model's time unit).
    t_start : float
        Its start.
    stream : file, optional
        Default ``sys.stderr``.
    width : int
        Characters of the bar.
    delay : float
        Wall-clock seconds before the line first appears (0: at once). A run that ends
        sooner shows nothing, so a delay of a few seconds shows the line only for runs that
        take that long.
    interval : float
        Wall-clock seconds wanted between a tissue's pauses: :attr:`steps` is adapted to
        the measured step rate.

    Notes
    -----
    Written by hand rather than with tqdm: the line is one ``write`` per percent, and the
    tracker also tells the model how often to pause (:attr:`steps`), which tqdm has no
    notion of. Callable as ``tracker(t, state)`` (a callback) or ``tracker(t)`` (the
    ``progress=`` argument of the continuum models).
    """

    def __init__(self, t_end, *, t_start=0.0, stream=None, width=30, delay=0.0,
                 interval=0.25):
        self.t_start, self.t_end = float(t_start), float(t_end)
        self.stream, self.width = stream or sys.stderr, int(width)
        self.delay, self.interval = float(delay), float(interval)
        self.steps = 20
        self.shown, self.percent = False, -1
        self._started = time.perf_counter()
        self._last = (self._started, None)

    def _adapt(self, state, now):
        n = state.get("steps") if isinstance(state, dict) else None
        if n is None:
            return
        then, n_then = self._last
        if n_then is not None and n > n_then and now > then:
            self.steps = int(min(max((n - n_then) * self.interval / (now - then), 1), 1e6))
        self._last = (now, n)

    def fraction(self, t):
        """The fraction of the simulated time span reached at ``t``, in [0, 1]."""
        span = self.t_end - self.t_start
        return min(max((float(t) - self.t_start) / span, 0.0), 1.0) if span > 0 else 1.0

    def __call__(self, t, state=None):
        now = time.perf_counter()
        self._adapt(state, now)
        frac = self.fraction(t)
        percent = int(100 * frac)
        if now - self._started < self.delay:
            return  # a run that ends within the delay shows nothing
        if self.shown and percent == self.percent:
            return  # redraw once per percent: some models report every solver step
        self.percent = percent
        k = int(round(frac * self.width))
        self.stream.write(f"\r[{'#' * k}{'.' * (self.width - k)}] t = {float(t):.4g} / "
                          f"{self.t_end:.4g} ({100 * frac:3.0f}%)")
        self.stream.flush()
        self.shown = True

    def close(self):
        """End the line (if one was drawn)."""
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def save_checkpoint(path, arrays, attrs):
    """Write a restart checkpoint atomically: ``arrays`` as datasets, ``attrs`` as the JSON
    attribute ``checkpoint``."""
    with atomic_h5(path) as f:
        f.attrs["checkpoint"] = json.dumps(attrs, default=json_default)
        for name, value in arrays.items():
            f.create_dataset(name, data=np.asarray(value))


def load_checkpoint(path):
    """Read a checkpoint written by :func:`save_checkpoint`: ``(arrays, attrs)``."""
    import h5py

    with h5py.File(path, "r") as f:
        return ({name: f[name][...] for name in f}, json.loads(f.attrs["checkpoint"]))


class CheckpointTracker:
    """Write a restart checkpoint at a run's pauses, at least ``steps`` accepted steps apart.

    Parameters
    ----------
    path : str or os.PathLike
        The checkpoint file (HDF5), atomically replaced at each write.
    steps : int
        Accepted steps between checkpoints (the run pauses at least this often).
    on_write : callable, optional
        Called with ``path`` after each write.

    Only the pauses of models that can be continued (their ``state["checkpoint"]``) are
    written; ``writes`` counts the checkpoints written.
    """

    def __init__(self, path, steps=100, on_write=None):
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise ValueError(f"steps: expected an integer >= 1, got {steps!r}")
        if on_write is not None and not callable(on_write):
            raise ValueError(f"on_write: expected a callable or None, got {on_write!r}")
        self.path, self.steps, self.on_write = path, int(steps), on_write
        self.writes, self._written_at = 0, -math.inf

    def __call__(self, t, state):
        record = state.get("checkpoint")
        if record is None or state["steps"] - self._written_at < self.steps:
            return
        arrays, attrs = record()
        save_checkpoint(self.path, arrays, attrs)
        self._written_at = state["steps"]
        self.writes += 1
        if self.on_write is not None:
            self.on_write(self.path)
