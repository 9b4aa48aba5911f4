"""The tissue a vertex model runs on: its polygonal cell complex in the arrays the kernels
read (vertex cycles, walls, outer walls), from a :class:`cellnet.CellComplex` or polygons."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


# -- the cell complex ----------------------------------------------------------------------
@dataclass(frozen=True)
class _Complex:
    """The arrays of a 2D cell complex the model needs, checked once."""

    vertices: np.ndarray       # (nv, 2)
    wall_vertices: np.ndarray  # (nw, 2) int
    wall_cells: np.ndarray     # (nw, 2) int, -1 = outside
    ptr: np.ndarray            # (nc + 1,) start of each cell's cycle in cyc
    cyc: np.ndarray            # counter-clockwise vertex cycles, concatenated
    cyc_walls: np.ndarray      # wall j of a cell joins cyc[j] and cyc[j + 1]

    @property
    def n_vertices(self):
        return self.vertices.shape[0]

    @property
    def n_walls(self):
        return self.wall_vertices.shape[0]

    @property
    def n_cells(self):
        return self.ptr.size - 1


def _as_complex(geometry):
    """Accept a ``CellComplex`` (or a ``CellNetwork`` carrying one) and check it."""
    name = "geometry"
    if hasattr(geometry, "edges") and not hasattr(geometry, "wall_vertices"):  # a network
        if getattr(geometry, "geometry", None) is None:
            raise ValueError(f"{name}: this CellNetwork has no cell complex (built from a "
                             "graph); the vertex model needs vertices and walls")
        geometry = geometry.geometry
    for attr in ("vertices", "wall_vertices", "wall_cells", "cell_vertices", "cell_walls"):
        if not hasattr(geometry, attr):
            raise ValueError(f"{name}: expected a 2D cell complex (cellnet.CellComplex), "
                             f"missing {attr!r}")
    if getattr(geometry, "dim", 2) != 2:
        raise ValueError(f"{name}: the vertex model is 2D, got dim={geometry.dim}")
    if getattr(geometry, "periodic", False):
        raise ValueError(f"{name}: periodic complexes are not supported (the box would be a "
                         "mechanical unknown); use a bounded tissue")
    X = np.array(geometry.vertices, dtype=float)
    wv = np.array(geometry.wall_vertices, dtype=np.int64)
    wc = np.array(geometry.wall_cells, dtype=np.int64)
    if X.ndim != 2 or X.shape[1] != 2 or not np.all(np.isfinite(X)):
        raise ValueError(f"{name}: vertices must be a finite (nv, 2) array, got shape {X.shape}")
    nv = X.shape[0]
    if wv.ndim != 2 or wv.shape[1] != 2 or wc.shape != wv.shape:
        raise ValueError(f"{name}: wall_vertices and wall_cells must both be (nw, 2), got "
                         f"{wv.shape} and {wc.shape}")
    cells_v = [np.asarray(c, dtype=np.int64) for c in geometry.cell_vertices]
    cells_w = [np.asarray(c, dtype=np.int64) for c in geometry.cell_walls]
    nc, nw = len(cells_v), wv.shape[0]
    if nc == 0:
        raise ValueError(f"{name}: has no cells")
    if len(cells_w) != nc:
        raise ValueError(f"{name}: cell_vertices and cell_walls list different numbers of "
                         f"cells ({nc} and {len(cells_w)})")
    if wv.size and (wv.min() < 0 or wv.max() >= nv):
        raise ValueError(f"{name}: wall_vertices refers to a vertex outside 0..{nv - 1}")
    if wc.size and (wc.min() < -1 or wc.max() >= nc):
        raise ValueError(f"{name}: wall_cells refers to a cell outside -1..{nc - 1}")
    if np.any(wv[:, 0] == wv[:, 1]):
        raise ValueError(f"{name}: wall {int(np.flatnonzero(wv[:, 0] == wv[:, 1])[0])} joins "
                         "a vertex to itself")
    for i, (cv, cw) in enumerate(zip(cells_v, cells_w)):
        if cv.size < 3 or cw.size != cv.size:
            raise ValueError(f"{name}: cell {i} needs a cycle of >= 3 vertices and as many "
                             f"walls (got {cv.size} and {cw.size})")
        if cw.min() < 0 or cw.max() >= nw:
            raise ValueError(f"{name}: cell {i} lists a wall outside 0..{nw - 1}")
        ends = np.sort(np.stack([cv, np.roll(cv, -1)], axis=1), axis=1)
        if not np.array_equal(np.sort(wv[cw], axis=1), ends):
            raise ValueError(f"{name}: cell {i}: wall j must join cell_vertices[j] and [j+1]")
        if not np.all((wc[cw] == i).any(axis=1)):
            raise ValueError(f"{name}: cell {i} lists a wall whose wall_cells omit it")
        rel = X[cv] - X[cv[0]]
        area = 0.5 * np.sum(rel[:, 0] * np.roll(rel[:, 1], -1) - np.roll(rel[:, 0], -1)
                            * rel[:, 1])
        if not area > 0:
            raise ValueError(f"{name}: cell {i} has area {area:.3g}: its vertex cycle must be "
                             "counter-clockwise")
    _check_joined(name, X, wv, wc, nc)
    ptr = np.zeros(nc + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([c.size for c in cells_v])
    X.setflags(write=False)
    return _Complex(X, wv, wc, ptr, np.concatenate(cells_v), np.concatenate(cells_w))


def _check_joined(name, X, wv, wc, nc):
    """Geometry the mechanics cannot hold, named before any solve (it once surfaced as a
    ZeroDivisionError or a "singular Jacobian ... near a bifurcation"): a wall of zero length,
    a vertex on no wall, a hinge (cells that meet at a single vertex: more than two outer walls
    end there) and cells in separate pieces (not joined through shared walls)."""
    length = np.hypot(*(X[wv[:, 1]] - X[wv[:, 0]]).T)
    scale = float(np.ptp(X, axis=0).max()) or 1.0
    short = np.flatnonzero(length <= 1e-12 * scale)
    if short.size:
        w = int(short[0])
        raise ValueError(f"{name}: wall {w} (vertices {wv[w, 0]}-{wv[w, 1]}, between cells "
                         f"{_cells_of(wc[w])}) has zero length; merge its two vertices")
    nv = X.shape[0]
    on_wall = np.zeros(nv, dtype=bool)
    on_wall[wv.ravel()] = True
    if not on_wall.all():
        raise ValueError(f"{name}: vertex {int(np.argmin(on_wall))} lies on no wall; remove "
                         "the unused vertex")
    outer = (wc == -1).any(axis=1)
    n_outer = np.bincount(wv[outer].ravel(), minlength=nv)
    hinge = np.flatnonzero(n_outer > 2)
    if hinge.size:
        v = int(hinge[0])
        cells = sorted({int(c) for c in wc[(wv == v).any(axis=1)].ravel() if c >= 0})
        raise ValueError(f"{name}: vertex {v} is a hinge: cells {cells} meet there at a single "
                         f"point ({int(n_outer[v])} outer walls end at it), which bears no "
                         "load; join the cells along a wall or separate them")
    inner = wc[(wc >= 0).all(axis=1)]
    if nc > 1:
        import scipy.sparse as sp
        from scipy.sparse.csgraph import connected_components

        graph = sp.coo_matrix((np.ones(len(inner)), (inner[:, 0], inner[:, 1])),
                              shape=(nc, nc))
        n_pieces, labels = connected_components(graph, directed=False)
        if n_pieces > 1:
            first = [int(np.flatnonzero(labels == k)[0]) for k in range(n_pieces)]
            raise ValueError(f"{name}: the cells form {n_pieces} separate pieces (first cells "
                             f"{first[:5]}), joined by no wall: each piece would float freely; "
                             "simulate each piece as its own tissue")


def _cells_of(pair):
    return " and ".join("the outside" if c < 0 else str(int(c)) for c in pair)


def _cell_centroids(X, ptr, cyc):
    """Area centroids of the cells, ``(nc, 2)``."""
    nc = ptr.size - 1
    out = np.empty((nc, 2))
    for i in range(nc):
        P = X[cyc[ptr[i]:ptr[i + 1]]]
        Q = np.roll(P, -1, axis=0)
        o = P[0]
        cr = (P[:, 0] - o[0]) * (Q[:, 1] - o[1]) - (Q[:, 0] - o[0]) * (P[:, 1] - o[1])
        A = 0.5 * cr.sum()
        out[i] = o + ((P - o + Q - o) * cr[:, None]).sum(axis=0) / (6.0 * A)
    return out


# -- small complexes from polygons (a single regular polygon has no lattice builder) --------
def _complex_from_polygons(polygons, tol=1e-9):
    """A :class:`cellnet.CellComplex` from counter-clockwise polygons (``(m_i, 2)`` arrays)
    that share vertices exactly where they touch (coordinates matched to ``tol`` times the
    size)."""
    from cellnet.tissues.geometry import CellComplex

    allpts = np.concatenate(polygons)
    scale = tol * max(float(np.ptp(allpts)), 1.0)
    keys, vertices = {}, []
    cell_vertices = []
    for P in polygons:
        ids = []
        for x, y in P:
            key = (round(x / scale), round(y / scale))
            if key not in keys:
                keys[key] = len(vertices)
                vertices.append((x, y))
            ids.append(keys[key])
        cell_vertices.append(ids)
    walls, wall_vertices, wall_cells = {}, [], []
    for i, cv in enumerate(cell_vertices):
        for a, b in zip(cv, np.roll(cv, -1)):
            key = (min(a, b), max(a, b))
            if key not in walls:  # oriented counter-clockwise around its first cell
                walls[key] = len(walls)
                wall_vertices.append((a, b))
                wall_cells.append([i, -1])
            else:
                wall_cells[walls[key]][1] = i
    return CellComplex(np.array(vertices), wall_vertices, wall_cells, len(polygons))


def _regular_polygon_complex(n, side=1.0, centre=(0.0, 0.0)):
    """One regular ``n``-gon of side ``side``."""
    R = side / (2.0 * np.sin(np.pi / n))
    th = 2.0 * np.pi * np.arange(n) / n
    return _complex_from_polygons([np.stack([centre[0] + R * np.cos(th),
                                             centre[1] + R * np.sin(th)], axis=1)])


def _align(X, X_ref):
    """``X`` translated and rotated onto ``X_ref``: equal centroids and
    ``sum_a (X_ref,a - c_ref) x R (X_a - c) = 0`` (the least-squares rotation)."""
    c, c_ref = X.mean(axis=0), X_ref.mean(axis=0)
    d, r = X - c, X_ref - c_ref
    cross = float(np.sum(r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0]))
    dot = float(np.sum(r * d))
    th = np.arctan2(-cross, dot)
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return c_ref + d @ R.T
