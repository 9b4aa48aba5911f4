"""Random tissues: Voronoi finite-size confidence intervals, random conductances vs EMA."""
import numpy as np
import pytest

from homogenisation.random_tissues import (confidence_interval, ema_conductance, ema_lognormal,
                                           random_conductance_study, voronoi_finite_size)


def test_confidence_interval():
    m, ci, sd = confidence_interval([1.0, 2.0, 3.0])
    assert m == 2.0 and abs(sd - 1.0) < 1e-15
    assert abs(ci - 4.3026527 / np.sqrt(3)) < 1e-7   # t_{0.975, 2} = 4.30265...


def test_ema_exact_for_uniform_and_limits():
    assert ema_conductance(np.full(10, 2.5)) == pytest.approx(2.5, rel=1e-15)
    g = np.array([1.0, 3.0])
    # z = 4, two equal-weight values: (1-x)/(1+x) + (3-x)/(3+x) = 0 -> x = sqrt(3)
    assert ema_conductance(g) == pytest.approx(np.sqrt(3.0), rel=1e-13)
    assert ema_conductance(g, z=2) == pytest.approx(1.5, rel=1e-13)      # harmonic mean
    assert 1.5 < ema_conductance(g, z=6) < 2.0                          # -> arithmetic as z grows
    # lognormal on the square lattice: symmetric under g -> 1/g, EMA = median exactly
    assert ema_lognormal(0.8) == pytest.approx(1.0, rel=1e-12)
    assert ema_lognormal(0.8, z=6) > 1.0
    with pytest.raises(ValueError):
        ema_conductance([1.0, -1.0])


def test_ema_uniform_lattice_is_exact():
    r = random_conductance_study(6, 0.0, 2)
    assert abs(r["mean"] - 1.0) < 1e-12 and abs(r["ema"] - 1.0) < 1e-12


@pytest.mark.parametrize("sigma", [0.25, 0.5])
def test_ema_close_for_mild_disorder(sigma):
    r = random_conductance_study(12, sigma, 6)
    assert abs(r["relative_difference"]) < 0.03
    assert abs(r["mean"] - r["ema"]) < r["ci"] + 0.01
    assert abs(r["mean"] / r["ema_samples"] - 1) < 0.01     # EMA of each sample's own bonds
    lo, up = r["bounds"]
    assert lo <= r["mean"] <= up


def test_ema_two_valued_asymmetric():
    r = random_conductance_study(12, 0.0, 6, distribution="discrete", values=[1.0, 4.0],
                                 probs=[0.7, 0.3])
    assert abs(r["relative_difference"]) < 0.03


def test_voronoi_ci_shrinks_with_size():
    for lloyd in (0, 3):
        rows = voronoi_finite_size([16, 144], 6, lloyd_iterations=lloyd)
        assert rows[1]["ci"] < rows[0]["ci"]
        assert rows[1]["anisotropy"] < rows[0]["anisotropy"]
        for r in rows:
            assert r["mean"] < r["voigt"]
            assert abs(r["l"] - 1 / np.sqrt(r["n_cells"])) < 1e-15
    # Lloyd-relaxed tissues are closer to the hexagonal prefactor 1 than Poisson ones
    poisson = voronoi_finite_size([144], 6)[0]
    lloyd = voronoi_finite_size([144], 6, lloyd_iterations=5)[0]
    assert 1.0 < lloyd["mean"] < poisson["mean"] < 1.2


def test_voronoi_3d_prefactor_rows():
    rows = voronoi_finite_size([20, 80], 3, dim=3)
    for r in rows:
        assert r["dim"] == 3
        assert abs(r["l"] - r["n_cells"] ** (-1 / 3)) < 1e-15
        assert 1.0 < r["mean"] < r["voigt"]
    assert rows[1]["ci"] < rows[0]["ci"]
    with pytest.raises(ValueError, match="^dim: must be 2 or 3"):
        voronoi_finite_size([20], 2, dim=1)
