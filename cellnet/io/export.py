"""ParaView export of tissues and their per-cell fields (VTK unstructured grids via meshio).

:func:`write_vtk` writes a tissue's cells, polygons in 2D and polyhedra in 3D, from its cell
complex (:attr:`cellnet.CellNetwork.geometry`), with any per-cell fields as cell data. With a
time series it writes one ``.vtu`` file per time and a ``.pvd`` collection that ParaView
opens as one animated data set; a deforming tissue (the vertex model) gives the vertex
positions of each time as ``points`` (:func:`write_vertex_vtk` does so for a
:class:`cellnet.VertexResult`).

Periodic tissues are written in one period, each cell whole around its centre (in its own
frame), so cells crossing a side overhang the box; vertices shared by cells in different
frames are written once per frame.
"""
from __future__ import annotations

import os
import pathlib
from xml.sax.saxutils import quoteattr

import numpy as np

from .sections import LabelVolume, _points3, _tissue_mesh

__all__ = ["write_vtk", "write_vertex_vtk", "write_label_volume", "write_label_tiff",
           "tissue_mesh"]

#: per-cell fields of a :class:`cellnet.VertexResult` written by :func:`write_vertex_vtk`
VERTEX_CELL_FIELDS = ("volume", "pressure", "water_potential", "osmotic_pressure")
#: per-wall fields of a :class:`cellnet.VertexResult` that :func:`write_vertex_vtk` can write
VERTEX_WALL_FIELDS = ("wall_length", "rest_length", "wall_strain", "tension")


def tissue_mesh(network):
    """Points and cells of a network's cell complex in meshio's form.

    ``network`` is a :class:`cellnet.CellNetwork` carrying a complex, or the complex itself.

    Returns
    -------
    points : ndarray (np, 3)
        ``[L]`` (2D tissues at ``z = 0``).
    blocks : list of (str, list)
        meshio cell blocks: ``("polygon", [(k,) int arrays])`` grouped by size in 2D,
        ``("polyhedronN", [[face arrays] per cell])`` grouped by vertex count in 3D.
    order : ndarray of int
        The cell index of each written cell, block after block (cell data follow it).
    """
    pts, blocks, order, _, _ = _tissue_mesh(network)
    return pts, blocks, order


def write_label_volume(path, volume, fields=None, *, times=None):
    """Write a label image and per-cell fields mapped to its voxels as VTK image data
    (``.vti``, which ParaView opens), with ``times`` one frame per time and a ``.pvd``.

    Parameters
    ----------
    path : str or path
        The ``.vti`` file, or with ``times`` the ``.pvd`` collection (frames
        ``<stem>_<k>.vti`` beside it).
    volume : cellnet.io.sections.LabelVolume
        2D or 3D; voxel ``[z, y, x]`` is the VTK cell ``(x, y, z)`` of size ``spacing``.
    fields : dict of str -> array_like
        Per-cell values ``(n_cells,)``, or ``(n_times, n_cells)`` with ``times``, written in
        single precision; NaN on voxels outside the cells. Every frame also holds ``cell_label``, each voxel's label
        (the segmentation's: background as it is in the image).

    Returns
    -------
    list of pathlib.Path
        The files written (the ``.pvd`` last).
    """
    import base64

    path = pathlib.Path(path)
    fields = {} if fields is None else dict(fields)
    shape = (volume.n_cells,) if times is None else (np.size(times), volume.n_cells)
    arrays = {}
    for name, v in fields.items():
        a = np.asarray(v, dtype=np.float64)
        if a.shape != shape:
            raise ValueError(f"fields: {name!r} must have shape {shape}, got {a.shape}")
        arrays[name] = a
    idx = volume.cell_index()
    lab = volume.labels
    h = volume.spacing[::-1]  # (dx, dy[, dz])
    dims = lab.shape[::-1] + (1,) * (3 - lab.ndim)  # cells along x, y, z
    spacing = tuple(h) + (1.0,) * (3 - lab.ndim)

    def data_array(name, a, vtype):
        raw = np.ascontiguousarray(a).ravel().tobytes()  # C order of (z, y, x): x fastest
        head = np.array([len(raw)], dtype=np.uint32).tobytes()
        text = base64.b64encode(head + raw).decode()
        return (f'        <DataArray type="{vtype}" Name={quoteattr(name)} '
                f'format="binary">{text}</DataArray>')

    def write(file, values):
        parts = [data_array("cell_label", lab.astype(np.int32), "Int32")]
        for name, v in values.items():
            # single precision: 4 bytes a voxel and field per frame (a 1e6-voxel stack of 5
            # fields, 20 MB a frame), ample for colour maps
            parts.append(data_array(name, np.where(idx >= 0, v[np.maximum(idx, 0)], np.nan)
                                    .astype(np.float32), "Float32"))
        extent = " ".join(f"0 {d}" for d in dims)
        text = ('<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" '
                'byte_order="LittleEndian" header_type="UInt32">\n'
                f'  <ImageData WholeExtent="{extent}" Origin="0 0 0" '
                f'Spacing="{" ".join(repr(float(s)) for s in spacing)}">\n'
                f'    <Piece Extent="{extent}">\n      <CellData Scalars="cell_label">\n'
                + "\n".join(parts) + '\n      </CellData>\n    </Piece>\n'
                '  </ImageData>\n</VTKFile>\n')
        tmp = file.with_name(file.name + ".tmp")
        tmp.write_text(text)
        os.replace(tmp, file)

    if times is None:
        write(path, arrays)
        return [path]
    t = np.asarray(times, dtype=np.float64).ravel()
    written, entries = [], []
    for k, tk in enumerate(t):
        frame = path.with_name(f"{path.stem}_{k:04d}.vti")
        write(frame, {name: a[k] for name, a in arrays.items()})
        written.append(frame)
        entries.append(f'    <DataSet timestep="{float(tk)!r}" part="0" '
                       f'file={quoteattr(os.path.basename(frame))}/>')
    _write_pvd(path, entries)
    return written + [path]


def write_label_tiff(path, volume, values, *, times=None):
    """Write a per-cell field on the voxels of a label image as a TIFF stack that napari
    and Fiji open over the segmentation: ImageJ hyperstack axes ``TZYX`` (``ZYX`` without
    ``times``; 2D images ``TYX``/``YX``), float32, NaN outside the cells, the pixel size in
    the resolution tags and ImageJ's z ``spacing`` (the volume's length unit).

    Parameters
    ----------
    path : str or path
        The ``.tif`` file.
    volume : cellnet.io.sections.LabelVolume
    values : array_like
        ``(n_cells,)``, or ``(n_times, n_cells)`` with ``times``.
    times : array_like, optional
        The output times (stored in the ImageJ metadata as ``finterval`` when uniform).

    Returns
    -------
    pathlib.Path
    """
    try:
        import tifffile
    except ImportError as exc:
        raise ValueError("path: writing TIFF stacks needs tifffile (pip install "
                         "'cellnet[images]')") from exc
    path = pathlib.Path(path)
    v = np.asarray(values, dtype=np.float64)
    shape = (volume.n_cells,) if times is None else (np.size(times), volume.n_cells)
    if v.shape != shape:
        raise ValueError(f"values: expected shape {shape}, got {v.shape}")
    idx = volume.cell_index()
    rows = v[None] if times is None else v
    data = np.stack([np.where(idx >= 0, r[np.maximum(idx, 0)], np.nan) for r in rows])
    data = data.astype(np.float32)
    axes = ("T" if times is not None else "") + "ZYX"[3 - volume.dim:]
    if times is None:
        data = data[0]
    h = volume.spacing
    metadata = {"axes": axes}
    if volume.dim == 3:
        metadata["spacing"] = float(h[0])
    if times is not None and np.size(times) > 1:
        dt = np.diff(np.asarray(times, dtype=float))
        if np.allclose(dt, dt[0]):
            metadata["finterval"] = float(dt[0])
    tmp = path.with_name(path.name + ".tmp.tif")
    tifffile.imwrite(tmp, data, imagej=True, resolution=(1.0 / h[-1], 1.0 / h[-2]),
                     metadata=metadata)
    os.replace(tmp, path)
    return path


def _mesh(pts, blocks, order, fields):
    import meshio

    cell_data = {}
    sizes = [len(b[1]) for b in blocks]
    bounds = np.concatenate([[0], np.cumsum(sizes)])
    for name, v in fields.items():
        vv = v[order]
        cell_data[name] = [vv[bounds[k]:bounds[k + 1]] for k in range(len(blocks))]
    return meshio.Mesh(pts, [meshio.CellBlock(t, d) for t, d in blocks], cell_data=cell_data)


def write_vtk(path, network, fields=None, *, times=None, points=None):
    """Write a tissue and its per-cell fields for ParaView.

    Parameters
    ----------
    path : str or path
        Without ``times``: the ``.vtu`` file. With ``times``: the ``.pvd`` collection; the
        frames go beside it as ``<stem>_<k>.vtu``.
    network : cellnet.CellNetwork or cellnet.CellComplex, or a list of them, or meshio.Mesh
        A 2D or 3D network with a cell complex, or the complex itself, or the cells a run
        file keeps (:class:`cellnet.io.sections.CellMesh`), or a label image
        (:class:`cellnet.io.sections.LabelVolume`: written by :func:`write_label_volume`). With ``times`` also a
        list of one per time, for a tissue whose cells change (a vertex tissue whose cells
        divide): each frame is written with its own cells. Or a mesh (the triangles or
        tetrahedra of a continuum field), whose fields are then per mesh point:
        ``(n_points,)``, or ``(n_times, n_points)`` with ``times``.
    fields : dict of str -> array_like, optional
        Per-cell values, shape ``(n_cells,)``, or ``(n_times, n_cells)`` with ``times``. With
        one network per time, item ``k`` holds at least that frame's ``n_cells`` values
        (the first ones are written: NaN padding after them is ignored).
    times : array_like, shape (n_times,), optional
        Output times (their unit is the caller's); one frame per time.
    points : array_like, shape (n_times, n_vertices, dim), optional
        With ``times``: the complex's vertex positions at each time (length), for a tissue
        that deforms (the cells keep the complex's vertex cycles); default: its fixed
        ``vertices`` in every frame. With one network per time, item ``k`` holds at least
        that frame's vertices.
        A mesh: its points' positions at each time ``(n_times, n_points, dim)`` (a
        deforming body); its fields may then also be vectors ``(n_times, n_points, 3)``.

    Returns
    -------
    list of pathlib.Path
        The files written (the ``.pvd`` last).
    """
    import meshio

    path = pathlib.Path(path)
    fields = {} if fields is None else dict(fields)
    if isinstance(network, LabelVolume):
        if points is not None:
            raise ValueError("points: a label image's voxels do not move")
        return write_label_volume(path.with_suffix(".vti") if times is None else path,
                                  network, fields, times=times)
    if isinstance(network, meshio.Mesh):
        if points is not None and times is None:
            raise ValueError("points: per-time point positions need times")
        return _write_mesh_frames(path, network, fields, times, points)
    if times is None:
        if isinstance(network, (list, tuple)):
            raise ValueError("network: one network per time needs times")
        pts, blocks, order, source, shift = _tissue_mesh(network)
        n = order.size
        if points is not None:
            raise ValueError("points: per-time vertex positions need times")
        arrays = {}
        for name, v in fields.items():
            a = np.asarray(v, dtype=np.float64)
            if a.shape != (n,):
                raise ValueError(f"fields: {name!r} must have shape ({n},) without times, got "
                                 f"{a.shape}")
            arrays[name] = a
        meshio.write(path, _mesh(pts, blocks, order, arrays), file_format="vtu")
        return [path]
    t = np.asarray(times, dtype=np.float64).ravel()
    frames = _frames(network, fields, t, points)
    written = []
    entries = []
    for k, tk in enumerate(t):
        frame = path.with_name(f"{path.stem}_{k:04d}.vtu")
        (pts, blocks, order, source, shift), values, pk = frames[k]
        pk = pts if pk is None else _points3(pk[source] + shift)
        meshio.write(frame, _mesh(pk, blocks, order, values), file_format="vtu")
        written.append(frame)
        entries.append(f'    <DataSet timestep="{float(tk)!r}" part="0" '
                       f'file={quoteattr(os.path.basename(frame))}/>')
    _write_pvd(path, entries)
    written.append(path)
    return written


def _frames(network, fields, t, points):
    """Check a time series before anything is written: per frame, the mesh of its cells,
    its per-cell field values and its vertex positions (None: the complex's own)."""
    per_time = isinstance(network, (list, tuple))
    if per_time and len(network) != t.size:
        raise ValueError(f"network: expected one network per time ({t.size}), got "
                         f"{len(network)}")
    meshes = {}

    def mesh(k):
        g = network[k] if per_time else network
        if id(g) not in meshes:
            meshes[id(g)] = _tissue_mesh(g)
        return meshes[id(g)]

    frames = []
    if not per_time:  # one set of cells: the arrays are checked whole
        m = mesh(0)
        n, source, shift = m[2].size, m[3], m[4]
        arrays = {}
        for name, v in fields.items():
            a = np.asarray(v, dtype=np.float64)
            if a.shape != (t.size, n):
                raise ValueError(f"fields: {name!r} must have shape ({t.size}, {n}) with "
                                 f"{t.size} times, got {a.shape}")
            arrays[name] = a
        if points is not None:
            points = np.asarray(points, dtype=np.float64)
            nv = int(source.max()) + 1 if source.size else 0
            if points.ndim != 3 or points.shape[0] != t.size or points.shape[1] < nv \
                    or points.shape[2] != shift.shape[1]:
                raise ValueError(f"points: expected shape ({t.size}, n_vertices >= {nv}, "
                                 f"{shift.shape[1]}) with {t.size} times, got {points.shape}")
            if not np.all(np.isfinite(points[:, source])):
                k = int(np.flatnonzero(~np.isfinite(points[:, source]).all(axis=(1, 2)))[0])
                raise ValueError(f"points: non-finite vertex positions at time index {k}")
        for k in range(t.size):
            frames.append((m, {name: a[k] for name, a in arrays.items()},
                           None if points is None else points[k]))
        return frames
    for name, v in fields.items():
        if len(v) != t.size:
            raise ValueError(f"fields: {name!r} must hold one row per time ({t.size}), got "
                             f"{len(v)}")
    if points is not None and len(points) != t.size:
        raise ValueError(f"points: expected one array per time ({t.size}), got {len(points)}")
    for k in range(t.size):
        m = mesh(k)
        n, source, shift = m[2].size, m[3], m[4]
        values = {}
        for name, v in fields.items():
            a = np.asarray(v[k], dtype=np.float64).ravel()
            if a.size < n:
                raise ValueError(f"fields: {name!r} at time index {k} has {a.size} values "
                                 f"for {n} cells")
            values[name] = a[:n]
        pk = None
        if points is not None:
            pk = np.asarray(points[k], dtype=np.float64)
            nv = int(source.max()) + 1 if source.size else 0
            if pk.ndim != 2 or pk.shape[0] < nv or pk.shape[1] != shift.shape[1]:
                raise ValueError(f"points: at time index {k} expected shape (n_vertices >= "
                                 f"{nv}, {shift.shape[1]}), got {pk.shape}")
            if not np.all(np.isfinite(pk[source])):
                raise ValueError(f"points: non-finite vertex positions at time index {k}")
        frames.append((m, values, pk))
    return frames


def _write_pvd(path, entries):
    """The ``.pvd`` collection of the frames (written atomically)."""
    text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
            '  <Collection>\n' + "\n".join(entries) + '\n  </Collection>\n</VTKFile>\n')
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _write_mesh_frames(path, mesh, fields, times, points=None):
    """:func:`write_vtk` for a simplex mesh (``meshio.Mesh``): the fields are point data,
    scalars ``(n_points,)`` or vectors ``(n_points, 3)`` (with ``times`` a leading time axis);
    ``points`` ``(n_times, n_points, dim)``, optional: the mesh's positions in each frame (a
    deforming body; default its own points)."""
    import meshio

    pts = _points3(np.asarray(mesh.points, dtype=np.float64))
    n = pts.shape[0]
    if not np.all(np.isfinite(pts)):
        i = int(np.flatnonzero(~np.all(np.isfinite(pts), axis=1))[0])
        raise ValueError(f"mesh: point {i} has non-finite coordinates {tuple(pts[i])}")
    cells = [meshio.CellBlock(b.type, b.data) for b in mesh.cells]
    for block in cells:  # a damaged file's elements pointing past the points: no VTK of it
        idx = np.asarray(block.data)
        bad = (idx < 0) | (idx >= n)
        if bad.any():
            e = int(np.flatnonzero(bad.any(axis=1))[0])
            raise ValueError(f"mesh: {block.type} element {e} refers to point "
                             f"{int(idx[e][bad[e]][0])}, but there are {n} points "
                             f"(0 ... {n - 1}); {int(bad.any(axis=1).sum())} such element(s)")
    shape = (n,) if times is None else (np.size(times), n)
    arrays = {}
    for name, v in fields.items():
        a = np.asarray(v, dtype=np.float64)
        if a.shape != shape and a.shape != shape + (3,):
            raise ValueError(f"fields: {name!r} must have shape {shape} (one value per mesh "
                             f"point{' and time' if times is not None else ''}) or "
                             f"{shape + (3,)} (a vector), got {a.shape}")
        arrays[name] = a
    if points is not None:
        points = np.asarray(points, dtype=np.float64)
        if points.shape != (np.size(times), n, np.shape(mesh.points)[1]):
            raise ValueError(f"points: expected shape ({np.size(times)}, {n}, "
                             f"{np.shape(mesh.points)[1]}) (per time, per mesh point), got "
                             f"{points.shape}")
        if not np.all(np.isfinite(points)):
            k = int(np.flatnonzero(~np.isfinite(points).all(axis=(1, 2)))[0])
            raise ValueError(f"points: non-finite positions at time index {k}")
    if times is None:
        meshio.write(path, meshio.Mesh(pts, cells, point_data=arrays), file_format="vtu")
        return [path]
    t = np.asarray(times, dtype=np.float64).ravel()
    written, entries = [], []
    for k, tk in enumerate(t):
        frame = path.with_name(f"{path.stem}_{k:04d}.vtu")
        pk = pts if points is None else _points3(points[k])
        meshio.write(frame, meshio.Mesh(pk, cells, point_data={name: a[k] for name, a in
                                                               arrays.items()}),
                     file_format="vtu")
        written.append(frame)
        entries.append(f'    <DataSet timestep="{float(tk)!r}" part="0" '
                       f'file={quoteattr(os.path.basename(frame))}/>')
    _write_pvd(path, entries)
    return written + [path]


class _Polygons:
    """The cells of one topology of a vertex run in the form :func:`_tissue_mesh` reads a
    2D complex (bounded: no frames); the positions come with each time."""

    dim = 2
    periodic = False

    def __init__(self, cycles, n_vertices):
        self.cell_vertices = [np.asarray(c, dtype=np.int64) for c in cycles]
        self.cell_vertex_offset = [np.zeros((c.size, 2), dtype=np.int64)
                                   for c in self.cell_vertices]
        self.n_cells = len(self.cell_vertices)
        self.vertices = np.zeros((n_vertices, 2))


def _per_output(result, name):
    value = getattr(result, name)
    if value is None:
        raise ValueError(f"fields: {name!r} is not in this result (not stored)")
    return value


def write_vertex_vtk(path, result, geometry=None, fields=VERTEX_CELL_FIELDS, *,
                     wall_fields=()):
    """Write a vertex-model run for ParaView: its deforming cells over time.

    One ``.vtu`` frame per output time holds the cells as polygons at that time's vertex
    positions ``result.vertices[k]`` (length; ``z = 0``) with the chosen per-cell fields as
    cell data; a ``.pvd`` collection at ``path`` lists the frames with their times (the
    run's time unit), as :func:`write_vtk` does. When cells divided during the run each
    frame has its own cells (``result.cell_vertices[k]``). With ``wall_fields`` the walls
    are written too, as line cells with those fields as cell data, in a second series
    ``<stem>_walls.pvd`` (frames ``<stem>_walls_<k>.vtu``).

    Parameters
    ----------
    path : str or path
        The ``.pvd`` file; frames beside it as ``<stem>_<k>.vtu``.
    result : cellnet.VertexResult
        A run of :meth:`cellnet.VertexTissue.simulate`, or one read back from a run file
        (:func:`cellnet.app.models.vertex.load_vertex_result`).
    geometry : cellnet.CellComplex or cellnet.CellNetwork, optional
        The tissue the run was built from (its vertex numbering is the result's); default,
        and always after divisions, the result's own vertex cycles.
    fields : sequence of str
        Per-cell fields of the result to write: any of ``volume`` (length^2, unit
        thickness), ``pressure``, ``water_potential``, ``osmotic_pressure`` (pressure).
    wall_fields : sequence of str
        Per-wall fields to write on the walls: any of ``wall_length``, ``rest_length``
        (length), ``wall_strain`` (-), ``tension`` (force per unit thickness).

    Returns
    -------
    list of pathlib.Path
        The files written (the cells' ``.pvd`` last; the walls' series before it).
    """
    fields, wall_fields = list(fields), list(wall_fields)
    for name in fields:
        if name not in VERTEX_CELL_FIELDS:
            raise ValueError(f"fields: {name!r} is not a per-cell field of a VertexResult; "
                             f"expected some of {VERTEX_CELL_FIELDS}")
    for name in wall_fields:
        if name not in VERTEX_WALL_FIELDS:
            raise ValueError(f"wall_fields: {name!r} is not a per-wall field of a "
                             f"VertexResult; expected some of {VERTEX_WALL_FIELDS}")
    values = {name: _per_output(result, name) for name in fields}
    walls = {name: _per_output(result, name) for name in wall_fields}
    if result.divided or geometry is None:
        topo = np.asarray(result.topology if result.topology is not None
                          else np.zeros(len(result.t)), dtype=np.int64)
        shared = {}
        frames = []
        for k in range(len(result.t)):
            if topo[k] not in shared:
                cycles = result.cell_vertices[k] if result.divided else result.cell_vertices
                shared[topo[k]] = _Polygons(cycles, len(result.vertices[k]))
            frames.append(shared[topo[k]])
        geometry = frames
    written = _write_walls(path, result, walls) if wall_fields else []
    return written + write_vtk(path, geometry, values, times=result.t,
                               points=result.vertices)


def _write_walls(path, result, walls):
    """The walls of every output as VTK line cells with per-wall cell data."""
    import meshio

    path = pathlib.Path(path)
    base = path.with_name(f"{path.stem}_walls.pvd")
    if result.wall_vertices is None:
        raise ValueError("result: holds no wall_vertices (a file written before they were "
                         "stored)")
    frames = []
    for k in range(len(result.t)):
        wv = np.asarray(result.wall_vertices[k] if result.divided else result.wall_vertices,
                        dtype=np.int64)
        X = np.asarray(result.vertices[k], dtype=np.float64)
        data = {}
        for name, v in walls.items():
            a = np.asarray(v[k], dtype=np.float64).ravel()
            if a.size < len(wv):
                raise ValueError(f"wall_fields: {name!r} at time index {k} has {a.size} "
                                 f"values for {len(wv)} walls")
            data[name] = [a[:len(wv)]]
        if not np.all(np.isfinite(X[np.unique(wv)])):
            raise ValueError(f"result: non-finite vertex positions at time index {k}")
        frames.append(meshio.Mesh(_points3(X), [meshio.CellBlock("line", wv)], cell_data=data))
    written, entries = [], []
    for k, (tk, mesh) in enumerate(zip(result.t, frames)):
        frame = path.with_name(f"{base.stem}_{k:04d}.vtu")
        meshio.write(frame, mesh, file_format="vtu")
        written.append(frame)
        entries.append(f'    <DataSet timestep="{float(tk)!r}" part="0" '
                       f'file={quoteattr(os.path.basename(frame))}/>')
    _write_pvd(base, entries)
    return written + [base]
