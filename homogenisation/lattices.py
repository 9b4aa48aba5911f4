r"""Periodic unit cells beyond square/hexagonal/cubic, as :class:`cellnet.CellNetwork` s.

Every builder returns a *periodic* network of ``reps`` primitive periods (a supercell, so
that node-displacement and random-conductance tests have several cells per period) with
exact wall areas (2D: wall lengths, unit thickness), centre distances and cell volumes
(2D: areas). Conventions as in :mod:`homogenisation.permeability`: wall conductance
``g_b = kappa A_b``; for one node per primitive period the corrector vanishes and
``K = (1/|period|) sum_b kappa A_b d_b (x) d_b`` (the Voigt value).

Closed forms (uniform ``kappa``; derived in each builder's docstring, checked to 1e-12 in
``tests/homogenisation/test_lattices.py``):

============================  =========================================  ====================
lattice                       ``K / kappa``                              ``l`` used
============================  =========================================  ====================
rectangular ``a x b``         ``diag(a, b)``                             ``a`` (x side)
triangular cells, side ``s``  ``(s/sqrt(3)) I = d I``                    ``d = s/sqrt(3)``
                                                                         (centre distance)
running bond ``b x c``        ``diag(b (1 + b/(4c)), c)``                ``c`` (brick height)
BCC / truncated octahedra     ``a (3 sqrt(3) + 2)/8 I``                  ``a`` (cube side)
============================  =========================================  ====================

The ``l`` column is each builder's own length, the one its closed form is simplest in. The
package's one cell size is ``l = (mean cell volume)^(1/dim)``
(:func:`homogenisation.cell_size`); :func:`prefactor_per_cell_size` gives every prefactor
in that ``l`` (rectangular: ``sqrt(a b)``, triangular: ``(sqrt(3)/4)^(1/2) s``, brick:
``sqrt(b c)``, BCC: ``a / 2^(1/3)``). "Anisotropy" is ``K_max / K_min`` everywhere
(:func:`homogenisation.anisotropy`).

A general identity behind the isotropic cases: for a Voronoi cell whose wall centroids sit
at the bond midpoints, ``sum_walls A_b |d_b| n_b (x) n_b = |period| I`` per period
(divergence theorem), so with one uniform centre distance ``l`` and a vanishing corrector
``K = kappa l I``.

:func:`move_nodes` returns a copy of a network with displaced node positions and the same
walls (areas, conductances); the effective tensor must not change (the corrector absorbs
the displacement, ``chi_i -> chi_i - u_i``).
"""
from __future__ import annotations

import itertools
import math

import numpy as np

__all__ = ["rectangular_lattice", "triangular_cell_lattice", "brick_lattice",
           "bcc_lattice", "move_nodes", "LATTICE_PREFACTORS", "prefactor_per_cell_size"]


def _reps(reps, dim):
    if np.isscalar(reps):
        reps = (int(reps),) * dim
    reps = tuple(int(r) for r in reps)
    if len(reps) != dim or min(reps) < 1:
        raise ValueError(f"reps: expected {dim} integers >= 1, got {reps}")
    return reps


def _positive(name, x):
    from cellnet.numerics.validation import scalar

    x = scalar(name, x)
    if not (math.isfinite(x) and x > 0):
        raise ValueError(f"{name}: must be finite and > 0, got {x}")
    return x


def _from_motif(pos, lattice, bonds, volume, reps):
    """Replicate a primitive motif into a periodic supercell ``CellNetwork``.

    ``pos`` (nm, dim) motif positions, ``lattice`` (dim, dim) primitive period vectors
    (rows), ``bonds`` list of ``(i, j, offset, area, distance)`` (each wall of one period
    once: ``j`` sits at ``pos[j] + offset @ lattice``), ``volume`` (nm,), ``reps``.
    """
    from cellnet import CellNetwork

    pos = np.asarray(pos, float)
    lattice = np.asarray(lattice, float)
    nm, dim = pos.shape
    reps = np.asarray(reps, int)
    cells = list(itertools.product(*[range(r) for r in reps]))
    index = {c: t for t, c in enumerate(cells)}
    n = nm * len(cells)
    position = np.empty((n, dim))
    vol = np.empty(n)
    for t, c in enumerate(cells):
        position[t * nm:(t + 1) * nm] = pos + np.asarray(c) @ lattice
        vol[t * nm:(t + 1) * nm] = volume
    edges, offs, areas, dists = [], [], [], []
    for t, c in enumerate(cells):
        for i, j, o, a, d in bonds:
            tgt = np.asarray(c) + np.asarray(o)
            sup, wrapped = np.divmod(tgt, reps)
            edges.append((t * nm + i, index[tuple(int(w) for w in wrapped)] * nm + j))
            offs.append(sup)
            areas.append(a)
            dists.append(d)
    super_lattice = lattice * reps[:, None]
    return CellNetwork(vol, position, np.array(edges), np.array(areas), np.array(dists),
                       periodic=True, lattice_vectors=super_lattice, offset=np.array(offs))


def rectangular_lattice(a=1.0, b=1.0, reps=(1, 1)):
    r"""Rectangular cells ``a`` (along x) by ``b`` (along y), one per period.

    Walls: the x-wall (normal x) has length ``b``, centre distance ``a``; the y-wall length
    ``a``, distance ``b``. Cell area ``a b``. With ``chi = 0``:
    ``K = (kappa/(a b)) (b a^2 e_x e_x + a b^2 e_y e_y) = kappa diag(a, b)``, i.e.
    ``K/(kappa a) = diag(1, b/a)`` (``l = a``) and the anisotropy
    ``K_max/K_min = max(a, b)/min(a, b)`` (the aspect ratio; ``K_xx/K_yy = a/b``: flux is
    easier along the long side, which has fewer walls per length).
    """
    a, b = _positive("a", a), _positive("b", b)
    reps = _reps(reps, 2)
    bonds = [(0, 0, (1, 0), b, a), (0, 0, (0, 1), a, b)]
    return _from_motif([[0.5 * a, 0.5 * b]], [[a, 0.0], [0.0, b]], bonds, [a * b], reps)


def triangular_cell_lattice(side=1.0, reps=(1, 1)):
    r"""Equilateral triangular cells of side ``s`` (the nodes form a honeycomb, 3 neighbours).

    Two cells per primitive period (an up and a down triangle), period vectors
    ``s (1, 0)`` and ``s (1/2, sqrt(3)/2)`` (area ``sqrt(3)/2 s^2``). Nodes at the centroids;
    neighbouring centroids are ``d = 2 x inradius = s/sqrt(3)`` apart, bond ``perpendicular``
    to the shared wall (length ``s``); cell area ``sqrt(3)/4 s^2 = 3 sqrt(3)/4 d^2``.
    The three bonds of each node are at 120 degrees, so ``sum_b g d_b = 0`` at every node and
    the corrector vanishes:
    ``K = (2/(sqrt(3) s^2)) kappa s (3/2) d^2 I = kappa d I = kappa s/sqrt(3) I``.
    So ``K/(kappa d) = I`` with ``l = d`` (centre distance), ``K/(kappa s) = I/sqrt(3)``.
    """
    s = _positive("side", side)
    reps = _reps(reps, 2)
    r3 = math.sqrt(3.0)
    d = s / r3
    lat = [[s, 0.0], [0.5 * s, 0.5 * r3 * s]]
    # up triangle (0,0),(s,0),(s/2, s sqrt3/2): centroid (s/2, s/(2 sqrt3));
    # down triangle (s,0),(3s/2, ..),(s/2, ..): centroid (s, s/sqrt3)
    pos = [[0.5 * s, s / (2 * r3)], [s, s / r3]]
    # up(0) neighbours: down(1) of the same period (across the right edge), down of period
    # (-1, 0)... check: down(1) at offset (-1, 0) sits at (0, s/sqrt3) (across the left edge),
    # down at offset (0, -1) sits at (s/2, -s/(2 sqrt3)) (across the bottom edge).
    bonds = [(0, 1, (0, 0), s, d), (0, 1, (-1, 0), s, d), (0, 1, (0, -1), s, d)]
    area = r3 / 4.0 * s * s
    return _from_motif(pos, lat, bonds, [area, area], reps)


def brick_lattice(length=2.0, height=1.0, reps=(1, 1)):
    r"""Running-bond bricks of length ``b`` (x) and height ``c`` (y), rows offset by ``b/2``.

    One brick per period, period vectors ``(b, 0)`` and ``(b/2, c)``; brick area ``b c``.
    Each brick has 6 walls: 2 horizontal neighbours (vertical walls of length ``c``, bond
    ``(+-b, 0)``, distance ``b``) and 4 vertical half-wall neighbours (horizontal walls of
    length ``b/2``, bonds ``(+-b/2, +-c)``, distance ``sqrt(b^2/4 + c^2)``). Per period:
    one horizontal wall and two half walls; with ``chi = 0``

        K = (kappa/(b c)) [c b^2 e_x e_x + (b/2)(2 (b/2)^2 e_x e_x + 2 c^2 e_y e_y)]
          = kappa diag(b (1 + b/(4 c)), c).

    ``K/(kappa c) = diag((b/c)(1 + b/(4c)), 1)`` with ``l = c`` (brick height); anisotropy
    ``K_max/K_min = K_xx/K_yy = (b/c)(1 + b/(4c))`` when that exceeds 1 (``5/4`` for square
    bricks ``b = c``: the half walls also carry x-flux, because the offset bonds have an
    x-component ``b/2``).
    """
    b, c = _positive("length", length), _positive("height", height)
    reps = _reps(reps, 2)
    dv = math.hypot(0.5 * b, c)
    lat = [[b, 0.0], [0.5 * b, c]]
    # up-right neighbour: offset (0, 1) -> (b/2, c); up-left: offset (-1, 1) -> (-b/2, c)
    bonds = [(0, 0, (1, 0), c, b), (0, 0, (0, 1), 0.5 * b, dv), (0, 0, (-1, 1), 0.5 * b, dv)]
    return _from_motif([[0.5 * b, 0.5 * c]], lat, bonds, [b * c], reps)


def bcc_lattice(a=1.0, reps=(1, 1, 1), conventional=False):
    r"""Body-centred-cubic nodes: truncated-octahedral cells (14 walls), cube side ``a``.

    The Voronoi cell of the BCC lattice is the truncated octahedron of edge
    ``e = a/(2 sqrt(2))`` and volume ``8 sqrt(2) e^3 = a^3/2``. Its 8 hexagonal faces face the
    nearest neighbours at ``(+-a/2, +-a/2, +-a/2)`` (distance ``sqrt(3) a/2``, face area
    ``(3 sqrt(3)/2) e^2 = 3 sqrt(3) a^2/16``); its 6 square faces face the second neighbours
    at ``+-a e_k`` (distance ``a``, area ``e^2 = a^2/8``). (Check: the surface is
    ``(6 + 12 sqrt(3)) e^2``; opposite squares are ``2 sqrt(2) e = a`` apart, opposite
    hexagons ``sqrt(6) e = sqrt(3) a/2``.)

    Primitive period vectors ``(a/2)(-1, 1, 1), (a/2)(1, -1, 1), (a/2)(1, 1, -1)`` (one node,
    volume ``a^3/2``), or with ``conventional=True`` the cube ``a I`` with 2 nodes (corner and
    centre). With ``chi = 0`` and per period 4 hexagonal and 3 square walls,
    ``sum_hex d d^T = a^2 I`` and ``sum_sq d d^T = a^2 I``:

        K = (2 kappa/a^3) (3 sqrt(3)/16 + 1/8) a^4 I = kappa a (3 sqrt(3) + 2)/8 I

    ``K/(kappa a) = (3 sqrt(3) + 2)/8 = 0.89951905...`` with ``l = a`` (cube side);
    ``K/(kappa l) = 2^(1/3) (3 sqrt(3) + 2)/8 = 1.13331...`` with ``l = V^(1/3)``; and
    ``K/(kappa l) = (3 sqrt(3) + 2)/(4 sqrt(3)) = 1.03867...`` with ``l = sqrt(3) a/2``
    (nearest-neighbour distance). The 7 walls per period (4 hex + 3 square) are the 14 faces
    of each cell, each shared by two cells.
    """
    a = _positive("a", a)
    reps = _reps(reps, 3)
    r3 = math.sqrt(3.0)
    Ah, As = 3 * r3 * a * a / 16.0, a * a / 8.0
    dh, ds = r3 * a / 2.0, a
    if not conventional:
        lat = 0.5 * a * np.array([[-1, 1, 1], [1, -1, 1], [1, 1, -1]], float)
        # nearest neighbours (a/2)(+-1, +-1, +-1): lattice coordinates of (a/2)(1,1,1) etc.
        inv = np.linalg.inv(lat)
        hexes = [(1, 1, 1), (-1, 1, 1), (1, -1, 1), (1, 1, -1)]
        squares = [(2, 0, 0), (0, 2, 0), (0, 0, 2)]
        bonds = []
        for vec, area, dist in [(v, Ah, dh) for v in hexes] + [(v, As, ds) for v in squares]:
            o = np.rint(0.5 * a * np.asarray(vec, float) @ inv).astype(int)
            bonds.append((0, 0, tuple(o), area, dist))
        return _from_motif([[0.0, 0.0, 0.0]], lat, bonds, [a ** 3 / 2.0], reps)
    lat = a * np.eye(3)
    bonds = []
    # hexagonal walls corner(0) -> centre(1): centre images at (a/2)(+-1,+-1,+-1) =
    # centre + offset with offset in {0, -1}^3
    for o in itertools.product((0, -1), repeat=3):
        bonds.append((0, 1, o, Ah, dh))
    for node in (0, 1):
        for k in range(3):
            o = [0, 0, 0]
            o[k] = 1
            bonds.append((node, node, tuple(o), As, ds))
    return _from_motif([[0.0, 0.0, 0.0], [0.5 * a] * 3], lat, bonds, [a ** 3 / 2.0] * 2, reps)


#: ``name -> (closed-form K/(kappa l) as a function of the builder's parameters, l)``.
LATTICE_PREFACTORS = {
    "rectangular": (lambda a=1.0, b=1.0: np.diag([1.0, b / a]), "a (x side)"),
    "triangular_cells": (lambda side=1.0: np.eye(2), "d = side/sqrt(3) (centre distance)"),
    "brick": (lambda length=2.0, height=1.0: np.diag(
        [(length / height) * (1.0 + length / (4.0 * height)), 1.0]), "c (brick height)"),
    "bcc": (lambda a=1.0: (3.0 * math.sqrt(3.0) + 2.0) / 8.0 * np.eye(3), "a (cube side)"),
}


#: ``name -> builder's own length l_b`` and cell volume, for :func:`prefactor_per_cell_size`.
_OWN_LENGTH = {
    "rectangular": lambda a=1.0, b=1.0: (a, a * b, 2),
    "triangular_cells": lambda side=1.0: (side / math.sqrt(3.0), math.sqrt(3.0) / 4 * side ** 2,
                                          2),
    "brick": lambda length=2.0, height=1.0: (height, length * height, 2),
    "bcc": lambda a=1.0: (a, a ** 3 / 2.0, 3),
}


def prefactor_per_cell_size(name, **params):
    """Closed-form ``K/(kappa l)`` of a lattice with the package's one cell size ``l``.

    ``l = (cell volume)^(1/dim)`` (:func:`homogenisation.cell_size`), not the builder's own
    length of :data:`LATTICE_PREFACTORS` (the two differ by ``l_b / l``).

    Parameters
    ----------
    name : {"rectangular", "triangular_cells", "brick", "bcc"}
    **params
        The builder's parameters (``a``, ``b``; ``side``; ``length``, ``height``; ``a``).

    Returns
    -------
    ndarray (dim, dim)
    """
    if name not in LATTICE_PREFACTORS:
        raise ValueError(f"name: expected one of {sorted(LATTICE_PREFACTORS)}, got {name!r}")
    for key, value in params.items():
        _positive(key, value)
    own, volume, dim = _OWN_LENGTH[name](**params)
    return LATTICE_PREFACTORS[name][0](**params) * own / volume ** (1.0 / dim)


def move_nodes(network, displacement):
    """Copy of a periodic ``network`` with node ``i`` moved by ``displacement[i]``.

    Walls, wall areas, offsets and volumes are kept (the conductances ``kappa A_b`` do not
    change); ``distance`` is recomputed as ``|bond vector|`` of the moved nodes. The bond
    vector of wall ``b`` changes by ``u_j - u_i``, which the periodic corrector absorbs
    (``chi_i -> chi_i - u_i``), so :func:`homogenisation.effective_permeability` is unchanged.
    """
    from cellnet import CellNetwork

    u = np.asarray(displacement, float)
    if u.shape != network.position.shape:
        raise ValueError(f"displacement: expected shape {network.position.shape}, got {u.shape}")
    pos = network.position + u
    e = network.edges
    bond = pos[e[:, 1]] + network.offset @ network.lattice_vectors - pos[e[:, 0]]
    return CellNetwork(network.volume, pos, e, network.wall_area, np.linalg.norm(bond, axis=1),
                       periodic=True, lattice_vectors=network.lattice_vectors,
                       offset=network.offset)
