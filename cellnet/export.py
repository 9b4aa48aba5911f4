"""ParaView export of tissues and their per-cell fields (VTK unstructured grids via meshio).

:func:`write_vtk` writes a tissue's cells, polygons in 2D and polyhedra in 3D, from its cell
complex (:attr:`cellnet.CellNetwork.geometry`), with any per-cell fields as cell data. With a
time series it writes one ``.vtu`` file per time and a ``.pvd`` collection that ParaView
opens as one animated data set.

Periodic tissues are written in one period, each cell whole around its centre (in its own
frame), so cells crossing a side overhang the box; vertices shared by cells in different
frames are written once per frame.
"""
from __future__ import annotations

import os
import pathlib
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["write_vtk", "tissue_mesh"]


def tissue_mesh(network):
    """Points and cells of a network's cell complex in meshio's form.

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
    g = getattr(network, "geometry", None)
    if g is None:
        raise ValueError("network: has no cell geometry (built from a graph); only networks "
                         "built from geometry can be exported as cells")
    box = g.box if g.periodic else None
    index = {}
    points = []

    def point(v, o):
        key = (int(v),) + tuple(int(x) for x in o)
        k = index.get(key)
        if k is None:
            k = len(points)
            index[key] = k
            x = g.vertices[v] + (np.asarray(o) * box if box is not None else 0.0)
            points.append(x)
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
    pts = np.array(points, dtype=np.float64)
    if g.dim == 2:
        pts = np.column_stack([pts, np.zeros(len(pts))])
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
    return pts, blocks, np.array(order, dtype=np.int64)


def _mesh(pts, blocks, order, fields):
    import meshio

    cell_data = {}
    sizes = [len(b[1]) for b in blocks]
    bounds = np.concatenate([[0], np.cumsum(sizes)])
    for name, v in fields.items():
        vv = v[order]
        cell_data[name] = [vv[bounds[k]:bounds[k + 1]] for k in range(len(blocks))]
    return meshio.Mesh(pts, [meshio.CellBlock(t, d) for t, d in blocks], cell_data=cell_data)


def write_vtk(path, network, fields=None, *, times=None):
    """Write a tissue and its per-cell fields for ParaView.

    Parameters
    ----------
    path : str or path
        Without ``times``: the ``.vtu`` file. With ``times``: the ``.pvd`` collection; the
        frames go beside it as ``<stem>_<k>.vtu``.
    network : cellnet.CellNetwork
        A 2D or 3D network with a cell complex.
    fields : dict of str -> array_like, optional
        Per-cell values, shape ``(n_cells,)``, or ``(n_times, n_cells)`` with ``times``.
    times : array_like, shape (n_times,), optional
        Output times (their unit is the caller's); one frame per time.

    Returns
    -------
    list of pathlib.Path
        The files written (the ``.pvd`` last).
    """
    import meshio

    path = pathlib.Path(path)
    fields = {} if fields is None else dict(fields)
    n = network.n_cells
    pts, blocks, order = tissue_mesh(network)
    if times is None:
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
    arrays = {}
    for name, v in fields.items():
        a = np.asarray(v, dtype=np.float64)
        if a.shape != (t.size, n):
            raise ValueError(f"fields: {name!r} must have shape ({t.size}, {n}) with "
                             f"{t.size} times, got {a.shape}")
        arrays[name] = a
    written = []
    entries = []
    for k, tk in enumerate(t):
        frame = path.with_name(f"{path.stem}_{k:04d}.vtu")
        mesh = _mesh(pts, blocks, order, {name: a[k] for name, a in arrays.items()})
        meshio.write(frame, mesh, file_format="vtu")
        written.append(frame)
        entries.append(f'    <DataSet timestep="{float(tk)!r}" part="0" '
                       f'file={quoteattr(os.path.basename(frame))}/>')
    text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
            '  <Collection>\n' + "\n".join(entries) + '\n  </Collection>\n</VTKFile>\n')
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    written.append(path)
    return written
