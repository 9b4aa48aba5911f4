"""continuum.steady: direct BVP solutions of the steady self-similar rod and of tip growth."""

import math
import warnings

import numpy as np
import pytest

from continuum import asymptotics as A
from continuum import steady as S
from continuum.rod import Rod, exponential_stiffness, step_stiffness

COMP = dict(k=1.0, p_star=0.15, eps_star=0.1)            # competition (p* > eps*)
TIP = dict(eta=0.5, sigma=1.0, eps_star=0.1, p_star=0.095)  # the paper's tip-growth figure


# -- competition: self_similar against the first-order closed form ---------------------------

def test_small_eta_agrees_with_competition_asymptotic_to_second_order():
    errs = []
    for eta in (0.1, 0.05, 0.025):
        r = S.self_similar(step_stiffness(eta), **COMP)
        assert r.success and r.crossings == []          # threshold never reached here
        errs.append(np.max(np.abs(r.p - A.competition_asymptotic(r.s, eta=eta, **COMP))))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((3.7 < ratios) & (ratios < 4.4)), (errs, ratios)
    # relative to the signal Delta p = eta p0/(1+k) the error is O(eta): ~5 % at eta = 0.1
    p0, _ = A.base_solution(**COMP)
    assert errs[0] < 0.1 * (0.1 * p0 / 2)


def test_velocity_gradient_and_far_field_agree_with_closed_forms():
    eta = 0.05
    r = S.self_similar(step_stiffness(eta), **COMP)
    s = np.linspace(-15, 15, 601)
    s = s[np.abs(s) > 1e-9]
    dv = r.velocity_gradient(s)
    ref = A.competition_velocity_gradient(s, eta=eta, **COMP)
    p0, a = A.base_solution(**COMP)
    assert np.max(np.abs(dv - ref)) < 0.2 * eta * a     # O(eta^2) against an O(eta) jump
    # v'(0+) - v'(0-) = eta p0 at first order; far field = the local base solutions
    jump = r.velocity_gradient(1e-12) - r.velocity_gradient(-1e-12)
    assert jump == pytest.approx(eta * p0, rel=3 * eta)
    assert r.dv[0] == pytest.approx(a, rel=1e-6)
    f1 = 1 - eta
    a_soft = COMP["k"] * (COMP["p_star"] - f1 * COMP["eps_star"]) / (1 + COMP["k"] * f1)
    assert r.dv[-1] == pytest.approx(a_soft, rel=1e-6)


def test_is_a_solution_with_exact_ramp_and_v0():
    """k = 0.1: the stiff side dips below threshold next to the interface, so the ramp is
    active/inactive on either side of a free internal point where eps = eps* exactly."""
    r = S.self_similar(step_stiffness(0.3), tol=1e-9, **{**COMP, "k": 0.1})
    assert r.success
    assert len(r.crossings) == 1 and -5 < r.crossings[0] < 0
    sc = r.crossings[0]
    assert r.strain(sc) == pytest.approx(COMP["eps_star"], abs=1e-12)
    # residuals of both ODEs with the exact ramp max(x, 0), on a fine grid
    assert max(r.residual.values()) < 1e-8, r.residual
    assert abs(r.v_at_zero) < 1e-12 and r.velocity(0.0) == pytest.approx(0, abs=1e-12)
    # the ramp really switches off: no growth on (sc, 0), v' = v eps' there
    inside = (r.s > sc + 1e-6) & (r.s < -1e-6)
    assert inside.sum() > 10 and not r.growing[inside].any()
    assert np.all(r.growing[r.s < sc - 1e-6])
    # continuity of p, p', v at the interface, jump of eps = p/f
    lo, hi = -1e-13, 1e-13
    for fn in (r.pressure, r.pressure_gradient, r.velocity):
        assert fn(lo) == pytest.approx(fn(hi), abs=1e-10)
    assert r.strain(hi) / r.strain(lo) == pytest.approx(1 / 0.7, rel=1e-9)


def test_independent_check_of_the_residual_by_finite_differences():
    """Recompute v' - (eps - eps*)_+ - v eps' and v' - p'' - k (p* - p) from the returned
    arrays only (a fine output grid, centred differences), away from the breakpoints."""
    k = 0.1
    r = S.self_similar(step_stiffness(0.3), tol=1e-10, **{**COMP, "k": k})
    s = np.linspace(-6, -0.2, 20001)
    s = s[np.abs(s - r.crossings[0]) > 0.01]
    h = 1e-3
    p, v = r.pressure, r.velocity
    dv = (v(s + h) - v(s - h)) / (2 * h)
    d2p = (p(s + h) - 2 * p(s) + p(s - h)) / h**2
    eps = p(s)
    deps = (p(s + h) - p(s - h)) / (2 * h)
    mass = dv - d2p - k * (COMP["p_star"] - p(s))
    growth = dv - np.maximum(eps - COMP["eps_star"], 0) - v(s) * deps
    assert np.max(np.abs(mass)) < 1e-6 and np.max(np.abs(growth)) < 1e-6


def test_end_conditions_and_truncation():
    """Asymptotic (decaying-mode Robin) and no-flux ends give the same solution; the domain
    does not matter once it contains the transition zone."""
    f = step_stiffness(0.3)
    base = S.self_similar(f, **{**COMP, "k": 0.1})
    s = np.linspace(-5, 5, 101)
    for kw in (dict(ends="no-flux"), dict(domain=(-40.0, 40.0)), dict(domain=(-10.0, 8.0))):
        other = S.self_similar(f, **{**COMP, "k": 0.1}, **kw)
        assert np.max(np.abs(other.pressure(s) - base.pressure(s))) < 1e-9, kw
    # on a short domain the Robin condition is far better than no flux
    short_r = S.self_similar(f, domain=(-3.0, 3.0), **{**COMP, "k": 0.1})
    short_n = S.self_similar(f, domain=(-3.0, 3.0), ends="no-flux", **{**COMP, "k": 0.1})
    s = np.linspace(-2.5, 2.5, 51)
    e_r = np.max(np.abs(short_r.pressure(s) - base.pressure(s)))
    e_n = np.max(np.abs(short_n.pressure(s) - base.pressure(s)))
    assert e_r < 0.2 * e_n, (e_r, e_n)


def test_interface_away_from_the_origin_matches_a_smoothed_step():
    """At a step where v != 0 the matching conditions v+ = v- exp(eps+ - eps-) and
    [p'] = [v] (water flux v - p' continuous) are the sharp limit of a tanh step of width w
    (difference O(w))."""
    eta = 0.3
    sharp = S.self_similar(lambda s: 1 - eta * (s >= 2.0), interfaces=[2.0], **COMP)
    assert sharp.success and max(sharp.residual.values()) < 1e-8
    vm, vp = sharp.velocity(2 - 1e-12), sharp.velocity(2 + 1e-12)
    em, ep = sharp.strain(2 - 1e-12), sharp.strain(2 + 1e-12)
    assert vp == pytest.approx(vm * math.exp(ep - em), rel=1e-9) and vp > vm
    s = np.linspace(-10, 10, 2001)
    s = s[np.abs(s - 2) > 0.3]
    d = []
    for w in (0.04, 0.02):
        sm = S.self_similar(lambda x: 1 - eta * (1 + np.tanh((x - 2.0) / w)) / 2, tol=1e-9,
                            **COMP)
        d.append(np.max(np.abs(sm.velocity(s) - sharp.velocity(s))))
    assert 1.8 < d[0] / d[1] < 2.2 and d[1] < 2e-4, d


def test_exponential_stiffness_and_smooth_f():
    """f = 1 - eta exp(-s/sigma) for s >= 0, 1 - eta below (continuous, f' jumps at 0)."""
    f = exponential_stiffness(0.3, 2.0)
    r = S.self_similar(f, **COMP)
    assert r.success and max(r.residual.values()) < 1e-8
    assert abs(r.v_at_zero) < 1e-12
    # f and the strain are continuous (no step): the strain is too
    assert r.strain(-1e-12) == pytest.approx(r.strain(1e-12), rel=1e-9)
    # analytic derivative gives the same answer as the built-in finite differences
    r2 = S.self_similar(lambda s: 1 - 0.3 * np.exp(-np.maximum(s, 0) / 2.0), interfaces=[0.0],
                        df=lambda s: np.where(s >= 0, 0.15 * np.exp(-np.maximum(s, 0) / 2.0), 0),
                        **COMP)
    s = np.linspace(-10, 10, 201)
    assert np.max(np.abs(r2.pressure(s) - r.pressure(s))) < 1e-9
    # far field: the local base solutions
    pb_left = (COMP["eps_star"] + COMP["k"] * COMP["p_star"]) / (1 / 0.7 + COMP["k"])
    assert r.p[0] == pytest.approx(pb_left, rel=1e-6)
    # a smooth bump without interface, scalar-only callable
    r3 = S.self_similar(lambda s: 1 - 0.2 * math.exp(-s * s), **COMP)
    assert r3.success and max(r3.residual.values()) < 1e-8


def test_kinematics_and_green_options():
    f = step_stiffness(0.3)
    lin = S.self_similar(f, **COMP)
    ex = S.self_similar(f, kinematics="exact", **COMP)
    gr = S.self_similar(f, growth="green", **COMP)
    s = np.linspace(-8, 8, 101)
    d = np.max(np.abs(ex.pressure(s) - lin.pressure(s)))
    assert 1e-7 < d < 1e-4        # O(eps) relative change of the (small) advective term
    assert max(gr.residual.values()) < 1e-8 and gr.success
    # green: far left base solves ((1+e)^2 - (1+e*)^2)/2 = k (p* - e)
    e = gr.p[0]
    assert 0.5 * ((1 + e)**2 - 1.1**2) == pytest.approx(COMP["k"] * (0.15 - e), rel=1e-6)


def test_dynamic_rod_converges_to_the_self_similar_solution():
    """A Rod (exact Lagrangian kinematics) started from the first-order profile relaxes to
    self_similar(kinematics="exact"); the remaining difference is the rod's O(h^2)
    discretisation error (ratio ~4 when h halves)."""
    eta = 0.3
    ss = S.self_similar(step_stiffness(eta), kinematics="exact", **COMP)
    errs = []
    for n in (240, 480):
        rod = Rod(domain=(-12, 12), n_cells=n, stiffness=step_stiffness(eta), **COMP)
        p_start = A.competition_asymptotic(rod.S0, eta=eta, **COMP)
        res = rod.simulate((0, 5), strain0=p_start / rod.f, rtol=1e-10, t_eval=[0.0, 5.0])
        e = [np.max(np.abs(res.p[j] - ss.pressure(res.s[j]))[np.abs(res.s[j]) < 8])
             for j in range(2)]
        assert e[1] < 0.05 * e[0]
        errs.append(e[1])
    assert 3.0 < errs[0] / errs[1] < 5.0, errs
    assert errs[1] < 3e-5


# -- tip growth ----------------------------------------------------------------------------

def test_tip_growth_asymptotic_delegates():
    a = S.tip_growth(k=0.1, **TIP)
    b = A.tip_growth_asymptotic(k=0.1, **TIP)
    assert a.Sigma == b.Sigma and a.v_inf == b.v_inf
    c = S.tip_growth(k=0.1, threshold="linear", **TIP)
    assert c.Sigma == A.tip_growth_asymptotic(k=0.1, threshold="linear", **TIP).Sigma


def test_tip_growth_full_is_a_solution():
    r = S.tip_growth(k=0.1, method="full", **TIP)
    assert r.success and r.growing_zone
    assert max(r.residual.values()) < 1e-8
    sol = r.solution
    assert sol.pressure_gradient(0.0) == pytest.approx(0, abs=1e-12)      # no flux at apex
    assert sol.velocity(0.0) == pytest.approx(0, abs=1e-12)
    assert sol.strain(r.Sigma) == pytest.approx(TIP["eps_star"], abs=1e-12)
    assert np.all(r.growing[r.s < r.Sigma - 1e-9]) and not r.growing[r.s > r.Sigma + 1e-9].any()
    assert r.v_inf == pytest.approx(sol.velocity(r.Sigma)) and r.v_inf > 0
    # elastic tail: p -> p*, v' = v eps', v_far = v(Sigma) exp(p* - eps*) (linear kinematics)
    assert r.p[-1] == pytest.approx(TIP["p_star"], abs=1e-10)
    assert r.v_far == pytest.approx(r.v_inf * math.exp(TIP["p_star"] - TIP["eps_star"]),
                                    rel=1e-6)


def test_tip_growth_full_vs_asymptotic_orders():
    """eps* - p* = D eta with D fixed (the scaling of the expansion): v_inf differs by
    O(eta^2) (v_inf itself is O(eta)) for both threshold variants; Sigma differs by O(eta):
    the threshold condition's O(eta^2) terms divided by its O(eta) slope."""
    p_star, D, k = 0.1, 0.05, 1.0
    dS = {"linear": [], "exact": []}
    dv = {"linear": [], "exact": []}
    for eta in (0.1, 0.05, 0.025):
        kw = dict(k=k, eta=eta, sigma=1.0, eps_star=p_star + D * eta, p_star=p_star)
        full = S.tip_growth(method="full", tol=1e-10, **kw)
        assert full.success
        for th in dS:
            a = S.tip_growth(threshold=th, **kw)
            dS[th].append(abs(full.Sigma - a.Sigma))
            dv[th].append(abs(full.v_inf - a.v_inf))
    for th in dS:
        rS = np.array(dS[th][:-1]) / np.array(dS[th][1:])
        rv = np.array(dv[th][:-1]) / np.array(dv[th][1:])
        assert np.all((1.8 < rS) & (rS < 2.3)), (th, dS[th])
        assert np.all((3.7 < rv) & (rv < 4.3)), (th, dv[th])


def test_tip_growth_large_k_limit():
    Sinf, vinf = A.tip_growth_large_k(exact=True, **TIP)
    assert Sinf == pytest.approx(TIP["sigma"] * math.log(TIP["eta"] * 0.1 / 0.005))
    errS, errv = [], []
    for k in (10.0, 100.0, 1000.0):
        r = S.tip_growth(k=k, method="full", **TIP)
        assert r.success
        errS.append(abs(r.Sigma - Sinf))
        errv.append(abs(r.v_inf - vinf))
    assert errS[-1] < 1e-4 and errv[-1] < 1e-4
    assert errv[0] > errv[1] > errv[2]
    assert errS[0] > errS[2]


def test_tip_growth_no_growth_zone():
    r = S.tip_growth(k=1.0, method="full", eta=0.02, sigma=1.0, eps_star=0.1, p_star=0.095)
    assert not r.growing_zone and r.Sigma == 0 and r.v_inf == 0
    with pytest.raises(ValueError, match="no growth zone"):
        S.tip_growth(k=1.0, method="full", eta=0.02, sigma=1.0, eps_star=0.1, p_star=0.095,
                     no_growth="raise")


# -- bad input -----------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, name", [
    (dict(k=-1.0), "k"),
    (dict(p_star=float("nan")), "p_star"),
    (dict(eps_star=-0.1), "eps_star"),
    (dict(domain=(1.0, 5.0)), "domain"),
    (dict(domain=(-1.0,)), "domain"),
    (dict(tol=0.0), "tol"),
    (dict(kinematics="lagrange"), "kinematics"),
    (dict(growth="cubic"), "growth"),
    (dict(ends="dirichlet"), "ends"),
    (dict(interfaces=[30.0]), "interfaces"),
    (dict(df=3.0), "df"),
])
def test_self_similar_refuses_bad_input(kwargs, name):
    kw = {**COMP, **kwargs}
    with pytest.raises(ValueError, match=name):
        S.self_similar(step_stiffness(0.1), **kw)


def test_self_similar_refuses_bad_f():
    with pytest.raises(ValueError, match="f must be"):
        S.self_similar(1.0, **COMP)
    with pytest.raises(ValueError, match="f must be"):
        S.self_similar(lambda s: -1.0 + 0 * s, **COMP)


@pytest.mark.parametrize("kwargs, name", [
    (dict(k=-1.0), "k"),
    (dict(k=0.0, method="full"), "k"),
    (dict(eta=1.0), "eta"),
    (dict(sigma=0.0), "sigma"),
    (dict(eps_star=-1.0), "eps_star"),
    (dict(p_star=0.2, method="full"), "p_star"),
    (dict(method="exact"), "method"),
    (dict(threshold="quadratic"), "threshold"),
    (dict(method="full", tol=-1.0), "tol"),
    (dict(method="full", s_max=-3.0), "s_max"),
    (dict(method="full", kinematics="x"), "kinematics"),
])
def test_tip_growth_refuses_bad_input(kwargs, name):
    kw = {"k": 0.1, **TIP, **kwargs}
    with pytest.raises(ValueError, match=name):
        S.tip_growth(**kw)
