"""The experimenter's measured permeability converging to the cell-problem value."""
import numpy as np
import pytest

import cellnet
from homogenisation import effective_permeability
from homogenisation.measured import measure_permeability, measured_permeability


@pytest.mark.parametrize("direction", [0, 1])
def test_square_lattice_exact_at_every_size(direction):
    # pinned faces give an exactly linear potential: both estimates are exact
    r = measured_permeability(lambda n: cellnet.square_lattice(n, n + 1, 2.0), [4, 8],
                              kappa=0.5, direction=direction, reference=2.0)
    assert np.all(r.error_interior < 1e-7)
    assert np.all(r.error_two_point < 1e-10)
    K = effective_permeability(cellnet.square_lattice(3, 3, 2.0, periodic=True), 0.5)
    assert abs(r.K_two_point[-1] / (K[direction, direction] / 0.5) - 1) < 1e-10


def test_flux_is_conserved_across_the_sample():
    res = measure_permeability(cellnet.hex_lattice(8, 8), direction=0)
    assert abs(res["Q_mid"] / res["Q"] - 1) < 1e-5        # Q from the bath loses digits
    assert res["n_bath"][0] == 8 and res["n_bath"][1] == 8  # one cell per row at each face


def test_hex_lattice_converges_monotonically():
    sizes = [4, 8, 16, 32]
    rx = measured_permeability(lambda n: cellnet.hex_lattice(n, n), sizes, direction=0,
                               periodic_builder=lambda n: cellnet.hex_lattice(n, n, periodic=True))
    ry = measured_permeability(lambda n: cellnet.hex_lattice(n, n), sizes, direction=1,
                               reference=1.0)
    np.testing.assert_allclose(rx.K_reference, 1.0, rtol=1e-12)
    for r in (rx, ry):
        assert np.all(np.diff(r.error_two_point) < 0)
    # zig-zag sides miss one diagonal wall per row pair: error exactly 1/(2n), order 1
    np.testing.assert_allclose(ry.error_two_point, 1 / (2 * np.array(sizes)), rtol=1e-5)
    assert abs(ry.rate_two_point - 1.0) < 0.01
    assert rx.error_two_point[-1] < 1.5e-3
    # the interior (core) estimate is nearly free of the face contact resistance
    assert np.all(np.diff(rx.error_interior) < 0)
    assert rx.error_interior[-1] < 1e-5 and ry.error_interior[-1] < 1e-7


def test_voronoi_within_seed_scatter():
    sizes, seeds = [6, 14], range(4)
    err = []
    for seed in seeds:
        r = measured_permeability(
            lambda n: cellnet.voronoi_tissue(n * n, box=(n, n), seed=seed, periodic=False),
            sizes,
            periodic_builder=lambda n: cellnet.voronoi_tissue(n * n, box=(n, n), seed=seed,
                                                              periodic=True))
        err.append(r.K_two_point / r.K_reference - 1)
    err = np.array(err)
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    assert rms[1] < rms[0]                       # scatter shrinks with the sample
    assert abs(err[:, 1].mean()) < 2 * err[:, 1].std(ddof=1)   # no bias beyond the scatter
    assert rms[1] < 0.08


def test_bad_input():
    with pytest.raises(ValueError, match="bounded"):
        measure_permeability(cellnet.square_lattice(4, 4, periodic=True))
    with pytest.raises(ValueError, match="direction"):
        measure_permeability(cellnet.square_lattice(4, 4), direction=2)
    with pytest.raises(ValueError, match="overlap"):
        measure_permeability(cellnet.square_lattice(1, 4))


def test_dirichlet_faces_are_exact():
    net = cellnet.voronoi_tissue(80, box=(4.0, 2.0), seed=3, periodic=False)
    res = measure_permeability(net, kappa=2.0, dpsi=0.2)
    psi = res["water_potential"]
    x = net.position[:, 0]
    lo, hi = x <= x.min() + 0.75 * np.sqrt(0.1), x >= x.max() - 0.75 * np.sqrt(0.1)
    np.testing.assert_array_equal(psi[lo], 0.1)
    np.testing.assert_array_equal(psi[hi], -0.1)
    # independent check: the same Dirichlet problem solved densely
    L = net.laplacian(2.0 * net.wall_area).toarray()
    free = ~(lo | hi)
    fixed_val = np.where(lo, 0.1, -0.1)
    dense = np.linalg.solve(L[np.ix_(free, free)], -L[np.ix_(free, ~free)] @ fixed_val[~free])
    np.testing.assert_allclose(psi[free], dense, rtol=1e-12, atol=1e-15)
    # conservation: the flux out of the - face crosses the mid-plane
    assert res["Q_mid"] == pytest.approx(res["Q"], rel=1e-12)
    assert res["K"] == res["K_interior"] and res["steady_state"] is None


def test_square_lattice_dirichlet_to_round_off():
    net = cellnet.square_lattice(9, 6, 2.0)
    res = measure_permeability(net, kappa=0.5)
    assert res["K_interior"] == pytest.approx(1.0, rel=1e-12)   # K = kappa * side
    assert res["K_two_point"] == pytest.approx(1.0, rel=1e-12)


def test_pin_flux_from_the_walls_even_at_a_huge_pin():
    # Q was k V (psi* - psi) at the bath cells: a tiny difference times a huge rate
    net = cellnet.hex_lattice(8, 8)
    exact = measure_permeability(net)
    for pin in (1e6, 1e12):
        res = measure_permeability(net, boundary="pin", pin_strength=pin)
        assert res["Q"] == pytest.approx(res["Q_mid"], rel=1e-10)
        assert res["K_interior"] == pytest.approx(exact["K_interior"], rel=1e-5)
        assert res["steady_state"] is not None


def test_given_face_sets():
    net = cellnet.square_lattice(6, 5)
    default = measure_permeability(net, direction=1)
    y = net.position[:, 1]
    lo, hi = np.flatnonzero(y < 1), y > 4
    given = measure_permeability(net, direction=1, face_cells=(lo, hi))
    assert given["K_interior"] == default["K_interior"]
    assert given["n_bath"] == (6, 6)
    with pytest.raises(ValueError, match=r"^face_cells: cell 0 is in both faces"):
        measure_permeability(net, face_cells=([0, 1], [0, 7]))
    with pytest.raises(ValueError, match=r"^face_cells\[1\]: holds no cell"):
        measure_permeability(net, face_cells=([0, 1], np.zeros(30, dtype=bool)))
    with pytest.raises(ValueError, match="^boundary: must be"):
        measure_permeability(net, boundary="robin")
