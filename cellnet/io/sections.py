"""The cells of a stored tissue, as a run file keeps them, and pictures of 3D tissues as
sections.

A run file keeps the geometry its tissue needs to be drawn and exported without reading
its source again (:func:`cellnet.io.storage.save_result`):

:class:`CellMesh`
    Points and, per cell, its faces as point-index cycles: one face (a polygon) per cell in
    2D, the polyhedron's faces in 3D (periodic tissues: each cell whole in its own frame, as
    :func:`cellnet.io.export.write_vtk` writes them). Stored as ``/network/mesh``.
:class:`LabelVolume`
    A label image (2D or 3D, indexed ``(y, x)`` / ``(z, y, x)``), its pixel size in the
    same order and the label of each cell (cell ``k`` is the ``k``-th smallest label).
    Stored as ``/network/label_image``.

A 3D tissue is drawn as sections (:func:`draw_sections`): the polygons a plane cuts from
each cell of a :class:`CellMesh` (cells are convex: Voronoi and lattice cells), or the slice
of a :class:`LabelVolume`, coloured by a per-cell field; three orthogonal planes through the
tissue's centre by default, each panel in the plane's own two coordinates (a ``z``-section
is drawn in ``(x, y)`` with ``y`` down as ``imshow`` shows the stack's slice, ``y`` and
``x`` sections with ``z`` down).
"""
from __future__ import annotations

import numpy as np

__all__ = ["CellMesh", "LabelVolume", "plane_section", "label_slice", "draw_sections",
           "draw_sections_series", "stored_cells", "AXES"]

AXES = "xyz"


class CellMesh:
    """Points and each cell's faces (see the module notes).

    Parameters
    ----------
    points : array_like, shape (n_points, dim)
        ``[L]``.
    cells : list of list of int arrays
        Per cell, its faces as cycles of point indices (2D: one face, the polygon,
        counter-clockwise).
    """

    def __init__(self, points, cells):
        self.points = np.asarray(points, dtype=np.float64)
        self.cells = [[np.asarray(f, dtype=np.int64) for f in faces] for faces in cells]
        self.dim = self.points.shape[1]
        self.n_cells = len(self.cells)

    @classmethod
    def of(cls, network):
        """The cells of a network's complex (or outlines, 2D) as :func:`write_vtk` writes
        them; None for a graph-only network."""
        g = getattr(network, "geometry", None)
        if g is None:
            outlines = getattr(network, "outlines", None)
            if outlines is None or network.dim != 2:
                return None
            pts = np.concatenate(outlines)
            start = np.concatenate([[0], np.cumsum([len(q) for q in outlines])])
            return cls(pts, [[np.arange(start[c], start[c + 1])]
                             for c in range(len(outlines))])
        pts, blocks, order, _, _ = _tissue_mesh(network)
        cells = [None] * network.n_cells
        k = 0
        for kind, members in blocks:
            for item in members:
                cells[order[k]] = [item] if kind == "polygon" else list(item)
                k += 1
        return cls(pts[:, :g.dim], cells)

    def arrays(self):
        """The flat arrays stored in a run file: ``points``, ``face_points`` (all faces'
        point indices), ``face_start`` (n_faces + 1) and ``cell_face_start`` (n_cells + 1)."""
        faces = [f for c in self.cells for f in c]
        return {"points": self.points,
                "face_points": np.concatenate(faces) if faces else np.zeros(0, np.int64),
                "face_start": np.concatenate([[0], np.cumsum([f.size for f in faces])]),
                "cell_face_start": np.concatenate([[0], np.cumsum([len(c) for c in
                                                                   self.cells])])}

    @classmethod
    def from_arrays(cls, points, face_points, face_start, cell_face_start):
        """Inverse of :meth:`arrays`."""
        fs, cs = np.asarray(face_start), np.asarray(cell_face_start)
        fp = np.asarray(face_points)
        faces = [fp[fs[f]:fs[f + 1]] for f in range(fs.size - 1)]
        return cls(points, [faces[cs[c]:cs[c + 1]] for c in range(cs.size - 1)])

    def cell_polygon(self, c):
        """2D: the polygon of cell ``c``, ``(k, 2)`` (as :func:`draw_tissue` reads cells)."""
        return self.points[self.cells[c][0]]

    @property
    def geometry(self):
        return self

    def bounds(self):
        return self.points.min(axis=0), self.points.max(axis=0)


class LabelVolume:
    """A label image with its pixel size and each cell's label (see the module notes)."""

    def __init__(self, labels, spacing, cell_label):
        self.labels = np.asarray(labels)
        self.dim = self.labels.ndim
        s = np.broadcast_to(np.asarray(spacing, dtype=np.float64), (self.dim,))
        self.spacing = np.array(s)  # array order (dz,) dy, dx
        self.cell_label = np.asarray(cell_label)
        self.n_cells = self.cell_label.size

    def cell_index(self):
        """The cell index of every pixel (-1: background, a label that is no cell)."""
        lab = self.labels
        idx = np.searchsorted(self.cell_label, lab)
        ok = (idx < self.n_cells) & (self.cell_label[np.minimum(idx, self.n_cells - 1)] == lab)
        return np.where(ok, idx, -1)

    def values_image(self, values, idx=None):
        """The per-cell ``values`` on the pixels (NaN outside the cells)."""
        idx = self.cell_index() if idx is None else idx
        v = np.asarray(values, dtype=np.float64)
        return np.where(idx >= 0, v[np.maximum(idx, 0)], np.nan)

    def bounds(self):
        size = np.array(self.labels.shape) * self.spacing  # array order
        return np.zeros(self.dim), size[::-1]  # (x, y[, z])


# -- a tissue's cells as the points and cell blocks a VTK file writes ----------------------

def _tissue_mesh(network):
    """:func:`tissue_mesh`, and for each written point the complex's vertex it copies and
    the period shift added to it (``points = vertices[source] + shift``)."""
    if isinstance(network, CellMesh):  # the cells a run file keeps
        return _stored_mesh(network)
    g = network if hasattr(network, "cell_vertices") else getattr(network, "geometry", None)
    if g is None:
        raise ValueError("network: has no cell geometry (built from a graph); only networks "
                         "built from geometry can be exported as cells")
    box = g.box if g.periodic else None
    index = {}
    source, shift = [], []

    def point(v, o):
        key = (int(v),) + tuple(int(x) for x in o)
        k = index.get(key)
        if k is None:
            k = len(source)
            index[key] = k
            source.append(int(v))
            shift.append(np.asarray(o) * box if box is not None else np.zeros(g.dim))
        return k

    groups = {}
    for c in range(g.n_cells):
        if g.dim == 2:
            ids = np.array([point(v, o) for v, o in zip(g.cell_vertices[c],
                                                        g.cell_vertex_offset[c])])
            groups.setdefault(("polygon", ids.size), []).append((c, ids))
        else:
            faces = []
            for w, s in zip(g.cell_faces[c], g.cell_face_side[c]):
                v, o = g._wall_in_frame(int(w), int(s))
                faces.append(np.array([point(a, b) for a, b in zip(v, o)]))
            nverts = np.unique(np.concatenate(faces)).size
            groups.setdefault((f"polyhedron{nverts}", nverts), []).append((c, faces))
    source = np.array(source, dtype=np.int64)
    shift = np.array(shift, dtype=np.float64).reshape(len(source), g.dim)
    pts = _points3(np.asarray(g.vertices, dtype=np.float64)[source] + shift)
    blocks, order = [], []
    # blocks by increasing vertex count: meshio's VTU reader splits the cell data back in
    # that order (a string order, polyhedron20 before polyhedron8, could not be read back)
    for key in sorted(groups, key=lambda k: (k[0][:7], k[1])):
        members = groups[key]
        if key[0] == "polygon":
            blocks.append(("polygon", np.array([ids for _, ids in members])))
        else:
            blocks.append((key[0], [faces for _, faces in members]))
        order += [c for c, _ in members]
    return pts, blocks, np.array(order, dtype=np.int64), source, shift


def _stored_mesh(mesh):
    """:func:`_tissue_mesh` of a :class:`cellnet.io.sections.CellMesh` (points written as
    they are: no period shifts)."""
    groups = {}
    for c, faces in enumerate(mesh.cells):
        if mesh.dim == 2:
            groups.setdefault(("polygon", faces[0].size), []).append((c, faces[0]))
        else:
            nverts = np.unique(np.concatenate(faces)).size
            groups.setdefault((f"polyhedron{nverts}", nverts), []).append((c, faces))
    blocks, order = [], []
    for key in sorted(groups, key=lambda k: (k[0][:7], k[1])):
        members = groups[key]
        if key[0] == "polygon":
            blocks.append(("polygon", np.array([ids for _, ids in members])))
        else:
            blocks.append((key[0], [faces for _, faces in members]))
        order += [c for c, _ in members]
    n = mesh.points.shape[0]
    return (_points3(mesh.points), blocks, np.array(order, dtype=np.int64),
            np.arange(n), np.zeros((n, mesh.dim)))


def _points3(x):
    """Points as VTK wants them, 3 coordinates (2D tissues at ``z = 0``)."""
    return x if x.shape[1] == 3 else np.column_stack([x, np.zeros(len(x))])


def stored_cells(data, prefix="network"):
    """The :class:`CellMesh` or :class:`LabelVolume` a run file keeps (a dict of its
    datasets, :func:`cellnet.app.plots.read_run`), or None."""
    m = f"{prefix}/mesh/"
    if m + "points" in data:
        return CellMesh.from_arrays(data[m + "points"], data[m + "face_points"],
                                    data[m + "face_start"], data[m + "cell_face_start"])
    if f"{prefix}/label_image" in data:
        return LabelVolume(data[f"{prefix}/label_image"], data[f"{prefix}/image_spacing"],
                           data[f"{prefix}/cell_label"])
    return None


def plane_section(mesh, axis, value):
    """The polygons the plane ``x[axis] = value`` cuts from the (convex) cells of a 3D
    :class:`CellMesh`: ``(cells, polygons)``, the polygons ``(k, 2)`` in the plane's other
    two coordinates (in increasing order: ``(x, y)`` for a ``z`` plane)."""
    keep = [d for d in range(3) if d != axis]
    cells, polys = [], []
    x = mesh.points
    for c, faces in enumerate(mesh.cells):
        pts = []
        for f in faces:
            a, b = x[f], x[np.roll(f, -1)]
            da, db = a[:, axis] - value, b[:, axis] - value
            cross = (da * db < 0) | ((da == 0) & (db != 0))
            if cross.any():
                s = (da[cross] / (da[cross] - db[cross]))[:, None]
                pts.append(a[cross] + s * (b[cross] - a[cross]))
        if not pts:
            continue
        p = np.unique(np.round(np.concatenate(pts)[:, keep], 12), axis=0)
        if p.shape[0] < 3:
            continue
        centre = p.mean(axis=0)
        p = p[np.argsort(np.arctan2(p[:, 1] - centre[1], p[:, 0] - centre[0]))]
        cells.append(c)
        polys.append(p)
    return np.array(cells, dtype=np.int64), polys


def label_slice(volume, axis, value):
    """The slice of a 3D :class:`LabelVolume` through ``x[axis] = value`` (length): the
    index image of its pixels (-1 outside the cells), shown as rows and columns in the
    plane's other two coordinates (``z``: rows ``y``, columns ``x``; ``y``: rows ``z``,
    columns ``x``; ``x``: rows ``z``, columns ``y``) and its ``extent`` for ``imshow``."""
    h = volume.spacing  # (dz, dy, dx)
    array_axis = 2 - axis
    n = volume.labels.shape[array_axis]
    i = int(np.clip(np.floor(value / h[array_axis]), 0, n - 1))
    idx = np.take(volume.cell_index(), i, axis=array_axis)
    rows, cols = [a for a in range(3) if a != array_axis]  # array axes left, in order
    extent = (0.0, volume.labels.shape[cols] * h[cols], volume.labels.shape[rows] * h[rows],
              0.0)
    return idx, extent


def _panel(ax, tissue, values, axis, value, lo, hi, cmap, length_unit):
    """One section on ``ax``; the artist (for the colour bar)."""
    from matplotlib.collections import PolyCollection

    names = [AXES[d] for d in range(3) if d != axis]
    suffix = f" [{length_unit}]" if length_unit and length_unit != "1" else ""
    if isinstance(tissue, LabelVolume):
        idx, extent = label_slice(tissue, axis, value)
        v = np.asarray(values, dtype=np.float64)
        img = np.where(idx >= 0, v[np.maximum(idx, 0)], np.nan)
        # rows downwards as the stack's slice shows them (z or y grows down the rows)
        art = ax.imshow(img, origin="upper", extent=extent, cmap=cmap, vmin=lo, vmax=hi,
                        interpolation="nearest")
    else:
        cells, polys = plane_section(tissue, axis, value)
        art = PolyCollection(polys, cmap=cmap, edgecolors="k", linewidths=0.3)
        art.set_array(np.asarray(values, dtype=np.float64)[cells])
        art.set_clim(lo, hi)
        ax.add_collection(art)
        lo_b, hi_b = tissue.bounds()
        keep = [d for d in range(3) if d != axis]
        ax.set_xlim(lo_b[keep[0]], hi_b[keep[0]])
        ax.set_ylim(hi_b[keep[1]], lo_b[keep[1]])  # the second coordinate downwards
    ax.set_aspect("equal")
    ax.set_xlabel(names[0] + suffix)
    ax.set_ylabel(names[1] + suffix)
    unit = f" {length_unit}" if length_unit and length_unit != "1" else ""
    ax.set_title(f"{AXES[axis]} = {_short(value)}{unit}")
    return art


def _short(x):
    from cellnet.io.drawing import number_text

    return number_text(x, 3)


def _centre(tissue):
    lo, hi = tissue.bounds()
    return 0.5 * (lo + hi)


def draw_sections(tissue, values, *, at=None, axes="zyx", label=None, units=None,
                  cmap="viridis", length_unit=None, fig=None):
    """Sections of a 3D tissue coloured by a per-cell field, one panel per plane.

    Parameters
    ----------
    tissue : CellMesh or LabelVolume
        3D.
    values : array_like, shape (n_cells,)
    at : sequence of 3 floats, optional
        The point ``(x, y, z)`` the planes pass through (default: the tissue's centre).
    axes : str
        The planes' normals, e.g. ``"zyx"`` (three orthogonal sections) or ``"z"``.
    label, units, cmap, length_unit
        The colour bar reads ``"label [units]"``; axes in ``length_unit``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    return draw_sections_series(tissue, np.asarray(values)[None], None, at=at, axes=axes,
                                label=label, units=units, cmap=cmap, length_unit=length_unit)


def draw_sections_series(tissue, values, times, *, at=None, axes="zyx", label=None,
                         units=None, time_unit=None, cmap="viridis", length_unit=None):
    """A grid of sections: one row per time (``values`` ``(n_times, n_cells)``), one column
    per plane, one colour range and one colour bar (see :func:`draw_sections`)."""
    import matplotlib.pyplot as plt

    from cellnet.io.drawing import _colorbar_label, add_colorbar, colour_range, time_title

    if tissue.dim != 3:
        raise ValueError(f"tissue: sections are drawn of 3D tissues (got {tissue.dim}D)")
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != tissue.n_cells:
        raise ValueError(f"values: expected shape (n_times, {tissue.n_cells}), got {v.shape}")
    point = _centre(tissue) if at is None else np.asarray(at, dtype=np.float64)
    normals = [AXES.index(a) for a in axes]
    lo, hi, uniform = colour_range(v)
    nrows, ncols = v.shape[0], len(normals)
    fig, grid = plt.subplots(nrows, ncols, figsize=(3.4 * ncols + 1.0, 3.0 * nrows),
                             squeeze=False, constrained_layout=True)
    art = None
    for r in range(nrows):
        for k, axis in enumerate(normals):
            art = _panel(grid[r, k], tissue, v[r], axis, point[axis], lo, hi, cmap,
                         length_unit)
        if times is not None:
            grid[r, 0].set_title(f"{time_title(times[r], time_unit)}, "
                                 + grid[r, 0].get_title())
    add_colorbar(art, grid.ravel().tolist(), _colorbar_label(label, units), uniform=uniform)
    return fig
