"""Parameter sweeps of a scene on Dask (``dask.distributed``), gathered into one HDF5 file.

A sweep is a scene with a ``[sweep]`` table mapping ``"table.key"`` to a list of values; the
grid is their Cartesian product. Points run as independent tasks on a local cluster (default)
or on an existing scheduler (``address``). A point that fails (a numerical failure, say) is
recorded with its error and does not stop the sweep.

Every model but ``comparison`` (a validity study is its own sweep) can be swept; each point
runs exactly what ``cellnet run`` runs for that scene (:func:`cellnet.app.runs.compute`).

File layout (plain h5py): ``/grid/<table.key>`` (n_points,) parameter values,
``/summary/<name>`` (n_points,) the summary of each point (NaN when failed), final profiles
(NaN padded to the longest point, NaN for a failed point), ``/ok`` (n_points,) bool,
``/error`` (n_points,) strings; attributes: the scene JSON, the model and the version.
Every dataset carries named netCDF-4 dimensions (``point``, then ``cell`` or ``node`` for the
profiles, ``k`` and ``node`` for the models solved per ``k``), so the file opens in xarray,
and its ``units`` (CF spelling, the scene's ``[units]``; ``"1"`` in nondimensional runs).
The swept parameters are coordinates: each ``<table.key>`` is also stored beside the
per-point variables (at the root and in ``/summary``) and named in their ``coordinates``
attribute, so ``xarray.open_dataset(path, engine="h5netcdf", group="summary")`` gives
``mean_pressure`` with ``parameters.k`` along ``point`` (``.set_index(point=[...])
.unstack("point")`` turns a grid of several keys into one dimension per key). Tissue sweeps
also store the cells' positions ``/position`` (point, cell, axis) at the last output and
each cell's segmentation label ``/cell_label`` (point, cell).
``cellnet plot`` of a sweep file draws a summary quantity against the first swept key (one
line per value of the second), :func:`plot_sweep`.
The final profiles, by model:

* chain, network: ``/pressure``, ``/volume`` (n_points, n_cells), the last stored time;
* rod: ``/pressure`` (``p``, E0) and ``/volume`` (current cell lengths, L_h) per material cell,
  the last output time;
* cylinder (steady, and dynamic at its last output time): ``/pressure`` (turgor, mu) and
  ``/volume`` (current radii ``r``, L_h) on the nodes from the axis to the surface;
* field, morphoelastic: ``/pressure`` (turgor) and ``/volume`` per mesh node (the field's
  nodal water volume; the morphoelastic field's lumped current volume, see its adapter);
* sphere: ``/pressure`` (turgor, mu) and ``/volume`` (current cell-centre radii ``r``, L_h)
  per material cell, inner to outer, the last output time;
* self-similar, tip (one steady solution per ``k``): ``/k`` (n_k,) and ``/pressure``, ``/s``
  (n_points, n_k, n_nodes): the full solution's pressure (E0) on its nodes ``s`` (L_h; from
  the step, or from the apex). Their summaries are per ``k`` (``k=<k>:<name>``).
"""
from __future__ import annotations

import json

import numpy as np


def run_point(scene: dict) -> dict:
    """Run one validated scene; return its summary and final profiles, or its error.

    Returns
    -------
    dict
        ``ok`` (bool), ``error`` (str, empty when ok), ``summary`` (dict of scalars) and
        ``profiles``: name -> array of the point's final profiles (layout by model in the
        module docstring; empty for a failed point).
    """
    from .registry import adapter
    from .runs import compute

    try:
        outcome = compute(scene)
        if not outcome.ok:
            return _failed(outcome.message)
        profiles = final_profiles(scene["model"], outcome.result)
        network = getattr(outcome.tissue, "network", None)
        if network is not None and getattr(network, "dim", 1) > 1:
            profiles["position"] = np.asarray(network.position, dtype=float)
            labels = getattr(network, "cell_label", None)
            profiles["cell_label"] = np.asarray(np.arange(network.n_cells) if labels is None
                                                else labels, dtype=float)
        units = None
        if adapter(scene["model"]).units:
            from .models._tissue import run_units

            units = run_units(scene, outcome.tissue)
        return {"ok": True, "error": "", "summary": outcome.summary,
                "profiles": profiles, "units": units}
    except (ValueError, RuntimeError, FloatingPointError, ArithmeticError) as exc:
        return _failed(f"{type(exc).__name__}: {exc}")


def final_profiles(model, result) -> dict:
    """The final profiles of one run's result (:attr:`cellnet.app.outcome.Outcome.result`).

    ``pressure`` and ``volume`` for the models with cells or nodes (a Tissue, Rod, sphere or
    cylinder result: for a time series, its last output time); ``pressure`` and ``s`` of
    shape (n_k, n_nodes) for the self-similar and tip models (their list of
    ``(k, full, other)`` solutions; NaN padded). Each model's adapter says which.
    """
    from .registry import adapter

    return adapter(model).final_profiles(result)


def padded_stack(arrays):
    """Stack arrays of one number of dimensions into one array with a new first axis,
    NaN padded to the largest extent along each axis; an empty array (a failed point) gives
    a row of NaN.

    Parameters
    ----------
    arrays : list of array_like
        At least one of them non-empty when any row should carry data; all non-empty ones
        of the same ``ndim``.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(arrays),) + max shape``, float.
    """
    arrays = [np.asarray(a, dtype=float) for a in arrays]
    filled = [a for a in arrays if a.size]
    if not filled:
        return np.full((len(arrays), 0), np.nan)
    shape = tuple(max(a.shape[d] for a in filled) for d in range(filled[0].ndim))
    out = np.full((len(arrays),) + shape, np.nan)
    for i, a in enumerate(arrays):
        if a.size:
            out[(i,) + tuple(slice(0, n) for n in a.shape)] = a
    return out


def _failed(error):
    """The result of a point that failed with ``error``."""
    return {"ok": False, "error": error, "summary": {}, "profiles": {}}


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
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise ImportError(f"cellnet sweep needs dask.distributed ({exc}): pip install "
                          "'cellnet[sweep]'") from exc

    from .validate import expand_sweep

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


#: The dimension of the one-dimensional final profiles of each model (default ``cell``).
PROFILE_DIMENSION = {"cylinder": "node", "field": "node", "morphoelastic": "node"}


def write_sweep(output, scene, points, results):
    """Gather the point results into one HDF5 file (layout in the module docstring)."""
    from cellnet import __version__

    from cellnet.io.storage import _json_default, atomic_h5, attach_dims
    from cellnet.io.units import check_units, summary_unit, unit

    grid = scene["sweep"]
    units = next((r["units"] for r in results if r.get("units")), None)
    units = check_units(units)
    names = sorted({k for r in results for k in r["summary"]})
    profiles = sorted({k for r in results for k in r["profiles"]})
    with atomic_h5(output) as f:
        f.attrs["cellnet_version"] = __version__
        f.attrs["model"] = scene["model"]
        f.attrs["scene"] = json.dumps(scene, default=_json_default)
        f.attrs["kind"] = "sweep"
        f.attrs["units"] = json.dumps(units)
        f.attrs["swept"] = json.dumps(list(grid))
        dim = next((r["profiles"]["position"].shape[1] for r in results
                    if "position" in r.get("profiles", {})), None)
        for key in grid:
            table, _, sub = key.partition(".")
            values = [p[table][sub] for p in points]
            try:
                data = np.asarray(values, dtype=float)
            except (TypeError, ValueError):  # strings, tables: stored as JSON text
                data = np.array([json.dumps(v, default=_json_default) for v in values],
                                dtype="S")
            for where in (f"grid/{key}", key, f"summary/{key}"):  # coordinates beside
                d = f.create_dataset(where, data=data)
                d.attrs.update(units=_swept_unit(units, key, dim),
                               description=f"the swept scene key {key} at each point")
        for name in names:
            d = f.create_dataset(f"summary/{name}", data=np.array(
                [float(r["summary"].get(name, np.nan)) if r["ok"] else np.nan
                 for r in results], dtype=float))
            try:
                d.attrs["units"] = summary_unit(units, name, dim)
            except ValueError:
                d.attrs["units"] = "1"
            d.attrs["coordinates"] = " ".join(grid)
        if scene["model"] in ("self-similar", "tip"):
            f.create_dataset("k", data=np.asarray(scene[scene["model"]]["k"], dtype=float))
        for name in profiles:
            d = f.create_dataset(name, data=padded_stack([r["profiles"].get(name, np.zeros(0))
                                                          for r in results]))
            if name == "cell_label":
                d.attrs["description"] = "segmentation label of each cell (NaN padded)"
            quantity = {"pressure": "pressure", "position": "length", "s": "length",
                        "volume": "volume" if scene["model"] in ("chain", "network",
                                                                 "field") else "length"}
            try:
                d.attrs["units"] = unit(units, quantity.get(name, "1"), dim or 1)
            except ValueError:
                d.attrs["units"] = "1"
            d.attrs["coordinates"] = " ".join(grid)
        f.create_dataset("ok", data=np.array([r["ok"] for r in results]))
        f.create_dataset("error", data=np.array([r["error"] for r in results], dtype="S"))
        per_point = ["ok", "error"] + [f"grid/{key}" for key in grid] + [
            f"summary/{name}" for name in names]  # "ok" first: /point at the root
        dims = dict.fromkeys(per_point, ("point",))
        along = PROFILE_DIMENSION.get(scene["model"], "cell")
        for name in profiles:
            dims[name] = ("point", along) if f[name].ndim == 2 else (
                ("point", "cell", "axis") if name == "position" else ("point", "k", "node"))
        for key in grid:
            dims[key] = dims[f"summary/{key}"] = ("point",)
        attach_dims(f, dims)


def _swept_unit(units, key, dim):
    """The unit of a swept scene key: the parameters' quantities of the tissue models
    (:data:`SWEPT_QUANTITIES`), ``"1"`` otherwise."""
    from cellnet.io.units import unit

    quantity = SWEPT_QUANTITIES.get(key, "1")
    try:
        return unit(units, quantity, dim)
    except ValueError:
        return "1"


#: the quantity of the swept keys that have one (tissue models, in the scene's [units])
SWEPT_QUANTITIES = {"parameters.E": "pressure", "parameters.Y": "tension",
                    "parameters.tau": "time", "parameters.k": "exchange",
                    "parameters.kappa": "conductance", "parameters.kappa_outer": "conductance",
                    "parameters.psi_star": "pressure", "parameters.psi_outer": "pressure",
                    "parameters.pi": "pressure", "parameters.K": "permeability",
                    "run.t_end": "time", "network.spacing": "length",
                    "chain.cell_length": "length"}
