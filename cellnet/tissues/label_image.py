"""Cell networks from segmented label images (2D or 3D), as segmentation tools write them.

A label image holds one integer label per pixel/voxel: every cell its own label, the outside
the ``background`` label. :func:`from_label_image` turns it into a :class:`cellnet.CellNetwork`:

Axes
    As scikit-image, napari and tifffile: a 2D image is indexed ``(row, col) = (y, x)``, a 3D
    one ``(z, y, x)``; ``spacing`` is given in the same order (``(dy, dx)``,
    ``(dz, dy, dx)``, as tifffile reports a stack's voxel size). Positions, outlines and
    polygon vertices are ``(x, y[, z])``: pixel ``[r, c]`` has its centre at
    ``x = (c + 1/2) dx``, ``y = (r + 1/2) dy`` (the image's corner at the origin), so ``y``
    grows downwards as the rows do, and a tissue drawn with its ``y`` axis pointing down
    (:func:`cellnet.io.drawing.draw_tissue` does so for label-image tissues) looks as
    ``imshow`` shows its image.
Cells
    The distinct labels other than ``background``, in increasing order: cell ``k`` is the
    ``k``-th smallest label (the labels need not be contiguous; ``cell_labels`` returns them).
    Volume: voxel count times the voxel volume ``prod(spacing)``. Position: the centroid of the
    voxel centres.
Walls between two cells
    The voxel faces between the two labels. Counting them overestimates an oblique wall's
    area: a plane with unit normal ``n`` is cut by ``A |n_d|`` of faces normal to axis ``d``,
    so the count is ``A ||n||_1`` (up to ``sqrt(dim)`` times too much). The vector estimator
    (``wall_area="vector"``) sums the faces with their orientation instead (``+`` when the
    first cell lies on the low side along ``d``, ``-`` otherwise): each axis gives the signed
    projected area ``S_d = A n_d`` of the wall, exactly for a plane apart from the wall's rim,
    and the area is ``|S|``. It has no staircase bias for flat walls (an error of order one
    voxel times the wall's perimeter remains) and underestimates a curved wall by the
    difference between its area and its vector area (second order in the wall's curvature
    times its size: small for the nearly flat walls between cells, but a half-disc's wall
    comes out at 2/pi of its length and a disc's inside a C-shaped ring at the chord of the
    gap). ``wall_area="normal"`` weights every face normal to axis ``d`` by ``|n_d|``, the
    wall's unit normal there estimated from the Gaussian-smoothed densities of the faces
    (``smoothing`` voxels): ``dA`` holds ``dA |n_d|`` faces along ``d``, so the weights sum to
    ``dA``, curved or not. The default ``wall_area="auto"`` takes the vector area unless it
    falls more than ``CURVED_WALL`` (3 %) below the normal-weighted one (a curved wall), then
    the latter: measured on discs, C-rings, half-discs (4-64 pixels of radius) and balls
    (4-16 voxels) within 2 % (``tests/cellnet/test_curved_walls.py``), and equal to the
    vector area on the straight walls of rasterised Voronoi tissues. ``wall_area="count"``
    gives the plain face count for comparison. Whatever the estimator, a wall's face count
    ``C`` bounds its area (``A <= C <= sqrt(dim) A`` for any surface): a wall whose estimate
    lies outside ``[C / sqrt(dim), C]`` by more than ``WALL_BOUND_SLACK`` (5 %) and one face
    is named, by its cells' labels, in a :class:`WallAreaWarning`.
Outer walls
    Faces on the image border are counted (they are axis-aligned, so the count is exact).
    Faces against the background (a curved outer surface, for which a vector area would be
    wrong) are weighted by ``|n_d|``, with ``n`` the unit normal of the background's indicator
    smoothed by a Gaussian of ``smoothing`` voxels: a surface element ``dA`` has ``dA |n_d|`` of
    faces normal to ``d``, so the weights sum to ``dA sum_d n_d^2 = dA``.
Distances
    Between the centroids of the two cells (through the periodic image for ``periodic``).
Outlines (2D, not periodic)
    For drawing only (:attr:`cellnet.CellNetwork.outlines`): each cell's boundary as the
    marching-squares contour of its indicator at level 1/2 (:func:`skimage.measure.find_contours`
    on the cell's bounding box), counter-clockwise, in the same coordinates as the centroids.
    Neighbouring cells' contours run along the same line midway between their pixel centres.
    No measure of the network is taken from them.
Polygons (2D, not periodic)
    For the vertex model: :func:`polygon_complex` (attached by ``polygons=True``) gives the
    cells as polygons of straight walls between junctions, the pixel corners where three or
    more labels meet (see its notes). With ``outline_tolerance`` (pixels) the outer walls
    follow a curved outline as polylines: on the shipped meristem image (148 cells, a dome)
    the outer cells keep at least 86 % of their pixel area at 1-2 pixels against 51 % with
    one chord each; below about one pixel the polyline follows the pixels' staircase, whose
    reflex corners walls in tension cannot hold (the vertex model then stops at its initial
    equilibrium, naming the wall).

Files
    :func:`read_label_image` reads a label image and the pixel size its file records
    (``.npy``, ``.npz`` with ``labels`` and ``spacing``, ``.tif`` through tifffile), or a
    built-in image (``"builtin:meristem"``); :mod:`cellnet.tissues.sources` makes the
    network of such a file as every scene and study names it.

Hand-written here: the face bookkeeping (a vectorised comparison of each voxel with its
neighbour along each axis, grouped by label pair with :func:`numpy.unique`), the oriented
(vector-area) sum and the periodic offsets. scikit-image does the connected components
(:func:`skimage.measure.label`, used to find cells in several pieces); scipy.ndimage the
Gaussian-derivative normals. scikit-image's region adjacency graphs and marching
squares/cubes were not used: the former counts boundary pixels (the staircase bias), and
marching squares on each cell's binary indicator overestimated the perimeters of rasterised
Voronoi cells by 3.1 % at 128^2 and 4.3 % at 512^2 pixels (40 cells; a bias that does not
shrink) at the cost of one contour per cell.
"""
from __future__ import annotations

import numbers
import os
import pathlib

import numpy as np

__all__ = ["from_label_image", "cell_labels", "merge_fragments", "polygon_complex",
           "read_label_image"]


def _check_labels(labels):
    arr = np.asarray(labels)
    if arr.dtype.kind not in "iu" or arr.dtype == np.bool_:
        raise ValueError(f"labels: must be an array of integers (got dtype {arr.dtype})")
    if arr.ndim not in (2, 3):
        raise ValueError(f"labels: must be a 2D or 3D array (got {arr.ndim} dimensions, "
                         f"shape {arr.shape})")
    if min(arr.shape) < 1:
        raise ValueError(f"labels: is empty (shape {arr.shape})")
    return arr


def _check_spacing(spacing, dim):
    from cellnet.numerics.validation import numeric_array

    try:  # booleans and strings refused by name, as everywhere ("1" is no length)
        s = np.array(numeric_array("spacing", spacing), dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"spacing: must be a length > 0 or {dim} of them "
                         f"(got {spacing!r})") from None
    if s.ndim == 0:
        s = np.full(dim, float(s))
    if s.shape != (dim,) or not (np.isfinite(s).all() and (s > 0).all()):
        raise ValueError(f"spacing: must be a length > 0 or {dim} of them (got {spacing!r})")
    return s


def _image_to_xyz(arr, spacing):
    """The image ``arr`` (indexed ``(row, col)`` / ``(z, y, x)``) as an array indexed
    ``(x, y[, z])`` and its spacing in that order (the given one is in the image's order)."""
    dim = arr.ndim
    h = _check_spacing(spacing, dim)[::-1].copy()
    return np.ascontiguousarray(arr.transpose(tuple(range(dim))[::-1])), h


def cell_labels(labels, background=0):
    """The labels of the cells of a label image, in the order of the network's cells."""
    arr = _check_labels(labels)
    u = np.unique(arr)
    return u if background is None else u[u != background]


def _components(idx, periodic, connectivity=None):
    """The connected piece of every voxel of an image of cell indices (``-1`` background):
    voxels with the same index joined by full connectivity (or ``connectivity``, as
    :func:`skimage.measure.label`; across the image's sides too when periodic). Returns int64
    piece numbers of ``idx``'s shape, one per piece."""
    import scipy.sparse
    import scipy.sparse.csgraph
    import skimage.measure

    if periodic:
        # label the image padded with one layer of its periodic images; pieces that meet
        # across a side share the original voxels of the padding
        pad = np.pad(idx, 1, mode="wrap")
        origin = np.pad(np.arange(idx.size).reshape(idx.shape), 1, mode="wrap").ravel()
        comp_p = skimage.measure.label(pad + 1, background=0, connectivity=connectivity)
        interior = (slice(1, -1),) * idx.ndim
        comp_in = comp_p[interior].ravel()
        ncomp = int(comp_p.max()) + 1
        g = scipy.sparse.coo_matrix((np.ones(origin.size), (comp_p.ravel(), comp_in[origin])),
                                    shape=(ncomp, ncomp))
        _, parent = scipy.sparse.csgraph.connected_components(g, directed=False)
        return parent[comp_in].reshape(idx.shape).astype(np.int64)
    return skimage.measure.label(idx + 1, background=0,
                                 connectivity=connectivity).astype(np.int64)


def _pieces(idx, n, periodic):
    """Number of connected pieces of every cell (see :func:`_components`); ``idx`` holds the
    cell index per voxel, -1 for background."""
    piece = _components(idx, periodic).ravel()
    cell = idx.ravel()
    inside = cell >= 0
    m = int(piece.max()) + 1
    pairs = np.unique(cell[inside] * m + piece[inside])
    return np.bincount(pairs // m, minlength=n)


def merge_fragments(labels, *, background=0, periodic=False, connectivity=None):
    """The label image with every cell reduced to its largest connected piece.

    Rasterising a tessellation can split a thin, oblique cell: its voxel centres need not
    touch (e.g. a sliver between two voxel rows), whereas a segmentation tool's cells are
    connected, and :func:`from_label_image` refuses a cell in pieces. Every voxel of a
    cell's smaller pieces takes the label of a neighbouring voxel of another piece
    (face neighbours, repeated until none is left), so that the stray voxels join the cells
    around them; the labels of the cells are kept.

    Parameters
    ----------
    labels : array_like of int, 2D or 3D
        Label image (as :func:`from_label_image`).
    background : int or None
        The outside's label; a stray piece enclosed by background becomes background.
    periodic : bool
        Pieces that meet across opposite sides are one piece; neighbours across the sides.
    connectivity : int, optional
        Which voxels of a cell are joined, as :func:`skimage.measure.label`: default full
        (corners too, as :func:`from_label_image`); ``1``: face neighbours only, so that a
        voxel joined to its cell only through a corner is given away too (what
        :func:`polygon_complex` needs: a cell that touches itself at a pixel corner is not a
        simple polygon).

    Returns
    -------
    ndarray
        A copy of ``labels`` (same dtype) with one connected piece per cell (with
        ``connectivity``).
    """
    arr = _check_labels(labels)
    _check_options(background, "vector", 1.0)
    cells = cell_labels(arr, background)
    idx = np.searchsorted(cells, arr).astype(np.int64)
    if background is not None:
        idx = np.where(arr == background, -1, idx)
    if connectivity is not None and (isinstance(connectivity, bool) or connectivity
                                     not in range(1, arr.ndim + 1)):
        raise ValueError(f"connectivity: must be 1..{arr.ndim} or None (got {connectivity!r})")
    piece = _components(idx, periodic, connectivity)
    inside = idx >= 0
    cell_of = np.full(int(piece.max()) + 1, -1, dtype=np.int64)
    cell_of[piece[inside]] = idx[inside]
    size = np.bincount(piece[inside], minlength=cell_of.size)
    # the largest piece of each cell: the last of its pieces sorted by size
    order = np.lexsort((size, cell_of))
    last = np.r_[cell_of[order][1:] != cell_of[order][:-1], True]
    keep = np.zeros(cell_of.size, dtype=bool)
    keep[order[last]] = True
    hole = inside & ~keep[piece]
    out = arr.copy()
    while hole.any():
        moved = False
        for d in range(arr.ndim):
            for shift in (1, -1):
                nb = np.roll(out, shift, axis=d)
                free = ~np.roll(hole, shift, axis=d)
                if background is not None:
                    free &= nb != background
                if not periodic:  # no neighbour across the image's side
                    edge = [slice(None)] * arr.ndim
                    edge[d] = 0 if shift == 1 else -1
                    free[tuple(edge)] = False
                take = hole & free
                out[take] = nb[take]
                hole &= ~take
                moved |= bool(take.any())
        if not moved:  # pieces enclosed by background only
            out[hole] = background
            break
    return out


def from_label_image(labels, *, spacing=1.0, background=0, periodic=False,
                     wall_area="auto", smoothing=1.5, polygons=False,
                     outline_tolerance=None):
    """A :class:`cellnet.CellNetwork` from a 2D or 3D label image (see the module notes).

    Parameters
    ----------
    labels : array_like of int, shape (n_y, n_x) or (n_z, n_y, n_x)
        One label per pixel / voxel, indexed ``(row, col)`` / ``(z, y, x)`` as scikit-image
        and napari (see the module notes: positions come out as ``(x, y[, z])``).
    spacing : float or sequence of float
        Voxel size along each array axis, ``[L]``, in the array's order (``(dy, dx)`` or
        ``(dz, dy, dx)``; anisotropic voxels: one length per axis).
    background : int or None
        The label of the outside (not a cell); None when every label is a cell.
    periodic : bool
        The image is one period of a periodic tissue: walls join cells across opposite sides
        (with image offsets) and there are no outer walls. Lattice vectors
        ``diag(shape * spacing)``.
    wall_area : {"auto", "vector", "normal", "count"}
        Estimator of the area of a wall between two cells (module notes): ``"auto"``
        (default) the oriented face sum, or for a curved wall the faces weighted by the
        smoothed normal; ``"vector"`` the oriented face sum only (no staircase bias for flat
        walls, short for curved ones); ``"normal"`` the weighted faces only; ``"count"`` the
        plain face count (biased, for comparison).
    smoothing : float
        Width, in voxels, of the Gaussian whose derivative gives the normals of the outer
        surface against the background (> 0).
    polygons : bool
        2D, not periodic: attach :func:`polygon_complex` of the image as the network's
        :attr:`~cellnet.CellNetwork.geometry` (so that :class:`cellnet.VertexTissue` runs on
        the network and it is drawn as polygons). The network's own volumes, wall areas and
        distances stay the pixel measures above; the polygons' differ from them by the
        junctions' pixel offsets and the chords of curved walls.
    outline_tolerance : float, optional
        With ``polygons``: :func:`polygon_complex`'s ``outline_tolerance`` (pixels), the outer
        walls as polylines within it of the pixel boundary instead of one chord each.

    Returns
    -------
    CellNetwork
        ``dim = labels.ndim``; 2D cells have unit thickness (volume = area, wall area =
        length); positions ``(x, y[, z])``; ``y_down`` is True (figures draw ``y``
        downwards, as ``imshow`` shows the image); ``cell_label`` holds each cell's label
        and ``label_image`` the image. No :attr:`~cellnet.CellNetwork.geometry` unless ``polygons`` (a voxel image
        is not a polygonal complex).

    Raises
    ------
    ValueError
        ``labels`` not integer, not 2D/3D, with no cell or a single one, a cell in several
        pieces (its label named), or a cell that touches no other cell (named);
        ``spacing``, ``background``, ``wall_area`` or ``smoothing`` invalid; with
        ``polygons``, a 3D or periodic image, the errors of :func:`polygon_complex`, or two
        cells that meet along two separate walls (the network has one wall per pair).
    """
    image = _check_labels(labels)
    dim = image.ndim
    arr, h = _image_to_xyz(image, spacing)  # indexed (x, y[, z]) from here on
    _check_options(background, wall_area, smoothing)
    periodic = bool(periodic)
    if periodic and background is not None and np.any(arr == background):
        raise ValueError("labels: a periodic image cannot contain background")
    if polygons and (dim != 2 or periodic):
        raise ValueError("polygons: needs a 2D image that is not periodic (got "
                         f"{dim} dimensions{', periodic' if periodic else ''})")
    if outline_tolerance is not None and not polygons:
        raise ValueError("outline_tolerance: only with polygons=True (it shapes the polygons' "
                         "outer walls)")

    cells, idx = _cell_indices(arr, background, periodic)
    n = cells.size
    counts = np.bincount(idx[idx >= 0], minlength=n).astype(np.float64)
    volume = counts * float(np.prod(h))
    box = np.array(arr.shape) * h
    centroid = _centroids(idx, cells, counts, h, periodic)

    keys, areas_v, areas_c, where, lows, axes = [], [], [], [], [], []
    outer = np.zeros(n)
    normals = []  # of the smoothed background, computed when first needed
    for d in range(dim):
        key, vec, cnt, out, p, lo = _axis_faces(idx, d, n, h, periodic, centroid, smoothing,
                                                normals)
        keys.append(key)
        areas_v.append(vec)
        areas_c.append(cnt)
        outer += out
        where.append(p)
        lows.append(lo)
        axes.append(np.full(lo.size, d))
    weights = None
    if wall_area in ("normal", "auto"):
        weights = _normal_weights(idx, np.concatenate(axes), np.concatenate(where),
                                  np.concatenate(lows), h, periodic, smoothing)
    edges, offset, area, count = _walls_from_faces(
        np.concatenate(keys), np.concatenate(areas_v), np.concatenate(areas_c), n, dim,
        wall_area, weights)
    _warn_wall_bounds(edges, area, count, cells, dim, float(np.prod(h) / np.min(h)),
                      wall_area)
    _check_connected(edges, n, cells)

    position = centroid
    if periodic:
        position = np.mod(centroid, box)
        position[position >= box] = 0.0
        # the offsets above refer to the unwrapped centroids; move them to the wrapped ones
        shift = np.rint((centroid - position) / box).astype(np.int64)
        offset = offset + shift[edges[:, 1]] - shift[edges[:, 0]]
    bond = position[edges[:, 1]] - position[edges[:, 0]]
    if periodic:
        bond = bond + offset * box
    distance = np.linalg.norm(bond, axis=1)
    close = distance <= 1e-9 * float(np.min(h))
    if close.any():  # a cell enclosed by another with the same centroid (a disc in a ring)
        i, j = (int(cells[c]) for c in edges[np.argmax(close)])
        raise ValueError(f"labels: the cells labelled {i} and {j} share a wall but have the same "
                         "centroid (one encloses the other, as a disc inside a ring): the "
                         "network's distance between them is zero; split the enclosing cell "
                         "or give the pair its own distance")

    from .network import CellNetwork, _canonical

    edges, offset = _canonical(edges, offset)
    outlines = cell_outlines(idx, n, h) if dim == 2 and not periodic else None
    geometry = None
    if polygons:
        geometry = polygon_complex(image, spacing=spacing, background=background,
                                   outline_tolerance=outline_tolerance)
        inner = geometry.wall_cells[geometry.wall_cells[:, 1] >= 0]
        if inner.shape != edges.shape or not np.array_equal(inner, edges):
            pair, count = np.unique(inner, axis=0, return_counts=True)
            i, j = cells[pair[np.argmax(count)]] if count.max() > 1 else (None, None)
            raise ValueError("polygons: the polygons' walls are not the network's "
                             + (f"(cells {int(i)} and {int(j)} meet along {count.max()} "
                                f"separate walls); use polygon_complex for the vertex model"
                                if i is not None else "walls"))
    net = CellNetwork(volume, position, edges, area, distance,
                      outer_area=None if periodic else outer, periodic=periodic,
                      lattice_vectors=np.diag(box) if periodic else None, offset=offset,
                      outlines=outlines, geometry=geometry)
    net.y_down = True  # y is the image's row coordinate: drawn downwards, as imshow shows it
    net.cell_label = cells  # each cell's segmentation label
    net.image_spacing = h[::-1].copy()  # the pixel size in the image's axis order
    net.label_image = image  # the image itself, for regions of a second image and exports
    return net


def polygon_complex(labels, *, spacing=1.0, background=0, outline_tolerance=None):
    """The polygonal cell complex of a bounded 2D label image (for the vertex model).

    Parameters
    ----------
    labels : array_like of int, shape (n_y, n_x)
        One label per pixel, indexed ``(row, col) = (y, x)`` (see the module notes).
    spacing : float or sequence of 2 floats
        Pixel size along each array axis, ``(dy, dx)``, ``[L]``.
    background : int or None
        The label of the outside (not a cell); None when every label is a cell.
    outline_tolerance : float, optional
        In pixels. None (default): every wall is straight between its two junctions. A
        number: each *outer* wall (a cell against the background or the image side) follows
        its pixel boundary as a polyline whose corners are at most this far from it
        (Douglas-Peucker, :func:`skimage.measure.approximate_polygon`), each segment an
        outer wall of its own and each corner a vertex shared by two of them. For tissues
        with a curved outline (a dome), where one chord per outer wall cuts off much of the
        outer cells; inner walls stay straight.

    Returns
    -------
    CellComplex
        Bounded, 2D: cell ``k`` is the ``k``-th smallest label (as in
        :func:`from_label_image`); vertices ``(x, y)`` ``[L]``, the pixel corners
        ``(a dx, b dy)`` (pixel ``[r, c]`` spans ``[c, c + 1] dx x [r, r + 1] dy``, the
        image's corner at the origin), counter-clockwise in ``(x, y)``; inner walls sorted by their cells ``(i, j)``, ``i < j``,
        then the outer walls sorted by cell.

    Notes
    -----
    Method. The image is padded with one ring of background: the outside of the image is
    background, and background counts as one label (a hole of background inside the
    tissue is outside too: its walls are outer walls). A pixel corner is a *junction* where
    three or more labels meet among its four pixels; the four corners of the image are
    vertices too when a cell fills them (so a tissue that fills the image keeps its
    rectangular outline). The pixel edges between two labels, joined at the corners that
    are not junctions, form chains from junction to junction; each chain becomes one
    straight wall between its two junctions (``wall_cells`` the two cells, or the cell and
    ``-1`` against the background or the image side), and each cell's polygon is the
    counter-clockwise cycle of its junctions. Straight walls between junctions are what
    vertex models of segmented tissues use; they are exact for a rasterised tessellation of
    straight walls up to the junctions' offsets (at most about one pixel), and a curved
    boundary between two junctions (e.g. a dome's outline against the background) is
    replaced by its chord, which cuts off the area between them. Polygon areas therefore
    approximate the pixel counts (:func:`from_label_image`'s volumes) only as well as the
    boundaries are straight between junctions.

    Hand-written here: the corner classification and the chains (vectorised comparisons of
    the four pixels around each corner, chains as the connected components of
    :func:`scipy.sparse.csgraph.connected_components` over the pixel edges). The cells'
    cycles are chained and checked by :class:`cellnet.CellComplex`.

    Raises
    ------
    ValueError
        ``labels`` not integer or not 2D (the vertex model is 2D); no cell, or a single one;
        a cell in several pieces (named); a cell that touches itself at a pixel corner
        (diagonal pixels: its outline is not a simple polygon, named); a boundary without a
        junction (a cell enclosed by a single other cell or by the background, named);
        a cell with fewer than three junctions, or whose walls do not close into one cycle
        (e.g. it encloses a hole; named). Such cells are not merged: fix the segmentation
        (e.g. :func:`merge_fragments` for stray pieces).
    """
    import scipy.sparse
    import scipy.sparse.csgraph

    from .geometry import CellComplex

    arr = _check_labels(labels)
    if arr.ndim != 2:
        raise ValueError(f"labels: must be a 2D array for a polygonal complex (got "
                         f"{arr.ndim} dimensions, shape {arr.shape})")
    arr, h = _image_to_xyz(arr, spacing)  # indexed (x, y) from here on
    _check_options(background, "vector", 1.0)
    if outline_tolerance is not None and (
            isinstance(outline_tolerance, bool)
            or not isinstance(outline_tolerance, numbers.Real)
            or not (np.isfinite(outline_tolerance) and outline_tolerance > 0)):
        raise ValueError(f"outline_tolerance: must be None or a number of pixels > 0 (got "
                         f"{outline_tolerance!r})")
    cells, idx = _cell_indices(arr, background, False)
    n0, n1 = idx.shape
    P = np.pad(idx, 1, constant_values=-1)
    # the four pixels around corner (a, b), a in 0..n0, b in 0..n1
    q00, q10, q01, q11 = P[:-1, :-1], P[1:, :-1], P[:-1, 1:], P[1:, 1:]
    distinct = (1 + (q10 != q00) + ((q01 != q00) & (q01 != q10))
                + ((q11 != q00) & (q11 != q10) & (q11 != q01)))
    pinch = (((q00 == q11) & (q00 != q01) & (q00 != q10) & (q00 >= 0))
             | ((q01 == q10) & (q01 != q00) & (q01 != q11) & (q01 >= 0)))
    if pinch.any():
        a, b = np.argwhere(pinch)[0]
        c = q00[a, b] if q00[a, b] == q11[a, b] and q00[a, b] >= 0 else q01[a, b]
        raise ValueError(f"labels: cell {int(cells[c])} touches itself across the pixel corner "
                         f"(row, col) = {(int(b), int(a))} (diagonal pixels): its outline is not a simple "
                         f"polygon (merge_fragments(labels, connectivity=1) gives such "
                         f"pixels to their neighbours)")
    junction = distinct >= 3
    for a, b in ((0, 0), (n0, 0), (0, n1), (n0, n1)):
        junction[a, b] |= distinct[a, b] == 2

    # pixel edges between two labels: along axis 0 from corner (a, b) to (a + 1, b), with
    # P[a + 1, b + 1] on its left; along axis 1 from (a, b) to (a, b + 1), P[a, b + 1] on
    # its left (counter-clockwise around the left label)
    nc1 = n1 + 1
    L0, R0 = P[1:-1, 1:], P[1:-1, :-1]
    L1, R1 = P[:-1, 1:-1], P[1:, 1:-1]
    a0, b0 = np.nonzero(L0 != R0)
    a1, b1 = np.nonzero(L1 != R1)
    start = np.concatenate([a0 * nc1 + b0, a1 * nc1 + b1])
    end = np.concatenate([(a0 + 1) * nc1 + b0, a1 * nc1 + b1 + 1])
    left = np.concatenate([L0[a0, b0], L1[a1, b1]])
    right = np.concatenate([R0[a0, b0], R1[a1, b1]])
    ne = start.size
    # chains: edges joined at the corners that are not junctions (exactly two edges there)
    corner = np.concatenate([start, end])
    edge = np.tile(np.arange(ne), 2)
    jflat = junction.ravel()
    free = ~jflat[corner]
    order = np.argsort(corner[free], kind="stable")
    pair = edge[free][order].reshape(-1, 2)
    g = scipy.sparse.coo_matrix((np.ones(len(pair)), (pair[:, 0], pair[:, 1])), shape=(ne, ne))
    nchain, chain = scipy.sparse.csgraph.connected_components(g, directed=False)
    # the ends of each chain: its incidences at junctions
    at_j = ~free
    jc, je = corner[at_j], edge[at_j]
    from_start = np.arange(2 * ne)[at_j] < ne  # the chain leaves the junction along +edge
    n_ends = np.bincount(chain[je], minlength=nchain)
    if np.any(n_ends != 2):
        k = int(np.flatnonzero(n_ends != 2)[0])
        e = int(np.flatnonzero(chain == k)[0])
        pair_lab = sorted(int(cells[x]) for x in (left[e], right[e]) if x >= 0)
        raise ValueError(f"labels: the boundary of cell {pair_lab[0]}"
                         + (f" with cell {pair_lab[1]}" if len(pair_lab) > 1 else "")
                         + " is a closed loop without a junction (a cell enclosed by a "
                         "single other cell or by the background)")
    o = np.argsort(chain[je], kind="stable")
    u, v = jc[o][0::2], jc[o][1::2]  # the two end junctions of each chain
    e_u, s_u = je[o][0::2], from_start[o][0::2]
    # walking from u into the chain along its first edge: the label on the left
    first = np.where(s_u, left[e_u], right[e_u])
    second = np.where(s_u, right[e_u], left[e_u])
    flip = (first < 0) | ((second >= 0) & (first > second))
    ci = np.where(flip, second, first)
    cj = np.where(flip, first, second)
    wu, wv = np.where(flip, v, u), np.where(flip, u, v)
    if np.any(wu == wv):
        k = int(np.flatnonzero(wu == wv)[0])
        raise ValueError(f"labels: cell {int(cells[ci[k]])} has a wall that starts and ends "
                         f"at the same junction (fewer than three junctions)")
    nw_cell = np.bincount(np.concatenate([ci, cj[cj >= 0]]), minlength=cells.size)
    if np.any(nw_cell < 3):
        k = int(np.argmax(nw_cell < 3))
        raise ValueError(f"labels: cell {int(cells[k])} has {int(nw_cell[k])} junctions; a "
                         f"polygon needs three or more")
    outer = cj < 0
    if outline_tolerance is not None and outer.any():
        wu, wv, ci, cj = _outline_walls(wu, wv, ci, cj, chain, start, end, nc1,
                                        float(outline_tolerance))
        outer = cj < 0
    worder = np.lexsort((cj, ci, outer))
    used, vid = np.unique(np.concatenate([wu, wv]), return_inverse=True)
    wverts = vid.reshape(2, -1).T[worder]
    xy = np.column_stack([used // nc1, used % nc1]) * h
    try:
        return CellComplex(xy, wverts, np.column_stack([ci, cj])[worder], cells.size,
                           box=None if np.any(idx < 0) else np.array(arr.shape) * h)
    except ValueError as exc:
        import re

        m = re.search(r"cell (\d+)", str(exc))
        if m is None:
            raise
        lab = int(cells[int(m.group(1))])
        raise ValueError(f"labels: the walls of cell {lab} do not close into one cycle of "
                         f"junctions (e.g. it encloses a hole or another cell)") from exc


def _outline_walls(wu, wv, ci, cj, chain, start, end, nc1, tolerance):
    """Each outer wall ``k`` (``cj[k] < 0``) split along its pixel chain into the segments of
    its Douglas-Peucker polyline (corners within ``tolerance`` pixels of the chain): the
    walls' end corners ``wu, wv`` and cells ``ci, cj`` with the outer ones replaced.

    Walls and chains are numbered alike (chain ``k`` is wall ``k``); a chain's pixel edges
    run from corner ``start[e]`` to ``end[e]`` (flat corner indices ``a * nc1 + b``)."""
    from skimage.measure import approximate_polygon

    edges_of = np.argsort(chain, kind="stable")
    first = np.searchsorted(chain[edges_of], np.arange(wu.size + 1))
    new_u, new_v, new_i, new_j = [wu[cj >= 0]], [wv[cj >= 0]], [ci[cj >= 0]], [cj[cj >= 0]]
    for k in np.flatnonzero(cj < 0):
        es = edges_of[first[k]:first[k + 1]]
        nbr = {}  # corner -> the other ends of its edges in this chain
        for a, b in zip(start[es].tolist(), end[es].tolist()):
            nbr.setdefault(a, []).append(b)
            nbr.setdefault(b, []).append(a)
        path, prev, here = [int(wu[k])], -1, int(wu[k])
        while here != wv[k]:  # walk the chain from one junction to the other
            nxt = nbr[here][0] if nbr[here][0] != prev else nbr[here][-1]
            prev, here = here, nxt
            path.append(here)
        a, b = np.divmod(np.asarray(path, dtype=np.int64), nc1)
        kept = approximate_polygon(np.column_stack([a, b]).astype(float), tolerance)
        corners = [int(x) * nc1 + int(y) for x, y in np.rint(kept).astype(np.int64)]
        new_u.append(np.asarray(corners[:-1], dtype=np.int64))
        new_v.append(np.asarray(corners[1:], dtype=np.int64))
        new_i.append(np.full(len(corners) - 1, ci[k]))
        new_j.append(np.full(len(corners) - 1, cj[k]))
    return tuple(np.concatenate(x) for x in (new_u, new_v, new_i, new_j))


def _check_options(background, wall_area, smoothing):
    """Raise on a bad ``background``, ``wall_area`` or ``smoothing`` of
    :func:`from_label_image`."""
    if background is not None and (isinstance(background, bool)
                                   or not isinstance(background, numbers.Integral)):
        raise ValueError(f"background: must be an integer label or None (got {background!r})")
    if wall_area not in ("auto", "vector", "normal", "count"):
        raise ValueError(f"wall_area: must be 'auto', 'vector', 'normal' or 'count' (got "
                         f"{wall_area!r})")
    if isinstance(smoothing, bool) or not isinstance(smoothing, numbers.Real) \
            or not (np.isfinite(smoothing) and smoothing > 0):
        raise ValueError(f"smoothing: must be a number of voxels > 0 (got {smoothing!r})")


def _cell_indices(arr, background, periodic):
    """The sorted cell labels and the cell index of each voxel (-1: background), int64;
    raises unless there are two or more cells, each in one piece."""
    cells = cell_labels(arr, background)
    n = cells.size
    if n == 0:
        raise ValueError("labels: holds no cell (every voxel is background)")
    if n == 1:
        raise ValueError(f"labels: holds a single cell (label {int(cells[0])}); a network "
                         f"needs two or more")
    idx = np.searchsorted(cells, arr)
    if background is not None:
        idx = np.where(arr == background, -1, idx)
    idx = idx.astype(np.int64)
    cnt = _pieces(idx, n, periodic)
    if np.any(cnt > 1):
        bad = np.flatnonzero(cnt > 1)
        raise ValueError(f"labels: cell {int(cells[bad[0]])} is in {int(cnt[bad[0]])} separate "
                         f"pieces" + (f" (and {bad.size - 1} more cells)" if bad.size > 1 else ""))
    return cells, idx


def _centroids(idx, cells, counts, h, periodic):
    """Voxel-centre mean of each cell, ``[L]``; periodic: each voxel taken at its image
    nearest the cell's circular mean position, so that a cell crossing a side is not torn
    apart (raises for a cell that wraps around a whole period)."""
    dim = idx.ndim
    n = cells.size
    box = np.array(idx.shape) * h
    flat = idx.ravel()
    inside = flat >= 0
    w = flat[inside]
    centroid = np.empty((n, dim))
    for d in range(dim):
        shp = [1] * dim
        shp[d] = idx.shape[d]
        xd = np.broadcast_to(((np.arange(idx.shape[d]) + 0.5) * h[d]).reshape(shp),
                             idx.shape).ravel()[inside]
        if periodic:
            ang = 2.0 * np.pi * xd / box[d]
            ref = np.arctan2(np.bincount(w, weights=np.sin(ang), minlength=n),
                             np.bincount(w, weights=np.cos(ang), minlength=n))
            ref = ref * box[d] / (2.0 * np.pi)
            xd = xd - np.rint((xd - ref[w]) / box[d]) * box[d]
            lo_d = np.full(n, np.inf)
            hi_d = np.full(n, -np.inf)
            np.minimum.at(lo_d, w, xd)
            np.maximum.at(hi_d, w, xd)
            wide = hi_d - lo_d >= box[d] - 2.5 * h[d]
            if np.any(wide):
                raise ValueError(f"labels: cell {int(cells[np.argmax(wide)])} wraps around the "
                                 f"whole periodic image along {'xyz'[d]}; a periodic image "
                                 f"needs cells smaller than its period")
        centroid[:, d] = np.bincount(w, weights=xd, minlength=n) / counts
    return centroid


def _axis_faces(idx, d, n, h, periodic, centroid, smoothing, normals):
    """The faces between each voxel and its ``+d`` neighbour.

    Returns ``(key, vec, count_area, outer)``: for each cell-cell face one int64 key per
    ``(low cell, high cell, offset)`` (offsets -1, 0 or +1), its oriented area vector (from
    the low cell to the high one) and its plain area; and each cell's outer area on this
    axis (faces against the background weighted by ``|n_d|`` of the smoothed background,
    plus the exact faces on the image border). ``normals`` is a list holding the smoothed
    background's normals once computed (shared between axes).
    """
    dim = idx.ndim
    box = np.array(idx.shape) * h
    face_area = float(np.prod(np.delete(h, d)))
    outer = np.zeros(n)
    a = idx
    b = np.roll(idx, -1, axis=d)
    if not periodic:
        sl = [slice(None)] * dim
        sl[d] = slice(0, -1)
        a, b = a[tuple(sl)], b[tuple(sl)]
    diff = a != b
    pa, pb = a[diff], b[diff]
    both = (pa >= 0) & (pb >= 0)
    bgf = (pa < 0) ^ (pb < 0)
    # cell-cell faces: orient from the smaller cell index to the larger
    fa, fb = pa[both], pb[both]
    sign = np.where(fa < fb, 1.0, -1.0)
    lo, hi = np.minimum(fa, fb), np.maximum(fa, fb)
    if periodic:
        # image offset of the high cell seen from the low one, from the face's voxels
        xa = (np.argwhere(diff)[both] + 0.5) * h
        xb = xa.copy()
        xb[:, d] += h[d]
        xlo = np.where((fa < fb)[:, None], xa, xb)
        xhi = np.where((fa < fb)[:, None], xb, xa)
        klo = np.rint((centroid[lo] - xlo) / box)
        xhi = xhi + klo * box
        off = np.rint((xhi - centroid[hi]) / box).astype(np.int64)
        if off.size and np.abs(off).max() > 1:
            raise ValueError("labels: a cell reaches beyond the neighbouring period "
                             "(periodic images need cells smaller than half the image)")
    else:
        off = np.zeros((lo.size, dim), dtype=np.int64)
    vec = np.zeros((lo.size, dim))
    vec[:, d] = sign * face_area
    code = np.zeros(lo.size, dtype=np.int64)
    for k in range(dim):
        code = code * 3 + (off[:, k] + 1)
    key = (lo * n + hi) * 3 ** dim + code
    if np.any(bgf):
        if not normals:
            normals.append(_background_normals(idx < 0, h, smoothing))
        p = np.argwhere((a < 0) != (b < 0))  # same order as bgf within diff
        q = p.copy()
        q[:, d] += 1
        nv = 0.5 * (normals[0][(slice(None),) + tuple(p.T)]
                    + normals[0][(slice(None),) + tuple(q.T)])
        norm = np.linalg.norm(nv, axis=0)
        w = np.where(norm > 0, np.abs(nv[d]) / np.where(norm > 0, norm, 1.0), 1.0)
        owner = np.where(pa[bgf] >= 0, pa[bgf], pb[bgf])
        outer += np.bincount(owner, weights=w * face_area, minlength=n)
    if not periodic:
        # faces on the image border (exact: axis-aligned)
        for end in (0, -1):
            side = np.take(idx, end, axis=d).ravel()
            side = side[side >= 0]
            outer += np.bincount(side, minlength=n) * face_area
    # the voxel on the low side of each cell-cell face (its neighbour is one step along d)
    return key, vec, np.full(lo.size, face_area), outer, np.argwhere(diff)[both], lo


#: ``wall_area="auto"``: a wall whose vector area is more than this fraction below its
#: normal-weighted area is curved, and takes the latter
CURVED_WALL = 0.03
#: a wall's estimate may lie this fraction outside its pixel boundary's bounds (the face count
#: ``C`` of an area ``A`` lies in ``[A, sqrt(dim) A]``) before :class:`WallAreaWarning` names it
WALL_BOUND_SLACK = 0.05


class WallAreaWarning(UserWarning):
    """Walls whose area estimate disagrees with their pixel boundary: outside
    ``[C / sqrt(dim), C]`` (``C`` the face count, ``A <= C <= sqrt(dim) A`` for any surface)
    by more than ``WALL_BOUND_SLACK`` and one voxel face."""


def _warn_wall_bounds(edges, area, count, cells, dim, face, wall_area):
    """Warn (naming the cells' labels) about walls whose estimate no surface can have."""
    low = count / np.sqrt(dim) * (1.0 - WALL_BOUND_SLACK) - face
    high = count * (1.0 + WALL_BOUND_SLACK) + face
    bad = np.flatnonzero((area < low) | (area > high))
    if bad.size == 0:
        return
    import warnings

    shown = "; ".join(f"cells {int(cells[edges[k, 0]])} and {int(cells[edges[k, 1]])}: "
                      f"{area[k]:.4g} against a pixel boundary of {count[k]:.4g}"
                      for k in bad[:5])
    warnings.warn(f"wall_area={wall_area!r}: {bad.size} wall(s) disagree with their pixel "
                  f"boundary C beyond the bounds of any surface (C/sqrt({dim}) ... C, "
                  f"{WALL_BOUND_SLACK:.0%} and one voxel face of slack): {shown}"
                  + (" ..." if bad.size > 5 else "") + " (labels; a curved wall's vector "
                  "area misses it: use wall_area='auto' or 'normal')", WallAreaWarning,
                  stacklevel=3)


def _normal_weights(idx, d_of, p, lo, h, periodic, smoothing):
    """``|n_d|`` of every cell-cell face (``p``: its low-side voxel, ``d_of``: its axis;
    ``lo`` unused, kept for the callers), with ``n`` the wall's unit normal there estimated
    from the local face densities: a surface element ``dA`` with normal ``n`` holds
    ``dA |n_d|`` faces normal to axis ``d``, so the Gaussian-smoothed densities ``D_d`` of the
    cell-cell faces (``smoothing`` voxels) are proportional to ``|n_d|`` and
    ``|n_d| = D_d / |D|``, signs not needed. Weighting each face by it sums to
    ``dA sum_d n_d^2 = dA``, curved or not (the outer walls' weighting, without a normal
    field per pair). Walls closer than the filter mix their densities: walls nearly parallel
    (a thin cell) share their normal; at junctions the error is of order the filter's width
    times the number of junctions."""
    import scipy.ndimage

    dim = idx.ndim
    D = np.empty((dim,) + idx.shape)
    for d in range(dim):
        b = np.roll(idx, -1, axis=d)
        face = (idx != b) & (idx >= 0) & (b >= 0)
        if not periodic:
            sl = [slice(None)] * dim
            sl[d] = -1
            face[tuple(sl)] = False  # no face across the image's side
        f = face.astype(np.float64)
        f = 0.5 * (f + np.roll(f, 1, axis=d))  # each face shared by its two voxels
        D[d] = scipy.ndimage.gaussian_filter(f, smoothing,
                                             mode="wrap" if periodic else "constant")
        D[d] /= float(np.prod(np.delete(h, d)))  # faces per unit area -> per unit volume
    q = p.copy()
    q[np.arange(len(p)), d_of] += 1
    if periodic:
        q %= np.array(idx.shape)
    Dm = 0.5 * (D[(slice(None),) + tuple(p.T)] + D[(slice(None),) + tuple(q.T)])
    norm = np.linalg.norm(Dm, axis=0)
    along = Dm[d_of, np.arange(len(p))]
    return np.where(norm > 0, along / np.where(norm > 0, norm, 1.0), 1.0)


def _walls_from_faces(key, vec, cnt_area, n, dim, wall_area, weights=None):
    """Group the faces by their key into walls: ``(edges, offset, area)`` with the area of
    the ``wall_area`` estimator (the oriented sum's norm, or the face count)."""
    uniq, inv = np.unique(key, return_inverse=True)
    inv = inv.ravel()
    m = uniq.shape[0]
    code = uniq % 3 ** dim
    pair = uniq // 3 ** dim
    offset = np.zeros((m, dim), dtype=np.int64)
    for k in range(dim - 1, -1, -1):
        offset[:, k] = code % 3 - 1
        code //= 3
    edges = np.stack([pair // n, pair % n], axis=1)
    count = np.bincount(inv, weights=cnt_area, minlength=m)
    if wall_area in ("normal", "auto"):
        normal = np.bincount(inv, weights=cnt_area * weights, minlength=m)
    if wall_area == "normal":
        area = normal
    elif wall_area in ("vector", "auto"):
        S = np.stack([np.bincount(inv, weights=vec[:, k], minlength=m) for k in range(dim)],
                     axis=1)
        area = np.linalg.norm(S, axis=1)
        # a wall whose faces cancel (a patch folded back on itself): keep its count
        tiny = area <= 1e-12 * count
        area[tiny] = count[tiny]
        if wall_area == "auto":  # a curved wall: its vector area falls short of its area
            curved = tiny | (area < (1.0 - CURVED_WALL) * normal)
            area[curved] = normal[curved]
    else:
        area = count
    return edges, offset, area, count


def _check_connected(edges, n, cells):
    """Raise unless every cell touches another and the cells form one connected tissue."""
    import scipy.sparse
    import scipy.sparse.csgraph

    deg = np.bincount(edges.ravel(), minlength=n)
    if np.any(deg == 0):
        k = int(np.argmin(deg))
        raise ValueError(f"labels: cell {int(cells[k])} touches no other cell")
    adj = scipy.sparse.coo_matrix((np.ones(edges.shape[0]), (edges[:, 0], edges[:, 1])),
                                  shape=(n, n))
    ncomp, comp = scipy.sparse.csgraph.connected_components(adj, directed=False)
    if ncomp > 1:
        sizes = np.bincount(comp)
        small = int(np.argmin(sizes))
        members = cells[comp == small][:5].tolist()
        raise ValueError(f"labels: the cells form {ncomp} groups that touch each other "
                         f"nowhere (e.g. labels {members} touch none of the others)")


def cell_outlines(idx, n, spacing):
    """Counter-clockwise outline of each cell of a 2D image of cell indices, ``[L]``.

    Parameters
    ----------
    idx : ndarray of int, shape (n0, n1)
        Cell index per pixel, ``-1`` for background.
    n : int
        Number of cells (every index ``0..n-1`` occurs, each cell in one piece).
    spacing : ndarray, shape (2,)
        Pixel size along each axis, ``[L]``.

    Returns
    -------
    list of ndarray, shape (k, 2)
        Cell ``c``'s boundary: the longest level-1/2 contour of its indicator, pixel
        ``(i0, i1)`` centred at ``(i + 1/2) * spacing``.
    """
    import scipy.ndimage
    from skimage.measure import find_contours

    outlines = []
    for c, box in enumerate(scipy.ndimage.find_objects(idx + 1, max_label=n)):
        # one pixel of margin so that the contour of a cell on the border closes
        mask = np.pad(idx[box] == c, 1).astype(np.float64)
        q = max(find_contours(mask, 0.5), key=len)[:-1]
        q = (q - 1.0 + [box[0].start, box[1].start] + 0.5) * spacing
        x, y = q[:, 0], q[:, 1]
        if np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)) < 0.0:
            q = q[::-1]
        outlines.append(np.ascontiguousarray(q))
    return outlines


def _background_normals(bg, h, smoothing):
    """Unit-free normals ``grad(G * 1_background)`` at every voxel, shape (dim, ...)."""
    import scipy.ndimage

    f = bg.astype(np.float64)
    out = np.empty((bg.ndim,) + bg.shape)
    for d in range(bg.ndim):
        order = [0] * bg.ndim
        order[d] = 1
        out[d] = scipy.ndimage.gaussian_filter(f, smoothing, order=order, mode="nearest") / h[d]
    return out


def voronoi_label_image(points, box, shape, *, periodic=False, first_label=1):
    """Rasterise the Voronoi tessellation of ``points`` in ``box`` into a label image.

    Each voxel gets the label ``first_label + k`` of the generator ``k`` nearest its centre
    (periodic: nearest image), so the image is the tessellation of
    :func:`cellnet.voronoi_tissue` with the same points sampled at the voxel centres. The
    image is indexed as :func:`from_label_image` reads it (``(row, col) = (y, x)``, or
    ``(z, y, x)``), so ``from_label_image(image, spacing=...)`` gives back the tessellation
    in the points' coordinates.

    Parameters
    ----------
    points : array_like, shape (n, dim)
        Generators inside the box, ``(x, y[, z])``, ``[L]``.
    box : sequence of dim floats
        Side lengths along ``x, y[, z]``, ``[L]``.
    shape : sequence of dim ints
        The image's array shape, ``(n_y, n_x)`` or ``(n_z, n_y, n_x)`` (voxel size
        ``box / shape[::-1]`` along ``x, y[, z]``).

    Returns
    -------
    ndarray of int32, shape ``shape``
    """
    import scipy.spatial

    pts = np.asarray(points, dtype=np.float64)
    box = np.asarray(box, dtype=np.float64)
    image_shape = tuple(int(s) for s in shape)
    shape = image_shape[::-1]  # voxels along x, y[, z]
    h = box / np.array(shape)
    axes = [(np.arange(s) + 0.5) * h[d] for d, s in enumerate(shape)]
    tree = scipy.spatial.cKDTree(pts, boxsize=box if periodic else None)
    out = np.empty(shape, dtype=np.int32)
    # slab by slab along axis 0 to bound memory
    rest = np.stack(np.meshgrid(*axes[1:], indexing="ij"), axis=-1).reshape(-1, len(shape) - 1)
    for i, x0 in enumerate(axes[0]):
        q = np.column_stack([np.full(rest.shape[0], x0), rest])
        _, k = tree.query(q, workers=-1)
        out[i] = (k + first_label).reshape(shape[1:])
    return np.ascontiguousarray(out.transpose(tuple(range(len(shape)))[::-1]))


# ------------------------------------------------------------------------------------------
# reading label-image files
# ------------------------------------------------------------------------------------------

#: ``builtin:NAME`` label images shipped with the package: name -> file
BUILTIN_IMAGES = {"meristem": pathlib.Path(__file__).parents[1] / "data" / "meristem_2d.npz"}


#: micrometres per unit of the length units TIFF metadata name (ImageJ's ``unit``, OME's
#: ``PhysicalSizeXUnit``, the TIFF ``ResolutionUnit`` centimetre)
_UM_PER_UNIT = {"um": 1.0, "\u00b5m": 1.0, "\u03bcm": 1.0, "micron": 1.0, "microns": 1.0,
                "micrometer": 1.0, "micrometre": 1.0, "nm": 1e-3, "nanometer": 1e-3,
                "mm": 1e3, "millimeter": 1e3, "cm": 1e4, "centimeter": 1e4, "m": 1e6}


def _tiff_spacing(tif, ndim):
    """The pixel size ``(..., y, x)`` in micrometres that a TIFF file records, or None.

    In this order: OME-TIFF's ``PhysicalSizeX/Y/Z`` (with their units, micrometres by
    default); ImageJ's resolution tags (pixels per ImageJ ``unit``) and its ``spacing`` (the
    z step of a stack); plain resolution tags in pixels per centimetre (``ResolutionUnit``
    3), or without a unit (``ResolutionUnit`` 1, as pipelines write pixels per micrometre:
    taken as micrometres). None where the file records no physical size: no tags, a unit
    that is no length (ImageJ's ``pixel``), resolution tags in dots per inch (TIFF's
    default unit: a display resolution such as 72 dpi, not a microscope's pixel), or a
    stack without its z step.
    """
    ome = _ome_spacing(tif, ndim)
    if ome is not None:
        return ome
    tags = tif.pages[0].tags
    size = []
    for name in ("YResolution", "XResolution"):
        tag = tags.get(name)
        if tag is None:
            return None
        num, den = tag.value
        if not num or not den:
            return None
        size.append(den / num)
    ij = tif.imagej_metadata or {}
    if ij:
        # ImageJ writes micrometres as the escape text "\\u00B5m"
        unit = str(ij.get("unit", "")).strip().lower().replace("\\u00b5", "\u00b5")
        factor = _UM_PER_UNIT.get(unit)
    else:
        res_unit = tags.get("ResolutionUnit")
        factor = {1: 1.0, 3: 1e4}.get(int(res_unit.value) if res_unit is not None else 2)
        if factor == 1.0 and size == [1.0, 1.0]:  # tifffile's placeholder: nothing recorded
            factor = None
    if factor is None:
        return None
    size = [s * factor for s in size]
    if ndim == 2:
        return np.array(size)
    z = ij.get("spacing") if ndim == 3 else None
    if z is None:
        return None
    return np.array([float(z) * factor] + size)


def _ome_spacing(tif, ndim):
    """``PhysicalSize{Z,Y,X}`` of an OME-TIFF's first image in micrometres, or None."""
    import xml.etree.ElementTree as ET

    text = getattr(tif, "ome_metadata", None)
    if not text:
        return None
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return None
    pixels = next((e for e in root.iter() if e.tag.endswith("Pixels")), None)
    if pixels is None:
        return None
    size = []
    for axis in "ZYX"[3 - ndim:]:
        value = pixels.get(f"PhysicalSize{axis}")
        factor = _UM_PER_UNIT.get(pixels.get(f"PhysicalSize{axis}Unit", "\u00b5m").lower())
        if value is None or factor is None:
            return None
        size.append(float(value) * factor)
    return np.array(size)


def read_label_image(path):
    """A label image and its pixel size from a file.

    Parameters
    ----------
    path : str or path-like
        ``.npy`` (the labels), ``.npz`` (an array ``labels`` and optionally ``spacing``) or
        ``.tif``/``.tiff`` (needs :mod:`tifffile`; the pixel size from its resolution tags
        and, for a stack, ImageJ's ``spacing``); ``"builtin:meristem"`` reads the synthetic
        meristem image shipped with the package.

    Returns
    -------
    labels : ndarray of int (2D or 3D)
    spacing : ndarray (dim,) or None
        The pixel size along each axis ``[L]`` as the file records it (TIFF files: in
        micrometres, from OME-TIFF's or ImageJ's metadata or resolution tags per
        centimetre, see :func:`_tiff_spacing`), None when it does not (then
        :func:`cellnet.from_label_image` takes 1).

    Raises
    ------
    ValueError
        ``"path: ..."``: no such file, an unknown suffix, an ``.npz`` without ``labels``,
        or a TIFF file without :mod:`tifffile`.
    """
    text = os.fspath(path)
    if isinstance(text, str) and text.startswith("builtin:"):
        name = text[len("builtin:"):]
        if name not in BUILTIN_IMAGES:
            raise ValueError(f"path: unknown built-in image {text!r} (available: "
                             f"{', '.join('builtin:' + n for n in BUILTIN_IMAGES)})")
        p = BUILTIN_IMAGES[name]
    else:
        p = pathlib.Path(text)
    if not p.is_file():
        raise ValueError(f"path: no such file: {text}")
    suffix = p.suffix.lower()
    if suffix not in (".npy", ".npz", ".tif", ".tiff"):
        raise ValueError(f"path: expected a .npy, .npz or .tif file, got {text}")
    if suffix in (".tif", ".tiff"):
        try:
            import tifffile
        except ImportError as exc:
            raise ValueError(f"path: {text}: reading TIFF files needs tifffile "
                             "(pip install tifffile)") from exc
    key = "the array" if suffix == ".npy" else "the image"
    try:  # a damaged file: name the file and what was being read, whatever the reader raised
        if suffix == ".npy":
            return np.load(p, allow_pickle=False), None
        if suffix == ".npz":
            key = "the archive"
            with np.load(p, allow_pickle=False) as d:
                if "labels" not in d:
                    raise _Missing(f"path: {text}: expected an array 'labels' (found "
                                   f"{sorted(d.files)})")
                key = "its array 'labels'"
                labels = d["labels"]
                key = "its array 'spacing'"
                return labels, (d["spacing"] if "spacing" in d else None)
        with tifffile.TiffFile(p) as tif:
            labels = tif.asarray()
            key = "its pixel size tags"
            return labels, _tiff_spacing(tif, labels.ndim)
    except _Missing:
        raise
    except Exception as exc:  # noqa: BLE001 - numpy, zipfile and tifffile raise many kinds
        raise ValueError(f"path: {text}: cannot read {key} of this {suffix} file, damaged or "
                         f"not a label image ({type(exc).__name__}: {exc})") from exc


class _Missing(ValueError):
    """A readable file without the array a label image needs (passed on as it is)."""
