"""Regular tissues: chains of cells and square, hexagonal and cubic lattices (bounded or
periodic), each with its cell complex. Conventions as :mod:`cellnet.tissues.network`."""

from __future__ import annotations

import functools

import numpy as np

from .network import (
    CellNetwork,
    _canonical,
    _check_positive_scalar,
    _check_size,
    _check_values,
)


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
