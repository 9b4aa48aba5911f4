"""Compare stored runs dataset by dataset, bit for bit.

Usage::

    python tools/compare_runs.py BEFORE AFTER [--allow-extra]

``BEFORE`` and ``AFTER`` are two HDF5 run files (``cellnet run -o``), or two folders whose
``*.h5`` files of the same name are compared. Every dataset (every group, recursively) must
have the same dtype, shape and bytes in both (NaN equals NaN only as the same bit pattern);
attributes (versions, the stored scene, statistics with timings) are not compared. A dataset
present in one file only is a difference (with ``--allow-extra``, one that only ``AFTER``
has is listed but allowed: a new output). Exit status 0 when every pair is identical, 1
otherwise; one line per file, then one line per differing dataset (with the largest
absolute difference of numeric data of the same shape).
"""
from __future__ import annotations

import argparse
import pathlib
import sys

import h5py
import numpy as np


def datasets(path):
    """``name -> array`` of every dataset of an HDF5 file."""
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()])
                     if isinstance(obj, h5py.Dataset) else None)
    return out


def _largest_difference(a, b):
    if a.shape != b.shape or a.dtype.kind not in "fiub" or b.dtype.kind not in "fiub":
        return ""
    with np.errstate(invalid="ignore", over="ignore"):
        d = np.abs(a.astype(float) - b.astype(float))
    finite = d[np.isfinite(d)]
    nan_mismatch = int(np.sum(np.isnan(a.astype(float)) != np.isnan(b.astype(float))))
    text = f"max |difference| {finite.max():.3g}" if finite.size else ""
    if nan_mismatch:
        text += f"{', ' if text else ''}{nan_mismatch} NaN in one only"
    return text


def compare_files(before, after, allow_extra=False):
    """The differences of two run files: a list of lines (empty: identical)."""
    a, b = datasets(before), datasets(after)
    lines = []
    for name in sorted(set(a) | set(b)):
        if name not in b:
            lines.append(f"  {name}: only in {before}")
            continue
        if name not in a:
            if not allow_extra:
                lines.append(f"  {name}: only in {after}")
            continue
        x, y = np.asarray(a[name]), np.asarray(b[name])
        if x.dtype != y.dtype or x.shape != y.shape:
            lines.append(f"  {name}: {x.dtype}{x.shape} against {y.dtype}{y.shape}")
        elif x.tobytes() != y.tobytes():
            lines.append(f"  {name}: values differ ({_largest_difference(x, y)})")
    return lines


def pairs(before, after):
    """The ``(before, after)`` file pairs of two files or two folders."""
    before, after = pathlib.Path(before), pathlib.Path(after)
    if before.is_file() and after.is_file():
        return [(before, after)], []
    if not (before.is_dir() and after.is_dir()):
        raise SystemExit(f"compare_runs: expected two files or two folders, got {before} and "
                         f"{after}")
    names = sorted(p.name for p in before.glob("*.h5"))
    missing = [n for n in names if not (after / n).is_file()]
    return [(before / n, after / n) for n in names if n not in missing], missing


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--allow-extra", action="store_true",
                        help="datasets only AFTER has are listed as allowed, not as changes")
    args = parser.parse_args(argv)
    found, missing = pairs(args.before, args.after)
    failed = bool(missing)
    for name in missing:
        print(f"{name}: missing in {args.after}")
    for x, y in found:
        lines = compare_files(x, y, args.allow_extra)
        n = len(datasets(x))
        print(f"{x.name}: {'identical' if not lines else 'DIFFERENT'} ({n} datasets)")
        for line in lines:
            print(line)
        failed |= bool(lines)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
