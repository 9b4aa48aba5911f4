"""The Voronoi tissue builder as it was before it was vectorised (reference for tests and
``benchmarks/bench_voronoi.py``; not part of the public API).

The Qhull step (:func:`cellnet.tissues.voronoi._voronoi_ridges`) is shared with the fast builder; what
is kept here is the per-face Python path after it: one occurrence per facet and cell, vertices
merged by a k-d tree over every occurrence, faces matched by their centroids
(:func:`cellnet.tissues.geometry.assemble`, the lattices' path), and the cells, areas and moments
computed face by face. Its results are what the
fast builder must reproduce (same cells, walls, offsets, areas and volumes).
"""
from __future__ import annotations

import numpy as np


class ReferenceComplex:
    """The measures of the old cell complex, from lists of walls (no validation)."""

    def __init__(self, vertices, wall_vertices, wall_cells, n_cells, *, periodic, box,
                 wall_offset, wall_vertex_offset):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.dim = self.vertices.shape[1]
        self.n_cells = int(n_cells)
        self.periodic = bool(periodic)
        self.box = None if box is None else np.asarray(box, dtype=np.float64)
        self.wall_cells = np.asarray(wall_cells, dtype=np.int64).reshape(-1, 2)
        self.wall_offset = np.asarray(wall_offset, dtype=np.int64).reshape(-1, self.dim)
        self.wv = [np.asarray(v, dtype=np.int64) for v in wall_vertices]
        self.wvo = [np.asarray(o, dtype=np.int64).reshape(-1, self.dim)
                    for o in wall_vertex_offset]
        self.n_walls = self.wall_cells.shape[0]
        self._build_cells()

    def _wall_in_frame(self, w, side):
        v, o = self.wv[w], self.wvo[w]
        if side == 0:
            return v, o
        return v[::-1], (o - self.wall_offset[w])[::-1]

    def _build_cells(self):
        per = [[] for _ in range(self.n_cells)]
        for w, (i, j) in enumerate(self.wall_cells.tolist()):
            per[i].append((w, 0))
            if j >= 0:
                per[j].append((w, 1))
        self.cell_walls, self.cell_side, self.cell_vertices, self.cell_vertex_offset = \
            [], [], [], []
        for occ in per:
            if self.dim == 2:
                start = {}
                for w, s in occ:
                    v, o = self._wall_in_frame(w, s)
                    start[(int(v[0]),) + tuple(o[0].tolist())] = (w, s, v, o)
                key = next(iter(start))
                verts, offs, walls, sides = [], [], [], []
                for _ in range(len(start)):
                    w, s, v, o = start[key]
                    verts.append(int(v[0]))
                    offs.append(o[0])
                    walls.append(w)
                    sides.append(s)
                    key = (int(v[1]),) + tuple(o[1].tolist())
                self.cell_vertices.append(np.array(verts, dtype=np.int64))
                self.cell_vertex_offset.append(np.array(offs, dtype=np.int64).reshape(-1, 2))
                self.cell_walls.append(np.array(walls, dtype=np.int64))
                self.cell_side.append(np.array(sides, dtype=np.int64))
            else:
                self.cell_walls.append(np.array([w for w, _ in occ], dtype=np.int64))
                self.cell_side.append(np.array([s for _, s in occ], dtype=np.int64))

    def wall_coordinates(self, w, side=0):
        v, o = self._wall_in_frame(int(w), int(side))
        x = self.vertices[v]
        return x + o * self.box if self.periodic else x

    def wall_areas(self):
        out = np.empty(self.n_walls)
        for w in range(self.n_walls):
            x = self.wall_coordinates(w)
            if self.dim == 2:
                out[w] = np.linalg.norm(x[1] - x[0])
            else:
                y = x[1:] - x[0]
                out[w] = np.linalg.norm(0.5 * np.cross(y[:-1], y[1:]).sum(axis=0))
        return out

    def outer_areas(self):
        outer = self.wall_cells[:, 1] < 0
        return np.bincount(self.wall_cells[outer, 0], weights=self.wall_areas()[outer],
                           minlength=self.n_cells)

    def _cell_moments(self):
        vol = np.zeros(self.n_cells)
        mom = np.zeros((self.n_cells, self.dim))
        for c in range(self.n_cells):
            if self.dim == 2:
                x = self.vertices[self.cell_vertices[c]]
                if self.periodic:
                    x = x + self.cell_vertex_offset[c] * self.box
                ref = x.mean(axis=0)
                y = x - ref
                y1 = np.roll(y, -1, axis=0)
                cr = y[:, 0] * y1[:, 1] - y[:, 1] * y1[:, 0]
                a = 0.5 * cr.sum()
                vol[c] = a
                mom[c] = ref * a + ((y + y1) * cr[:, None]).sum(axis=0) / 6.0
            else:
                xs = [self.wall_coordinates(w, s)
                      for w, s in zip(self.cell_walls[c], self.cell_side[c])]
                ref = np.concatenate(xs).mean(axis=0)
                v_tot, m_tot = 0.0, np.zeros(3)
                for x in xs:
                    y = x - ref
                    a, b, cc = y[0], y[1:-1], y[2:]
                    tv = np.einsum("j,kj->k", a, np.cross(b, cc)) / 6.0
                    v_tot += tv.sum()
                    m_tot += ((a + b + cc) / 4.0 * tv[:, None]).sum(axis=0)
                vol[c] = v_tot
                mom[c] = ref * v_tot + m_tot
        return vol, mom

    def cell_volumes(self):
        return self._cell_moments()[0]

    def cell_centroids(self):
        vol, mom = self._cell_moments()
        return mom / vol[:, None]


def _faces(points, box, periodic):
    """Each kept cell's Voronoi facets as occurrences (cell, coordinates, outward normal)."""
    from .voronoi import _voronoi_ridges

    r = _voronoi_ridges(points, box, periodic)
    pts, cell, V, flat, ptr = r["pts"], r["cell"], r["vertices"], r["flat"], r["ptr"]
    a, b, a_in, b_in = r["a"], r["b"], r["a_in"], r["b_in"]
    occ_cell, occ_coords, occ_normal = [], [], []
    for k in range(a.shape[0]):
        for this, other, this_in, other_in in ((a[k], b[k], a_in[k], b_in[k]),
                                               (b[k], a[k], b_in[k], a_in[k])):
            if not this_in:
                continue
            if not periodic and not other_in and cell[other] != cell[this]:
                continue  # a cell against another cell's mirror: zero area
            occ_cell.append(int(cell[this]))
            occ_coords.append(V[flat[ptr[k]:ptr[k + 1]]])
            occ_normal.append(pts[other] - pts[this])
    return occ_cell, occ_coords, occ_normal


def assemble(n_cells, cell_of_face, face_coords, reference, *, periodic, box, tol,
             normals=None):
    """The old assembly: :func:`cellnet.tissues.geometry.assemble` (vertices merged by a k-d tree over
    every occurrence, faces oriented and matched by their centroids, one Python step per
    face; still the lattices' path), as a :class:`ReferenceComplex`."""
    from .geometry import assemble as assemble_faces

    cx = assemble_faces(n_cells, cell_of_face, face_coords, reference, periodic=periodic,
                        box=box, tol=tol, normals=normals)
    return ReferenceComplex(cx.vertices, cx._wv, cx.wall_cells, n_cells, periodic=periodic,
                            box=cx.box, wall_offset=cx.wall_offset,
                            wall_vertex_offset=cx._wvo)


def voronoi_complex(points, box, periodic):
    """The old path from generator points to the Voronoi :class:`ReferenceComplex`."""
    points = np.asarray(points, dtype=np.float64)
    n, dim = points.shape
    box = np.asarray(box, dtype=np.float64)
    cells, coords, normals = _faces(points, box, periodic)
    scale = (np.prod(box) / n) ** (1.0 / dim)
    return assemble(n, cells, coords, points, periodic=periodic, box=box, tol=1e-10 * scale,
                    normals=normals)


def voronoi_network(points, box, periodic):
    """The old builder's :class:`cellnet.CellNetwork` (without ``geometry``) and complex."""
    from .network import CellNetwork

    cx = voronoi_complex(points, box, periodic)
    inner = cx.wall_cells[:, 1] >= 0
    edges, offset = cx.wall_cells[inner], cx.wall_offset[inner]
    bond = points[edges[:, 1]] - points[edges[:, 0]]
    if periodic:
        bond = bond + offset @ np.diag(box)
    net = CellNetwork(cx.cell_volumes(), points, edges, cx.wall_areas()[inner],
                      np.linalg.norm(bond, axis=1), outer_area=cx.outer_areas(),
                      periodic=periodic, lattice_vectors=np.diag(box) if periodic else None,
                      offset=offset)
    return net, cx
