"""Argument checks shared by every solver: each raises ``ValueError`` starting with the name.

One place for the checks that cellnet, continuum and homogenisation all make, so that a bad
argument gets the same message whichever solver it was passed to.

The rule, everywhere:

- a *number* is a Python ``int``/``float``, a numpy integer or floating scalar (or a 0-d
  numeric array); booleans, strings, ``None`` and complex numbers are refused by name (``"1"``
  is not converted, ``True`` is not 1);
- where an *integer* is meant (sizes, counts, step limits) only integers are accepted:
  ``10.5`` is refused, never truncated, and so is ``10.0``;
- array-valued parameters must hold numbers (a boolean or string array is refused).
"""
from __future__ import annotations

import math
import numbers
import operator

import numpy as np


def _kind(value):
    """A short description of a refused value's type, for the message."""
    if isinstance(value, (bool, np.bool_)):
        return "a boolean"
    if isinstance(value, (str, bytes)):
        return "a string"
    if value is None:
        return "None"
    if isinstance(value, (complex, np.complexfloating)):
        return "a complex number"
    return f"a {type(value).__name__}"


def _real(name, value):
    """A real scalar as a float, inf and NaN let through (booleans, strings, None refused)."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        return float(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        if isinstance(value, (np.ndarray, list, tuple)):
            raise ValueError(f"{name} must be a scalar, got an array of shape "
                             f"{np.shape(value)}")
        raise ValueError(f"{name} must be a real number, got {_kind(value)} ({value!r})")
    return float(value)


def integer(name, value, minimum=None, maximum=None):
    """An integer (Python or numpy; booleans, floats and strings refused) within bounds."""
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be an integer, got a boolean ({value!r})")
    try:
        i = operator.index(value)
    except TypeError:
        raise ValueError(f"{name} must be an integer, got {_kind(value)} ({value!r})"
                         + ("; it is not rounded" if isinstance(value, numbers.Real) else "")
                         ) from None
    if minimum is not None and i < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {i}")
    if maximum is not None and i > maximum:
        raise ValueError(f"{name} must be an integer <= {maximum}, got {i}")
    return int(i)


def boolean(name, value):
    """A boolean flag (Python or numpy bool); numbers and strings refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {_kind(value)} ({value!r})")
    return bool(value)


def choice(name, value, options):
    """One of ``options`` (strings), compared exactly."""
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name} must be one of {tuple(options)}, got {value!r}")
    return value


def in_range(name, value, low, high, *, closed_high=False):
    """A finite scalar with ``low <= value < high`` (``<= high`` if ``closed_high``)."""
    x = scalar(name, value)
    if not (low <= x and (x <= high if closed_high else x < high)):
        bracket = "]" if closed_high else ")"
        raise ValueError(f"{name}: must lie in [{low:g}, {high:g}{bracket}, got {x:g}")
    return x


def tolerances(rtol, atol, volume_scale):
    """``(rtol, atol)`` of an adaptive integrator: ``rtol`` in ``[1e-14, 1)``, ``atol > 0``.

    ``atol=None`` gives ``1e-3 rtol volume_scale`` (the models' default: a thousandth of the
    relative tolerance of a typical cell volume).
    """
    rtol = in_range("rtol", rtol, 1e-14, 1.0)
    if atol is None:
        return rtol, 1e-3 * rtol * float(volume_scale)
    x = _real("atol", atol)
    if not (math.isfinite(x) and x > 0):
        raise ValueError(f"atol: must be finite and > 0, got {x}")
    return rtol, x


def optional_positive(name, value):
    """``None`` (use the default) or a finite scalar ``> 0``."""
    return None if value is None else positive(name, value)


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
    if isinstance(t_span, (str, bytes)):
        raise ValueError(f"t_span: expected two numbers (t0, t1), got {t_span!r}")
    try:
        t0, t1 = t_span
        t0, t1 = _real("t_span[0]", t0), _real("t_span[1]", t1)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"t_span: expected two numbers (t0, t1), got {t_span!r}") from exc
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise ValueError(f"t_span: need finite t0 < t1, got {t_span!r}")
    return t0, t1


def output_times(t_eval, t0, t1, default=101):
    """Sorted output times inside ``[t0, t1]``; ``None`` gives ``default`` uniform times."""
    if t_eval is None:
        return np.linspace(t0, t1, default)
    t_eval = numeric_array("t_eval", t_eval)
    if t_eval.ndim != 1 or t_eval.size == 0:
        raise ValueError(f"t_eval: expected a non-empty 1D array, got shape {t_eval.shape}")
    if not np.all(np.isfinite(t_eval)):
        raise ValueError("t_eval: must be finite")
    if np.any(np.diff(t_eval) < 0):
        raise ValueError("t_eval: must be sorted in increasing order")
    if t_eval[0] < t0 or t_eval[-1] > t1:
        raise ValueError(f"t_eval: must lie inside t_span [{t0}, {t1}]")
    return np.ascontiguousarray(t_eval)


def numeric_array(name, value):
    """``value`` as a float array; refused (by name) when it holds booleans or strings."""
    if isinstance(value, (str, bytes, bool, np.bool_)) or value is None:
        raise ValueError(f"{name}: expected numbers, got {_kind(value)} ({value!r})")
    raw = np.asarray(value)
    if isinstance(value, (list, tuple)) and raw.dtype.kind in "iuf":
        raw = np.asarray(value, dtype=object)  # a True among numbers would become 1
    if raw.dtype.kind not in "iuf":
        if raw.dtype.kind == "O":  # lists of Python numbers mixed with other objects
            flat = raw.ravel().tolist()
            bad = next((v for v in flat if isinstance(v, (bool, np.bool_))
                        or not isinstance(v, numbers.Real)), None)
            if bad is None:
                return raw.astype(float)
            raise ValueError(f"{name}: expected numbers, found {_kind(bad)} ({bad!r})")
        raise ValueError(f"{name}: expected numbers, got an array of dtype {raw.dtype}")
    return raw.astype(float)


def per_item(name, value, n, positions, *, lower=None, strict=False, allow_inf=False):
    """A per-cell (or per-wall) parameter given as scalar, ``(n,)`` array or callable.

    ``positions`` is what a callable receives (cell positions, wall midpoints, material
    coordinates); a scalar result is broadcast.

    Raises ``ValueError`` starting with ``name`` on a wrong shape, NaN, or a value out of range.
    """
    if callable(value):
        try:
            returned = value(positions)
        except Exception as exc:  # the user's function failed: say which parameter
            raise ValueError(f"{name}: the callable raised {exc!r}") from exc
        arr = numeric_array(f"{name} (returned by the callable)", returned)
        if arr.shape == ():
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise ValueError(f"{name}: the callable must return shape ({n},), got {arr.shape}")
    else:
        try:
            arr = numeric_array(name, value)
        except ValueError as exc:
            raise ValueError(f"{name}: expected a number, an array of shape ({n},) or a "
                             f"callable, got {_kind(value) if np.ndim(value) == 0 else 'an array'}"
                             f" ({value!r})") from exc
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
