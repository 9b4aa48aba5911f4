"""Cell networks: the geometry and topology of a tissue of cells exchanging water.

A :class:`CellNetwork` is an undirected graph whose nodes are cells and whose edges are the
walls between neighbouring cells. It carries only geometry; the physics (:doc:`/theory/network`) lives in
:mod:`cellnet.tissue`, which turns a wall's area ``A_ij`` and a permeability ``kappa_ij`` into
the wall conductance ``c_ij = kappa_ij A_ij``.

Conventions
-----------
Units
    Any consistent length unit ``[L]`` (the reference set uses micrometres). Volumes are in
    ``[L]^dim``, wall areas in ``[L]^(dim-1)``, distances and positions in ``[L]``.
Dimension and the unit-thickness convention
    * 1D (``dim == 1``, :func:`chain`): cells are segments of unit cross-section, so a cell's
      volume is its length and every wall has area 1 (dimensionless, ``[L]^0``).
    * 2D (``dim == 2``): cells are prisms of unit thickness, so a cell's volume is its area
      ``[L]^2`` and a wall's area is its length ``[L]``.
    * 3D (``dim == 3``): volumes ``[L]^3`` and wall areas ``[L]^2``.
Arrays (all read-only, float64 or int64)
    ``volume`` (n,), ``position`` (n, dim) cell centres (Voronoi: the generator points),
    ``edges`` (m, 2) the two cells of each wall, each wall listed once, ``wall_area`` (m,),
    ``distance`` (m,) centre-to-centre distance across the wall, ``outer_area`` (n,) area of a
    cell's walls on the tissue boundary (zero for inner cells and everywhere in a periodic
    network), ``offset`` (m, dim) periodic image offsets.
Periodic networks
    A periodic network tiles space by the rows of ``lattice_vectors`` (dim, dim). Wall ``b``
    joins cell ``i = edges[b, 0]`` to the image of cell ``j = edges[b, 1]`` that sits at
    ``position[j] + offset[b] @ lattice_vectors``; ``bond_vectors()`` returns that vector minus
    ``position[i]``. The same wall seen from ``j`` has the opposite offset. Two cells may share
    several walls with different offsets (e.g. a periodic chain of two cells), and a cell may
    share a wall with one of its own images (``i == j`` with a non-zero offset, e.g. a periodic
    lattice one cell wide). A wall is a duplicate of another when it joins the same two cells
    with the same offset (up to the reversal ``(i, j, o) == (j, i, -o)``).
Orientation
    The builders of this module list every wall with ``edges[b, 0] <= edges[b, 1]`` (and, for a
    wall to a cell's own image, with the first non-zero offset component positive). The
    constructor does not require it; :meth:`CellNetwork.to_networkx` /
    :func:`from_networkx` reproduce the arrays exactly for networks in that orientation.

Validation
----------
Every constructor and builder checks its input before doing any work and raises
:class:`ValueError` whose message starts with the name of the offending parameter, e.g.
``"volume: must be finite and > 0 (got nan at cell 3)"``, ``"network: has no cells"`` or
``"network: is disconnected (3 components)"``.
"""

from __future__ import annotations

import functools
import itertools
import numbers
import operator

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph

# networkx and scipy.spatial are imported where they are used (to_networkx/from_networkx,
# voronoi_tissue): together they are a third of the start-up of a chain run

__all__ = [
    "CellNetwork",
    "chain",
    "square_lattice",
    "hex_lattice",
    "cubic_lattice",
    "voronoi_tissue",
    "from_networkx",
]


# ----------------------------------------------------------------------------------------------
# validation helpers
# ----------------------------------------------------------------------------------------------

def _check_size(name, value, minimum=1):
    """Return ``value`` as a Python int >= ``minimum`` or raise ``ValueError`` naming it."""
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name}: must be an integer >= {minimum} (got {value!r})")
    try:
        ivalue = operator.index(value)
    except TypeError:
        raise ValueError(f"{name}: must be an integer >= {minimum} (got {value!r})") from None
    if ivalue < minimum:
        raise ValueError(f"{name}: must be an integer >= {minimum} (got {ivalue})")
    return ivalue


def _check_positive_scalar(name, value):
    """Return ``value`` as a finite float > 0 or raise ``ValueError`` naming it."""
    if isinstance(value, (bool, np.bool_, str, bytes)):  # "1" is not converted (one rule)
        raise ValueError(f"{name}: must be a finite number > 0 (got {value!r})")
    try:
        fvalue = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a finite number > 0 (got {value!r})") from None
    if np.ndim(value) != 0:
        raise ValueError(f"{name}: must be a scalar (got shape {np.shape(value)})")
    if not (np.isfinite(fvalue) and fvalue > 0):
        raise ValueError(f"{name}: must be a finite number > 0 (got {fvalue!r})")
    return fvalue


def _float_array(name, value, shape_desc, expected_shape):
    """Copy ``value`` into a float64 array of ``expected_shape`` (None entries are free)."""
    from cellnet.numerics.validation import numeric_array  # booleans and strings refused, as everywhere

    try:
        arr = np.array(numeric_array(name, value), dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be an array of numbers") from None
    if arr.ndim != len(expected_shape) or any(
        e is not None and s != e for s, e in zip(arr.shape, expected_shape)
    ):
        raise ValueError(f"{name}: expected shape {shape_desc}, got {arr.shape}")
    return arr


def _int_array(name, value, shape_desc, expected_shape):
    """Copy ``value`` into an int64 array of ``expected_shape``; integral floats are accepted."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be an array of integers") from None
    if arr.size == 0:
        # an empty list stands for no rows
        if arr.ndim < len(expected_shape):
            arr = np.zeros((0,) + tuple(0 if e is None else e for e in expected_shape[1:]),
                           dtype=np.int64)
        elif arr.dtype.kind not in "iuf":
            arr = arr.astype(np.int64)
    if arr.dtype.kind == "b" or arr.dtype.kind not in "iuf":
        raise ValueError(f"{name}: must be integers (got dtype {arr.dtype})")
    if arr.dtype.kind == "f":
        bad = ~(np.isfinite(arr) & (arr == np.round(arr)))
        if np.any(bad):
            first = np.argwhere(bad)[0]
            raise ValueError(f"{name}: must be integers (got {float(arr[tuple(first)])!r} at "
                             f"index {tuple(int(k) for k in first)})")
    arr = np.array(arr, dtype=np.int64)
    if arr.ndim != len(expected_shape) or any(
        e is not None and s != e for s, e in zip(arr.shape, expected_shape)
    ):
        raise ValueError(f"{name}: expected shape {shape_desc}, got {arr.shape}")
    return arr


def _check_values(name, arr, what, positive=True):
    """Raise unless every entry of the 1D array ``arr`` is finite and > 0 (or >= 0)."""
    ok = np.isfinite(arr) & ((arr > 0) if positive else (arr >= 0))
    if not ok.all():
        k = int(np.argmin(ok))
        cond = "> 0" if positive else ">= 0"
        raise ValueError(f"{name}: must be finite and {cond} "
                         f"(got {float(arr[k])!r} at {what} {k})")


def _canonical(edges, offset):
    """Orient walls so that ``i <= j`` and, for ``i == j``, the first non-zero offset is > 0.

    Returns new ``(edges, offset)`` arrays (int64) describing the same walls.
    """
    i, j = edges[:, 0], edges[:, 1]
    flip = i > j
    same = i == j
    if np.any(same) and offset.shape[1]:
        nz = offset[same] != 0
        first = np.argmax(nz, axis=1)
        sign = offset[same][np.arange(nz.shape[0]), first]
        sub = np.zeros(same.sum(), dtype=bool)
        sub[sign < 0] = True
        flip = flip.copy()
        flip[np.flatnonzero(same)[sub]] = True
    if not np.any(flip):
        return edges, offset
    edges = edges.copy()
    offset = offset.copy()
    edges[flip] = edges[flip][:, ::-1]
    offset[flip] = -offset[flip]
    return edges, offset


def _wall_keys(n, edges, offset, use_offset):
    """One int64 key per wall (equal keys <=> same wall); returns None when keys would overflow."""
    i = edges[:, 0].astype(np.int64)
    j = edges[:, 1].astype(np.int64)
    key = i * n + j
    if not use_offset or offset.shape[0] == 0:
        return key if n <= 3_000_000_000 else None
    lo = offset.min(axis=0)
    span = offset.max(axis=0) - lo + 1
    total = float(n) * float(n) * float(np.prod(span.astype(np.float64)))
    if total >= 2.0 ** 62:
        return None
    for d in range(offset.shape[1]):
        key = key * int(span[d]) + (offset[:, d] - lo[d])
    return key


def _find_duplicate(n, edges, offset, use_offset):
    """Return a pair of wall indices describing the same wall, or None."""
    m = edges.shape[0]
    if m < 2:
        return None
    key = _wall_keys(n, edges, offset, use_offset)
    if key is not None:
        s = np.sort(key)
        if not np.any(s[1:] == s[:-1]):
            return None
        order = np.argsort(key, kind="stable")
        sk = key[order]
        k = int(np.flatnonzero(sk[1:] == sk[:-1])[0])
        return int(order[k]), int(order[k + 1])
    rows = np.concatenate([edges, offset], axis=1) if use_offset else edges
    _, inverse, counts = np.unique(rows, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    dup = np.flatnonzero(counts > 1)
    if dup.size == 0:
        return None
    walls = np.flatnonzero(inverse == dup[0])
    return int(walls[0]), int(walls[1])


def _check_outlines(outlines, n, dim):
    """``outlines`` as a tuple of read-only ``(k, 2)`` float arrays, one per cell, or None."""
    if outlines is None:
        return None
    if dim != 2:
        raise ValueError(f"outlines: only 2D networks carry outlines (got dim {dim})")
    outlines = tuple(np.array(q, dtype=np.float64) for q in outlines)
    if len(outlines) != n:
        raise ValueError(f"outlines: expected one polygon per cell ({n}), got {len(outlines)}")
    for c, q in enumerate(outlines):
        if q.ndim != 2 or q.shape[1] != 2 or q.shape[0] < 3 or not np.isfinite(q).all():
            raise ValueError(f"outlines: cell {c} needs a finite (k, 2) polygon with k >= 3 "
                             f"(got shape {q.shape})")
        q.setflags(write=False)
    return outlines


def _check_geometry(geometry, n, dim, periodic, edges, offset):
    """Raise unless ``geometry`` is None or a cell complex whose cells and first walls are the
    network's."""
    if geometry is None:
        return
    from .geometry import CellComplex

    if not isinstance(geometry, CellComplex):
        raise ValueError(f"geometry: must be a cellnet.CellComplex or None "
                         f"(got {type(geometry).__name__})")
    if geometry.n_cells != n or geometry.dim != dim or geometry.periodic != periodic:
        raise ValueError(f"geometry: {geometry!r} does not match the network (n_cells {n}, "
                         f"dim {dim}, periodic {periodic})")
    m = edges.shape[0]
    wc, wo = geometry.wall_cells, geometry.wall_offset
    if (np.count_nonzero(wc[:, 1] >= 0) != m or not np.array_equal(wc[:m], edges)
            or not np.array_equal(wo[:m], offset)):
        raise ValueError("geometry: its inner walls are not the network's edges (same order, "
                         "orientation and offsets)")


# ----------------------------------------------------------------------------------------------
# the network
# ----------------------------------------------------------------------------------------------

class CellNetwork:
    """An immutable network of cells joined by walls.

    Parameters
    ----------
    volume : array_like, shape (n,)
        Cell volumes, ``[L]^dim`` (1D: length times unit cross-section; 2D: area times unit
        thickness; 3D: volume). Finite and > 0.
    position : array_like, shape (n, dim)
        Cell centres, ``[L]`` (Voronoi tissues: the generator points). Finite.
    edges : array_like of int, shape (m, 2)
        The two cells of each wall, each wall listed once. Indices in ``0..n-1``. A wall may
        join a cell to one of its own periodic images (``i == j``) only in a periodic network
        and only with a non-zero ``offset``; otherwise self-loops are rejected.
    wall_area : array_like, shape (m,)
        Area of each wall, ``[L]^(dim-1)`` (2D: wall length times unit thickness; 1D: 1).
        Finite and > 0.
    distance : array_like, shape (m,)
        Centre-to-centre distance across each wall, ``[L]`` (periodic: to the image given by
        ``offset``). Finite and > 0. It is not required to equal ``|bond_vectors()|``.
    outer_area : array_like, shape (n,), optional
        Area of each cell's walls on the tissue boundary, ``[L]^(dim-1)``; finite and >= 0.
        Default zeros.
    periodic : bool, optional
        Whether the network is periodic (then ``lattice_vectors`` is required).
    lattice_vectors : array_like, shape (dim, dim), optional
        Rows are the period vectors, ``[L]``; must be non-singular. Only with ``periodic``.
    offset : array_like of int, shape (m, dim), optional
        Integer image offsets: the neighbour ``edges[b, 1]`` of ``edges[b, 0]`` sits at
        ``position[j] + offset[b] @ lattice_vectors``. Default zeros; must be zero when not
        periodic.
    geometry : cellnet.CellComplex, optional
        The cell complex the network describes (its first ``m`` walls are ``edges`` with
        ``offset``, in order); available as :attr:`geometry`. Default None.
    outlines : sequence of array_like, optional
        2D only: one counter-clockwise polygon ``(k, 2)`` per cell, ``[L]``, used to draw a
        tissue that has no cell complex (a label image's cell outlines); available as
        :attr:`outlines`. Drawing only: no measure of the network is computed from it.
        Default None.

    Raises
    ------
    ValueError
        With a message starting with the offending parameter name (``volume``, ``position``,
        ``edges``, ``wall_area``, ``distance``, ``outer_area``, ``lattice_vectors``,
        ``offset``) or with ``network`` for an empty or disconnected network.

    Notes
    -----
    All arrays are stored as read-only copies (float64, or int64 for ``edges`` and
    ``offset``). Validation is O(m log m) (duplicate walls) and O(n + m) (connectivity).
    """

    def __init__(self, volume, position, edges, wall_area, distance, outer_area=None,
                 periodic=False, lattice_vectors=None, offset=None, *, geometry=None,
                 outlines=None):
        # -- cells
        volume = _float_array("volume", volume, "(n,)", (None,))
        n = volume.shape[0]
        if n == 0:
            raise ValueError("network: has no cells")
        _check_values("volume", volume, "cell")

        position = _float_array("position", position, f"({n}, dim)", (n, None))
        if position.shape[1] < 1:
            raise ValueError(f"position: expected shape ({n}, dim) with dim >= 1, "
                             f"got {position.shape}")
        dim = position.shape[1]
        bad = ~np.isfinite(position).all(axis=1)
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(f"position: must be finite (got {position[k].tolist()} at cell {k})")

        # -- walls
        edges = _int_array("edges", edges, "(m, 2)", (None, 2))
        m = edges.shape[0]
        wall_area = _float_array("wall_area", wall_area, f"({m},)", (m,))
        _check_values("wall_area", wall_area, "wall")
        distance = _float_array("distance", distance, f"({m},)", (m,))
        _check_values("distance", distance, "wall")

        if outer_area is None:
            outer_area = np.zeros(n)
        else:
            outer_area = _float_array("outer_area", outer_area, f"({n},)", (n,))
            _check_values("outer_area", outer_area, "cell", positive=False)

        # -- periodicity
        periodic = bool(periodic)
        if periodic:
            if lattice_vectors is None:
                raise ValueError("lattice_vectors: required when periodic is True")
            lattice_vectors = _float_array("lattice_vectors", lattice_vectors,
                                           f"({dim}, {dim})", (dim, dim))
            if not np.isfinite(lattice_vectors).all():
                raise ValueError("lattice_vectors: must be finite")
            det = np.linalg.det(lattice_vectors)
            scale = np.prod(np.linalg.norm(lattice_vectors, axis=1))
            if not (abs(det) > 1e-12 * scale):
                raise ValueError(f"lattice_vectors: must be non-singular "
                                 f"(determinant {float(det)!r})")
        elif lattice_vectors is not None:
            raise ValueError("lattice_vectors: must be None when periodic is False")

        if offset is None:
            offset = np.zeros((m, dim), dtype=np.int64)
        else:
            offset = _int_array("offset", offset, f"({m}, {dim})", (m, dim))
            if not periodic and np.any(offset):
                b = int(np.argmax(np.any(offset != 0, axis=1)))
                raise ValueError(f"offset: must be zero when periodic is False "
                                 f"(got {offset[b].tolist()} at wall {b})")

        # -- topology
        if m:
            lo, hi = int(edges.min()), int(edges.max())
            if lo < 0 or hi >= n:
                bad = (edges < 0) | (edges >= n)
                b = int(np.argmax(bad.any(axis=1)))
                raise ValueError(f"edges: cell index out of range 0..{n - 1} "
                                 f"(got {edges[b].tolist()} at wall {b})")
            loop = edges[:, 0] == edges[:, 1]
            if periodic:
                loop &= ~np.any(offset != 0, axis=1)
            if loop.any():
                b = int(np.argmax(loop))
                extra = " with zero offset" if periodic else ""
                raise ValueError(f"edges: self-loop at wall {b} (cell {int(edges[b, 0])} to "
                                 f"itself{extra})")
            ce, co = _canonical(edges, offset)
            dup = _find_duplicate(n, ce, co, periodic)
            if dup is not None:
                b0, b1 = dup
                what = f"cells {int(ce[b0, 0])} and {int(ce[b0, 1])}"
                if periodic:
                    what += f" with offset {co[b0].tolist()}"
                raise ValueError(f"edges: duplicate wall between {what} (walls {b0} and {b1})")
        if n > 1:
            adj = scipy.sparse.csr_matrix(
                (np.ones(m, dtype=np.int8), (edges[:, 0], edges[:, 1])), shape=(n, n))
            ncomp, _ = scipy.sparse.csgraph.connected_components(adj, directed=False)
            if ncomp > 1:
                raise ValueError(f"network: is disconnected ({ncomp} components)")

        _check_geometry(geometry, n, dim, periodic, edges, offset)
        outlines = _check_outlines(outlines, n, dim)
        self._store(volume, position, edges, wall_area, distance, outer_area, periodic,
                    lattice_vectors, offset, geometry, outlines)

    def _store(self, volume, position, edges, wall_area, distance, outer_area, periodic,
               lattice_vectors, offset, geometry=None, outlines=None):
        for arr in (volume, position, edges, wall_area, distance, outer_area, offset):
            arr.setflags(write=False)
        if lattice_vectors is not None:
            lattice_vectors.setflags(write=False)
        self._volume = volume
        self._position = position
        self._edges = edges
        self._wall_area = wall_area
        self._distance = distance
        self._outer_area = outer_area
        self._periodic = periodic
        self._lattice_vectors = lattice_vectors
        self._offset = offset
        self._geometry = geometry
        self._outlines = outlines

    @classmethod
    def _trusted(cls, volume, position, edges, wall_area, distance, outer_area, periodic,
                 lattice_vectors, offset, geometry=None, outlines=None):
        """Wrap arrays that are valid by construction (the lattice builders), skipping the
        O(m log m) checks; the arrays must be fresh (they are made read-only, not copied)."""
        self = object.__new__(cls)
        f8, i8 = np.float64, np.int64
        self._store(np.ascontiguousarray(volume, f8), np.ascontiguousarray(position, f8),
                    np.ascontiguousarray(edges, i8), np.ascontiguousarray(wall_area, f8),
                    np.ascontiguousarray(distance, f8), np.ascontiguousarray(outer_area, f8),
                    bool(periodic),
                    None if lattice_vectors is None else np.array(lattice_vectors, f8),
                    np.ascontiguousarray(offset, i8), geometry, outlines)
        return self

    def __reduce__(self):
        # pickling keeps the arrays read-only (they are restored through _store)
        return (CellNetwork._trusted, (np.array(self._volume), np.array(self._position),
                                       np.array(self._edges), np.array(self._wall_area),
                                       np.array(self._distance), np.array(self._outer_area),
                                       self._periodic, self._lattice_vectors,
                                       np.array(self._offset), self._geometry,
                                       self._outlines))

    # -- stored arrays -------------------------------------------------------------------------
    @property
    def volume(self):
        """(n,) float64: cell volumes, ``[L]^dim``."""
        return self._volume

    @property
    def position(self):
        """(n, dim) float64: cell centres, ``[L]``."""
        return self._position

    @property
    def edges(self):
        """(m, 2) int64: the two cells of each wall, each wall once."""
        return self._edges

    @property
    def wall_area(self):
        """(m,) float64: wall areas, ``[L]^(dim-1)`` (2D: length; 1D: 1)."""
        return self._wall_area

    @property
    def distance(self):
        """(m,) float64: centre-to-centre distance across each wall, ``[L]``."""
        return self._distance

    @property
    def outer_area(self):
        """(n,) float64: area of each cell's walls on the tissue boundary, ``[L]^(dim-1)``."""
        return self._outer_area

    @property
    def periodic(self):
        """bool: whether the network is periodic."""
        return self._periodic

    @property
    def lattice_vectors(self):
        """(dim, dim) float64 period vectors as rows, ``[L]``; None when not periodic."""
        return self._lattice_vectors

    @property
    def offset(self):
        """(m, dim) int64: periodic image offset of ``edges[:, 1]`` seen from ``edges[:, 0]``."""
        return self._offset

    @property
    def outlines(self):
        """Cell outlines for drawing (2D: a tuple of counter-clockwise ``(k, 2)`` polygons,
        ``[L]``), or None. Label-image networks carry them (their cells have no polygonal
        complex); networks with a :attr:`geometry` are drawn from that instead."""
        return self._outlines

    @property
    def geometry(self):
        """:class:`cellnet.CellComplex` the network was built from, or None (graph only).

        Its walls ``0..m-1`` are this network's walls in the same order and orientation; its
        outer walls follow. Networks made by :func:`from_networkx` or the constructor carry
        none unless ``geometry`` is passed.
        """
        g = self._geometry
        if g is not None and not hasattr(g, "dim"):
            # a lattice builds its complex on first use (a million-cell lattice needs none)
            g = g()._aligned(self._edges, self._offset)
            self._geometry = g
        return g

    @property
    def n_cells(self):
        """int: number of cells ``n``."""
        return self._volume.shape[0]

    @property
    def n_walls(self):
        """int: number of walls ``m`` (inner walls; outer walls are in ``outer_area``)."""
        return self._edges.shape[0]

    @property
    def dim(self):
        """int: spatial dimension (1, 2 or 3)."""
        return self._position.shape[1]

    def __repr__(self):
        kind = "periodic " if self._periodic else ""
        return (f"CellNetwork({kind}dim={self.dim}, n_cells={self.n_cells}, "
                f"n_walls={self.n_walls})")

    # -- derived quantities --------------------------------------------------------------------
    def bond_vectors(self):
        """Vectors from each wall's first cell to (the image of) its second cell.

        Returns
        -------
        ndarray, shape (m, dim)
            ``position[j] + offset @ lattice_vectors - position[i]``, ``[L]``.
        """
        i, j = self._edges[:, 0], self._edges[:, 1]
        d = self._position[j] - self._position[i]
        if self._periodic:
            d += self._offset @ self._lattice_vectors
        return d

    def incidence(self):
        """Signed wall-cell incidence matrix ``B`` (m, n): ``B[b, i] = -1``, ``B[b, j] = +1``.

        ``(B @ x)[b] = x[j] - x[i]`` is the difference of a cell field across wall ``b`` and
        ``laplacian(c) == -B.T @ diag(c) @ B``. A wall to a cell's own image gives a zero row.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (m, n)
        """
        m, n = self.n_walls, self.n_cells
        rows = np.repeat(np.arange(m), 2)
        cols = self._edges.ravel()
        data = np.tile(np.array([-1.0, 1.0]), m)
        B = scipy.sparse.csr_matrix((data, (rows, cols)), shape=(m, n))
        B.eliminate_zeros()
        return B

    def laplacian(self, conductance):
        """Weighted graph Laplacian of the network.

        Parameters
        ----------
        conductance : float or array_like, shape (m,)
            Wall conductances ``c_ij`` (e.g. ``kappa_ij * wall_area``), finite and >= 0, in
            the unit of the flux per unit potential difference. A scalar applies to every wall.

        Returns
        -------
        scipy.sparse.csr_matrix, shape (n, n)
            ``L`` with ``L[i, j] = sum of c over walls between i and j`` (i != j) and
            ``L[i, i] = -sum_j L[i, j]``: symmetric, negative semidefinite, rows sum to 0, so
            that ``(L @ psi)[i] = sum_j c_ij (psi_j - psi_i)``. Walls between a cell and its
            own image cancel out.
        """
        m, n = self.n_walls, self.n_cells
        c = np.asarray(conductance, dtype=np.float64)
        if c.ndim == 0:
            c = np.full(m, float(c))
        elif c.shape != (m,):
            raise ValueError(f"conductance: expected shape ({m},) or a scalar, got {c.shape}")
        _check_values("conductance", c, "wall", positive=False)
        i, j = self._edges[:, 0], self._edges[:, 1]
        rows = np.concatenate([i, j, i, j])
        cols = np.concatenate([j, i, i, j])
        data = np.concatenate([c, c, -c, -c])
        L = scipy.sparse.csr_matrix((data, (rows, cols)), shape=(n, n))
        L.sum_duplicates()
        L.eliminate_zeros()
        return L

    # -- conversion ----------------------------------------------------------------------------
    def to_networkx(self):
        """Return the network as a networkx graph (see :func:`from_networkx` for the names).

        Nodes are ``0..n-1`` with attributes ``volume`` (float), ``position`` (tuple of
        ``dim`` floats) and ``outer_area`` (float). Edges carry ``wall_area``, ``distance``,
        ``offset`` (tuple of ``dim`` ints, for the edge read from the smaller node to the
        larger) and ``wall`` (the wall's index in :attr:`edges`, used by :func:`from_networkx`
        to restore the order). Graph attributes: ``periodic``, ``dim`` and ``lattice_vectors``
        (tuple of row tuples, or None).

        Returns
        -------
        networkx.Graph
            A :class:`networkx.MultiGraph` (a subclass of Graph) when two cells share more
            than one wall (small periodic networks), otherwise a plain :class:`networkx.Graph`.
        """
        n, m = self.n_cells, self.n_walls
        ce, co = _canonical(self._edges, self._offset)
        pair = ce[:, 0].astype(np.int64) * n + ce[:, 1]
        multi = m > 1 and np.unique(pair).size < m
        import networkx

        G = networkx.MultiGraph() if multi else networkx.Graph()
        G.graph["periodic"] = self._periodic
        G.graph["dim"] = self.dim
        G.graph["lattice_vectors"] = (None if self._lattice_vectors is None else
                                      tuple(tuple(r) for r in self._lattice_vectors.tolist()))
        vol = self._volume.tolist()
        pos = self._position.tolist()
        out = self._outer_area.tolist()
        G.add_nodes_from((k, {"volume": vol[k], "position": tuple(pos[k]),
                              "outer_area": out[k]}) for k in range(n))
        # offsets are stored for the edge read from the smaller node to the larger one; for a
        # wall to a cell's own image, as listed in self.edges
        i, j = self._edges[:, 0], self._edges[:, 1]
        so = np.where((i > j)[:, None], -self._offset, self._offset).tolist()
        ea = self._wall_area.tolist()
        ed = self._distance.tolist()
        el = self._edges.tolist()
        G.add_edges_from((el[b][0], el[b][1], {"wall_area": ea[b], "distance": ed[b],
                                               "offset": tuple(so[b]), "wall": b})
                         for b in range(m))
        return G


# ----------------------------------------------------------------------------------------------
# builders
# ----------------------------------------------------------------------------------------------

def _outer_from_degree(n, edges, faces, face_area):
    """Outer wall area of cells of a lattice with ``faces`` faces of area ``face_area`` each."""
    deg = np.bincount(edges.ravel(), minlength=n)
    return (faces - deg) * face_area


def _grid_walls(shape, periodic):
    """Walls of a rectangular grid of cells (x index fastest), in canonical orientation.

    For each axis ``d`` in turn, the wall of every cell to its ``+d`` neighbour, listed in cell
    order; when periodic, the wall of the last cell of a line to the first is stored from the
    first cell with offset -1 along ``d`` (a line of one cell: to its own image, offset +1).
    """
    dim = len(shape)
    n = int(np.prod(shape))
    k = np.arange(n, dtype=np.int64)
    edge_list, off_list = [], []
    stride = 1
    for d in range(dim):
        size = shape[d]
        cd = (k // stride) % size if dim > 1 else k
        if periodic:
            e = np.empty((n, 2), dtype=np.int64)
            o = np.zeros((n, dim), dtype=np.int64)
            if size == 1:
                e[:, 0] = k
                e[:, 1] = k
                o[:, d] = 1
            else:
                last = cd == size - 1
                e[:, 0] = np.where(last, k - (size - 1) * stride, k)
                e[:, 1] = np.where(last, k, k + stride)
                o[last, d] = -1
        else:
            src = k[cd < size - 1]
            e = np.empty((src.shape[0], 2), dtype=np.int64)
            e[:, 0] = src
            e[:, 1] = src + stride
            o = np.zeros((src.shape[0], dim), dtype=np.int64)
        edge_list.append(e)
        off_list.append(o)
        stride *= size
    return np.concatenate(edge_list), np.concatenate(off_list)


def chain(n, cell_length=1.0, *, periodic=False):
    """A chain of ``n`` cells along x with unit cross-section.

    Parameters
    ----------
    n : int
        Number of cells, >= 1.
    cell_length : float or array_like, shape (n,)
        Cell lengths, ``[L]``, finite and > 0.
    periodic : bool, optional
        Join the last cell to the first through a wall with lattice vector
        ``[[sum(cell_length)]]``; then no cell has outer walls.

    Returns
    -------
    CellNetwork
        ``dim == 1``; the left edge of cell 0 is at ``x = 0`` and ``position`` holds the cell
        centres; ``volume = cell_length``, every ``wall_area = 1``, ``distance = (l_i + l_j)/2``,
        ``outer_area = 1`` on each end cell (2 for a single cell), 0 when periodic.
        Wall ``b`` joins cells ``b`` and ``b + 1``; the periodic wall (last) joins cell 0 to
        the image of cell ``n - 1`` at offset -1 (a single periodic cell borders its own
        image at offset +1).
    """
    n = _check_size("n", n)
    from cellnet.numerics.validation import numeric_array

    length = np.array(numeric_array("cell_length", cell_length), dtype=np.float64)  # a copy
    if length.ndim == 0:
        length = np.full(n, float(length))
    elif length.shape != (n,):
        raise ValueError(f"cell_length: expected a scalar or shape ({n},), got {length.shape}")
    _check_values("cell_length", length, "cell")
    periodic = bool(periodic)

    right = np.cumsum(length)
    position = (right - 0.5 * length)[:, None]
    i = np.arange(n - 1, dtype=np.int64)
    edges = np.stack([i, i + 1], axis=1)
    distance = 0.5 * (length[:-1] + length[1:])
    offset = np.zeros((n - 1, 1), dtype=np.int64)
    if periodic:
        if n == 1:
            edges = np.array([[0, 0]], dtype=np.int64)
            offset = np.array([[1]], dtype=np.int64)
        else:
            edges = np.concatenate([edges, [[0, n - 1]]])
            offset = np.concatenate([offset, [[-1]]])
        distance = np.concatenate([distance, [0.5 * (length[0] + length[-1])]])
        outer = np.zeros(n)
        lattice = np.array([[right[-1]]])
    else:
        outer = np.zeros(n)
        outer[0] += 1.0
        outer[-1] += 1.0
        lattice = None
    return CellNetwork._trusted(length, position, edges, np.ones(edges.shape[0]), distance,
                                outer, periodic, lattice, offset)


def _grid_network(sizes, spacing, periodic):
    dim = len(sizes)
    n = int(np.prod(sizes))
    edges, offset = _grid_walls(sizes, periodic)
    m = edges.shape[0]
    grids = np.meshgrid(*[(np.arange(s) + 0.5) * spacing for s in sizes[::-1]], indexing="ij")
    position = np.stack([g.ravel() for g in grids[::-1]], axis=1)
    face = spacing ** (dim - 1)
    outer = np.zeros(n) if periodic else _outer_from_degree(n, edges, 2 * dim, face)
    lattice = np.diag(np.asarray(sizes, dtype=np.float64) * spacing) if periodic else None
    from .geometry import grid_complex

    return CellNetwork._trusted(np.full(n, spacing ** dim), position, edges, np.full(m, face),
                                np.full(m, spacing), outer, periodic, lattice, offset,
                                functools.partial(grid_complex, tuple(sizes), spacing,
                                                  periodic))


def square_lattice(nx, ny, spacing=1.0, periodic=False):
    """A rectangular patch of ``nx`` by ``ny`` square cells of side ``spacing``.

    Parameters
    ----------
    nx, ny : int
        Number of cells along x and y, >= 1.
    spacing : float
        Cell side = centre distance, ``[L]``.
    periodic : bool
        Periodic in both directions with lattice vectors ``diag(nx, ny) * spacing``.

    Returns
    -------
    CellNetwork
        ``dim == 2``; cell ``ix + nx * iy`` is centred at ``((ix + 1/2) s, (iy + 1/2) s)``,
        volume ``s^2`` (unit thickness), wall area ``s``, distance ``s``; outer area ``s`` per
        side on the boundary (total ``2 (nx + ny) s``). Walls: ``nx (ny - 1) + ny (nx - 1)``
        bounded, ``2 nx ny`` periodic.
    """
    nx = _check_size("nx", nx)
    ny = _check_size("ny", ny)
    spacing = _check_positive_scalar("spacing", spacing)
    return _grid_network((nx, ny), spacing, bool(periodic))


def cubic_lattice(nx, ny, nz, spacing=1.0, periodic=False):
    """A box of ``nx`` by ``ny`` by ``nz`` cubic cells of side ``spacing``.

    Parameters
    ----------
    nx, ny, nz : int
        Number of cells along x, y and z, >= 1.
    spacing : float
        Cell side = centre distance, ``[L]``.
    periodic : bool
        Periodic in all three directions with lattice vectors ``diag(nx, ny, nz) * spacing``.

    Returns
    -------
    CellNetwork
        ``dim == 3``; cell ``ix + nx (iy + ny iz)`` centred at ``((ix, iy, iz) + 1/2) s``,
        volume ``s^3``, wall area ``s^2``, distance ``s``; outer area ``s^2`` per boundary
        face (total ``2 (nx ny + ny nz + nz nx) s^2``). Periodic: ``3 nx ny nz`` walls.
    """
    nx = _check_size("nx", nx)
    ny = _check_size("ny", ny)
    nz = _check_size("nz", nz)
    spacing = _check_positive_scalar("spacing", spacing)
    return _grid_network((nx, ny, nz), spacing, bool(periodic))


def hex_lattice(nx, ny, spacing=1.0, periodic=False):
    """A patch of ``nx`` by ``ny`` regular hexagonal cells ("pointy-top", offset rows).

    Parameters
    ----------
    nx, ny : int
        Cells per row and number of rows, >= 1. ``ny`` must be even when periodic.
    spacing : float
        Centre-to-centre distance ``d`` between neighbours, ``[L]``. The hexagon side (= wall
        length) is ``d / sqrt(3)`` and the cell area ``sqrt(3)/2 d^2``.
    periodic : bool
        Periodic with lattice vectors ``[[nx d, 0], [0, ny sqrt(3)/2 d]]``.

    Returns
    -------
    CellNetwork
        ``dim == 2``; cell ``c + nx r`` is centred at
        ``((c + 1/2 + (r mod 2)/2) d, (r + 1/2) sqrt(3)/2 d)`` (odd rows shifted by ``d/2``).
        Each wall has area ``d/sqrt(3)`` (unit thickness) and distance ``d``; a boundary cell
        has outer area ``(6 - number of neighbours) d / sqrt(3)``. Periodic: ``3 nx ny`` walls.
    """
    nx = _check_size("nx", nx)
    ny = _check_size("ny", ny)
    spacing = _check_positive_scalar("spacing", spacing)
    periodic = bool(periodic)
    if periodic and ny % 2:
        raise ValueError(f"ny: must be even when periodic (got {ny})")

    d = spacing
    h = d * np.sqrt(3.0) / 2.0
    side = d / np.sqrt(3.0)
    n = nx * ny
    r, c = np.divmod(np.arange(n, dtype=np.int64), nx)
    odd = r % 2
    position = np.stack([(c + 0.5 + 0.5 * odd) * d, (r + 0.5) * h], axis=1)

    # neighbours: right (c+1, r); up-left and up-right in row r+1 at columns
    # c - 1 + odd and c + odd
    cand = [(c + 1, r), (c - 1 + odd, r + 1), (c + odd, r + 1)]
    edge_list, off_list = [], []
    src = np.arange(n, dtype=np.int64)
    for cc, rr in cand:
        ox, cw = np.divmod(cc, nx)
        oy, rw = np.divmod(rr, ny)
        if periodic:
            keep = np.ones(n, dtype=bool)
        else:
            keep = (ox == 0) & (oy == 0)
        e = np.stack([src[keep], (cw + nx * rw)[keep]], axis=1)
        o = np.stack([ox[keep], oy[keep]], axis=1)
        edge_list.append(e)
        off_list.append(o)
    edges, offset = _canonical(np.concatenate(edge_list), np.concatenate(off_list))
    m = edges.shape[0]
    outer = np.zeros(n) if periodic else _outer_from_degree(n, edges, 6, side)
    lattice = np.array([[nx * d, 0.0], [0.0, ny * h]]) if periodic else None
    from .geometry import hex_complex

    return CellNetwork._trusted(np.full(n, np.sqrt(3.0) / 2.0 * d * d), position, edges,
                                np.full(m, side), np.full(m, d), outer, periodic, lattice,
                                offset, functools.partial(hex_complex, position.copy(), d,
                                                          periodic, np.array([nx * d, ny * h])))


# ----------------------------------------------------------------------------------------------
# Voronoi tissues
# ----------------------------------------------------------------------------------------------

def _surround(points, box, periodic, margin):
    """Points of the kept copy plus the images (periodic) or mirrors (bounded) that lie within
    ``margin`` of the box (all of them when ``margin`` is None).

    Returns ``pts`` (N, dim), ``cell`` (N,) the original index of each point, ``shift``
    (N, dim) its periodic image offset (bounded: zeros) and ``kept`` (N,) True for the
    original points, which come first, in order.
    """
    n, dim = points.shape
    box = np.asarray(box, dtype=np.float64)
    idx = np.arange(n, dtype=np.int64)
    pts, cell, shift, kept = [points], [idx], [np.zeros((n, dim), dtype=np.int64)], [
        np.ones(n, dtype=bool)]
    if periodic:
        images = [s for s in itertools.product((-1, 0, 1), repeat=dim) if any(s)]
        for s in images:
            q = points + np.array(s) * box
            sel = slice(None) if margin is None else (
                np.all((q >= -margin) & (q <= box + margin), axis=1))
            pts.append(q[sel])
            cell.append(idx[sel])
            shift.append(np.broadcast_to(np.array(s), (pts[-1].shape[0], dim)))
    else:
        for d in range(dim):
            x = points[:, d]
            for mirrored, gap in ((-x, x), (2 * box[d] - x, box[d] - x)):
                q = points.copy()
                q[:, d] = mirrored
                sel = slice(None) if margin is None else (gap <= margin)
                pts.append(q[sel])
                cell.append(idx[sel])
                shift.append(np.zeros((pts[-1].shape[0], dim), dtype=np.int64))
    kept += [np.zeros(c.shape[0], dtype=bool) for c in cell[1:]]
    return (np.concatenate(pts), np.concatenate(cell), np.concatenate(shift),
            np.concatenate(kept))


def _take_rows(ptr, sel):
    """Positions of the rows of the groups ``sel`` of a flat layout (group ``g`` holds rows
    ``ptr[g]:ptr[g + 1]``), in order, and the new group pointer."""
    sizes = ptr[sel + 1] - ptr[sel]
    new_ptr = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    rows = np.arange(new_ptr[-1], dtype=np.int64) + np.repeat(ptr[sel] - new_ptr[:-1], sizes)
    return rows, new_ptr


def _voronoi_ridges(points, box, periodic):
    """Qhull's Voronoi diagram of ``points`` and the images (periodic) or mirrors (bounded)
    near the box, reduced to the ridges that touch a kept (original) point.

    Bounded: the cells are clipped to the box by mirroring the points across its sides (for
    a point inside the box its mirror is never nearer than the point itself, so the mirrors
    add exactly the box's planes). Periodic: the images of the points in the 3^dim - 1
    neighbouring copies are added. Only the images (mirrors) within a margin of the box enter
    Qhull; the margin is accepted when every vertex ``v`` of every kept cell has its empty
    sphere (radius ``|v - p|``) inside the covered region, which makes the kept cells exact,
    and is doubled otherwise (up to the full tiling / full mirrors, exact for any number of
    points).

    Returns
    -------
    dict
        ``pts``, ``cell``, ``shift``, ``kept`` as :func:`_surround`; ``vertices`` the Voronoi
        vertices; per touching ridge ``a``, ``b`` (its two points), ``a_in``, ``b_in`` (kept
        or not), and its vertex ids ``flat[ptr[k]:ptr[k + 1]]`` (in Qhull's order).
    """
    import scipy.spatial

    n, dim = points.shape
    box = np.asarray(box, dtype=np.float64)
    margin = 4.0 * (np.prod(box) / n) ** (1.0 / dim)  # a few cell sizes: enough for random points
    while True:
        full = margin >= box.max()
        pts, cell, shift, kept = _surround(points, box, periodic, None if full else margin)
        vor = scipy.spatial.Voronoi(pts)
        rp = np.asarray(vor.ridge_points, dtype=np.int64)
        rv = vor.ridge_vertices
        all_sizes = np.fromiter(map(len, rv), dtype=np.int64, count=len(rv))
        all_flat = np.fromiter(itertools.chain.from_iterable(rv), dtype=np.int64,
                               count=int(all_sizes.sum()))
        a, b = rp[:, 0], rp[:, 1]
        touch = np.flatnonzero(kept[a] | kept[b])
        a, b = a[touch], b[touch]
        a_in, b_in = kept[a], kept[b]
        rows, ptr = _take_rows(np.concatenate([[0], np.cumsum(all_sizes)]), touch)
        flat = all_flat[rows]
        sizes = np.diff(ptr)
        if np.any(flat < 0):
            ok = False
        elif full:
            ok = True
        else:
            p = pts[np.repeat(np.where(a_in, a, b), sizes)]
            v = vor.vertices[flat]
            # the images / mirrors reach at most one period beyond the box
            reach = np.minimum(margin, box)
            lo, hi = -reach, box + reach
            r = np.linalg.norm(v - p, axis=1)[:, None]
            ok = bool(np.all(v - r >= lo) and np.all(v + r <= hi))
        if ok:
            break
        if full:  # pragma: no cover - the full tiling / mirroring always bounds the kept cells
            raise RuntimeError("voronoi: unbounded cell in the kept copy")
        margin *= 2.0
    return {"pts": pts, "cell": cell, "shift": shift, "kept": kept, "vertices": vor.vertices,
            "a": a, "b": b, "a_in": a_in, "b_in": b_in, "ptr": ptr, "flat": flat}


def _voronoi_cells(points, box, periodic):
    """The 2D Voronoi cells of ``points`` in the box computed from Qhull's ridges directly
    (fans of triangles from the generators): an independent check of the cell complex.

    Returns
    -------
    dict
        ``edges`` (m, 2), ``offset`` (m, 2), ``wall_area`` (m,) ridge lengths,
        ``distance`` (m,), ``ridge_vertices`` (m, 2, 2) the ridge end points in the frame of
        ``edges[:, 0]``, ``volume`` (n,) cell areas, ``centroid`` (n, 2) cell centroids (in
        the frame of the generator), ``outer_area`` (n,) length of each cell's boundary on
        the box.
    """
    n, dim = points.shape
    if dim != 2:
        raise ValueError(f"points: _voronoi_cells is the 2D check (got dim {dim})")
    box = np.asarray(box, dtype=np.float64)
    r = _voronoi_ridges(points, box, periodic)
    pts, cell, shift, V, flat = r["pts"], r["cell"], r["shift"], r["vertices"], r["flat"]
    a, b, a_in, b_in = r["a"], r["b"], r["a_in"], r["b_in"]

    v1, v2 = V[flat[0::2]], V[flat[1::2]]
    ia, ib = cell[a], cell[b]
    length = np.linalg.norm(v2 - v1, axis=1)

    # area and centroid: fan of triangles (generator, v1, v2) over the ridges of each kept cell
    area = np.zeros(n)
    mom = np.zeros((n, 2))
    for inside, end in ((a_in, a), (b_in, b)):
        p = pts[end[inside]]
        idx = cell[end[inside]]
        w1, w2 = v1[inside] - p, v2[inside] - p
        tri = 0.5 * np.abs(w1[:, 0] * w2[:, 1] - w1[:, 1] * w2[:, 0])
        cen = p + (w1 + w2) / 3.0
        area += np.bincount(idx, weights=tri, minlength=n)
        for k in range(2):
            mom[:, k] += np.bincount(idx, weights=tri * cen[:, k], minlength=n)
    centroid = mom / area[:, None]  # in the frame of the generator

    tiny = length <= 1e-12 * np.sqrt(np.prod(box) / n)
    outer = np.zeros(n)
    both = a_in & b_in
    if periodic:
        # keep each wall once: the ridge seen from the kept cell with the smaller index (for a
        # wall to its own image: the one with positive first non-zero offset); ridges between
        # two kept cells are listed once by Qhull. The ridge vertices are in the frame of the
        # kept endpoint, which is i.
        sa, sb = shift[a], shift[b]
        i = np.where(a_in, ia, ib)
        j = np.where(a_in, ib, ia)
        off = np.where(a_in[:, None], sb - sa, sa - sb)
        first_pos = np.where(off[:, 0] != 0, off[:, 0] > 0, off[:, 1] > 0)
        keep = ((i < j) | ((i == j) & first_pos) | both) & ~tiny
        e, o = _canonical(np.stack([i[keep], j[keep]], axis=1), off[keep])
    else:
        # ridges between a cell and its own mirror are on the box boundary; ridges between a
        # cell and another cell's mirror have zero length (box corners)
        own = (a_in ^ b_in) & (ia == ib)
        inner_cell = np.where(a_in, ia, ib)
        outer = np.bincount(inner_cell[own], weights=length[own], minlength=n)
        keep = both & ~tiny
        e, o = _canonical(np.stack([ia[keep], ib[keep]], axis=1),
                          np.zeros((int(keep.sum()), 2), dtype=np.int64))
    x1, x2 = v1[keep], v2[keep]
    bond = points[e[:, 1]] + o @ np.diag(box) - points[e[:, 0]]
    # (central-central ridges flipped by _canonical have offset 0: one common frame)
    return {
        "edges": e,
        "offset": o,
        "wall_area": length[keep],
        "distance": np.linalg.norm(bond, axis=1),
        "ridge_vertices": np.stack([x1, x2], axis=1),
        "volume": area,
        "centroid": centroid,
        "outer_area": outer,
    }


def _voronoi_complex(points, box, periodic):
    """The :class:`~cellnet.tissues.geometry.CellComplex` of the Voronoi cells of ``points``.

    Each Voronoi facet of a kept cell is one *occurrence* (Qhull's ridges in order, seen from
    their first point, then their second). Vertices closer than ``1e-10`` cell sizes are one
    vertex (numbered in the order they first occur, wrapped into the box when periodic);
    3D faces are ordered counter-clockwise around their outward normal. The two occurrences
    of an inner face are paired by their cells and image offset. Walls: inner ones sorted by
    ``(i, j, offset)`` in canonical orientation, then outer ones by cell (as
    :func:`cellnet.tissues.geometry.assemble` orders them).
    """
    from . import _complex_kernels as K
    from .geometry import CellComplex

    n, dim = points.shape
    box = np.asarray(box, dtype=np.float64)
    tol = 1e-10 * (np.prod(box) / n) ** (1.0 / dim)
    r = _voronoi_ridges(points, box, periodic)
    pts, cell, shift, kept, V = r["pts"], r["cell"], r["shift"], r["kept"], r["vertices"]

    # occurrences: ridge k seen from a (2k) then from b (2k + 1), for kept points; a cell
    # against another cell's mirror (zero area, at box corners) is left out
    this = np.stack([r["a"], r["b"]], axis=1).ravel()
    other = np.stack([r["b"], r["a"]], axis=1).ravel()
    ok = kept[this] & (periodic | kept[other] | (cell[other] == cell[this]))
    occ = np.flatnonzero(ok)
    this, other = this[occ], other[occ]
    rows, optr = _take_rows(r["ptr"], occ // 2)
    xv = r["flat"][rows]  # Qhull vertex of each occurrence row

    vid, voff, rep = _merge_vertices(V, xv, box, periodic, tol)
    y = rep[vid] + (voff * box if periodic else 0.0)

    # orient each occurrence, drop degenerate ones
    if dim == 2:
        p = points[cell[this]]
        d0, d1 = y[0::2] - p, y[1::2] - p
        flip = d0[:, 0] * d1[:, 1] - d0[:, 1] * d1[:, 0] < 0
        take = np.stack([2 * np.arange(occ.size) + flip, 2 * np.arange(occ.size) + ~flip],
                        axis=1)
        keep = ~((vid[0::2] == vid[1::2]) & np.all(voff[0::2] == voff[1::2], axis=1))
        take = take[keep].ravel()
        optr = np.arange(0, 2 * int(keep.sum()) + 1, 2, dtype=np.int64)
    else:
        optr, take, keep = K.order_faces(optr, vid, voff, y, pts[other] - pts[this])
    vid, voff = vid[take], voff[take]
    this, other = this[keep], other[keep]

    # pair the two occurrences of each inner face by (cells, offset); the kept point has no
    # image shift
    i, j = cell[this], cell[other]
    outer = np.zeros(this.size, dtype=bool) if periodic else ~kept[other]
    prim, key = _pair_occurrences(i, j, shift[other], np.flatnonzero(~outer))
    out_occ = np.flatnonzero(outer)
    out_occ = out_occ[np.argsort(i[out_occ], kind="stable")]
    walls = np.concatenate([prim, out_occ])
    rows, wptr = _take_rows(optr, walls)
    wflat, wflat_offset = vid[rows], voff[rows]
    wall_cells = np.concatenate([key[:, :2], np.column_stack([i[out_occ], -np.ones(
        out_occ.size, dtype=np.int64)])])
    wall_offset = np.concatenate([key[:, 2:], np.zeros((out_occ.size, dim), np.int64)])

    # drop vertices no face uses
    used = np.zeros(rep.shape[0], dtype=bool)
    used[wflat] = True
    new = np.cumsum(used) - 1
    return CellComplex._from_flat(rep[used], wptr, new[wflat], wflat_offset, wall_cells, n,
                                  periodic=periodic, box=box, wall_offset=wall_offset)


def _merge_vertices(V, xv, box, periodic, tol):
    """One vertex for Qhull's vertices ``xv`` (an id per occurrence row) that are the same
    (by id) or closer than ``tol`` (periodic images, degenerate vertices), numbered in the
    order they first occur, at the (wrapped, when periodic) position of that occurrence.

    Returns ``(vid, offset, rep)``: each row's vertex and the image offset that takes it
    there (``rep[vid] + offset * box`` is Qhull's vertex), and the vertex positions.
    """
    import scipy.spatial

    from .geometry import _wrap

    dim = V.shape[1]
    used_q, first_row = np.unique(xv, return_index=True)
    W = _wrap(V[used_q], box) if periodic else V[used_q]
    pairs = scipy.spatial.cKDTree(W, boxsize=box if periodic else None).query_pairs(
        tol, output_type="ndarray")
    nu = used_q.shape[0]
    g = scipy.sparse.coo_matrix((np.ones(pairs.shape[0]), (pairs[:, 0], pairs[:, 1])),
                                shape=(nu, nu))
    ncomp, comp = scipy.sparse.csgraph.connected_components(g, directed=False)
    comp_first = np.full(ncomp, np.iinfo(np.int64).max)
    np.minimum.at(comp_first, comp, first_row)
    order = np.argsort(comp_first)
    rank = np.empty(ncomp, dtype=np.int64)
    rank[order] = np.arange(ncomp)
    first_member = np.empty(ncomp, dtype=np.int64)
    is_first = first_row == comp_first[comp]
    first_member[comp[is_first]] = np.flatnonzero(is_first)
    rep = W[first_member[order]]
    vid_u = rank[comp]
    off_u = (np.rint((V[used_q] - rep[vid_u]) / box).astype(np.int64) if periodic
             else np.zeros((nu, dim), dtype=np.int64))
    pos = np.searchsorted(used_q, xv)
    return vid_u[pos], off_u[pos], rep


def _pair_occurrences(i, j, s, inner):
    """The occurrences ``inner`` of inner faces (cell ``i`` against the image of cell ``j``
    at offset ``s``) paired into walls: each wall kept from its occurrence in canonical
    orientation (``i < j``, or ``i == j`` with the first non-zero offset positive).

    Returns the kept occurrences sorted by ``(i, j, offset)`` and those keys (m, 2 + dim);
    raises when a face's other side is missing.
    """
    nz = s[inner] != 0
    first_sign = s[inner][np.arange(inner.size), np.argmax(nz, axis=1)]
    flipped = (i[inner] > j[inner]) | ((i[inner] == j[inner]) & (first_sign < 0))
    prim, sec = inner[~flipped], inner[flipped]
    kp = np.column_stack([i[prim], j[prim], s[prim]])
    ks = np.column_stack([j[sec], i[sec], -s[sec]])
    op = np.lexsort(kp.T[::-1])
    osec = np.lexsort(ks.T[::-1])
    if kp.shape != ks.shape or not np.array_equal(kp[op], ks[osec]):
        raise RuntimeError("geometry: a face of the Voronoi complex has no other side")
    return prim[op], kp[op]


def _network_from_complex(cx, position, lattice_vectors=None):
    """A :class:`CellNetwork` whose volumes, wall areas and outer areas are those of the cell
    complex ``cx`` and whose distances join the ``position`` of the cells across each wall."""
    inner = cx.wall_cells[:, 1] >= 0
    edges = cx.wall_cells[inner]
    offset = cx.wall_offset[inner]
    area = cx.wall_areas()
    bond = position[edges[:, 1]] - position[edges[:, 0]]
    if cx.periodic:
        lv = np.diag(cx.box) if lattice_vectors is None else lattice_vectors
        bond = bond + offset @ lv
    return CellNetwork(cx.cell_volumes(), position, edges, area[inner],
                       np.linalg.norm(bond, axis=1), outer_area=cx.outer_areas(),
                       periodic=cx.periodic,
                       lattice_vectors=(np.diag(cx.box) if lattice_vectors is None
                                        else lattice_vectors) if cx.periodic else None,
                       offset=offset, geometry=cx)


def voronoi_tissue(n_cells, *, box=(1.0, 1.0), seed=0, lloyd_iterations=0, periodic=True,
                   points=None, affine=None):
    """A 2D or 3D tissue of Voronoi cells of random (or given) generator points in a box.

    Parameters
    ----------
    n_cells : int or None
        Number of cells, >= 1 (None when ``points`` is given: its length).
    box : sequence of 2 or 3 floats
        Side lengths ``(L_1, ..., L_dim)`` of the box ``[0, L_1] x ... x [0, L_dim]``, ``[L]``;
        its length sets the dimension.
    seed : int, numpy.random.Generator or None
        Passed to :func:`numpy.random.default_rng`; the generators are
        ``rng.uniform(size=(n_cells, dim)) * box``. The same seed gives the same tissue.
        Unused when ``points`` is given.
    lloyd_iterations : int
        Number of Lloyd relaxation steps (>= 0): each replaces every generator by the centroid
        of its cell (periodic: wrapped back into the box). More steps give more regular cells.
    periodic : bool
        Periodic Voronoi tessellation of the torus (lattice vectors ``diag(box)``, no outer
        walls); otherwise the cells are clipped to the box and ``outer_area`` is the area of
        each cell's boundary on the box sides.
    points : array_like, shape (n, dim), optional
        Given generator points inside the box (periodic: in ``[0, L)``), distinct, instead of
        random ones.
    affine : array_like, shape (dim, dim), optional
        A linear map ``A`` applied to the finished tissue (generators, vertices, volumes, wall
        areas, distances): its cells are the Voronoi cells of the mapped generators ``A x`` in
        the stretched metric ``|A^-1 (x - y)|``, e.g. ``diag(3, 1)`` for cells elongated
        three times along x. Lloyd iterations happen in that metric too (an affine map keeps
        centroids). Must be non-singular; diagonal when periodic (periods ``A box``).

    Returns
    -------
    CellNetwork
        ``dim = len(box)``; ``position`` = generators, ``volume`` = cell areas (2D, unit
        thickness) or volumes (3D), summing to the box's, ``wall_area`` = facet lengths /
        areas, ``distance`` = distance between the generators across each facet (through the
        offset), ``outer_area`` = area on the box sides; all computed from the cell complex
        attached as ``geometry``. Vertices closer than ``1e-10 (|box| / n_cells)^(1/dim)``
        (degenerate Voronoi vertices) are merged, which drops the facets that vanish.
    """
    try:
        box_arr = np.array(box, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"box: must be two finite lengths > 0 (2D) or three (3D) "
                         f"(got {box!r})") from None
    if box_arr.shape not in ((2,), (3,)) or not (np.isfinite(box_arr).all()
                                                and (box_arr > 0).all()):
        raise ValueError(f"box: must be two finite lengths > 0 (2D) or three (3D) "
                         f"(got {box!r})")
    dim = box_arr.shape[0]
    if points is None:
        n = _check_size("n_cells", n_cells)
    else:
        points = _float_array("points", points, f"(n, {dim})", (None, dim))
        if n_cells is not None and _check_size("n_cells", n_cells) != points.shape[0]:
            raise ValueError(f"n_cells: {n_cells} but points has {points.shape[0]} rows")
        n = points.shape[0]
        if n == 0:
            raise ValueError("points: must hold at least one point")
        inside = np.isfinite(points).all(axis=1) & np.all(points >= 0, axis=1) & (
            np.all(points < box_arr, axis=1) if periodic else np.all(points <= box_arr, axis=1))
        if not inside.all():
            k = int(np.argmin(inside))
            raise ValueError(f"points: must lie in the box {box_arr.tolist()} (got "
                             f"{points[k].tolist()} at point {k})")
        if n > 1:
            import scipy.spatial

            tree = scipy.spatial.cKDTree(points, boxsize=box_arr if periodic else None)
            close = tree.query_pairs(1e-9 * (np.prod(box_arr) / n) ** (1.0 / dim),
                                     output_type="ndarray")
            if close.shape[0]:
                raise ValueError(f"points: points {int(close[0, 0])} and {int(close[0, 1])} "
                                 f"coincide")
    lloyd_iterations = _check_size("lloyd_iterations", lloyd_iterations, minimum=0)
    periodic = bool(periodic)
    if affine is not None:
        A = _float_array("affine", affine, f"({dim}, {dim})", (dim, dim))
        if not np.isfinite(A).all() or abs(np.linalg.det(A)) <= 1e-12 * np.abs(A).max() ** dim:
            raise ValueError(f"affine: must be a finite non-singular matrix (got {A.tolist()})")
        if periodic and np.any(A != np.diag(np.diag(A))):
            raise ValueError("affine: must be diagonal for a periodic tissue (the periods stay "
                             "along the axes)")
    if points is None:
        try:
            rng = np.random.default_rng(seed)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"seed: not a valid seed ({exc})") from None
        points = rng.uniform(size=(n, dim)) * box_arr

    for _ in range(lloyd_iterations):
        points = _voronoi_complex(points, box_arr, periodic).cell_centroids()
        if periodic:
            points = np.mod(points, box_arr)
            points[points >= box_arr] = 0.0  # mod can round up to the period
    cx = _voronoi_complex(points, box_arr, periodic)
    if affine is not None:
        cx = _mapped_complex(cx, A)
        points = points @ A.T
    return _network_from_complex(cx, points)


def _mapped_complex(cx, A):
    """The complex ``cx`` mapped by ``x -> A x`` (diagonal ``A`` when periodic)."""
    from .geometry import CellComplex

    wv = [np.array(v) for v in (cx.wall_vertices if cx.dim == 3 else list(cx.wall_vertices))]
    wvo = list(cx.wall_vertex_offset)
    if np.linalg.det(A) < 0:  # a reflection reverses every orientation
        wv = [v[::-1] for v in wv]
        wvo = [np.asarray(o)[::-1] for o in wvo]
    box = None
    if cx.box is not None and np.all(A == np.diag(np.diag(A))):
        box = np.abs(np.diag(A)) * cx.box
    if cx.periodic and np.any(np.diag(A) < 0):
        raise ValueError("affine: must have a positive diagonal for a periodic tissue")
    return CellComplex(cx.vertices @ A.T, wv, cx.wall_cells, cx.n_cells, periodic=cx.periodic,
                       box=box, wall_offset=cx.wall_offset, wall_vertex_offset=wvo)


# ----------------------------------------------------------------------------------------------
# networkx
# ----------------------------------------------------------------------------------------------

_EDGE_NAMES = ("wall_area", "distance", "offset", "wall", "kappa", "conductance")


def from_networkx(graph, *, dim=None, ignore=(), return_kappa=False):
    """Build a :class:`CellNetwork` from an undirected networkx graph.

    Parameters
    ----------
    graph : networkx.Graph or networkx.MultiGraph
        Nodes are cells, edges are walls (a MultiGraph may hold several walls between two
        cells of a periodic network). Nodes are relabelled ``0..n-1`` in ``sorted(graph.nodes)``
        order (so they must be mutually comparable). Attribute names:

        * node ``volume`` (required), ``[L]^dim``;
        * node ``position`` (required), a sequence of ``dim`` floats, ``[L]``;
        * node ``outer_area`` (default 0), ``[L]^(dim-1)``;
        * edge ``wall_area`` (default 1.0), ``[L]^(dim-1)``;
        * edge ``distance`` (default: the Euclidean distance between the positions, through
          the offset), ``[L]``;
        * edge ``offset`` (default zeros), ``dim`` integers for the edge read from the node
          that comes first in the sorted order to the other one (for a self-loop, as stored);
        * edge ``wall`` (optional): the wall's index. When every edge has one and they are
          ``0..m-1`` the walls are listed in that order; a partial or repeated set is an
          error. Without them the walls are sorted by their two node indices (parallel edges
          of a MultiGraph in ``graph.edges`` order), and a ``UserWarning`` says so when that
          differs from the order of ``graph.edges`` (an array of per-wall values kept in
          edge order would land on the wrong walls);
        * edge ``kappa`` (wall permeability per unit area, ``[L]/([T][P])``) or
          ``conductance`` (``kappa * wall_area``, ``[L]^dim/([T][P])``): per-wall values that
          travel with their walls, returned with ``return_kappa=True``;
        * graph ``periodic`` (default False), ``dim`` (optional, as the argument) and
          ``lattice_vectors`` (required when periodic, ignored otherwise).

        Any other edge attribute is refused by name (a misspelled ``area`` would otherwise
        leave every wall at area 1), unless listed in ``ignore``.
        :meth:`CellNetwork.to_networkx` writes exactly these names.
    dim : int, optional
        Spatial dimension. Positions with more coordinates are accepted only if the extra
        ones are zero on every node (dropped). Default: the graph's ``dim`` attribute, else
        the length of the positions, except that positions whose last coordinate is zero on
        every node are refused (a 2D network stored with ``z = 0`` would silently become 3D):
        pass ``dim`` then.
    ignore : sequence of str
        Edge attribute names to ignore.
    return_kappa : bool
        Also return the per-wall permeability from the edges' ``kappa`` or ``conductance``
        (every edge must carry one of them).

    Returns
    -------
    CellNetwork, or (CellNetwork, ndarray of shape (m,)) with ``return_kappa``
        Walls oriented from the smaller to the larger node index; the kappa array is in the
        network's wall order.
    """
    import networkx

    if not isinstance(graph, networkx.Graph):
        raise ValueError(f"graph: must be a networkx graph (got {type(graph).__name__})")
    if graph.is_directed():
        raise ValueError("graph: must be undirected")
    nodes, volume, outer, position, dim = _graph_nodes(graph, dim)
    periodic = bool(graph.graph.get("periodic", False))
    lattice = graph.graph.get("lattice_vectors", None)
    if periodic and lattice is None:
        raise ValueError("lattice_vectors: required when the graph attribute periodic is True")
    if not periodic:
        lattice = None
    rows = _graph_walls(graph, {u: k for k, u in enumerate(nodes)}, set(ignore), return_kappa)
    edges, wall_area, offset, distance = _wall_arrays(rows, position, dim, periodic, lattice)
    net = CellNetwork(volume, position, edges, wall_area, distance, outer_area=outer,
                      periodic=periodic, lattice_vectors=lattice, offset=offset)
    carried = [r[6] is not None or r[7] is not None for r in rows]
    if not return_kappa:
        if any(carried):
            raise ValueError("kappa: the graph's edges carry kappa or conductance; pass "
                             "return_kappa=True to receive them in the network's wall order")
        return net
    return net, _wall_kappa(rows, net.wall_area)


def _graph_nodes(graph, dim):
    """The nodes of a networkx graph in sorted order and their ``volume``, ``outer_area`` and
    ``position`` (n, dim) arrays, with the dimension (``dim``, else the graph's ``dim``
    attribute, else from the positions); see :func:`from_networkx`."""
    try:
        nodes = sorted(graph.nodes)
    except TypeError:
        raise ValueError("graph: node labels must be sortable") from None
    n = len(nodes)
    if n == 0:
        raise ValueError("network: has no cells")
    if dim is None:
        dim = graph.graph.get("dim", None)
    if dim is not None:
        dim = _check_size("dim", dim)
    volume = np.empty(n)
    outer = np.zeros(n)
    pos_list = []
    for k, u in enumerate(nodes):
        data = graph.nodes[u]
        if "volume" not in data:
            raise ValueError(f"volume: missing on node {u!r}")
        if "position" not in data:
            raise ValueError(f"position: missing on node {u!r}")
        for name, arr, default in (("volume", volume, None), ("outer_area", outer, 0.0)):
            try:
                arr[k] = data[name] if default is None else data.get(name, default)
            except (TypeError, ValueError):
                raise ValueError(f"{name}: must be a number (got {data.get(name)!r} on node "
                                 f"{u!r})") from None
        pos_list.append(np.atleast_1d(np.asarray(data["position"], dtype=np.float64)))
    ncoord = pos_list[0].shape[0]
    for k, p in enumerate(pos_list):
        if p.shape != (ncoord,):
            raise ValueError(f"position: expected {ncoord} coordinates on every node "
                             f"(got shape {p.shape} on node {nodes[k]!r})")
    position = np.array(pos_list).reshape(n, ncoord)
    if dim is None:
        if ncoord > 1 and n > 1 and not position[:, -1].any():
            raise ValueError(f"position: coordinate {ncoord - 1} is zero on every node; pass "
                             f"dim={ncoord - 1} to read a {ncoord - 1}D network (dropping it) "
                             f"or dim={ncoord} to keep it")
        dim = ncoord
    elif ncoord < dim:
        raise ValueError(f"position: {ncoord} coordinates on the nodes for dim={dim}")
    elif ncoord > dim:
        extra = position[:, dim:]
        if extra.any():
            k = int(np.argmax(extra.any(axis=1)))
            raise ValueError(f"position: dim={dim} but node {nodes[k]!r} has a non-zero "
                             f"coordinate beyond the first {dim} ({position[k].tolist()})")
        position = np.ascontiguousarray(position[:, :dim])
    return nodes, volume, outer, position, dim


def _graph_walls(graph, index, ignore, return_kappa):
    """One row ``(i, j, wall_area, distance, offset, wall, kappa, conductance, (u, v))`` per
    edge of ``graph`` (``i <= j`` node indices, missing values None), in the network's wall
    order: by the edges' ``wall`` index when they carry one, else sorted by ``(i, j)`` (with
    a ``UserWarning`` when that is not the order of ``graph.edges``, unless ``return_kappa``
    carries the per-wall values)."""
    import warnings

    rows = []
    for u, v, data in graph.edges(data=True):
        unknown = set(data) - set(_EDGE_NAMES) - ignore
        if unknown:
            name = sorted(unknown)[0]
            raise ValueError(f"{name}: unknown edge attribute (on the edge {u!r}-{v!r}); known "
                             f"are {', '.join(_EDGE_NAMES)} (pass ignore=[{name!r}] to skip "
                             f"it)")
        if "kappa" in data and "conductance" in data:
            raise ValueError(f"kappa: the edge {u!r}-{v!r} carries both kappa and conductance")
        iu, iv = index[u], index[v]
        if iu > iv:
            iu, iv = iv, iu
        rows.append((iu, iv, data.get("wall_area", 1.0), data.get("distance", None),
                     data.get("offset", None), data.get("wall", None),
                     data.get("kappa", None), data.get("conductance", None), (u, v)))
    m = len(rows)
    walls = [r[5] for r in rows]
    given = [w is not None for w in walls]
    if any(given):
        if not all(given) or not all(isinstance(w, numbers.Integral) for w in walls) \
                or sorted(walls) != list(range(m)):
            raise ValueError("wall: when given, every edge needs one and they must be the "
                             f"integers 0..{m - 1}, each once")
        return sorted(rows, key=lambda r: r[5])
    order = sorted(range(m), key=lambda b: (rows[b][0], rows[b][1]))  # stable
    if order != list(range(m)) and not return_kappa:
        # stacklevel 3: the caller of from_networkx
        warnings.warn("from_networkx: the walls are sorted by their two cells, which is not "
                      "the order of graph.edges; per-wall values kept in edge order would "
                      "land on the wrong walls (give each edge a 'wall' index, or carry "
                      "them on the edges as 'kappa' or 'conductance')", UserWarning,
                      stacklevel=3)
    return [rows[b] for b in order]


def _wall_arrays(rows, position, dim, periodic, lattice):
    """``(edges, wall_area, offset, distance)`` of the wall rows of :func:`_graph_walls`
    (distance: the given one, else through the offset between the positions)."""
    m = len(rows)
    edges = np.array([(r[0], r[1]) for r in rows], dtype=np.int64).reshape(m, 2)
    try:
        wall_area = np.array([r[2] for r in rows], dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("wall_area: must be numbers") from None
    offset = np.zeros((m, dim), dtype=np.int64)
    for b, r in enumerate(rows):
        if r[4] is not None:
            o = np.atleast_1d(np.asarray(r[4]))
            if o.shape != (dim,):
                raise ValueError(f"offset: expected {dim} integers on every edge "
                                 f"(got shape {o.shape} at wall {b})")
            if o.dtype.kind not in "iuf" or o.dtype.kind == "b" or np.any(o != np.round(o)):
                raise ValueError(f"offset: must be integers (got {r[4]!r} at wall {b})")
            offset[b] = o.astype(np.int64)
    distance = np.empty(m)
    need = [b for b, r in enumerate(rows) if r[3] is None]
    if need:
        need = np.array(need)
        bond = position[edges[need, 1]] - position[edges[need, 0]]
        if periodic:
            lv = _float_array("lattice_vectors", lattice, f"({dim}, {dim})", (dim, dim))
            bond = bond + offset[need] @ lv
        distance[need] = np.linalg.norm(bond, axis=1)
    for b, r in enumerate(rows):
        if r[3] is not None:
            try:
                distance[b] = r[3]
            except (TypeError, ValueError):
                raise ValueError(f"distance: must be a number (got {r[3]!r} at wall {b})") \
                    from None
    return edges, wall_area, offset, distance


def _wall_kappa(rows, wall_area):
    """The per-wall permeability from the rows' ``kappa`` or ``conductance / wall_area``."""
    kappa = np.empty(len(rows))
    for b, r in enumerate(rows):
        try:
            if r[6] is not None:
                kappa[b] = r[6]
            elif r[7] is not None:
                kappa[b] = float(r[7]) / wall_area[b]
            else:
                raise ValueError(f"kappa: missing on the edge {r[8][0]!r}-{r[8][1]!r} (give "
                                 f"every edge kappa or conductance)")
        except (TypeError, ValueError) as exc:
            if str(exc).startswith("kappa: missing"):
                raise
            raise ValueError(f"kappa: must be a number (on the edge {r[8][0]!r}-{r[8][1]!r})") \
                from None
    _check_values("kappa", kappa, "wall", positive=False)
    return kappa
