"""Writing files safely: atomically (never a half-written file where a finished one is
expected, nor a stray temporary one), HDF5 and JSON, and numpy values in JSON attributes.

:func:`atomic_path` is the one atomic write (a temporary beside the target, renamed over it
only on success, with the umask's permissions); :func:`atomic_h5` and :func:`write_json`
write through it.
"""
from __future__ import annotations

import contextlib
import json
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


def temporary_prefix(path):
    """Prefix of the temporary files that become ``path``: ``.NAME.tmp-PID-``."""
    return f".{os.path.basename(path)}.tmp-{os.getpid()}-"


def honour_umask(path):
    """Give a file made by :func:`tempfile.mkstemp` (always 0600) the permissions a plain
    ``open`` would (``0666`` less the umask), as the PNG figures beside it have."""
    mask = os.umask(0o022)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def remove_stale_temporaries(path):
    """Remove temporary files of ``path`` left by a writer that no longer runs (kill -9).

    Temporaries are named ``.NAME.tmp-PID-XXXX.SUFFIX`` beside ``path``; one is stale when no
    process ``PID`` exists. Those of live writers (concurrent runs) are left alone. Returns
    the removed paths.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    stem = f".{os.path.basename(path)}.tmp-"
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        if not name.startswith(stem):
            continue
        pid_text = name[len(stem):].partition("-")[0]
        if not pid_text.isdigit():
            continue
        try:
            os.kill(int(pid_text), 0)
            continue  # its writer is alive
        except ProcessLookupError:
            pass
        except (PermissionError, OverflowError):
            continue  # another user's live process (or not a pid at all)
        try:
            os.remove(os.path.join(folder, name))
            removed.append(os.path.join(folder, name))
        except OSError:
            pass
    return removed


@contextlib.contextmanager
def atomic_path(path, suffix):
    """A temporary file name beside ``path`` to write; renamed over ``path`` only when the
    block ends without an exception (else removed).

    The temporary is ``.NAME.tmp-PID-XXXX<suffix>`` (found and removed by
    :func:`remove_stale_temporaries` if its writer is killed); the file gets the permissions
    of the umask, like any file the user creates.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=temporary_prefix(path), suffix=suffix, dir=folder)
    os.close(fd)
    try:
        yield tmp
        honour_umask(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


@contextlib.contextmanager
def atomic_h5(path):
    """Open a temporary HDF5 file beside ``path``; rename it over ``path`` only on success
    (:func:`atomic_path`)."""
    import h5py

    with atomic_path(path, ".h5") as tmp:
        with h5py.File(tmp, "w") as f:
            yield f


def write_json(path, data):
    """Write ``data`` as JSON to ``path`` atomically (:func:`atomic_path`; numpy values
    through :func:`json_default`)."""
    with atomic_path(path, ".json") as tmp:
        with open(tmp, "w") as fh:
            json.dump(data, fh, default=json_default)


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
