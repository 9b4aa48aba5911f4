"""Exact permeability prefactors of the extra periodic lattices (homogenisation.lattices)."""
import math

import numpy as np
import pytest

from homogenisation import effective_permeability, wiener_bounds
from homogenisation.lattices import (LATTICE_PREFACTORS, bcc_lattice, brick_lattice,
                                     move_nodes, rectangular_lattice, triangular_cell_lattice)

R3 = math.sqrt(3.0)

# (builder, kwargs, l, closed-form K/(kappa l))
CASES = [
    (rectangular_lattice, dict(a=1.0, b=1.0), 1.0, np.eye(2)),
    (rectangular_lattice, dict(a=0.7, b=2.1, reps=(2, 3)), 0.7, np.diag([1.0, 3.0])),
    (triangular_cell_lattice, dict(side=1.0), 1.0 / R3, np.eye(2)),
    (triangular_cell_lattice, dict(side=2.5, reps=(3, 2)), 2.5 / R3, np.eye(2)),
    (brick_lattice, dict(length=2.0, height=1.0), 1.0, np.diag([3.0, 1.0])),
    (brick_lattice, dict(length=1.0, height=1.0, reps=(2, 2)), 1.0, np.diag([1.25, 1.0])),
    (brick_lattice, dict(length=3.0, height=0.5, reps=(2, 3)), 0.5,
     np.diag([6.0 * (1 + 1.5), 1.0])),
    (bcc_lattice, dict(a=1.0), 1.0, (3 * R3 + 2) / 8 * np.eye(3)),
    (bcc_lattice, dict(a=0.8, reps=(2, 1, 2)), 0.8, (3 * R3 + 2) / 8 * np.eye(3)),
    (bcc_lattice, dict(a=1.3, conventional=True), 1.3, (3 * R3 + 2) / 8 * np.eye(3)),
]


def _psd(M, tol=1e-12):
    return np.linalg.eigvalsh(0.5 * (M + M.T)).min() >= -tol * max(1.0, np.abs(M).max())


@pytest.mark.parametrize("builder,kw,l,pref", CASES)
def test_exact_prefactor(builder, kw, l, pref):
    for kappa in (1.0, 0.37):
        K = effective_permeability(builder(**kw), kappa=kappa)
        assert np.allclose(K, K.T, rtol=0, atol=1e-15)
        assert np.max(np.abs(K / (kappa * l) - pref)) < 1e-12, K / (kappa * l)


def test_prefactor_table_matches():
    net = brick_lattice(2.0, 1.0)
    assert np.allclose(effective_permeability(net), LATTICE_PREFACTORS["brick"][0](2.0, 1.0),
                       rtol=1e-12, atol=0)
    K = effective_permeability(rectangular_lattice(0.5, 2.0))
    assert np.allclose(K / 0.5, LATTICE_PREFACTORS["rectangular"][0](0.5, 2.0), rtol=1e-12)
    assert abs(LATTICE_PREFACTORS["bcc"][0]()[0, 0] - 0.8995190528383290) < 1e-15
    K = effective_permeability(triangular_cell_lattice(1.0))
    assert np.allclose(K * R3, LATTICE_PREFACTORS["triangular_cells"][0](), rtol=1e-12)


def test_geometry_tiles_space_and_walls_close():
    for net in (rectangular_lattice(0.7, 2.1, (2, 3)), triangular_cell_lattice(1.0, (2, 2)),
                brick_lattice(2.0, 1.0, (2, 2)), bcc_lattice(1.0, (2, 2, 2)),
                bcc_lattice(1.0, conventional=True)):
        vol = abs(np.linalg.det(net.lattice_vectors))
        assert abs(net.volume.sum() - vol) < 1e-12 * vol
        d = net.bond_vectors()
        assert np.allclose(np.linalg.norm(d, axis=1), net.distance, rtol=1e-14)
    # Voronoi identity for the Voronoi-type cells: sum_walls A |d| n n^T = |period| I
    for net in (rectangular_lattice(0.7, 2.1, (2, 3)), triangular_cell_lattice(1.0, (2, 2)),
                bcc_lattice(1.0, (2, 2, 2)), bcc_lattice(0.9, conventional=True)):
        d = net.bond_vectors()
        n = d / np.linalg.norm(d, axis=1)[:, None]
        M = (n.T * (net.wall_area * net.distance)) @ n
        vol = abs(np.linalg.det(net.lattice_vectors))
        assert np.allclose(M, vol * np.eye(net.dim), rtol=0, atol=1e-12 * vol)
    # truncated octahedron: 8 hexagons + 6 squares, surface (3/4 + 3 sqrt(3)/2) a^2
    net = bcc_lattice(1.0, (2, 2, 2))
    deg = np.bincount(net.edges.ravel(), minlength=net.n_cells)
    assert np.all(deg == 14)
    surf = np.bincount(net.edges.ravel(), weights=np.repeat(net.wall_area, 2))
    assert np.allclose(surf, 0.75 + 1.5 * R3, rtol=1e-14)
    # triangles: 3 walls; bricks: 6 walls of total length 2 (b + c)
    assert np.all(np.bincount(triangular_cell_lattice(1.0, (2, 2)).edges.ravel()) == 3)
    nb = brick_lattice(2.0, 1.0, (2, 2))
    surf = np.bincount(nb.edges.ravel(), weights=np.repeat(nb.wall_area, 2))
    assert np.allclose(surf, 2 * (2.0 + 1.0), rtol=1e-14)


def test_anisotropy():
    for a, b in [(1.0, 2.0), (3.0, 0.5)]:
        K = effective_permeability(rectangular_lattice(a, b))
        assert abs(K[0, 0] / K[1, 1] - a / b) < 1e-12 * a / b
        assert abs(K[0, 1]) < 1e-14
    for b, c in [(1.0, 1.0), (2.0, 1.0), (4.0, 0.5)]:
        K = effective_permeability(brick_lattice(b, c))
        ratio = (b / c) * (1 + b / (4 * c))
        assert abs(K[0, 0] / K[1, 1] - ratio) < 1e-12 * ratio
        assert abs(K[0, 1]) < 1e-14
    # the isotropic ones stay isotropic when rotated copies are compared: K = k I exactly
    for net in (triangular_cell_lattice(1.0), bcc_lattice(1.0)):
        K = effective_permeability(net)
        assert np.max(np.abs(K - K[0, 0] * np.eye(net.dim))) < 1e-14


@pytest.mark.parametrize("net", [rectangular_lattice(1.0, 2.0, (3, 2)),
                                 triangular_cell_lattice(1.0, (2, 3)),
                                 brick_lattice(2.0, 1.0, (2, 3)),
                                 bcc_lattice(1.0, (2, 2, 1)),
                                 bcc_lattice(1.0, (1, 1, 2), conventional=True)])
def test_invariance_when_nodes_move(net):
    rng = np.random.default_rng(3)
    kappa = rng.uniform(0.2, 2.0, net.n_walls)
    K0 = effective_permeability(net, kappa=kappa)
    Ku0 = effective_permeability(net)
    # displacements up to 0.15 of the smallest centre distance: nodes stay inside their cells
    u = rng.uniform(-1, 1, net.position.shape) * 0.15 * net.distance.min()
    moved = move_nodes(net, u)
    assert np.max(np.abs(moved.position - net.position)) > 0
    for kap, ref in ((kappa, K0), (1.0, Ku0)):
        K = effective_permeability(moved, kappa=kap)
        assert np.max(np.abs(K - ref)) < 1e-12 * np.abs(ref).max()
    # the Voigt bound does change with the node positions (it is only a bound)
    _, up = wiener_bounds(moved)
    assert _psd(up - Ku0)


@pytest.mark.parametrize("net", [rectangular_lattice(1.0, 2.0, (3, 2)),
                                 triangular_cell_lattice(1.0, (2, 3)),
                                 brick_lattice(2.0, 1.0, (2, 3)),
                                 bcc_lattice(1.0, (2, 2, 1))])
def test_bounds(net):
    # uniform kappa, one node per primitive period: K equals the Voigt value
    lo, up = wiener_bounds(net, kappa=0.5)
    K = effective_permeability(net, kappa=0.5)
    assert np.max(np.abs(up - K)) < 1e-12 * np.abs(K).max()
    assert np.max(np.abs(lo - K)) < 1e-12 * np.abs(K).max()
    rng = np.random.default_rng(7)
    kappa = np.exp(rng.normal(0.0, 0.8, net.n_walls))
    lo, up = wiener_bounds(net, kappa=kappa)
    K = effective_permeability(net, kappa=kappa)
    assert _psd(up - K) and _psd(K - lo)
    assert np.trace(up - K) > 1e-6 and np.trace(K - lo) > 1e-6  # strictly inside


def test_bad_input():
    with pytest.raises(ValueError, match="a:"):
        rectangular_lattice(a=0.0)
    with pytest.raises(ValueError, match="reps"):
        brick_lattice(reps=(0, 1))
    with pytest.raises(ValueError, match="displacement"):
        move_nodes(bcc_lattice(), np.zeros((2, 3)))
