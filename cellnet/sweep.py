"""Parameter sweeps of a scene on Dask (``dask.distributed``), gathered into one HDF5 file.

A sweep is a scene with a ``[sweep]`` table mapping ``"table.key"`` to a list of values; the
grid is their Cartesian product. Points run as independent tasks on a local cluster (default)
or on an existing scheduler (``address``). A point that fails (a numerical failure, say) is
recorded with its error and does not stop the sweep.

File layout (plain h5py): ``/grid/<table.key>`` (n_points,) parameter values,
``/summary/<name>`` (n_points,) the summary of each point (NaN when failed),
``/pressure`` and ``/volume`` (n_points, n_cells) final profiles (NaN padded), ``/ok``
(n_points,) bool, ``/error`` (n_points,) strings; attributes: the scene JSON and the version.
"""
from __future__ import annotations

import json

import numpy as np


def run_point(scene: dict) -> dict:
    """Run one validated scene; return its summary and final profiles, or its error.

    ``pressure`` is the last stored pressure profile (cells for chain and network models,
    material cells for the rod, axis-to-surface for the cylinder); ``volume`` the last cell
    volumes (rod: current cell lengths; cylinder: the current radii ``r``).
    """
    from .scene import compute

    try:
        outcome = compute(scene)
        if not outcome.ok:
            return _failed(outcome.message)
        res, model = outcome.result, scene["model"]
        if model in ("chain", "network"):
            pressure, volume = res.pressure[-1], res.volume[-1]
        elif model == "rod":
            pressure, volume = res.p[-1], res.cell_length[-1]
        else:
            pressure, volume = res.p, res.r
        return {"ok": True, "error": "", "summary": outcome.summary,
                "pressure": np.asarray(pressure), "volume": np.asarray(volume)}
    except (ValueError, RuntimeError, FloatingPointError, ArithmeticError) as exc:
        return _failed(f"{type(exc).__name__}: {exc}")


def _failed(error):
    return {"ok": False, "error": error, "summary": {}, "pressure": np.zeros(0),
            "volume": np.zeros(0)}


def run_sweep(scene: dict, output, *, address=None, n_workers=2, progress=None):
    """Run every point of ``scene['sweep']`` on Dask and write one HDF5 file.

    Parameters
    ----------
    scene : dict
        A validated scene with a ``sweep`` table.
    output : str or os.PathLike
        The HDF5 file (written atomically once every point has returned).
    address : str, optional
        Scheduler address of an existing cluster; default: a local cluster of
        ``n_workers`` single-threaded worker processes, closed afterwards.
    progress : callable, optional
        Called as ``progress(done, total)`` when a point returns.

    Returns
    -------
    list of dict
        The per-point results in grid order.
    """
    from dask.distributed import Client, LocalCluster, as_completed

    from .scene import expand_sweep

    points = expand_sweep(scene)
    cluster = None
    if address is None:
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        address = cluster
    try:
        with Client(address) as client:
            futures = client.map(run_point, points, pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            results = [None] * len(points)
            for done, fut in enumerate(as_completed(futures), start=1):
                try:
                    results[index[fut.key]] = fut.result()
                except Exception as exc:  # the worker itself failed on this point
                    results[index[fut.key]] = _failed(repr(exc))
                if progress is not None:
                    progress(done, len(points))
    finally:
        if cluster is not None:
            cluster.close()
    write_sweep(output, scene, points, results)
    return results


def write_sweep(output, scene, points, results):
    """Gather the point results into one HDF5 file (layout in the module docstring)."""
    from . import __version__
    from .storage import _json_default, _padded, atomic_h5

    grid = scene["sweep"]
    names = sorted({k for r in results for k in r["summary"]})
    with atomic_h5(output) as f:
        f.attrs["cellnet_version"] = __version__
        f.attrs["scene"] = json.dumps(scene, default=_json_default)
        for key in grid:
            table, _, sub = key.partition(".")
            values = [p[table][sub] for p in points]
            try:
                data = np.asarray(values, dtype=float)
            except (TypeError, ValueError):  # strings, tables: stored as JSON text
                data = np.array([json.dumps(v, default=_json_default) for v in values],
                                dtype="S")
            f.create_dataset(f"grid/{key}", data=data)
        for name in names:
            f.create_dataset(f"summary/{name}", data=np.array(
                [float(r["summary"].get(name, np.nan)) if r["ok"] else np.nan
                 for r in results], dtype=float))
        for field in ("pressure", "volume"):
            f.create_dataset(field, data=_padded([r[field] for r in results]))
        f.create_dataset("ok", data=np.array([r["ok"] for r in results]))
        f.create_dataset("error", data=np.array([r["error"] for r in results], dtype="S"))
