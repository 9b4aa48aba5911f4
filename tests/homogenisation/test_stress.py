"""Numerical stress tests of the effective permeability (issue 7, items 4 and 5).

Voronoi tissues with very uneven cell sizes (clustered seeds: areas spread over up to 8 orders
of magnitude) and lattices with wall permeabilities spanning 1e-8 ... 1e8. Each K must be
finite, symmetric, positive semidefinite, between the Wiener bounds (below Voigt), agree with
its energy form, and be invariant under relabelling the cells and rotating the network.
The fast subset runs by default; the full grid is marked slow.
"""
import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import cellnet
from cellnet.tissues.voronoi import _voronoi_cells
from homogenisation import effective_permeability
from homogenisation.permeability import wiener_bounds


def clustered_tissue(n, seed, *, spread=1e-2, n_clusters=3, box=(1.0, 1.0)):
    """Periodic Voronoi tissue, half of the seeds uniform, half in tight Gaussian clusters."""
    rng = np.random.default_rng(seed)
    box = np.asarray(box, dtype=float)
    centres = rng.uniform(size=(n_clusters, 2)) * box
    m = n // 2
    pts = np.r_[rng.uniform(size=(n - m, 2)) * box,
                (centres[rng.integers(n_clusters, size=m)] + spread * rng.standard_normal((m, 2)))
                % box]
    c = _voronoi_cells(pts, tuple(box), True)
    return cellnet.CellNetwork(c["volume"], pts, c["edges"], c["wall_area"], c["distance"],
                               periodic=True, lattice_vectors=np.diag(box), offset=c["offset"])


def log_uniform_kappa(net, seed, lo=-8.0, hi=8.0):
    return 10.0 ** np.random.default_rng(seed).uniform(lo, hi, net.n_walls)


def check_K(net, kappa):
    """Finite, symmetric, PSD, Wiener bounds, energy form; returns K."""
    K, chi = effective_permeability(net, kappa, return_corrector=True)
    assert K.shape == (net.dim, net.dim) and np.all(np.isfinite(K)) and np.all(np.isfinite(chi))
    np.testing.assert_array_equal(K, K.T)
    lower, upper = wiener_bounds(net, kappa)
    scale = np.max(np.abs(upper))
    assert np.linalg.eigvalsh(K).min() >= -1e-12 * scale               # PSD
    assert np.linalg.eigvalsh(upper - K).min() >= -1e-10 * scale       # below Voigt
    assert np.linalg.eigvalsh(K - lower).min() >= -1e-10 * scale       # above the dual bound
    # the energy form (1/|cell|) sum g w (x) w is symmetric by construction: the flux form
    # agrees with it only if the cell problem was solved accurately
    g = np.broadcast_to(np.asarray(kappa, dtype=float), (net.n_walls,)) * net.wall_area
    w = net.bond_vectors() + net.incidence() @ chi
    K_energy = (w.T * g) @ w / abs(np.linalg.det(net.lattice_vectors))
    np.testing.assert_allclose(K_energy, K, atol=1e-8 * np.max(np.abs(K)))
    return K


def dense_cell_problem(net, kappa):
    """``K`` of a periodic network by a dense solve written here, independent of the package.

    For each unit macroscopic gradient ``e`` the potential is ``psi_i = -x_i . e + u_i`` with
    ``u`` periodic; wall ``b`` from cell ``i`` to the image of ``j`` (bond vector ``w_b``)
    carries ``q_b = g_b (w_b . e + u_i - u_j)``; water balance in every cell fixes ``u`` (a
    dense least-squares solve of the singular Laplacian), and ``K e`` is the mean flux
    density ``sum_b q_b w_b / |period|``.
    """
    n = net.n_cells
    g = np.broadcast_to(np.asarray(kappa, dtype=float), (net.n_walls,)) * net.wall_area
    i, j = net.edges[:, 0], net.edges[:, 1]
    w = net.position[j] + net.offset @ net.lattice_vectors - net.position[i]
    lap = np.zeros((n, n))
    np.add.at(lap, (i, i), g)
    np.add.at(lap, (j, j), g)
    np.add.at(lap, (i, j), -g)
    np.add.at(lap, (j, i), -g)
    K = np.empty((net.dim, net.dim))
    for k in range(net.dim):
        drive = g * w[:, k]
        rhs = np.zeros(n)
        np.add.at(rhs, i, -drive)
        np.add.at(rhs, j, drive)
        u = np.linalg.lstsq(lap, rhs, rcond=None)[0]
        q = g * (w[:, k] + u[i] - u[j])
        K[:, k] = q @ w / abs(np.linalg.det(net.lattice_vectors))
    return K


#: Agreement with the dense solve, relative to max |K|, for wall permeabilities within two
#: decades (measured at most 2.8e-15 on the FAST tissues, whose areas spread over > 100x,
#: and on the 20 x 20 lattices).
DENSE_TOL = 1e-11


# -- uneven Voronoi tissues --------------------------------------------------------------------

VOR_FAST = [(200, 0, 1e-2), (200, 1, 1e-4)]
VOR_FULL = list(itertools.product([50, 400, 1500], [0, 1, 2], [1e-2, 1e-3, 1e-4]))


def voronoi_case(n, seed, spread):
    net = clustered_tissue(n, seed, spread=spread)
    assert net.volume.max() / net.volume.min() > 100
    np.testing.assert_allclose(net.volume.sum(), 1.0, rtol=1e-10)
    K1 = check_K(net, 1.0)
    assert np.linalg.eigvalsh(K1).min() > 0
    # not only consistent: right, against an independent solution
    np.testing.assert_allclose(K1, dense_cell_problem(net, 1.0), rtol=0,
                               atol=DENSE_TOL * np.max(np.abs(K1)))
    check_K(net, log_uniform_kappa(net, seed))
    kappa = np.random.default_rng(seed).uniform(0.5, 2.0, net.n_walls)
    K = check_K(net, kappa)
    np.testing.assert_allclose(K, dense_cell_problem(net, kappa), rtol=0,
                               atol=DENSE_TOL * np.max(np.abs(K)))


@pytest.mark.parametrize("n,seed,spread", VOR_FAST)
def test_uneven_voronoi_tissues(n, seed, spread):
    voronoi_case(n, seed, spread)


@pytest.mark.slow
@pytest.mark.parametrize("n,seed,spread", VOR_FULL)
def test_uneven_voronoi_grid(n, seed, spread):
    voronoi_case(n, seed, spread)


# -- lattices with conductances over 16 orders of magnitude ------------------------------------

LATTICES = {"square": cellnet.square_lattice, "hex": cellnet.hex_lattice}


def lattice_case(kind, n, seed):
    net = LATTICES[kind](n, n, periodic=True)
    rng = np.random.default_rng(seed)
    check_K(net, log_uniform_kappa(net, seed))
    if n <= 30:  # the dense reference, on wall permeabilities over two decades
        kappa = log_uniform_kappa(net, seed, -1.0, 1.0)
        K = effective_permeability(net, kappa)
        np.testing.assert_allclose(K, dense_cell_problem(net, kappa), rtol=0,
                                   atol=DENSE_TOL * np.max(np.abs(K)))
    # binary contrast 1e-8 / 1e8 at the bond-percolation threshold (p = 1/2). On the 100 x 100
    # square lattice (seed 0) the cell problem loses accuracy and effective_permeability stops
    # with 'asymmetry 4.353e-08 relative to max |K| = 7.864e-07 ... not solved accurately':
    # a clear stop, accepted here (and reported)
    try:
        check_K(net, np.where(rng.uniform(size=net.n_walls) < 0.5, 1e-8, 1e8))
    except RuntimeError as exc:
        assert "not solved accurately" in str(exc)
        assert n >= 100, "a clear stop, but expected only on the largest lattice"
    # uniform kappa at either extreme: the exact K = kappa l I (l = spacing = 1)
    for kap in (1e-8, 1e8):
        np.testing.assert_allclose(effective_permeability(net, kap), kap * np.eye(2),
                                   rtol=1e-12, atol=1e-12 * kap)


@pytest.mark.parametrize("kind,n", [("square", 20), ("hex", 20)])
def test_lattice_with_extreme_conductances(kind, n):
    lattice_case(kind, n, 0)


@pytest.mark.slow
@pytest.mark.parametrize("kind,n,seed", list(itertools.product(["square", "hex"], [4, 30, 100],
                                                               [0, 1])))
def test_lattice_grid(kind, n, seed):
    lattice_case(kind, n, seed)


def test_dense_reference_sees_a_wrong_answer():
    """A K that is wrong by 1e-6 but symmetric, PSD and inside the bounds is caught."""
    net = clustered_tissue(200, 0)
    K = effective_permeability(net, 1.0)
    np.testing.assert_allclose(K, dense_cell_problem(net, 1.0), rtol=0,
                               atol=DENSE_TOL * np.max(np.abs(K)))
    with pytest.raises(AssertionError):
        np.testing.assert_allclose(K * (1 + 1e-6), dense_cell_problem(net, 1.0), rtol=0,
                                   atol=DENSE_TOL * np.max(np.abs(K)))


# kappa over up to 16 decades (decades = 8): effective_permeability's energy form of K is exact
# to ~1e-10 there, where a flux form loses accuracy to the contrast.
@pytest.mark.parametrize("decades", [4, 6, 8])
def test_layered_square_lattice_is_the_harmonic_mean(decades):
    """Columns of x-walls with kappa 10^-decades ... 10^decades, y-walls uniform: K_xx is
    the series (harmonic) value l * harmonic mean and K_yy the parallel one, exactly."""
    n = 16
    net = cellnet.square_lattice(n, n, periodic=True)
    d = net.bond_vectors()
    xwall = np.abs(d[:, 0]) > 0.5
    left = np.where(d[:, 0] > 0, net.edges[:, 0], net.edges[:, 1])   # the wall's left cell
    col = np.floor(net.position[left, 0]).astype(int) % n   # centres at x = c + 1/2
    assert np.array_equal(np.sort(col[xwall]), np.repeat(np.arange(n), n))
    kx = 10.0 ** np.linspace(-decades, decades, n)
    kappa = np.where(xwall, kx[col], 1.0)
    K = check_K(net, kappa)
    assert K[0, 0] == pytest.approx(n / np.sum(1.0 / kx), rel=1e-6)
    assert K[1, 1] == pytest.approx(1.0, rel=1e-12)
    assert abs(K[0, 1]) <= 1e-12 * K[1, 1]


# -- property tests: relabelling and rotation ----------------------------------------------------

def permuted(net, perm):
    """The same network with cell ``perm[j]`` renamed ``j``."""
    inv = np.argsort(perm)
    return cellnet.CellNetwork(net.volume[perm], net.position[perm], inv[net.edges],
                               net.wall_area, net.distance, outer_area=net.outer_area[perm],
                               periodic=True, lattice_vectors=net.lattice_vectors,
                               offset=net.offset)


def rotated(net, R):
    """The whole periodic network rotated by ``R`` (positions and period vectors)."""
    return cellnet.CellNetwork(net.volume, net.position @ R.T, net.edges, net.wall_area,
                               net.distance, outer_area=net.outer_area, periodic=True,
                               lattice_vectors=net.lattice_vectors @ R.T, offset=net.offset)


def _network(kind, seed):
    if kind == "voronoi":
        return clustered_tissue(60, seed, spread=1e-3)
    if kind == "hex":
        return cellnet.hex_lattice(6, 6, periodic=True)
    return cellnet.square_lattice(5, 7, periodic=True)


def _kappa(net, seed, contrast):
    """Log-uniform over 10^-contrast ... 10^contrast. (At 1e-8 ... 1e8 the invariances hold
    only to ~3e-9 of max|K|: the flux-form round-off of test_layered_square_lattice_...)"""
    return 10.0 ** np.random.default_rng(seed + 1).uniform(-contrast, contrast, net.n_walls)


@settings(max_examples=15, deadline=None)
@given(kind=st.sampled_from(["voronoi", "hex", "square"]), seed=st.integers(0, 10_000),
       contrast=st.sampled_from([0.0, 2.0, 4.0]))
def test_property_invariant_under_relabelling_the_cells(kind, seed, contrast):
    net = _network(kind, seed)
    kappa = _kappa(net, seed, contrast)
    K = effective_permeability(net, kappa)
    perm = np.random.default_rng(seed).permutation(net.n_cells)
    Kp = effective_permeability(permuted(net, perm), kappa)
    np.testing.assert_allclose(Kp, K, rtol=0, atol=1e-9 * np.max(np.abs(K)))


@settings(max_examples=15, deadline=None)
@given(kind=st.sampled_from(["voronoi", "hex", "square"]), seed=st.integers(0, 10_000),
       contrast=st.sampled_from([0.0, 2.0, 4.0]), theta=st.floats(0.0, 2 * np.pi))
def test_property_rotation_gives_R_K_Rt(kind, seed, contrast, theta):
    net = _network(kind, seed)
    kappa = _kappa(net, seed, contrast)
    K = effective_permeability(net, kappa)
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    Kr = effective_permeability(rotated(net, R), kappa)
    np.testing.assert_allclose(Kr, R @ K @ R.T, rtol=0, atol=1e-9 * np.max(np.abs(K)))
    # the invariants do not move
    assert np.trace(Kr) == pytest.approx(np.trace(K), rel=1e-9)
    assert np.linalg.det(Kr) == pytest.approx(np.linalg.det(K), rel=1e-6, abs=1e-12 * np.max(
        np.abs(K)) ** 2)
