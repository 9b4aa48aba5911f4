"""Numerical stress tests: each case converges cleanly or stops with a reason, never quietly wrong.

The fast subset runs by default; the full grid is marked slow.
"""
import itertools
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import cellnet


def step_chain(n=40, lh=10.0, k=1.0, eps_star=0.01, psi_star=0.05, **kw):
    net = cellnet.chain(n)
    E = np.where(np.arange(n) < n // 2, 1.0, 0.5)
    return cellnet.Tissue(net, E=E, kappa=lh**2, k=k, psi_star=psi_star, eps_star=eps_star,
                          **kw)


def assert_clean(res):
    V = np.asarray(res.volume)
    assert np.all(np.isfinite(V)) and np.all(V > 0)
    assert abs(res.stats["water_balance_error"]) < 1e-10


def radau_reference(tissue, strain0, T):
    """The chain's volumes and grown volumes at ``T`` by scipy's Radau at rtol 1e-11.

    An independent solution: the right-hand side is written here from the model's equations
    (``p = E (V/G - 1)``, ``pi = 0``, wall flux ``kappa A (psi_j - psi_i)``, bulk supply
    ``k V (psi* - psi)``, growth ``G g(V/G)``), not taken from cellnet's kernels, and the
    integrator is another method (5th-order implicit Runge-Kutta, own step control).
    """
    from scipy.integrate import solve_ivp

    n = tissue.network.n_cells
    E, k, psi_star, eps_star = tissue.E, tissue.k, tissue.psi_star, tissue.eps_star
    inv_tau = 1.0 / tissue.tau
    cond = tissue.conductance
    green = tissue.growth == "green"

    def rhs(t, y):
        V, G = y[:n], y[n:]
        a = V / G
        psi = E * (a - 1.0)
        dV = k * V * (psi_star - psi)
        flux = cond * (psi[1:] - psi[:-1])  # into cell i from cell i + 1
        dV[:-1] += flux
        dV[1:] -= flux
        if green:
            g = np.maximum(a * a - (1.0 + eps_star) ** 2, 0.0) * 0.5 * inv_tau
        else:
            g = np.maximum(a - 1.0 - eps_star, 0.0) * inv_tau
        return np.concatenate([dV, G * g])

    G0 = np.asarray(tissue.network.volume, float)
    y0 = np.concatenate([G0 * (1.0 + strain0), G0])
    sol = solve_ivp(rhs, (0.0, T), y0, method="Radau", rtol=1e-11, atol=1e-14 * G0.mean(),
                    t_eval=[T])
    assert sol.success, sol.message
    return sol.y[:n, -1], sol.y[n:, -1]


#: What the default tolerance (rtol 1e-6 local error) must give against the tight Radau
#: reference after one tau: relative error of every cell's volume and grown volume
#: (measured at most 6.4e-8 over the FAST corners, both growth laws).
REFERENCE_TOL = 1e-6


def run_case(lh, k, T=1.0, check_reference=False, **kw):
    tissue = step_chain(lh=lh, k=k, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a conservation warning fails the case
        res = tissue.simulate((0.0, T), strain0=0.03, t_eval=[0.0, T], rtol=1e-6)
    assert_clean(res)
    if check_reference:  # not only clean: right, against an independent solution
        V_ref, G_ref = radau_reference(tissue, 0.03, T)
        np.testing.assert_allclose(res.volume[-1], V_ref, rtol=REFERENCE_TOL)
        np.testing.assert_allclose(res.grown_volume[-1], G_ref, rtol=REFERENCE_TOL)
    return res


FAST = [(0.01, 1.0), (1000.0, 1.0), (10.0, 0.0), (10.0, 1e4)]
FULL = list(itertools.product([0.01, 0.1, 1.0, 10.0, 100.0, 1000.0], [0.0, 1e-2, 1.0, 1e2, 1e4]))


@pytest.mark.parametrize("lh,k", FAST)
def test_stiffness_and_supply_extremes(lh, k):
    run_case(lh, k, check_reference=True)


@pytest.mark.parametrize("growth", ["linear", "green"])
def test_reference_sees_a_wrong_answer(growth):
    """The Radau reference is sharp enough to catch a 1e-4 error that conserves water."""
    tissue = step_chain(growth=growth)
    res = tissue.simulate((0.0, 1.0), strain0=0.03, t_eval=[0.0, 1.0], rtol=1e-6)
    V_ref, G_ref = radau_reference(tissue, 0.03, 1.0)
    np.testing.assert_allclose(res.volume[-1], V_ref, rtol=REFERENCE_TOL)
    wrong = tissue.simulate((0.0, 1.0 + 1e-3), strain0=0.03, t_eval=[0.0, 1.0 + 1e-3])
    with pytest.raises(AssertionError):
        np.testing.assert_allclose(wrong.grown_volume[-1], G_ref, rtol=REFERENCE_TOL)


@pytest.mark.slow
@pytest.mark.parametrize("lh,k", FULL)
def test_stiffness_and_supply_grid(lh, k):
    # every grid point against the independent reference (the full grid is the subsample
    # of the slow run; the default run checks the FAST corners)
    run_case(lh, k, check_reference=True)
    run_case(lh, k, growth="green", check_reference=True)


@pytest.mark.parametrize("offset", [-1e-9, 1e-9])
def test_threshold_just_around_the_base_pressure(offset):
    """eps* a hair above or below the Lockhart strain p0 = k psi*/(1+k): the ramp kinks."""
    p0 = 1.0 * 0.05 / 2.0
    res = run_case(10.0, 1.0, eps_star=p0 + offset, T=5.0)
    assert res.stats["steps"] < 500


def test_long_horizon_hundred_tau():
    res = run_case(10.0, 1.0, T=100.0)
    assert res.stats["steps"] < 2000


def lockhart_closed_form(t, a0, E, k, psi_star, eps_star):
    """Stretch and log grown volume of one Lockhart cell under bulk supply (tau = 1, active).

    ``d ln V/dt = k (psi* - E (a - 1))`` and ``d ln G/dt = a - 1 - eps*`` give the logistic
    ``a' = a (c - b a)``, ``c = k psi* + k E + 1 + eps*``, ``b = k E + 1``, so
    ``a(t) = c a0 e^{ct} / (c + b a0 (e^{ct} - 1))`` and
    ``ln G(t)/G0 = (1/b) ln((c + b a0 (e^{ct} - 1))/c) - (1 + eps*) t``.
    """
    c, b = k * psi_star + k * E + 1.0 + eps_star, k * E + 1.0
    log_den = c * t + math.log(b * a0) + math.log1p((c - b * a0) * math.exp(-c * t) / (b * a0))
    a = c * a0 * math.exp(c * t - log_den)
    return a, (log_den - math.log(c)) / b - (1.0 + eps_star) * t


@pytest.mark.parametrize("T", [1.0, 100.0])
@pytest.mark.parametrize("k", [1e-2, 1.0, 1e2])
def test_uniform_chain_against_the_closed_form(T, k):
    """A uniform chain is n identical Lockhart cells (no wall flux): the logistic closed form,
    including 100 tau of growth by a factor up to e^96."""
    E, psi_star, eps_star, a0 = 1.0, 0.05, 0.01, 1.03
    tissue = cellnet.Tissue(cellnet.chain(8), E=E, kappa=100.0, k=k, psi_star=psi_star,
                            eps_star=eps_star)
    res = tissue.simulate((0.0, T), strain0=a0 - 1.0, t_eval=[0.0, T], rtol=1e-6)
    a, log_g = lockhart_closed_form(T, a0, E, k, psi_star, eps_star)
    np.testing.assert_allclose(res.volume[-1] / res.grown_volume[-1], a, rtol=1e-6)
    # log of the grown volume (absolute: measured at most 3.6e-7 after 100 tau)
    np.testing.assert_allclose(np.log(res.grown_volume[-1]), log_g, rtol=0, atol=2e-6)


@pytest.mark.parametrize("first_step", [1e-14, 10.0])
def test_very_small_and_very_large_first_steps(first_step):
    tissue = step_chain()
    ref = tissue.simulate((0.0, 1.0), strain0=0.03, t_eval=[1.0], rtol=1e-8).volume[-1]
    res = tissue.simulate((0.0, 1.0), strain0=0.03, t_eval=[1.0], rtol=1e-8,
                          first_step=first_step)
    assert_clean(res)
    np.testing.assert_allclose(res.volume[-1], ref, rtol=1e-6)


def test_cells_driven_towards_zero_volume_stop_with_the_reason():
    tissue = step_chain(psi_star=-5.0)  # beyond what p >= -E can balance
    with pytest.raises(cellnet.IntegrationError, match="zero volume") as info:
        tissue.simulate((0.0, 2.0), strain0=0.0)
    partial = info.value.partial
    assert np.all(np.asarray(partial.volume) > 0)


def test_uneven_2d_tissue():
    """A Voronoi tissue with clustered seeds: cell areas spread over orders of magnitude."""
    rng = np.random.default_rng(4)
    net = cellnet.voronoi_tissue(80, box=(4.0, 4.0), seed=4, periodic=False)
    areas = net.volume
    assert areas.max() / areas.min() > 5
    tissue = cellnet.Tissue(net, kappa=rng.uniform(1.0, 100.0, net.n_walls), kappa_outer=1.0,
                            psi_outer=0.05, E=rng.uniform(0.5, 2.0, net.n_cells))
    res = tissue.simulate((0.0, 3.0), strain0=rng.uniform(0.0, 0.05, net.n_cells), rtol=1e-6)
    assert_clean(res)


# -- property tests on random networks --------------------------------------------------

@settings(max_examples=15, deadline=None)
@given(n=st.integers(2, 30), seed=st.integers(0, 10_000), lh=st.floats(0.1, 100.0))
def test_property_closed_chain_conserves_water(n, seed, lh):
    rng = np.random.default_rng(seed)
    tissue = cellnet.Tissue(cellnet.chain(n, rng.uniform(0.5, 2.0, n)),
                            E=rng.uniform(0.5, 2.0, n), kappa=lh**2 * rng.uniform(0.5, 2.0, n - 1),
                            eps_star=rng.uniform(0.0, 0.05, n))
    res = tissue.simulate((0.0, 2.0), strain0=rng.uniform(0.0, 0.1, n), t_eval=[0.0, 2.0])
    total = res.volume.sum(axis=1)
    assert abs(total[1] / total[0] - 1.0) < 1e-12


@settings(max_examples=10, deadline=None)
@given(n=st.integers(2, 20), seed=st.integers(0, 10_000))
def test_property_mirror_symmetric_chain_stays_symmetric(n, seed):
    rng = np.random.default_rng(seed)
    half = rng.uniform(0.5, 2.0, (n + 1) // 2)
    E = np.r_[half, half[: n // 2][::-1]]
    strain0 = np.r_[(h := rng.uniform(0.0, 0.1, (n + 1) // 2)), h[: n // 2][::-1]]
    tissue = cellnet.Tissue(cellnet.chain(n), E=E, kappa=25.0, k=1.0, psi_star=0.05)
    res = tissue.simulate((0.0, 1.0), strain0=strain0, t_eval=[1.0])
    np.testing.assert_allclose(res.volume[-1], res.volume[-1][::-1], rtol=1e-10)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10_000), factor=st.floats(1.05, 3.0))
def test_property_stiffer_cells_hold_higher_pressure(seed, factor):
    """Elastic steady state under bulk supply: stiffening every cell raises every pressure."""
    rng = np.random.default_rng(seed)
    n = 12
    net = cellnet.chain(n)
    E = rng.uniform(0.5, 2.0, n)
    kw = dict(kappa=4.0, k=rng.uniform(0.1, 1.0, n), psi_star=0.05, pi=0.2,
              osmolytes="conserved")
    soft = cellnet.Tissue(net, E=E, **kw).steady_state()
    stiff = cellnet.Tissue(net, E=E * factor, **kw).steady_state()
    # a stiffer wall takes up less water for the same potential: volume drops, pressure
    # (which balances the same potential against the osmotic pressure) does not fall
    assert np.all(stiff.volume <= soft.volume + 1e-15)
    assert np.all(stiff.pressure >= soft.pressure - 1e-15)


@pytest.mark.parametrize("eta", [0.9, 0.99])
def test_strong_softening(eta):
    """A stiffness step of 1 : (1 - eta), up to a hundredfold."""
    net = cellnet.chain(40)
    E = np.where(np.arange(40) < 20, 1.0, 1.0 - eta)
    tissue = cellnet.Tissue(net, E=E, kappa=100.0, k=1.0, psi_star=0.05, eps_star=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = tissue.simulate((0.0, 5.0), strain0=0.03, rtol=1e-7, t_eval=[0.0, 5.0])
    assert_clean(res)
    # the soft side takes up more water: its cells end longer than the stiff side's
    assert res.volume[-1][30] > res.volume[-1][10]
