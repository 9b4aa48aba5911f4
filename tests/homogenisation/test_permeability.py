"""Tests of the discrete periodic cell problem (homogenisation.permeability)."""
import numpy as np
import pytest

import cellnet
from cellnet.tissues.network import CellNetwork
from homogenisation import effective_permeability, wiener_bounds
from homogenisation.permeability import effective_permeability as _ep

TOL = 1e-12


def _psd(M, tol=1e-12):
    M = 0.5 * (M + M.T)
    return np.linalg.eigvalsh(M).min() >= -tol * max(1.0, np.abs(M).max())


@pytest.mark.parametrize("n, l, kappa", [(1, 1.0, 1.0), (3, 2.0, 0.5), (5, 0.3, 7.0)])
def test_periodic_chain(n, l, kappa):
    net = cellnet.chain(n, l, periodic=True)
    K = effective_permeability(net, kappa)
    assert K.shape == (1, 1)
    assert abs(K[0, 0] / (kappa * l) - 1.0) < TOL


@pytest.mark.parametrize("nx, ny", [(1, 1), (2, 3), (4, 4)])
@pytest.mark.parametrize("s", [1.0, 2.5])
def test_square_prefactor(nx, ny, s):
    kappa = 0.7
    K, chi = _ep(cellnet.square_lattice(nx, ny, s, periodic=True), kappa,
                 return_corrector=True)
    np.testing.assert_allclose(K / (kappa * s), np.eye(2), rtol=0, atol=TOL)
    np.testing.assert_allclose(chi, 0.0, atol=1e-12 * s)      # one node per primitive cell


@pytest.mark.parametrize("n", [1, 2])
def test_cubic_prefactor(n):
    s, kappa = 1.5, 2.0
    K, chi = _ep(cellnet.cubic_lattice(n, n, n, s, periodic=True), kappa,
                 return_corrector=True)
    np.testing.assert_allclose(K / (kappa * s), np.eye(3), rtol=0, atol=TOL)
    np.testing.assert_allclose(chi, 0.0, atol=1e-12 * s)


@pytest.mark.parametrize("nx, ny", [(1, 2), (3, 4)])
def test_hex_prefactor(nx, ny):
    # one-node formula: K = (1/A) (d/sqrt 3) kappa sum_{3 walls} d_b d_b^T,
    # A = sqrt(3)/2 d^2, sum = (3/2) d^2 I  ->  K = kappa d I  (prefactor 1, l = centre distance)
    d, kappa = 2.0, 0.3
    K, chi = _ep(cellnet.hex_lattice(nx, ny, d, periodic=True), kappa, return_corrector=True)
    A = np.sqrt(3) / 2 * d ** 2
    one_node = (1 / A) * (d / np.sqrt(3)) * kappa * 1.5 * d ** 2
    assert abs(one_node / (kappa * d) - 1.0) < TOL
    np.testing.assert_allclose(K / (kappa * d), np.eye(2), rtol=0, atol=TOL)
    np.testing.assert_allclose(chi, 0.0, atol=1e-12 * d)


def test_multi_node_square_equals_single():
    K1 = effective_permeability(cellnet.square_lattice(1, 1, 1.3, periodic=True), 0.4)
    K2 = effective_permeability(cellnet.square_lattice(5, 3, 1.3, periodic=True), 0.4)
    np.testing.assert_allclose(K2, K1, rtol=0, atol=TOL)


def test_layered_series_and_parallel():
    s, k1, k2 = 1.5, 1.0, 9.0
    for ny in (1, 3):
        net = cellnet.square_lattice(2, ny, s, periodic=True)
        d = net.bond_vectors()
        xwall = np.abs(d[:, 0]) > 0.5 * s
        col = net.edges[:, 0] % 2
        kappa = np.where(xwall, np.where(net.offset[:, 0] != 0, k2, k1),
                         np.where(col == 0, k1, k2))
        K = effective_permeability(net, kappa)
        harmonic = 2.0 / (1.0 / k1 + 1.0 / k2)
        arithmetic = 0.5 * (k1 + k2)
        assert abs(K[0, 0] / (s * harmonic) - 1) < TOL
        assert abs(K[1, 1] / (s * arithmetic) - 1) < TOL
        assert abs(K[0, 1]) < TOL * s * k2
        lower, upper = wiener_bounds(net, kappa)
        # Reuss-type bound is exact for series layering, Voigt for the parallel direction
        assert abs(lower[0, 0] - K[0, 0]) < 1e-12 * K[0, 0]
        assert abs(upper[1, 1] - K[1, 1]) < 1e-12 * K[1, 1]
        assert upper[0, 0] > K[0, 0] and lower[1, 1] < K[1, 1]


@pytest.mark.parametrize("net", [cellnet.square_lattice(4, 5, 1.0, periodic=True),
                                 cellnet.hex_lattice(4, 4, 1.0, periodic=True),
                                 cellnet.cubic_lattice(3, 3, 3, 1.0, periodic=True)],
                         ids=["square", "hex", "cubic"])
def test_random_kappa_bounds(net):
    rng = np.random.default_rng(3)
    kappa = rng.uniform(0.1, 5.0, net.n_walls)
    K = effective_permeability(net, kappa)
    lower, upper = wiener_bounds(net, kappa)
    assert np.array_equal(K, K.T)
    assert np.linalg.eigvalsh(K).min() > 0
    assert _psd(upper - K)
    assert _psd(K - lower)
    assert not np.allclose(K, upper)           # heterogeneity: strictly inside


def test_zero_kappa_walls():
    net = cellnet.square_lattice(3, 3, 1.0, periodic=True)
    kappa = np.ones(net.n_walls)
    kappa[0] = 0.0
    K = effective_permeability(net, kappa)
    lower, upper = wiener_bounds(net, kappa)
    assert _psd(upper - K) and _psd(K - lower)
    # all walls closed: no flow at all (every cell its own component)
    np.testing.assert_array_equal(effective_permeability(net, 0.0), np.zeros((2, 2)))


def test_node_displacement_invariance():
    net = cellnet.voronoi_tissue(40, box=(1.0, 1.5), seed=2)
    rng = np.random.default_rng(0)
    pos = net.position + rng.uniform(-0.03, 0.03, net.position.shape)
    moved = CellNetwork(net.volume, pos, net.edges, net.wall_area, net.distance,
                        net.outer_area, periodic=True, lattice_vectors=net.lattice_vectors,
                        offset=net.offset)
    assert np.array_equal(moved.edges, net.edges)
    assert not np.allclose(moved.bond_vectors(), net.bond_vectors())
    kappa = rng.uniform(0.2, 3.0, net.n_walls)
    for k in (1.0, kappa):
        K0, chi0 = _ep(net, k, return_corrector=True)
        K1, chi1 = _ep(moved, k, return_corrector=True)
        np.testing.assert_allclose(K1, K0, rtol=0, atol=1e-12 * np.abs(K0).max())
        # the corrector absorbs the displacement: x_i + chi_i is unchanged up to a constant
        shift = (pos + chi1) - (net.position + chi0)
        np.testing.assert_allclose(shift - shift[0], 0.0, atol=1e-10)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_voronoi_spd_below_voigt(seed):
    net = cellnet.voronoi_tissue(60, seed=seed, lloyd_iterations=1)
    K = effective_permeability(net, 2.0)
    lower, upper = wiener_bounds(net, 2.0)
    assert np.array_equal(K, K.T)
    assert np.linalg.eigvalsh(K).min() > 0
    assert _psd(upper - K)
    assert np.linalg.eigvalsh(upper - K).max() > 1e-3 * np.abs(K).max()   # strictly below
    np.testing.assert_allclose(lower, K, atol=1e-12 * np.abs(K).max())    # uniform kappa
    kappa = np.random.default_rng(seed).uniform(0.5, 2.0, net.n_walls)
    K = effective_permeability(net, kappa)
    lower, upper = wiener_bounds(net, kappa)
    assert _psd(upper - K) and _psd(K - lower)


def test_errors():
    with pytest.raises(ValueError, match="^network"):
        effective_permeability(cellnet.square_lattice(2, 2))
    with pytest.raises(ValueError, match="^network"):
        wiener_bounds(cellnet.chain(3))
    net = cellnet.square_lattice(2, 2, periodic=True)
    for bad in (-1.0, np.nan, np.inf, np.ones(3), np.ones((net.n_walls, 1))):
        with pytest.raises(ValueError, match="^kappa"):
            effective_permeability(net, bad)
        with pytest.raises(ValueError, match="^kappa"):
            wiener_bounds(net, bad)
    with pytest.raises(TypeError, match="^kappa"):
        effective_permeability(net, "abc")


def test_lazy_exports():
    import homogenisation
    assert set(homogenisation.__all__) >= {"effective_permeability", "wiener_bounds",
                                           "hydromechanical_length",
                                           "cells_per_hydromechanical_length"}
    with pytest.raises(AttributeError):
        homogenisation.does_not_exist
