"""Argument checks shared by every solver: each raises ``ValueError`` starting with the name.

One place for the checks that cellnet, continuum and homogenisation all make, so that a bad
argument gets the same message whichever solver it was passed to.
"""
from __future__ import annotations

import math

import numpy as np


def _real(name, value):
    """A real scalar as a float, inf and NaN let through (booleans, None, arrays refused)."""
    if isinstance(value, (bool, np.bool_)) or value is None:
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if arr.ndim != 0:
        raise ValueError(f"{name} must be a scalar, got an array of shape {arr.shape}")
    return float(arr)


def scalar(name, value):
    """A finite real scalar (booleans, arrays, NaN and inf refused)."""
    x = _real(name, value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    return x


def nonnegative(name, value):
    """A finite scalar ``>= 0``."""
    x = scalar(name, value)
    if x < 0:
        raise ValueError(f"{name} must be >= 0, got {x}")
    return x


def positive(name, value):
    """A finite scalar ``> 0``."""
    x = scalar(name, value)
    if x <= 0:
        raise ValueError(f"{name} must be > 0, got {x}")
    return x


def positive_or_inf(name, value):
    """A scalar ``> 0`` where ``inf`` (or ``None``) means "switched off" (e.g. no growth)."""
    x = math.inf if value is None else _real(name, value)
    if math.isnan(x) or x <= 0:
        raise ValueError(f"{name} must be > 0 (or inf: no growth), got {value!r}")
    return x


def nonnegative_or_inf(name, value):
    """A scalar ``>= 0`` where ``inf`` is allowed (e.g. an infinitely fast exchange)."""
    x = _real(name, value)
    if math.isnan(x) or x < 0:
        raise ValueError(f"{name} must be >= 0 (or inf), got {x}")
    return x


def time_span(t_span):
    """``(t0, t1)`` as floats with ``t0 < t1``, both finite."""
    try:
        t0, t1 = (float(x) for x in t_span)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"t_span: expected two numbers (t0, t1), got {t_span!r}") from exc
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise ValueError(f"t_span: need finite t0 < t1, got {t_span!r}")
    return t0, t1


def output_times(t_eval, t0, t1, default=101):
    """Sorted output times inside ``[t0, t1]``; ``None`` gives ``default`` uniform times."""
    if t_eval is None:
        return np.linspace(t0, t1, default)
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or t_eval.size == 0:
        raise ValueError(f"t_eval: expected a non-empty 1D array, got shape {t_eval.shape}")
    if not np.all(np.isfinite(t_eval)):
        raise ValueError("t_eval: must be finite")
    if np.any(np.diff(t_eval) < 0):
        raise ValueError("t_eval: must be sorted in increasing order")
    if t_eval[0] < t0 or t_eval[-1] > t1:
        raise ValueError(f"t_eval: must lie inside t_span [{t0}, {t1}]")
    return np.ascontiguousarray(t_eval)


def per_item(name, value, n, positions, *, lower=None, strict=False, allow_inf=False):
    """A per-cell (or per-wall) parameter given as scalar, ``(n,)`` array or callable.

    ``positions`` is what a callable receives (cell positions, wall midpoints, material
    coordinates); a scalar result is broadcast.

    Raises ``ValueError`` starting with ``name`` on a wrong shape, NaN, or a value out of range.
    """
    if callable(value):
        try:
            arr = np.asarray(value(positions), dtype=float)
        except Exception as exc:  # the user's function failed: say which parameter
            raise ValueError(f"{name}: the callable raised {exc!r}") from exc
        if arr.shape == ():
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise ValueError(f"{name}: the callable must return shape ({n},), got {arr.shape}")
    else:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name}: expected a number, an array of shape ({n},) or a "
                             f"callable, got {value!r}") from exc
        if arr.ndim == 0:
            arr = np.full(n, float(arr))
        elif arr.shape != (n,):
            raise ValueError(f"{name}: expected a scalar or shape ({n},), got shape {arr.shape}")
    bad = np.isnan(arr) | (np.isinf(arr) if not allow_inf else np.isneginf(arr))
    if bad.any():
        raise ValueError(f"{name}: must be finite (got {arr[bad][0]} at index "
                         f"{int(np.flatnonzero(bad)[0])})")
    if lower is not None:
        low = arr <= lower if strict else arr < lower
        if low.any():
            rel = ">" if strict else ">="
            raise ValueError(f"{name}: must be {rel} {lower} (got {arr[low][0]} at index "
                             f"{int(np.flatnonzero(low)[0])})")
    return np.ascontiguousarray(arr)
