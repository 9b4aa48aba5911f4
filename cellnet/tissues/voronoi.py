"""Voronoi tissues in 2D and 3D (bounded or periodic, optionally Lloyd-relaxed), built with
their cell complexes by the compiled builder of :mod:`cellnet.tissues._complex_kernels`.
Conventions as :mod:`cellnet.tissues.network`."""

from __future__ import annotations

import itertools

import numpy as np

from .network import CellNetwork, _canonical, _check_size, _float_array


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
    from cellnet.numerics.validation import numeric_array

    try:  # booleans and strings refused by name, as everywhere ("1" is no length)
        box_arr = np.array(numeric_array("box", box), dtype=np.float64)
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
        if not periodic:  # a generator on a side coincides with its own mirror image
            side = np.any((points == 0) | (points == box_arr), axis=1)
            if side.any():
                k = int(np.argmax(side))
                raise ValueError(f"points: point {k} ({points[k].tolist()}) lies on a side of "
                                 f"the box {box_arr.tolist()}; a bounded tissue's generators "
                                 "must lie strictly inside (the box's sides are the mirror "
                                 "planes of the cells' outer walls)")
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
