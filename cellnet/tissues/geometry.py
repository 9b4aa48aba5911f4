"""Cell complexes: the polygons (2D) and polyhedra (3D) a tissue of cells is made of.

A :class:`CellComplex` is the geometry a :class:`cellnet.CellNetwork` was built from
(``CellNetwork.geometry``). The network keeps only what the water model needs (volumes, wall
areas, centre distances, outer areas); the complex keeps the vertices, the walls as polygons
with the two cells they separate, and each cell's walls, so that a tissue can be drawn as its
cells, exported, or moved (vertex models).

Conventions
-----------
Walls and faces
    A *wall* separates two cells or a cell and the outside. In 2D it is a segment between two
    vertices; in 3D a planar polygon (a *face*). ``wall_cells[w] = (i, j)``: the two cells,
    ``j = -1`` for an outer wall (on the tissue boundary). Walls ``0..m-1`` are the walls of
    the network in the order of ``CellNetwork.edges`` (same cells, same orientation, same
    periodic ``offset``); the outer walls follow (``wall_cells[:, 1] == -1``).
Orientation
    2D: wall ``w`` runs from ``wall_vertices[w, 0]`` to ``wall_vertices[w, 1]`` counter-clockwise
    around its first cell ``wall_cells[w, 0]`` (so clockwise around the second). Each cell's
    vertices ``cell_vertices[c]`` form a counter-clockwise cycle and ``cell_walls[c][k]`` joins
    ``cell_vertices[c][k]`` to ``cell_vertices[c][k + 1]`` (cyclically).
    3D: ``face_vertices[f]`` is counter-clockwise seen from outside the first cell
    ``face_cells[f, 0]``, i.e. its right-handed normal points from the first cell to the second
    (or to the outside). ``cell_faces[c]`` lists the faces of cell ``c`` and
    ``cell_face_side[c]`` says on which side of each it lies (0: first cell, 1: second).
Periodic complexes
    A periodic complex tiles space with the periods ``box`` (lattice vectors ``diag(box)``).
    Vertices are stored once, wrapped into ``[0, box)``. Each cell has a *frame*: the copy of
    space in which the network's ``position`` of that cell lies. An occurrence of a vertex
    carries an integer image offset: in the frame of cell ``c`` the vertex
    ``cell_vertices[c][k]`` sits at ``vertices[v] + cell_vertex_offset[c][k] * box``; the
    vertices of wall ``w`` sit at ``vertices[v] + wall_vertex_offset[w] * box`` in the frame of
    its first cell, and the second cell's frame is shifted by ``wall_offset[w] * box`` (its
    image across the wall sits at ``position[j] + wall_offset[w] * box``, as the network's
    ``offset``). In a bounded complex all offsets are zero.
Units
    The length unit ``[L]`` of the network: volumes ``[L]^dim``, wall areas ``[L]^(dim-1)`` (2D:
    lengths, unit thickness), vertices ``[L]``.

Every quantity of the network (cell volumes, wall areas, outer areas) is computed from the
complex by :meth:`CellComplex.cell_volumes`, :meth:`CellComplex.wall_areas` and
:meth:`CellComplex.outer_areas`; the builders of :mod:`cellnet.tissues.network` use them.
"""
from __future__ import annotations

import functools

import numpy as np

__all__ = ["CellComplex"]


def _ro(arr, dtype):
    out = np.ascontiguousarray(arr, dtype=dtype)
    if out is arr:
        out = out.copy()
    out.setflags(write=False)
    return out


class CellComplex:
    """The vertices, walls and cells of a 2D or 3D tissue (see the module notes).

    Built by the tissue builders (:func:`cellnet.square_lattice`, :func:`cellnet.hex_lattice`,
    :func:`cellnet.cubic_lattice`, :func:`cellnet.voronoi_tissue`) and attached to the network
    they return as ``CellNetwork.geometry``. All arrays are read-only.

    Parameters
    ----------
    vertices : array_like, shape (nv, dim)
        Vertex coordinates, ``[L]`` (periodic: wrapped into ``[0, box)``).
    wall_vertices : sequence of int sequences
        For each wall its vertices: 2D two (in the order of the module notes), 3D a polygon.
    wall_cells : array_like of int, shape (nw, 2)
        The two cells of each wall, ``-1`` for the outside (second column only).
    n_cells : int
        Number of cells.
    periodic : bool
        Whether the complex is periodic with periods ``box``.
    box : array_like, shape (dim,), optional
        Periods (periodic, required) or the side lengths of the box the tissue fills (bounded,
        optional: None when its outline is not a box).
    wall_offset : array_like of int, shape (nw, dim), optional
        Image offset of the second cell seen from the first (periodic); default zeros.
    wall_vertex_offset : sequence of int arrays (k_w, dim), optional
        Image offsets of each wall's vertices in the frame of its first cell; default zeros.

    Notes
    -----
    The constructor derives the cells' boundaries from the walls: in 2D it chains each
    cell's walls (oriented counter-clockwise around it) into its vertex cycle and raises
    ``ValueError`` if they do not close into one cycle; in 3D it checks that every edge of a
    cell's faces is shared by exactly two of its faces (the surface is closed).
    """

    def __init__(self, vertices, wall_vertices, wall_cells, n_cells, *, periodic=False,
                 box=None, wall_offset=None, wall_vertex_offset=None):
        vertices = np.array(vertices, dtype=np.float64)
        if vertices.ndim != 2 or vertices.shape[1] not in (2, 3):
            raise ValueError(f"vertices: expected shape (nv, 2) or (nv, 3), got {vertices.shape}")
        dim = vertices.shape[1]
        wv = [np.asarray(v, dtype=np.int64).ravel() for v in wall_vertices]
        sizes = np.array([v.size for v in wv], dtype=np.int64)
        flat = np.concatenate(wv) if wv else np.zeros(0, dtype=np.int64)
        flat_offset = None
        if wall_vertex_offset is not None:
            wvo = [np.asarray(o, dtype=np.int64).reshape(-1, dim) for o in wall_vertex_offset]
            flat_offset = (np.concatenate(wvo) if wvo else np.zeros((0, dim), dtype=np.int64))
            if [o.shape[0] for o in wvo] != sizes.tolist():
                raise ValueError("wall_vertex_offset: expected one offset per wall vertex")
        self._setup(vertices, np.concatenate([[0], np.cumsum(sizes)]), flat, flat_offset,
                    wall_cells, n_cells, periodic, box, wall_offset)

    @classmethod
    def _from_flat(cls, vertices, ptr, flat, flat_offset, wall_cells, n_cells, *, periodic,
                   box, wall_offset):
        """The complex of walls given as flat arrays (the layout of :mod:`cellnet.tissues._complex_kernels`)
        instead of lists: the fast path of the builders."""
        self = cls.__new__(cls)
        self._setup(np.array(vertices, dtype=np.float64), ptr, flat, flat_offset, wall_cells,
                    n_cells, periodic, box, wall_offset)
        return self

    def _setup(self, vertices, ptr, flat, flat_offset, wall_cells, n_cells, periodic, box,
               wall_offset):
        dim = vertices.shape[1]
        nv = vertices.shape[0]
        wall_cells = np.array(wall_cells, dtype=np.int64).reshape(-1, 2)
        nw = wall_cells.shape[0]
        n = int(n_cells)
        if np.any(wall_cells[:, 0] < 0) or np.any(wall_cells >= n) or np.any(wall_cells < -1):
            raise ValueError("wall_cells: entries must be cell indices 0..n_cells-1 (second "
                             "column: -1 for the outside)")
        ptr = np.asarray(ptr, dtype=np.int64)
        flat = np.asarray(flat, dtype=np.int64)
        if ptr.shape[0] - 1 != nw:
            raise ValueError(f"wall_vertices: expected {nw} walls, got {ptr.shape[0] - 1}")
        sizes = np.diff(ptr)
        bad_size = (sizes != 2) if dim == 2 else (sizes < 3)
        missing = (flat < 0) | (flat >= nv)
        bad_ref = np.zeros(nw, dtype=bool)
        bad_ref[np.repeat(np.arange(nw), sizes)[missing]] = True
        if np.any(bad_size | bad_ref):
            w = int(np.argmax(bad_size | bad_ref))
            if bad_size[w]:
                raise ValueError(f"wall_vertices: wall {w} has {sizes[w]} vertices")
            raise ValueError(f"wall_vertices: wall {w} refers to a missing vertex")
        periodic = bool(periodic)
        if box is not None:
            box = np.array(box, dtype=np.float64).reshape(dim)
        if periodic and box is None:
            raise ValueError("box: required when periodic")
        if wall_offset is None:
            wall_offset = np.zeros((nw, dim), dtype=np.int64)
        wall_offset = np.array(wall_offset, dtype=np.int64).reshape(nw, dim)
        if flat_offset is None:
            flat_offset = np.zeros((flat.shape[0], dim), dtype=np.int64)
        flat_offset = np.asarray(flat_offset, dtype=np.int64).reshape(-1, dim)
        if not periodic and (wall_offset.any() or flat_offset.any()):
            raise ValueError("wall_offset: must be zero in a bounded complex")

        self._dim = dim
        self._n = n
        self._periodic = periodic
        self._box = None if box is None else _ro(box, np.float64)
        self._vertices = _ro(vertices, np.float64)
        self._wall_cells = _ro(wall_cells, np.int64)
        self._wall_offset = _ro(wall_offset, np.int64)
        self._wptr = _ro(ptr, np.int64)
        self._wflat = _ro(flat, np.int64)
        self._wflat_offset = _ro(flat_offset, np.int64)
        self._build_cells()

    # -- flat storage, lists on demand ---------------------------------------------------------
    @functools.cached_property
    def _wv(self):
        p, f = self._wptr, self._wflat  # views of read-only arrays are read-only
        return [f[p[w]:p[w + 1]] for w in range(p.shape[0] - 1)]

    @functools.cached_property
    def _wvo(self):
        p, f = self._wptr, self._wflat_offset
        return [f[p[w]:p[w + 1]] for w in range(p.shape[0] - 1)]

    def _per_cell(self, arr):
        p = self._cptr
        return [arr[p[c]:p[c + 1]] for c in range(self._n)]

    @functools.cached_property
    def _cell_walls(self):
        return self._per_cell(self._cwalls)

    @functools.cached_property
    def _cell_side(self):
        return self._per_cell(self._cside)

    @functools.cached_property
    def _cell_vertices(self):
        return self._per_cell(self._cverts) if self._dim == 2 else None

    @functools.cached_property
    def _cell_vertex_offset(self):
        return self._per_cell(self._cvoff) if self._dim == 2 else None

    def _box_or_zeros(self):
        """The periods for shifting by image offsets (zeros when bounded: no shift)."""
        return self._box if self._periodic else np.zeros(self._dim)

    # -- cells from walls ----------------------------------------------------------------------
    def _occurrences(self):
        """Each cell's wall occurrences ``(wall, side)`` in increasing wall order, as flat
        arrays ``(ptr, wall, side)``."""
        wc = self._wall_cells
        inner = np.flatnonzero(wc[:, 1] >= 0)
        cell = np.concatenate([wc[:, 0], wc[inner, 1]])
        wall = np.concatenate([np.arange(wc.shape[0], dtype=np.int64), inner])
        side = np.concatenate([np.zeros(wc.shape[0], np.int64), np.ones(inner.size, np.int64)])
        order = np.lexsort((side, wall, cell))
        ptr = np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=self._n))])
        return ptr.astype(np.int64), wall[order], side[order]

    def _wall_in_frame(self, w, side):
        """Vertex ids and offsets of wall ``w`` in the frame of its cell on ``side``, oriented
        counter-clockwise (2D) / outward (3D) for that cell."""
        lo, hi = self._wptr[w], self._wptr[w + 1]
        v, o = self._wflat[lo:hi], self._wflat_offset[lo:hi]
        if side == 0:
            return v, o
        return v[::-1], (o - self._wall_offset[w])[::-1]

    def _build_cells(self):
        from . import _complex_kernels as K

        ptr, wall, side = self._occurrences()
        if self._dim == 2:
            code, c, v, cv, cvo, cw, cs = K.chain_cells_2d(
                ptr, wall, side, self._wflat.reshape(-1, 2),
                self._wflat_offset.reshape(-1, 2, 2), self._wall_offset)
            self._cverts = _ro(cv, np.int64)
            self._cvoff = _ro(cvo, np.int64)
        else:
            code, c, p, q = K.check_closed_3d(ptr, wall, side, self._wptr, self._wflat,
                                              self._wflat_offset, self._wall_offset)
            cw, cs = wall, side
        if code == K.NO_WALLS:
            raise ValueError(f"wall_cells: cell {c} has no "
                             f"{'walls' if self._dim == 2 else 'faces'}")
        if code == K.TWO_LEAVING:
            raise ValueError(f"wall_vertices: cell {c} has two walls leaving vertex {v} (its "
                             f"boundary is not one cycle)")
        if code == K.NOT_CLOSED:
            raise ValueError(f"wall_vertices: the walls of cell {c} do not close into a cycle")
        if code == K.NOT_ONE_CYCLE:
            raise ValueError(f"wall_vertices: the walls of cell {c} do not form one cycle")
        if code == K.OPEN_SURFACE:
            raise ValueError(f"face_vertices: the faces of cell {c} do not close (edge "
                             f"{p}-{q})")
        self._cptr = _ro(ptr, np.int64)
        self._cwalls = _ro(cw, np.int64)
        self._cside = _ro(cs, np.int64)

    # -- fields --------------------------------------------------------------------------------
    @property
    def dim(self):
        """int: 2 or 3."""
        return self._dim

    @property
    def n_cells(self):
        """int: number of cells."""
        return self._n

    @property
    def n_walls(self):
        """int: number of walls (faces in 3D), inner and outer."""
        return self._wall_cells.shape[0]

    @property
    def periodic(self):
        """bool: whether the complex is periodic with periods ``box``."""
        return self._periodic

    @property
    def box(self):
        """(dim,) float64 periods (periodic) or side lengths of the filled box, or None."""
        return self._box

    @property
    def vertices(self):
        """(nv, dim) float64: vertex coordinates, ``[L]``."""
        return self._vertices

    @property
    def wall_cells(self):
        """(nw, 2) int64: the two cells of each wall (``-1``: outside)."""
        return self._wall_cells

    @property
    def wall_offset(self):
        """(nw, dim) int64: image offset of the second cell seen from the first."""
        return self._wall_offset

    @property
    def wall_vertices(self):
        """2D: (nw, 2) int64 end vertices of each wall; 3D: the faces' polygons (a list)."""
        if self._dim == 2:
            return self._wflat.reshape(-1, 2)
        return self._wv

    @property
    def wall_vertex_offset(self):
        """2D: (nw, 2, 2) int64; 3D: list of (k, 3): vertex image offsets in the first cell's
        frame."""
        if self._dim == 2:
            return self._wflat_offset.reshape(-1, 2, 2)
        return self._wvo

    @property
    def cell_walls(self):
        """list of int64 arrays: each cell's walls (2D: in the order of its vertex cycle)."""
        return self._cell_walls

    @property
    def cell_wall_side(self):
        """list of int64 arrays: for each of a cell's walls, 0 if the cell is the wall's first
        cell, 1 if it is the second."""
        return self._cell_side

    # 2D names
    @property
    def cell_vertices(self):
        """2D: list of int64 arrays, each cell's counter-clockwise vertex cycle."""
        if self._dim != 2:
            raise AttributeError("cell_vertices: defined for 2D complexes (3D: cell_faces)")
        return self._cell_vertices

    @property
    def cell_vertex_offset(self):
        """2D: list of (k, 2) int64: image offsets of each cell's vertices in its frame."""
        if self._dim != 2:
            raise AttributeError("cell_vertex_offset: defined for 2D complexes")
        return self._cell_vertex_offset

    # 3D names
    @property
    def face_vertices(self):
        """3D: list of int64 arrays, each face's polygon (see the orientation notes)."""
        if self._dim != 3:
            raise AttributeError("face_vertices: defined for 3D complexes (2D: wall_vertices)")
        return self._wv

    @property
    def face_vertex_offset(self):
        """3D: list of (k, 3) int64 vertex image offsets in the face's first cell's frame."""
        if self._dim != 3:
            raise AttributeError("face_vertex_offset: defined for 3D complexes")
        return self._wvo

    @property
    def face_cells(self):
        """3D: (nf, 2) int64, the two cells of each face (``-1``: outside)."""
        if self._dim != 3:
            raise AttributeError("face_cells: defined for 3D complexes (2D: wall_cells)")
        return self._wall_cells

    @property
    def face_offset(self):
        """3D: (nf, 3) int64, as :attr:`wall_offset`."""
        if self._dim != 3:
            raise AttributeError("face_offset: defined for 3D complexes (2D: wall_offset)")
        return self._wall_offset

    @property
    def cell_faces(self):
        """3D: list of int64 arrays, each cell's faces."""
        if self._dim != 3:
            raise AttributeError("cell_faces: defined for 3D complexes (2D: cell_walls)")
        return self._cell_walls

    @property
    def cell_face_side(self):
        """3D: as :attr:`cell_wall_side`."""
        if self._dim != 3:
            raise AttributeError("cell_face_side: defined for 3D complexes")
        return self._cell_side

    def __repr__(self):
        kind = "periodic " if self._periodic else ""
        return (f"CellComplex({kind}dim={self._dim}, n_cells={self._n}, "
                f"n_walls={self.n_walls}, n_vertices={self._vertices.shape[0]})")

    # -- coordinates ---------------------------------------------------------------------------
    def _coords(self, ids, offs):
        x = self._vertices[ids]
        if self._periodic:
            x = x + offs * self._box
        return x

    def wall_coordinates(self, w, side=0):
        """Coordinates ``(k, dim)`` of wall ``w``'s vertices in the frame of its cell on
        ``side`` (0: first cell, 1: second), oriented for that cell, ``[L]``."""
        v, o = self._wall_in_frame(int(w), int(side))
        return self._coords(v, o)

    def cell_polygon(self, c):
        """2D: coordinates ``(k, 2)`` of cell ``c``'s counter-clockwise vertex cycle in its
        frame, ``[L]``."""
        if self._dim != 2:
            raise AttributeError("cell_polygon: defined for 2D complexes")
        return self._coords(self._cell_vertices[c], self._cell_vertex_offset[c])

    # -- measures ------------------------------------------------------------------------------
    def wall_areas(self):
        """(nw,) float64: wall lengths (2D, unit thickness) or face areas (3D), ``[L]^(dim-1)``.

        3D: the norm of the polygon's vector area ``(1/2) sum_k x_k x x_{k+1}`` (exact for a
        planar polygon).
        """
        from . import _complex_kernels as K

        return K.wall_areas(self._wptr, self._wflat, self._wflat_offset, self._vertices,
                            self._box_or_zeros())

    def outer_areas(self):
        """(n,) float64: total area of each cell's outer walls, ``[L]^(dim-1)``."""
        outer = self._wall_cells[:, 1] < 0
        return np.bincount(self._wall_cells[outer, 0], weights=self.wall_areas()[outer],
                           minlength=self._n)

    def _cell_moments(self):
        """Volumes and first moments of the cells (in their frames), by the compiled loops."""
        from . import _complex_kernels as K

        box = self._box_or_zeros()
        if self._dim == 2:
            return K.cell_moments_2d(self._cptr, self._cverts, self._cvoff, self._vertices, box)
        return K.cell_moments_3d(self._cptr, self._cwalls, self._cside, self._wptr, self._wflat,
                                 self._wflat_offset, self._wall_offset, self._vertices, box)

    def cell_volumes(self):
        """(n,) float64: cell areas (2D, shoelace formula) or volumes (3D, signed tetrahedra
        of a fan of each face, exact for polyhedra with planar faces), ``[L]^dim``."""
        return self._cell_moments()[0]

    def cell_centroids(self):
        """(n, dim) float64: centroids of the cells in their frames, ``[L]`` (periodic: may
        lie outside the box)."""
        vol, mom = self._cell_moments()
        return mom / vol[:, None]

    def edges(self):
        """Unique edges of the complex (2D: the walls; 3D: the polygon sides), as an
        ``(ne, 2)`` array of vertex indices (periodic: a pair of vertices may be joined by
        several edges with different image offsets; each is counted)."""
        if self._dim == 2:
            return self.wall_vertices
        keys = set()
        out = []
        for v, o in zip(self._wv, self._wvo):
            k = v.size
            for a in range(k):
                b = (a + 1) % k
                rel = tuple((o[b] - o[a]).tolist())
                if (v[a], v[b]) <= (v[b], v[a]):
                    key = (int(v[a]), int(v[b]), rel)
                else:
                    key = (int(v[b]), int(v[a]), tuple(-r for r in rel))
                if key[0] == key[1]:
                    rel = key[2]
                    neg = tuple(-r for r in rel)
                    key = (key[0], key[1], max(rel, neg))
                if key not in keys:
                    keys.add(key)
                    out.append(key[:2])
        return np.array(out, dtype=np.int64).reshape(-1, 2)

    def euler_characteristic(self):
        """``V - E + F`` (2D, F = cells) or ``V - E + F - C`` (3D, F = faces, C = cells).

        A bounded tissue (a disc or a ball) has 1, a periodic one (torus) 0.
        """
        V = self._vertices.shape[0]
        E = self.edges().shape[0]
        if self._dim == 2:
            return V - E + self._n
        return V - E + self.n_walls - self._n

    # -- reordering ----------------------------------------------------------------------------
    def _aligned(self, edges, offset):
        """The same complex with walls ``0..m-1`` matching ``edges``/``offset`` (a network's
        walls, same orientation) and the outer walls after them."""
        edges = np.asarray(edges, dtype=np.int64)
        offset = np.asarray(offset, dtype=np.int64)
        index = {}
        for w, ((i, j), o) in enumerate(zip(self._wall_cells.tolist(),
                                            self._wall_offset.tolist())):
            if j < 0:
                continue
            index[(i, j) + tuple(o)] = (w, False)
            index[(j, i) + tuple(-x for x in o)] = (w, True)
        order, flip = [], []
        for b, ((i, j), o) in enumerate(zip(edges.tolist(), offset.tolist())):
            hit = index.pop((i, j) + tuple(o), None)
            if hit is None:
                raise ValueError(f"geometry: no wall between cells {i} and {j} with offset {o} "
                                 f"(network wall {b})")
            index.pop((j, i) + tuple(-x for x in o), None)
            order.append(hit[0])
            flip.append(hit[1])
        inner = self._wall_cells[:, 1] >= 0
        if len(order) != int(inner.sum()):
            raise ValueError(f"geometry: {int(inner.sum())} inner walls for {len(order)} "
                             f"network walls")
        outer = np.flatnonzero(~inner)
        outer = outer[np.argsort(self._wall_cells[outer, 0], kind="stable")]
        wv, wvo, wc, wo = [], [], [], []
        for w, f in zip(order, flip):
            if not f:
                wv.append(self._wv[w])
                wvo.append(self._wvo[w])
                wc.append(self._wall_cells[w])
                wo.append(self._wall_offset[w])
            else:
                v, o = self._wall_in_frame(w, 1)
                wv.append(v)
                wvo.append(o)
                wc.append(self._wall_cells[w][::-1])
                wo.append(-self._wall_offset[w])
        for w in outer:
            wv.append(self._wv[w])
            wvo.append(self._wvo[w])
            wc.append(self._wall_cells[w])
            wo.append(self._wall_offset[w])
        return CellComplex(self._vertices, wv, np.array(wc).reshape(-1, 2), self._n,
                           periodic=self._periodic, box=self._box,
                           wall_offset=np.array(wo).reshape(-1, self._dim),
                           wall_vertex_offset=wvo)

    def __reduce__(self):
        return (_rebuild_flat, (self._vertices, self._wptr, self._wflat, self._wflat_offset,
                                self._wall_cells, self._n, self._periodic, self._box,
                                self._wall_offset))


def _rebuild(vertices, wv, wall_cells, n, periodic, box, wall_offset, wvo):
    # kept for complexes pickled before the flat layout
    return CellComplex(vertices, wv, wall_cells, n, periodic=periodic, box=box,
                       wall_offset=wall_offset, wall_vertex_offset=wvo)


def _rebuild_flat(vertices, ptr, flat, flat_offset, wall_cells, n, periodic, box, wall_offset):
    return CellComplex._from_flat(vertices, ptr, flat, flat_offset, wall_cells, n,
                                  periodic=periodic, box=box, wall_offset=wall_offset)


def _vector_area(x):
    """Vector area ``(1/2) sum_k (x_k - x_0) x (x_{k+1} - x_0)`` of a polygon ``x`` (k, 3)."""
    y = x[1:] - x[0]
    return 0.5 * np.cross(y[:-1], y[1:]).sum(axis=0)


# ----------------------------------------------------------------------------------------------
# assembling a complex from each cell's faces
# ----------------------------------------------------------------------------------------------

def _wrap(x, box):
    w = x - np.floor(x / box) * box
    w[(w >= box) | (w < 0)] = 0.0
    return w


def _order_polygon(x, normal):
    """Indices ordering the vertices of the convex planar polygon ``x`` (k, 3)
    counter-clockwise around ``normal``."""
    m = x.mean(axis=0)
    n = normal / np.linalg.norm(normal)
    y = x - m
    e1 = y[np.argmax(np.linalg.norm(y, axis=1))]
    e1 = e1 - n * (e1 @ n)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    return np.argsort(np.arctan2(y @ e2, y @ e1), kind="stable")


def assemble(n_cells, cell_of_face, face_coords, reference, *, periodic, box, tol,
             normals=None):
    """Build a :class:`CellComplex` from each cell's faces given by coordinates.

    Parameters
    ----------
    n_cells : int
    cell_of_face : sequence of int
        For each face occurrence, the cell it bounds. Every inner face occurs twice (once per
        cell), an outer face once.
    face_coords : sequence of arrays (k, dim)
        The occurrence's vertex coordinates in its cell's frame, ``[L]``. 2D: the two end
        points in any order; 3D: a convex planar polygon, in any order.
    reference : array_like, shape (n, dim)
        A point inside each (convex) cell, in its frame: orients the faces.
    periodic, box
        As for :class:`CellComplex`.
    tol : float
        Vertices closer than ``tol`` are one vertex (degenerate Voronoi vertices); faces left
        with fewer than 2 (2D) or 3 (3D) vertices are dropped.
    normals : sequence of arrays (dim,), optional
        Outward normal direction of each occurrence (3D ordering); default from the
        polygon's best-fit plane, oriented away from ``reference``.

    Returns
    -------
    CellComplex
        Inner walls sorted by ``(i, j, offset)`` in canonical orientation (``i <= j``, for
        ``i == j`` the first non-zero offset positive), then the outer walls by cell.
    """
    import scipy.spatial

    cell_of_face = np.asarray(cell_of_face, dtype=np.int64)
    reference = np.asarray(reference, dtype=np.float64)
    dim = reference.shape[1]
    box = None if box is None else np.asarray(box, dtype=np.float64)
    nocc = len(face_coords)
    sizes = np.array([len(x) for x in face_coords], dtype=np.int64)
    X = np.concatenate(face_coords).reshape(-1, dim) if nocc else np.zeros((0, dim))
    ptr = np.concatenate([[0], np.cumsum(sizes)])

    # -- merge vertices
    if periodic:
        W = _wrap(X, box)
        tree = scipy.spatial.cKDTree(W, boxsize=box)
    else:
        W = X
        tree = scipy.spatial.cKDTree(W)
    pairs = tree.query_pairs(tol, output_type="ndarray")
    N = X.shape[0]
    g = scipy.sparse.coo_matrix((np.ones(pairs.shape[0]), (pairs[:, 0], pairs[:, 1])),
                                shape=(N, N))
    _, label = scipy.sparse.csgraph.connected_components(g, directed=False)
    uniq, first, vid = np.unique(label, return_index=True, return_inverse=True)
    vid = vid.ravel()
    rep = W[first]
    shift = (np.rint((X - rep[vid]) / box).astype(np.int64) if periodic
             else np.zeros((N, dim), dtype=np.int64))
    Y = rep[vid] + (shift * box if periodic else 0.0)

    # -- orient each occurrence, drop degenerate ones
    occ_v, occ_o, occ_c, occ_cell = [], [], [], []
    for f in range(nocc):
        sl = slice(ptr[f], ptr[f + 1])
        v, o, y = vid[sl], shift[sl], Y[sl]
        c = cell_of_face[f]
        p = reference[c]
        if dim == 2:
            if v[0] == v[1] and np.array_equal(o[0], o[1]):
                continue
            d0, d1 = y[0] - p, y[1] - p
            if d0[0] * d1[1] - d0[1] * d1[0] < 0:
                v, o, y = v[::-1], o[::-1], y[::-1]
        else:
            nrm = None if normals is None else np.asarray(normals[f], dtype=np.float64)
            if nrm is None:
                m = y.mean(axis=0)
                nrm = np.linalg.svd(y - m)[2][-1]
                if nrm @ (m - p) < 0:
                    nrm = -nrm
            idx = _order_polygon(y, nrm)
            v, o, y = v[idx], o[idx], y[idx]
            keep = np.ones(v.size, dtype=bool)
            nxt = np.roll(np.arange(v.size), -1)
            same = (v == v[nxt]) & (o == o[nxt]).all(axis=1)
            keep &= ~same
            v, o, y = v[keep], o[keep], y[keep]
            if v.size < 3:
                continue
        occ_v.append(v)
        occ_o.append(o)
        occ_c.append(y.mean(axis=0))
        occ_cell.append(c)
    occ_cell = np.array(occ_cell, dtype=np.int64)
    cen = np.array(occ_c).reshape(-1, dim)

    # -- match the two occurrences of each inner face by their centroid
    cw = _wrap(cen, box) if periodic else cen
    ftree = scipy.spatial.cKDTree(cw, boxsize=box if periodic else None)
    fp = ftree.query_pairs(tol, output_type="ndarray")
    count = np.bincount(fp.ravel(), minlength=len(occ_v))
    if np.any(count > 1):
        raise RuntimeError("geometry: a face matched more than one other face")
    if periodic and np.any(count == 0):
        raise RuntimeError("geometry: a face of a periodic complex has no other side")

    rows = []  # (i, j, offset tuple, occurrence kept, other occurrence)
    for a, b in fp.tolist():
        i, j = int(occ_cell[a]), int(occ_cell[b])
        off = (np.rint((cen[a] - cen[b]) / box).astype(np.int64) if periodic
               else np.zeros(dim, dtype=np.int64))
        # canonical: i < j, or i == j with the first non-zero offset positive
        nz = off[off != 0]
        if i > j or (i == j and nz.size and nz[0] < 0):
            a, b, i, j, off = b, a, j, i, -off
        rows.append((i, j, tuple(off.tolist()), a))
    rows.sort(key=lambda r: (r[0], r[1]) + r[2])
    outer = np.flatnonzero(count == 0)
    outer = outer[np.argsort(occ_cell[outer], kind="stable")]
    wv = [occ_v[r[3]] for r in rows] + [occ_v[a] for a in outer]
    wvo = [occ_o[r[3]] for r in rows] + [occ_o[a] for a in outer]
    wc = [(r[0], r[1]) for r in rows] + [(int(occ_cell[a]), -1) for a in outer]
    wo = [r[2] for r in rows] + [(0,) * dim for _ in outer]
    # drop vertices no face uses (merged duplicates are already one)
    used = np.zeros(rep.shape[0], dtype=bool)
    for v in wv:
        used[v] = True
    new = np.cumsum(used) - 1
    wv = [new[v] for v in wv]
    return CellComplex(rep[used], wv, np.array(wc, dtype=np.int64).reshape(-1, 2), n_cells,
                       periodic=periodic, box=box,
                       wall_offset=np.array(wo, dtype=np.int64).reshape(-1, dim),
                       wall_vertex_offset=wvo)


# ----------------------------------------------------------------------------------------------
# lattices
# ----------------------------------------------------------------------------------------------

def _polygon_faces(corners):
    """The sides ``(corners[k], corners[k+1])`` of a polygon (2D faces)."""
    return [corners[[k, (k + 1) % len(corners)]] for k in range(len(corners))]


def grid_complex(sizes, spacing, periodic):
    """Complex of a square (2D) or cubic (3D) grid of cells of side ``spacing`` filling
    ``[0, sizes * spacing]``; cell ``k`` is the grid cell of the x-fastest index ``k``."""
    dim = len(sizes)
    s = float(spacing)
    n = int(np.prod(sizes))
    grids = np.meshgrid(*[(np.arange(m) + 0.5) * s for m in sizes[::-1]], indexing="ij")
    centre = np.stack([g.ravel() for g in grids[::-1]], axis=1)
    h = 0.5 * s
    if dim == 2:
        corners = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
        local = _polygon_faces(corners)
    else:
        local = []
        for d in range(3):
            a, b = [k for k in range(3) if k != d]
            for sign in (-1.0, 1.0):
                q = np.zeros((4, 3))
                q[:, d] = sign * h
                q[:, a] = [-h, h, h, -h]
                q[:, b] = [-h, -h, h, h]
                local.append(q)
    cells, coords = [], []
    for c in range(n):
        for q in local:
            cells.append(c)
            coords.append(centre[c] + q)
    box = np.asarray(sizes, dtype=np.float64) * s
    return assemble(n, cells, coords, centre, periodic=periodic, box=box, tol=1e-9 * s)


def hex_complex(position, spacing, periodic, box):
    """Complex of pointy-top regular hexagons of centre distance ``spacing`` centred at
    ``position``."""
    n = position.shape[0]
    side = spacing / np.sqrt(3.0)
    ang = np.deg2rad(30.0 + 60.0 * np.arange(6))
    corners = side * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    local = _polygon_faces(corners)
    cells, coords = [], []
    for c in range(n):
        for q in local:
            cells.append(c)
            coords.append(position[c] + q)
    return assemble(n, cells, coords, position, periodic=periodic,
                    box=box if periodic else None, tol=1e-9 * spacing)
