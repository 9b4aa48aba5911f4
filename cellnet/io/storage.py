"""Run storage: one HDF5 file per run (see :doc:`/conventions`), readable with plain h5py.

Layout::

    /t                 (n_t,)            time, resizable along time
    /volume            (n_t, n_cells)    cell volumes                      } resizable along
    /grown_volume      (n_t, n_cells)    grown (unstressed) volumes        } time; with
    /pressure          (n_t, n_cells)    turgor                            } division, padded
    /water_potential   (n_t, n_cells)    p - pi                            } with NaN up to
    /osmotic_pressure  (n_t, n_cells)    pi                                } the largest count
    /n_cells           (n_t,)            number of cells at each time
    /network/{volume, position, edges, wall_area, distance, outer_area}
    /network/{cell_polygon_points, cell_polygon_start}   2D tissues with a cell complex
    /network/cell_label  (n_cells,)      each cell's segmentation label (else its index)
    /network/mesh/{points, face_points, face_start, cell_face_start}   3D cells (polyhedra)
    /network/{label_image, image_spacing}   a label-image tissue's image and pixel size
    /network/parameters/{E, tau, eps_star, k, psi_star, pi, kappa_outer, psi_outer}
                       (n_cells,) and /network/parameters/kappa (n_walls,): the per-cell
                       (per-wall) values of the tissue
    attrs: model, cellnet_version, scene (JSON), stats (JSON), units, success, message,
           fields (the stored cell fields); per dataset: units, description

Network runs also carry netCDF-4 dimensions (HDF5 dimension scales ``/time``, ``/cell`` and,
in ``/network``, ``cell``, ``wall``, ``axis``, ``side``) attached to the axes above, so
``xarray.open_dataset(path, engine="h5netcdf")`` opens them with named dimensions and the
units in each variable's attributes (``group="network"`` for the geometry,
``group="network/parameters"`` for the parameters).

Only the fields a scene asks for are stored (``save_result(..., fields=[...])``); ``/t`` and
``/n_cells`` always are. Continuum runs (rod, cylinder) and validity studies are written by
:func:`save_datasets` with the same conventions: time-first datasets resizable along time,
``units`` and ``description`` on every dataset, the scene and version as attributes, and
named dimensions (the optional fifth element of each dataset's tuple, see
:func:`attach_dims`), so that every run file opens in xarray without ``phony_dim_*``.

Writes are atomic: the file is written under a temporary name in the same folder
(``.NAME.tmp-PID-XXXX.h5``) and renamed over the target only once complete, so an
interrupted run never leaves a truncated file where a finished one is expected (and an
existing file survives a failed write); a temporary left by a killed writer is removed by
the next run of the same output (:func:`remove_stale_temporaries`). Files get the
permissions of the umask.
"""
from __future__ import annotations

import json
import os

import numpy as np

from cellnet.numerics.files import (atomic_h5, json_default as _json_default, padded_rows as _padded,
                            remove_stale_temporaries)
from cellnet.numerics.trackers import load_checkpoint, save_checkpoint

FIELDS = {
    "volume": ("volume", "cell volume V_i (2D: area x unit thickness)"),
    "grown_volume": ("volume", "grown (unstressed) cell volume G_i"),
    "pressure": ("pressure", "turgor pressure p_i = E_i (V_i/G_i - 1)"),
    "water_potential": ("pressure", "water potential psi_i = p_i - pi_i"),
    "osmotic_pressure": ("pressure", "osmotic pressure pi_i"),
}

__all__ = ["FIELDS", "atomic_h5", "save_result", "load_result", "save_datasets",
           "attach_dims", "save_checkpoint", "load_checkpoint", "remove_stale_temporaries"]


def save_result(path, result, *, network=None, scene=None, units=None, fields=None,
                model="network", parameters=None):
    """Write a :class:`cellnet.TissueResult` to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Target file (``.h5``). Its folder must exist.
    result : TissueResult
    network : CellNetwork, optional
        Stored under ``/network`` when given.
    scene : dict, optional
        The full scene description, stored as a JSON attribute.
    units : dict, optional
        Names of the unit system, e.g. ``{"length": "um", "time": "s", "pressure": "MPa"}``;
        default: nondimensional (``"1"``). Every dataset's ``units`` attribute is written
        in the CF spelling (:mod:`cellnet.io.units`: ``"um2"``, ``"um s-1 MPa-1"``).
    fields : sequence of str, optional
        The cell fields to store (names of :data:`FIELDS`); default all.
    model : str
        Stored as the ``model`` attribute (``"chain"`` or ``"network"``).
    parameters : dict, optional
        ``name -> (array, kind, description)``: the model's per-cell (or per-wall) parameter
        arrays, stored under ``/parameters`` (``kind`` one of ``"pressure"``, ``"time"``,
        ``"1"``, ``"conductance"``, ``"rate"``).
    """
    from cellnet import __version__

    path = os.fspath(path)
    fields = list(FIELDS) if fields is None else list(fields)
    unknown = [f for f in fields if f not in FIELDS]
    if unknown:
        raise ValueError(f"fields: unknown {unknown} (known: {list(FIELDS)})")
    from cellnet.io.units import check_units, unit

    units = check_units(units)
    dim = network.dim if network is not None else 1
    unit_of = {kind: unit(units, kind, dim) for kind in ("volume", "pressure", "time")}
    with atomic_h5(path) as f:
        f.attrs["model"] = model
        f.attrs["cellnet_version"] = __version__
        f.attrs["fields"] = json.dumps(fields)
        f.attrs["scene"] = json.dumps(scene or {}, default=_json_default)
        f.attrs["stats"] = json.dumps(result.stats, default=_json_default)
        f.attrs["success"] = bool(result.success)
        f.attrs["message"] = result.message
        f.attrs["units"] = json.dumps(units)
        d = f.create_dataset("t", data=np.asarray(result.t), maxshape=(None,), chunks=True)
        d.attrs.update(units=unit_of["time"], description="output time")
        d = f.create_dataset("n_cells", data=np.asarray(result.n_cells), maxshape=(None,),
                             chunks=True)
        d.attrs.update(units="1", description="number of cells at each output time")
        width = network.n_cells if network is not None else 0
        time = _scale(f, "time", np.asarray(result.t), unit_of["time"], "output time",
                      resizable=True)
        for d in (f["t"], f["n_cells"]):
            d.dims[0].attach_scale(time)
        cell = None
        for name in fields:
            kind, description = FIELDS[name]
            data = _padded(getattr(result, name))
            if data.size == 0:  # a run that stopped before its first output
                data = np.zeros((0, max(data.shape[1] if data.ndim == 2 else 0, width, 1)))
            d = f.create_dataset(name, data=data, maxshape=(None, data.shape[1]),
                                 chunks=True, compression="gzip", compression_opts=4)
            d.attrs.update(units=unit_of[kind], description=description)
            if cell is None:
                cell = _scale(f, "cell", np.arange(data.shape[1]), "1", "cell index")
            d.dims[0].attach_scale(time)
            if data.shape[1] == cell.shape[0]:
                d.dims[1].attach_scale(cell)
        if parameters:
            units_of = dict(unit_of, **{"1": "1",
                                        "conductance": unit(units, "conductance"),
                                        "rate": unit(units, "exchange")})
            g = f.require_group("network/parameters")
            for name, (values, kind, description) in parameters.items():
                d = g.create_dataset(name, data=np.asarray(values, dtype=float))
                d.attrs.update(units=units_of[kind], description=description)
        if network is not None:
            g = f.require_group("network")
            g.attrs["periodic"] = bool(network.periodic)
            gcell = _scale(g, "cell", np.arange(network.n_cells), "1", "cell index")
            wall = _scale(g, "wall", np.arange(network.n_walls), "1", "wall index")
            axis = _scale(g, "axis", np.arange(network.dim), "1", "coordinate axis")
            side = _scale(g, "side", np.arange(2), "1", "the two cells of a wall")
            dims = {"volume": (gcell,), "position": (gcell, axis), "edges": (wall, side),
                    "wall_area": (wall,), "distance": (wall,), "outer_area": (gcell,)}
            length = unit(units, "length")
            area = unit(units, "wall_area", network.dim)
            geometry_units = {"volume": unit(units, "volume", network.dim),
                              "position": length, "edges": "1", "wall_area": area,
                              "distance": length, "outer_area": area}
            for name in ("volume", "position", "edges", "wall_area", "distance",
                         "outer_area"):
                d = g.create_dataset(name, data=np.asarray(getattr(network, name)))
                d.attrs["units"] = geometry_units[name]
                for k, sc in enumerate(dims[name]):
                    d.dims[k].attach_scale(sc)
            if network.dim == 2 and (network.geometry is not None
                                     or network.outlines is not None):
                _store_polygons(g, network, axis, units["length"])
            _store_cells(g, network, gcell, length)
        if parameters:  # per cell, kappa per wall: the dimensions of /network
            attach_dims(f["network/parameters"], {
                name: ("wall",) if name == "kappa" else ("cell",) for name in parameters})
    return path


def _store_polygons(g, network, axis, length):
    """The 2D cells as polygons (so that a run can be drawn as its cells): the vertices of
    cell ``c`` are ``cell_polygon_points[cell_polygon_start[c]:cell_polygon_start[c + 1]]``,
    counter-clockwise, in the cell's frame."""
    from cellnet.io.drawing import cell_polygons

    polys = cell_polygons(network)
    start = np.concatenate([[0], np.cumsum([len(q) for q in polys])])
    pts = _scale(g, "polygon_point", np.arange(start[-1]), "1", "polygon vertex index")
    bound = _scale(g, "cell_bound", np.arange(start.size), "1", "cell boundary index")
    d = g.create_dataset("cell_polygon_points", data=np.concatenate(polys))
    d.attrs.update(units=length, description="vertices of the cell polygons, counter-clockwise")
    d.dims[0].attach_scale(pts)
    d.dims[1].attach_scale(axis)
    d = g.create_dataset("cell_polygon_start", data=start)
    d.attrs.update(units="1", description="first vertex of each cell's polygon (and the total)")
    d.dims[0].attach_scale(bound)


def _store_cells(g, network, cell, length):
    """What a run needs to be drawn and exported without its source: each cell's
    segmentation label (``cell_label``: a label image's labels, else the cell index), a 3D
    tissue's cells as polyhedra (``mesh/``: :class:`cellnet.io.sections.CellMesh`) and a
    label image itself (``label_image``, ``image_spacing`` in the image's axis order)."""
    from cellnet.io.sections import CellMesh

    labels = getattr(network, "cell_label", None)
    labels = np.arange(network.n_cells) if labels is None else np.asarray(labels)
    d = g.create_dataset("cell_label", data=labels.astype(np.int64))
    d.attrs.update(units="1", description="segmentation label of each cell (a label "
                                          "image's; else the cell index)")
    d.dims[0].attach_scale(cell)
    if network.dim == 3 and network.geometry is not None:
        mesh = CellMesh.of(network)
        m = g.require_group("mesh")
        meta = {"points": (length, "points of the cells' faces (point, axis)"),
                "face_points": ("1", "point indices of every face, face after face"),
                "face_start": ("1", "first entry of each face in face_points (and the "
                                    "total)"),
                "cell_face_start": ("1", "first face of each cell (and the total): cell c "
                                         "is faces cell_face_start[c]:cell_face_start[c+1]")}
        for name, values in mesh.arrays().items():
            d = m.create_dataset(name, data=values)
            d.attrs.update(units=meta[name][0], description=meta[name][1])
        attach_dims(m, {"points": ("mesh_point", "mesh_axis"), "face_points": ("entry",),
                        "face_start": ("face_bound",), "cell_face_start": ("cell_bound",)})
    image = getattr(network, "label_image", None)
    if image is not None:
        d = g.create_dataset("label_image", data=np.asarray(image), compression="gzip",
                             compression_opts=4, chunks=True)
        d.attrs.update(units="1", description="the tissue's label image, indexed (y, x) or "
                                              "(z, y, x)")
        attach_dims(g, {"label_image": tuple(f"image_{a}" for a in "zyx"[3 - d.ndim:])})
        spacing = getattr(network, "image_spacing", None)
        if spacing is not None:
            d = g.create_dataset("image_spacing", data=np.asarray(spacing, dtype=float))
            d.attrs.update(units=length, description="pixel size along each image axis, "
                                                     "(dy, dx) or (dz, dy, dx)")
            attach_dims(g, {"image_spacing": ("image_axis",)})


def _scale(group, name, values, units, description, resizable=False):
    """A netCDF-4 dimension (an HDF5 dimension scale named ``name``): xarray's h5netcdf
    engine then labels the axes attached to it."""
    kw = dict(maxshape=(None,), chunks=True) if resizable else {}
    d = group.create_dataset(name, data=values, **kw)
    d.make_scale(name)
    d.attrs.update(units=units, description=description)
    return d


def load_result(path):
    """Read a file written by :func:`save_result` back into a :class:`cellnet.TissueResult`.

    Runs with a changing cell count (division) come back as lists of per-time arrays with the
    NaN padding removed; fields that were not stored come back as ``None``.
    """
    import h5py

    from cellnet.tissue import TissueResult

    with h5py.File(path, "r") as f:
        n_cells = f["n_cells"][...]
        stored = {name: f[name][...] for name in FIELDS if name in f}
        widths = {v.shape[1] for v in stored.values()}
        ragged = n_cells.size > 0 and (np.any(n_cells != n_cells[0])
                                       or any(w != n_cells[0] for w in widths))
        if ragged:
            stored = {k: [row[:m] for row, m in zip(v, n_cells)] for k, v in stored.items()}
        fields = {name: stored.get(name) for name in FIELDS}  # None: not stored
        return TissueResult(t=f["t"][...], n_cells=n_cells,
                            stats=json.loads(f.attrs["stats"]),
                            success=bool(f.attrs["success"]), message=str(f.attrs["message"]),
                            **fields)


def save_datasets(path, datasets, *, scene=None, model="", success=True, message="",
                  groups=None, units=None):
    """Write named arrays to one HDF5 file atomically (continuum runs, studies).

    Parameters
    ----------
    datasets : dict
        ``name -> (array, units, description, time_first[, dims])``; ``name`` may contain
        ``/`` (groups). ``units`` in the paper's scales (``"L_h"``, ``"E0/tau"``, ...: a
        nondimensional model's, :func:`cellnet.io.units.paper_scale`) are stored as the CF
        unit ``"1"`` with the scale in a ``scale`` attribute. Time-first arrays are resizable along their first axis. ``dims``,
        optional, names the array's axes as netCDF-4 dimensions (one name per axis, e.g.
        ``("time", "cell")``), attached by :func:`attach_dims`: a 1-D array whose ``dims`` is
        its own name is the coordinate of that dimension (``"time": (t, "s", "output time",
        True, ("time",))``), a dimension without one gets an index coordinate.
    scene : dict, optional
        Stored as JSON in the ``scene`` attribute.
    model : str
        The ``model`` attribute.
    groups : dict, optional
        ``group -> {name: scalar}``: scalars stored as 0-d datasets (and as group attributes),
        each with the ``units`` of :func:`cellnet.io.units.summary_unit`.
    units : dict, optional
        The run's unit names ``{length, time, pressure}``, stored as the ``units``
        attribute (JSON) as :func:`save_result` does; default nondimensional.

    Examples
    --------
    >>> save_datasets("run.h5", {  # doctest: +SKIP
    ...     "time": (t, "tau", "output time", True, ("time",)),
    ...     "p": (p, "E0", "pressure", True, ("time", "cell"))})
    """
    from cellnet import __version__
    from cellnet.io.units import check_units, paper_scale, summary_unit

    path = os.fspath(path)
    dims = {}
    for name, spec in datasets.items():
        if len(spec) not in (4, 5):
            raise ValueError(f"datasets: {name!r} expected (array, units, description, "
                             f"time_first[, dims]), got {len(spec)} items")
        if len(spec) == 5 and spec[4] is not None:
            dims[name] = spec[4]
    with atomic_h5(path) as f:
        f.attrs["model"] = model
        f.attrs["cellnet_version"] = __version__
        f.attrs["scene"] = json.dumps(scene or {}, default=_json_default)
        f.attrs["success"] = bool(success)
        f.attrs["message"] = message
        run_units = check_units(units)
        f.attrs["units"] = json.dumps(run_units)
        for name, (data, unit_name, description, time_first, *_) in datasets.items():
            data = np.asarray(data)
            kw = {}
            if time_first and data.ndim >= 1:
                kw = dict(maxshape=(None,) + data.shape[1:], chunks=True)
                if data.ndim == 2 and data.size:
                    kw.update(compression="gzip", compression_opts=4)
            d = f.create_dataset(name, data=data, **kw)
            if paper_scale(unit_name):  # a pure number in the paper's scales: CF "1"
                d.attrs.update(units="1", scale=unit_name,
                               description=f"{description} (in units of {unit_name})")
            else:
                d.attrs.update(units=unit_name, description=description)
        for group, values in (groups or {}).items():
            g = f.require_group(group)
            dim = values.get("dim")
            for k, v in values.items():
                d = g.create_dataset(k, data=v)
                try:
                    d.attrs["units"] = summary_unit(run_units, k, dim)
                except ValueError:  # a volume of unknown dimension
                    d.attrs["units"] = "1" if run_units["length"] == "1" else ""
                g.attrs[k] = v
        attach_dims(f, dims)
    return path


def attach_dims(group, dims):
    """Name the axes of stored datasets as netCDF-4 dimensions (HDF5 dimension scales), so
    that ``xarray.open_dataset(path, engine="h5netcdf")`` labels them instead of inventing
    ``phony_dim_*``; plain h5py reading is unchanged.

    Parameters
    ----------
    group : h5py.File or h5py.Group
        Open for writing; ``dims``'s names are relative to it.
    dims : dict
        ``name -> tuple of dimension names``, one per axis of the dataset ``group[name]``.
        A dimension is the 1-D dataset of that name in the dataset's own group or, failing
        that, the nearest parent group holding one (as netCDF looks dimensions up): its
        values are the coordinate (``time`` holding the output times, say), and its length
        must be the axis length. A 1-D dataset whose dimension is its own name is made such a
        coordinate. Where no dataset of that name exists, an index ``0, 1, ..., n-1`` (units
        ``1``) is created in the dataset's group, resizable where the axis is.

    Raises
    ------
    ValueError
        A count of names other than the dataset's number of axes, or a dimension whose
        length differs from the axis it labels.
    """
    for name, names in dims.items():
        d = group[name]
        names = (names,) if isinstance(names, str) else tuple(names)
        if len(names) != d.ndim:
            raise ValueError(f"dims: {name!r} has {d.ndim} axes, got the dimension names "
                             f"{names}")
        own = d.name.rsplit("/", 1)[-1]
        if names == (own,):  # a coordinate variable: the dimension itself
            if not d.is_scale:
                d.make_scale(own)
            continue
        for axis, dim in enumerate(names):
            scale = _dimension(d, axis, dim)
            if not any(s == scale for s in d.dims[axis]):
                d.dims[axis].attach_scale(scale)


def _dimension(d, axis, dim):
    """The dimension scale ``dim`` that axis ``axis`` of dataset ``d`` is attached to: the
    dataset of that name in ``d``'s group or the nearest parent holding one (made a scale),
    else a new index in ``d``'s group."""
    import h5py

    n = d.shape[axis]
    g = d.parent
    while True:
        found = g.get(dim)
        if isinstance(found, h5py.Dataset):
            if found.ndim != 1 or found.shape[0] != n:
                raise ValueError(f"dims: axis {axis} of {d.name!r} has length {n}, the "
                                 f"dimension {found.name!r} has shape {found.shape}")
            if not found.is_scale:
                found.make_scale(dim)
            return found
        if g.name == "/":
            break
        g = g.parent
    return _scale(d.parent, dim, np.arange(n), "1", f"{dim} index",
                  resizable=d.maxshape[axis] is None)
