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
    The builders (:mod:`~cellnet.tissues.lattices`, :mod:`~cellnet.tissues.voronoi`,
    :mod:`~cellnet.tissues.graphs`) list every wall with ``edges[b, 0] <= edges[b, 1]`` (and,
    for a wall to a cell's own image, with the first non-zero offset component positive). The
    constructor does not require it; :meth:`CellNetwork.to_networkx` /
    :func:`~cellnet.tissues.graphs.from_networkx` reproduce the arrays exactly for networks in that orientation.

Validation
----------
Every constructor and builder checks its input before doing any work and raises
:class:`ValueError` whose message starts with the name of the offending parameter, e.g.
``"volume: must be finite and > 0 (got nan at cell 3)"``, ``"network: has no cells"`` or
``"network: is disconnected (3 components)"``.
"""

from __future__ import annotations

import operator

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph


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
    from cellnet.numerics.validation import (
        numeric_array,  # booleans and strings refused, as everywhere
    )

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
