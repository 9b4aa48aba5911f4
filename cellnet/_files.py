"""Writing HDF5 files safely: atomically (never a half-written file where a finished one is
expected, nor a stray temporary one), and numpy values in JSON attributes."""
from __future__ import annotations

import contextlib
import os
import tempfile

import numpy as np


def json_default(obj):
    """``json.dumps`` ``default=`` for numpy arrays and scalars (others: their repr)."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    return repr(obj)


@contextlib.contextmanager
def atomic_h5(path):
    """Open a temporary HDF5 file beside ``path``; rename it over ``path`` only on success."""
    import h5py

    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".h5", dir=folder)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            yield f
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def padded_rows(rows):
    """Stack a list of 1D arrays into a NaN-padded 2D array (or pass a 2D array through):
    time-first datasets of runs whose cell count changes (division)."""
    if isinstance(rows, np.ndarray):
        return rows
    width = max((r.size for r in rows), default=0)
    out = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        out[i, :r.size] = r
    return out
