"""Numerical stress tests of the continuum solvers (issue 7, items 4 and 5).

Each case either converges cleanly (water balance within the stated tolerance, everything finite,
positive lengths) or stops with an error that says what went wrong; none may return wrong
numbers quietly. The fast subset runs by default; the full grids are marked slow.

Rod units (nondimensional, paper Sec. 3): the cell size ``h`` is in units of ``L_h``, so
``L_h/l = 1/h``.
"""
import itertools
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import continuum
from continuum.rod import RodIntegrationError, step_stiffness

P_STAR, EPS_STAR, STRAIN0 = 0.05, 0.01, 0.03
BALANCE_TOL = 1e-9      # the rod's stated tolerance (check_conservation warns above it)


# ------------------------------------------------------------------------------------------
# the rod
# ------------------------------------------------------------------------------------------

def step_rod(h, k, eta=0.5, n=40, *, p_star=P_STAR, eps_star=EPS_STAR, **kw):
    """``n`` cells of size ``h`` (``L_h/l = 1/h``), stiffness step ``eta`` in the middle."""
    L = h * n
    return continuum.Rod(domain=(-L / 2, L / 2), n_cells=n, stiffness=step_stiffness(eta), k=k,
                         p_star=p_star, eps_star=eps_star, **kw)


def assert_clean(res, tol=BALANCE_TOL):
    """Finite, positive lengths, ordered faces, water balance held.

    The balance is measured against the larger of the initial and final rod lengths: the
    reported ``water_balance_error`` is relative to the *initial* length, which turns round-off
    into a spurious violation when the rod grows by orders of magnitude (see
    ``test_conservation_warning_does_not_fire_on_round_off``).
    """
    V, G = np.asarray(res.cell_length), np.asarray(res.grown_length)
    for name in ("cell_length", "grown_length", "p", "v", "s_faces", "inflow"):
        arr = np.asarray(getattr(res, name))
        assert np.all(np.isfinite(arr)), f"{name} not finite"
    assert np.all(V > 0) and np.all(G > 0), "non-positive length"
    assert np.all(np.diff(res.s_faces, axis=1) > 0), "faces out of order"
    L0, L1 = V[0].sum(), V[-1].sum()
    err = res.stats["water_balance_error"] * L0 / max(L0, L1)
    assert abs(err) < tol, f"water balance off by {err:.3e}"


def run(rod, T=1.0, *, strain0=STRAIN0, t_eval=None, **kw):
    """Simulate with every warning an error except the (separately tested) balance warning."""
    t_eval = [0.0, T] if t_eval is None else t_eval
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = rod.simulate((0.0, T), strain0=strain0, t_eval=t_eval, check_conservation=False,
                           **kw)
    assert_clean(res)
    return res


H_ALL = [100.0, 10.0, 1.0, 0.1, 0.01, 0.001]          # L_h/l = 0.01 ... 1000
K_ALL = [0.0, 1e-2, 1.0, 1e2, 1e4]
ETA_ALL = [0.0, 0.5, 0.9, 0.99]
FAST = [(100.0, 1.0, 0.5, "linear"), (0.001, 1.0, 0.5, "linear"), (1.0, 0.0, 0.99, "green"),
        (1.0, 1e4, 0.99, "green"), (0.01, 1e4, 0.9, "linear"), (10.0, 1e-2, 0.0, "green")]
FULL = list(itertools.product(H_ALL, K_ALL, ETA_ALL, ["linear", "green"]))


def radau_rod(h, k, eta, growth, T=1.0, n=40, strain0=STRAIN0):
    """Cell and grown lengths of :func:`step_rod` at ``T`` by scipy's Radau at rtol 1e-11.

    Independent of the rod's code: the right-hand side is written here from the equations of
    :mod:`continuum.rod` (``K = 1``, ``p_i = f_i (l_i/g_i - 1)``, face flux
    ``c_j (p_left - p_right)`` with ``c_j = 2/(l_left + l_right)`` of the current lengths, no
    flux at the ends, bulk ``k l_i (p* - p_i)``, growth ``g_i (eps_i - eps*)_+`` or
    ``g_i (alpha_i^2 - (1 + eps*)^2)_+/2``), and the integrator is another method.
    """
    from scipy.integrate import solve_ivp

    S0 = -0.5 * h * n + (np.arange(n) + 0.5) * h
    f = np.where(S0 >= 0.0, 1.0 - eta, 1.0)

    def rhs(t, y):
        l, g = y[:n], y[n:]
        a = l / g
        p = f * (a - 1.0)
        c = 2.0 / (l[:-1] + l[1:])
        flux = c * (p[:-1] - p[1:])  # from cell j to cell j + 1
        dl = k * l * (P_STAR - p)
        dl[:-1] -= flux
        dl[1:] += flux
        if growth == "green":
            rate = np.maximum(a * a - (1.0 + EPS_STAR) ** 2, 0.0) * 0.5
        else:
            rate = np.maximum(a - 1.0 - EPS_STAR, 0.0)
        return np.concatenate([dl, g * rate])

    y0 = np.concatenate([np.full(n, h * (1.0 + strain0)), np.full(n, h)])
    sol = solve_ivp(rhs, (0.0, T), y0, method="Radau", rtol=1e-11, atol=1e-14 * h,
                    t_eval=[T])
    assert sol.success, sol.message
    return sol.y[:n, -1], sol.y[n:, -1]


#: Relative error of every cell and grown length after one tau that the default rtol 1e-6
#: must meet against the independent Radau solution, per e-fold of growth: a local error
#: control keeps the error of ``ln g`` at a small multiple of rtol per e-fold (measured at
#: most 8e-8 on the FAST cases with under one e-fold, 1.5e-6 with 16.4 e-folds at k = 1e4,
#: eta = 0.99; in the full grid the largest is at h = 0.1, eta = 0.99, k = 0: 1.9e-6 with 0.1
#: e-fold, an integration error that converges with the tolerance, 4.5e-6 / 1.9e-6 / 4.0e-8 /
#: 3.2e-9 at rtol 1e-5 ... 1e-8). A global error of twice rtol is what a local control gives.
ROD_REFERENCE_TOL = 2.5e-6


def reference_tol(g_ref, g0):
    return ROD_REFERENCE_TOL * (1.0 + float(np.max(np.log(g_ref / g0))))


def rod_case(h, k, eta, growth):
    rod = step_rod(h, k, eta, growth=growth)
    res = run(rod)
    # not quietly wrong: the default tolerance agrees with an independent solution
    l_ref, g_ref = radau_rod(h, k, eta, growth)
    tol = reference_tol(g_ref, h)
    np.testing.assert_allclose(res.cell_length[-1], l_ref, rtol=tol)
    np.testing.assert_allclose(res.grown_length[-1], g_ref, rtol=tol)
    return res


def test_rod_reference_sees_a_wrong_answer():
    """A wrong softening (eta 0.5 instead of 0.5 + 1e-4) conserves water, passes every
    cleanliness check, and is caught by the independent reference."""
    l_ref, _ = radau_rod(1.0, 1.0, 0.5, "linear")
    np.testing.assert_allclose(run(step_rod(1.0, 1.0, 0.5)).cell_length[-1], l_ref,
                               rtol=ROD_REFERENCE_TOL)
    with pytest.raises(AssertionError):
        np.testing.assert_allclose(run(step_rod(1.0, 1.0, 0.5 + 1e-4)).cell_length[-1], l_ref,
                                   rtol=ROD_REFERENCE_TOL)


@pytest.mark.parametrize("h,k,eta,growth", FAST)
def test_rod_extremes(h, k, eta, growth):
    rod_case(h, k, eta, growth)


@pytest.mark.slow
@pytest.mark.parametrize("h,k,eta,growth", FULL)
def test_rod_grid(h, k, eta, growth):
    rod_case(h, k, eta, growth)


@pytest.mark.parametrize("method", ["BDF", "Radau"])
@pytest.mark.parametrize("h,k", [(100.0, 1e4), (0.001, 1.0)])
def test_rod_method_of_lines_agrees_at_the_extremes(h, k, method):
    rod = step_rod(h, k, 0.9)
    ref = run(rod, rtol=1e-10)
    res = run(rod, method=method, rtol=1e-8)
    np.testing.assert_allclose(res.cell_length[-1], ref.cell_length[-1], rtol=1e-5)


# the water-balance warning must compare against round-off, not fire on it
def test_conservation_warning_does_not_fire_on_round_off():
    rod = step_rod(1.0, 1e4, 0.99, growth="green")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rod.simulate((0.0, 1.0), strain0=STRAIN0, t_eval=[0.0, 1.0])


# -- thresholds a hair around the base pressure ----------------------------------------------

@pytest.mark.parametrize("offset", [-1e-9, 1e-9])
@pytest.mark.parametrize("k", [1e-2, 1.0, 1e4])
def test_threshold_just_around_the_base_pressure(offset, k):
    """eps* = p* -+ 1e-9: the base pressure p0 = (eps* + k p*)/(1+k) sits 1e-9 k/(1+k) above
    or below the threshold, so the ramp kinks right at the base state."""
    eps_star = P_STAR + offset
    p0 = (eps_star + k * P_STAR) / (1 + k)
    # uniform rod started at the base state: it must stay there (growing or elastic)
    uni = continuum.Rod(domain=(-20.0, 20.0), n_cells=40, k=k, p_star=P_STAR,
                        eps_star=eps_star)
    res = run(uni, 5.0, strain0=p0)
    assert np.max(np.abs(res.p - p0)) < 1e-8
    assert res.stats["steps"] < 100
    # with a stiffness step the kink sits inside the rod
    res = run(step_rod(1.0, k, 0.5, eps_star=eps_star), 5.0)
    assert res.stats["steps"] < 500


# -- requested steps --------------------------------------------------------------------------

@pytest.mark.parametrize("first_step", [1e-10, 1.0, 10.0, 1e3])
def test_rodas4_small_and_large_first_steps(first_step):
    rod = step_rod(1.0, 1.0)
    ref = run(rod, rtol=1e-8)
    res = run(rod, rtol=1e-8, first_step=first_step)
    np.testing.assert_allclose(res.cell_length[-1], ref.cell_length[-1], rtol=1e-6)


# the step-size floor follows a requested tiny first step instead of calling it a collapse
def test_rodas4_tiny_first_step_is_not_a_collapse():
    rod = step_rod(1.0, 1.0)
    ref = run(rod, rtol=1e-8)
    res = run(rod, rtol=1e-8, first_step=1e-14)
    np.testing.assert_allclose(res.cell_length[-1], ref.cell_length[-1], rtol=1e-6)


@pytest.mark.parametrize("method", ["BDF", "Radau", "LSODA"])
def test_method_of_lines_first_steps(method):
    rod = step_rod(1.0, 1.0)
    ref = run(rod, rtol=1e-8)
    res = run(rod, method=method, rtol=1e-8, first_step=1e-14)
    np.testing.assert_allclose(res.cell_length[-1], ref.cell_length[-1], rtol=1e-5)
    with pytest.raises(ValueError, match="first_step"):   # longer than the span: named
        rod.simulate((0.0, 1.0), method=method, first_step=10.0)


@pytest.mark.parametrize("method,fixed_step,T,rel", [
    ("rodas4", 1e-3, 1.0, 1e-8), ("rodas4", 0.1, 1.0, 1e-4), ("rodas4", 10.0, 100.0, 1e-2),
    ("btcs", 1e-3, 1.0, 1e-3), ("btcs", 0.1, 1.0, 5e-2), ("btcs", 10.0, 100.0, None)])
def test_fixed_steps_small_and_large(method, fixed_step, T, rel):
    """Fixed steps from 1e-3 to 10 tau: clean, and as accurate as their order allows (BTCS is
    first order: with 10 tau steps the lengths after 100 tau are up to 76% off, their
    logarithms up to 18%)."""
    rod = step_rod(1.0, 1.0)
    ref = run(rod, T, rtol=1e-10)
    res = run(rod, T, method=method, fixed_step=fixed_step)
    if rel is None:   # first order, a dt ~ 0.5: compare the logarithmic growth
        np.testing.assert_allclose(np.log(res.cell_length[-1] / rod.h),
                                   np.log(ref.cell_length[-1] / rod.h), rtol=0.25)
    else:
        np.testing.assert_allclose(res.cell_length[-1], ref.cell_length[-1], rtol=rel)


def test_btcs_too_long_fixed_step_names_the_step():
    """One BTCS step of 50 tau: Newton cannot stay physical; the error says to shorten it."""
    with pytest.raises(RodIntegrationError, match="reduce fixed_step") as info:
        step_rod(1.0, 1.0).simulate((0.0, 100.0), strain0=STRAIN0, method="btcs",
                                    fixed_step=50.0)
    ok = np.all(np.isfinite(info.value.partial.cell_length), axis=1)
    assert np.all(info.value.partial.cell_length[ok] > 0)


# -- long horizons ------------------------------------------------------------------------------

LONG = [(1.0, 1.0, "linear"), (0.01, 1.0, "green"), (100.0, 1e4, "linear"), (0.1, 0.0, "green")]


@pytest.mark.parametrize("h,k,growth", LONG[:2])
def test_long_horizon_hundred_tau(h, k, growth):
    rod = step_rod(h, k, 0.5, growth=growth)
    res = run(rod, 100.0)
    assert res.stats["steps"] < 2000
    bdf = run(rod, 100.0, method="BDF", rtol=1e-8)
    np.testing.assert_allclose(res.cell_length[-1], bdf.cell_length[-1], rtol=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("h,k,growth", LONG)
@pytest.mark.parametrize("eta", [0.5, 0.9])
def test_long_horizon_grid(h, k, growth, eta):
    rod = step_rod(h, k, eta, growth=growth)
    res = run(rod, 100.0, t_eval=np.linspace(0.0, 100.0, 11))
    assert res.stats["steps"] < 5000
    ref = run(rod, 100.0, rtol=1e-10, t_eval=np.linspace(0.0, 100.0, 11))
    np.testing.assert_allclose(res.cell_length, ref.cell_length, rtol=1e-4)
    # the stiff far end settles on the growing base pressure (eps* + k p*)/(1 + k) (linear law)
    if k > 0 and h <= 1.0 and growth == "linear":
        p0 = (EPS_STAR + k * P_STAR) / (1 + k)
        assert res.p[-1, 0] == pytest.approx(p0, rel=1e-3)


# -- cells driven towards zero volume ---------------------------------------------------------

ZERO = {  # name: (rod parameters, horizon)
    "bulk p*=-5": (dict(k=1.0, p_star=-5.0), 2.0),
    "dirichlet -5": (dict(left=("dirichlet", -5.0), right=("dirichlet", -5.0)), 2.0),
    # soft cells (f = 0.5) cannot reach psi = -0.9 (p >= -f); their stiff neighbours can, and
    # pull water out of the soft cell at the step through a bounded conductance: that cell
    # empties in finite time (t ~ 6.5)
    "bulk p*=-0.9": (dict(k=1.0, p_star=-0.9), 20.0),
}


def _partial_is_physical(exc):
    V = np.asarray(exc.partial.cell_length)
    ok = np.all(np.isfinite(V), axis=1)
    return ok.any() and np.all(V[ok] > 0)


def _zero_volume_run(which, method=None, **kw):
    params, T = ZERO[which]
    rod = continuum.Rod(domain=(-20.0, 20.0), n_cells=40, stiffness=step_stiffness(0.5),
                        **params, **kw)
    extra = dict(fixed_step=0.01) if method == "btcs" else {}
    return rod.simulate((0.0, T), strain0=0.0, method=method, **extra)


@pytest.mark.parametrize("which", list(ZERO))
def test_zero_volume_frozen_conductances_stop_with_the_reason(which):
    """hydraulics='cellular' runs cellnet's chain loop, which names the cause."""
    with pytest.raises(RodIntegrationError, match="zero volume") as info:
        _zero_volume_run(which, hydraulics="cellular")
    assert _partial_is_physical(info.value)


# BTCS names the physical cause (a non-positive length), not only a failed Newton iteration
@pytest.mark.parametrize("which", ["bulk p*=-5", "dirichlet -5", "bulk p*=-0.9"])
def test_zero_volume_btcs_stops_physical(which):
    with pytest.raises(RodIntegrationError, match="non-positive length") as info:
        _zero_volume_run(which, "btcs")
    assert _partial_is_physical(info.value)


# the Rodas4 rod names the emptying cell
@pytest.mark.parametrize("which", list(ZERO))
def test_zero_volume_rodas4_names_the_cause(which):
    with pytest.raises(RodIntegrationError, match="zero volume") as info:
        _zero_volume_run(which)
    assert _partial_is_physical(info.value)


# method-of-lines runs also stop at an emptying cell and name it
@pytest.mark.parametrize("method", ["BDF", "Radau"])
def test_zero_volume_method_of_lines_stops_physical(method):
    with pytest.raises(RodIntegrationError, match="zero volume") as info:
        _zero_volume_run("bulk p*=-5", method)
    assert _partial_is_physical(info.value)


# LSODA either stops with a physical partial result or returns positive lengths
def test_zero_volume_lsoda_does_not_return_negative_lengths():
    try:
        res = _zero_volume_run("bulk p*=-5", "LSODA")
    except RodIntegrationError as exc:
        assert _partial_is_physical(exc)
    else:
        assert np.all(res.cell_length > 0)


# ------------------------------------------------------------------------------------------
# steady self-similar solutions and tip growth
# ------------------------------------------------------------------------------------------

SS = dict(p_star=0.1, eps_star=0.05)


def check_steady(res):
    """Success with small residuals, or an unsuccessful result that says so (and warned)."""
    for name in ("s", "p", "v", "eps"):
        assert np.all(np.isfinite(getattr(res, name))), name
    if res.success:
        assert max(res.residual.values()) < 1e-6, res.residual
    else:
        assert res.message
    return res


def solve_ss(eta, k, **kw):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        res = continuum.self_similar(step_stiffness(eta), k=k, **{**SS, **kw})
    check_steady(res)
    warned = any(issubclass(x.category, RuntimeWarning) for x in w)
    assert warned == (not res.success)
    if res.success:
        assert abs(res.v_at_zero) < 1e-10
    return res


SS_FAST = [(0.99, 1e-3), (0.99, 1e4), (0.5, 1.0)]
SS_FULL = list(itertools.product([0.1, 0.5, 0.9, 0.99], [1e-3, 1e-1, 1.0, 1e2, 1e4]))


@pytest.mark.parametrize("eta,k", SS_FAST)
def test_self_similar_extremes(eta, k):
    res = solve_ss(eta, k)
    if k < 1e-2 and not res.success:
        # weak supply: the competition reaches beyond the default (-20, 20) and self_similar
        # says so (measured: 1.5e-3 off at eta = 0.99, k = 1e-3); a wide line converges
        assert "too short" in res.message
        res = solve_ss(eta, k, domain=(-80.0, 80.0))
    assert res.success


@pytest.mark.slow
@pytest.mark.parametrize("eta,k", SS_FULL)
def test_self_similar_grid(eta, k):
    res = solve_ss(eta, k)
    print(f"self_similar eta={eta} k={k}: success={res.success} residual="
          f"{max(res.residual.values()):.2e} crossings={res.crossings}")


@pytest.mark.parametrize("offset", [-1e-9, 1e-9])
@pytest.mark.parametrize("side", ["stiff", "soft"])
@pytest.mark.parametrize("k", [1e-3, 1.0, 1e4])
def test_self_similar_thresholds_near_the_base_pressure(side, offset, k):
    """eps* a hair around the base strain of either side (stiff: eps* = p*, soft:
    eps* = p* (1 - eta)); success, or an unsuccessful result that warned."""
    eta = 0.5
    eps_star = (SS["p_star"] if side == "stiff" else SS["p_star"] * (1 - eta)) + offset
    res = solve_ss(eta, k, eps_star=eps_star)
    print(f"self_similar {side} offset={offset} k={k}: success={res.success} "
          f"residual={max(res.residual.values()):.2e} message={res.message!r}")


# a domain too short for the far field: self_similar warns when an end is in the other regime
def test_self_similar_short_domain_is_not_quietly_wrong():
    s = np.linspace(-3.0, 3.0, 61)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        short = continuum.self_similar(step_stiffness(0.5), k=1e-3, **SS)
    long = continuum.self_similar(step_stiffness(0.5), k=1e-3, domain=(-80.0, 80.0), **SS)
    warned = any(issubclass(x.category, RuntimeWarning) for x in w)
    assert warned or np.max(np.abs(short.pressure(s) - long.pressure(s))) < 1e-6


def solve_tip(eta, k, **kw):
    kw = {**dict(sigma=1.0, eps_star=0.1, p_star=0.095), **kw}
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        res = continuum.tip_growth(k=k, eta=eta, method="full", **kw)
    assert all(np.isfinite(x) for x in (res.Sigma, res.v_inf, res.v_far))
    for name in ("s", "p", "v", "eps"):
        assert np.all(np.isfinite(getattr(res, name))), name
    warned = any(issubclass(x.category, RuntimeWarning) for x in w)
    if res.success:
        assert not warned
        if res.growing_zone:   # collocation tol 1e-8; ordinary cases reach <= 6e-8
            assert max(res.residual.values()) < 1e-5, res.residual
            assert 0.0 <= res.Sigma < res.s[-1] and res.v_inf >= 0.0
    else:
        assert warned and res.message
    return res


TIP_FAST = [(0.99, 1e-1), (0.99, 1e4), (0.1, 1e-3)]
TIP_FULL = list(itertools.product([0.1, 0.5, 0.9, 0.99], [1e-3, 1e-1, 1.0, 1e2, 1e4]))


@pytest.mark.parametrize("eta,k", TIP_FAST)
def test_tip_growth_extremes(eta, k):
    res = solve_tip(eta, k)
    assert res.success and res.Sigma > 0 and res.v_inf > 0


@pytest.mark.slow
@pytest.mark.parametrize("eta,k", TIP_FULL)
def test_tip_growth_grid(eta, k):
    """(eta=0.99, k=1e-3 fails cleanly: 'maximum number of mesh nodes is exceeded', ~40 s.)"""
    res = solve_tip(eta, k)
    print(f"tip_growth eta={eta} k={k}: success={res.success} Sigma={res.Sigma:.4g} "
          f"v_inf={res.v_inf:.4g} residual={max(res.residual.values()):.2e}")
    if k >= 1e2 and res.success:   # the exact k >> 1 limit of Sigma (docs/theory/errata.rst)
        assert res.Sigma == pytest.approx(math.log(eta * 0.1 / 0.005), rel=2e-2)


@pytest.mark.parametrize("eta", [0.5, 0.99])
def test_tip_growth_thresholds_near_the_base_pressure(eta):
    p_star = 0.095
    # eps* a hair above p*: a long growth zone ~ sigma log(eta eps*/(eps* - p*)), finite
    res = solve_tip(eta, 1.0, eps_star=p_star + 1e-9)
    assert res.success and 5.0 < res.Sigma < 20.0
    # a hair below p*: the base grows without bound, refused with the reason
    with pytest.raises(ValueError, match="p_star must be <= eps_star"):
        continuum.tip_growth(k=1.0, eta=eta, sigma=1.0, eps_star=p_star - 1e-9, p_star=p_star,
                             method="full")
    # a hair above the apex strain p*/(1 - eta): no growth zone, said so
    res = solve_tip(eta, 1.0, eps_star=p_star / (1 - eta) + 1e-9)
    assert not res.growing_zone and res.Sigma == 0.0 and "no growth zone" in res.message


# a vanishing growth zone: Sigma >= 0 and small, or reported as a failure (never Sigma < 0)
@pytest.mark.parametrize("eta", [0.5, 0.99])
def test_tip_growth_vanishing_growth_zone(eta):
    """eps* a hair below the apex strain: a tiny growth zone, Sigma >= 0 and small."""
    p_star = 0.095
    res = solve_tip(eta, 1.0, eps_star=p_star / (1 - eta) - 1e-9)
    if res.success:
        expect = (1 - eta) ** 2 * 1e-9 / (eta * p_star)
        assert res.Sigma == pytest.approx(expect, rel=0.05)


# ------------------------------------------------------------------------------------------
# the stem
# ------------------------------------------------------------------------------------------

def check_cylinder(sol, p_a):
    vals = [sol.zeta_dot, sol.mean_pressure, sol.central_pressure, sol.M_z, sol.a, sol.delta_T_z]
    assert np.all(np.isfinite(vals))
    for name in ("p", "r", "T_z", "alpha_z", "alpha_r"):
        assert np.all(np.isfinite(getattr(sol, name))), name
    assert sol.zeta_dot > 0 and sol.a > 0 and np.all(np.diff(sol.r) > 0)
    # the parabola of eqn steady-sol-stress and the free end caps
    parab = p_a + sol.zeta_dot * (sol.r ** 2 - sol.a ** 2) / 4
    assert np.max(np.abs(parab - sol.p)) < 1e-8 * max(1.0, abs(p_a))
    assert abs(sol.axial_force()) < 1e-8 * sol.M_z


A_ALL = [0.05, 0.5, 2.0, 5.0, 10.0, 20.0]
DTAU_ALL = [0.0, 0.1, 1.0, 10.0]


@pytest.mark.parametrize("A,dtau", [(0.05, 0.0), (20.0, 10.0), (20.0, 0.0), (0.05, 10.0)])
def test_cylinder_steady_extremes(A, dtau):
    check_cylinder(continuum.Cylinder(A, dtau).steady(), 0.3)


@pytest.mark.slow
@pytest.mark.parametrize("A,dtau", list(itertools.product(A_ALL, DTAU_ALL)))
@pytest.mark.parametrize("p_a", [1e-6, 0.3, 10.0])
def test_cylinder_steady_grid(A, dtau, p_a):
    check_cylinder(continuum.Cylinder(A, dtau, p_a=p_a).steady(), p_a)


@pytest.mark.parametrize("p_a", [1e-6, 1e-3, 3.0, 10.0])
def test_cylinder_surface_pressure_near_zero_and_large(p_a):
    for A in (0.05, 20.0):
        check_cylinder(continuum.Cylinder(A, 1.0, p_a=p_a).steady(), p_a)


def test_cylinder_failures_are_recorded_by_steady_map():
    """p_a = 100: Newton fails (RuntimeError naming A, dtau); p_a = 0: no elongation. The map
    records every failed point as NaN with a message, and every other point is finite."""
    A, dtau = [0.05, 1.0, 20.0], [0.0, 10.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # sqrt of a Newton trial point
        with pytest.raises(RuntimeError, match="Newton failed"):
            continuum.Cylinder(2.0, 1.0, p_a=100.0).steady()
        for p_a in (100.0, 0.0, 0.3):
            m = continuum.steady_map(A, dtau, processes=1, p_a=p_a)
            for field in ("zeta_dot", "mean_pressure", "central_pressure", "M_z_ratio", "a"):
                arr = getattr(m, field)
                bad = {(i, j) for i, j in zip(*np.nonzero(~np.isfinite(arr)))}
                assert bad == set(m.messages), (p_a, field)
            assert all(m.messages.values())
            if p_a == 100.0:
                assert len(m.messages) == 6
                assert all("Newton failed" in x for x in m.messages.values())
            if p_a == 0.3:
                assert not m.messages
            if p_a == 0.0:   # no turgor, no growth: zero elongation or a clear refusal
                ok = np.isfinite(m.zeta_dot)
                assert np.all(np.abs(m.zeta_dot[ok]) < 1e-12)
                assert all("zeta_dot" in x for x in m.messages.values())


@pytest.mark.slow
def test_cylinder_steady_map_extreme_grid():
    m = continuum.steady_map(np.geomspace(0.05, 20.0, 12), [0.0, 0.1, 1.0, 3.0, 10.0],
                             processes=1)
    assert not m.messages
    for field in ("delta_T_z", "zeta_dot", "mean_pressure", "central_pressure", "M_z_ratio",
                  "a", "inequality"):
        assert np.all(np.isfinite(getattr(m, field))), field
    # the negative-pressure boundary: central pressure < 0 exactly where the inequality fails
    assert np.array_equal(m.central_pressure < 0, m.inequality > 0)


@pytest.mark.slow
@pytest.mark.parametrize("A,dtau", [(0.05, 0.0), (0.05, 10.0), (20.0, 0.0), (20.0, 10.0)])
def test_cylinder_steady_state_is_stationary_for_the_dynamics(A, dtau):
    """Radial and hoop growth off: the steady solution does not move under simulate()."""
    cyl = continuum.Cylinder(A, dtau, tau_r=np.inf, tau_theta=np.inf)
    st = cyl.steady()
    dyn = cyl.simulate((0.0, 2.0), t_eval=np.linspace(0.0, 2.0, 21))
    for name in ("p", "r", "a", "zeta_dot", "water"):
        assert np.all(np.isfinite(getattr(dyn, name))), name
    np.testing.assert_allclose(dyn.zeta_dot, st.zeta_dot, rtol=2e-5)
    np.testing.assert_allclose(dyn.mean_pressure, st.mean_pressure, rtol=1e-6)
    assert dyn.water_balance_error() < 1e-5


# ------------------------------------------------------------------------------------------
# property tests
# ------------------------------------------------------------------------------------------

@settings(max_examples=10, deadline=None)
@given(n_half=st.integers(2, 15), seed=st.integers(0, 10_000), k=st.floats(0.0, 10.0),
       lh=st.sampled_from([0.3, 1.0, 10.0, 100.0]), growth=st.sampled_from(["linear", "green"]),
       psi_b=st.floats(0.0, 0.1))
def test_property_rod_mirror_symmetry(n_half, seed, k, lh, growth, psi_b):
    """A mirror-symmetric stiffness, strain and supply with equal end conditions give a
    mirror-symmetric solution: l_i = l_{n-1-i} and v(-s) = -v(s) about the centre."""
    rng = np.random.default_rng(seed)
    n = 2 * n_half
    half_f = rng.uniform(0.2, 2.0, n_half)
    half_e = rng.uniform(0.0, 0.08, n_half)
    f = np.r_[half_f, half_f[::-1]]
    eps0 = np.r_[half_e, half_e[::-1]]
    h = 1.0 / lh
    bc = ("dirichlet", psi_b)
    rod = continuum.Rod(domain=(-n * h / 2, n * h / 2), n_cells=n, stiffness=f, k=k,
                        p_star=0.05, eps_star=0.02, growth=growth, left=bc, right=bc)
    res = run(rod, 1.0, strain0=eps0)
    V = res.cell_length[-1]
    np.testing.assert_allclose(V, V[::-1], rtol=1e-9)
    np.testing.assert_allclose(res.v[-1], -res.v[-1][::-1], atol=1e-9 * np.max(np.abs(res.v)))


def _drop(eta, k):
    res = continuum.self_similar(step_stiffness(eta), k=k, p_star=0.1, eps_star=0.05,
                                 domain=(-30.0, 30.0))
    assert res.success
    return float(res.pressure(-30.0) - res.pressure(30.0))


@settings(max_examples=6, deadline=None)
@given(eta=st.floats(0.05, 0.9), factor=st.floats(1.05, 1.1), k=st.sampled_from([0.5, 1.0,
                                                                                  10.0]))
def test_property_steady_pressure_drop_grows_with_the_softening(eta, factor, k):
    """The steady pressure drop across a stiffness step increases monotonically with eta
    (Delta p = eta p0/(1 + k) to first order), and matches that to first order."""
    eta2 = min(eta * factor, 0.95)
    d1, d2 = _drop(eta, k), _drop(eta2, k)
    assert 0.0 < d1 < d2
    p0 = continuum.base_solution(k=k, p_star=0.1, eps_star=0.05)[0]
    if eta < 0.1:
        assert d1 == pytest.approx(continuum.pressure_drop(eta=eta, k=k, p_star=0.1,
                                                           eps_star=0.05), rel=0.2)
    assert d1 < p0


@settings(max_examples=6, deadline=None)
@given(eta=st.floats(0.05, 0.9), factor=st.floats(1.05, 1.3), seed=st.integers(0, 1000))
def test_property_dynamic_rod_pressure_drop_grows_with_the_softening(eta, factor, seed):
    """The same monotone response in the dynamic rod after a few tau (same initial state)."""
    eta2 = min(eta * factor, 0.99)
    k = np.random.default_rng(seed).uniform(0.5, 5.0)
    drops = []
    for e in (eta, eta2):
        rod = continuum.Rod(domain=(-8.0, 8.0), n_cells=64, stiffness=step_stiffness(e), k=k,
                            p_star=0.1, eps_star=0.05)
        res = run(rod, 3.0, strain0=0.07)
        drops.append(res.p[-1, 0] - res.p[-1, -1])
    assert 0.0 < drops[0] < drops[1]
