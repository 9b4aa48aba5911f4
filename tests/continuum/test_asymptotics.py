"""Closed forms of continuum.asymptotics against independent numerical solutions.

The reference solutions are direct BVP solves (scipy.integrate.solve_bvp, collocation with
tight tolerance) of the same first-order linear problems, and mpmath for the Hermite functions.
"""

import math

import numpy as np
import pytest
from scipy import integrate, special

from continuum import asymptotics as A

# paper, Fig. 4: eta = 0.3, p* - eps* = 0.05, k = 1, 3, 5   (eps* itself is not given)
FIG4 = dict(eta=0.3, p_star=0.15, eps_star=0.1)
# paper, Fig. 5: k = 0.1, eps* = 0.1, p* = 0.095, sigma = 1, eta = 0.5
FIG5 = dict(k=0.1, eta=0.5, sigma=1.0, eps_star=0.1, p_star=0.095)


def c_of(k, p_star, eps_star):
    p0, a = A.base_solution(k=k, p_star=p_star, eps_star=eps_star)
    return (1.0 + k) / a


# ----------------------------------------------------------------------------------------------
# independent reference: eqn p1 on both half-lines, glued at s = 0
# ----------------------------------------------------------------------------------------------

def bvp_competition(eta, k, p_star, eps_star, L=40.0, tol=1e-10):
    """p(s) from solve_bvp of p1'' - a s p1' - (1+k) p1 = p0 theta(s) on [-L, L].

    Right half y = (p1(s), p1'(s)), left half u(xi) = p1(-xi); C^0/C^1 matching at 0; at
    |s| = L the two-term far-field log-derivative of the decaying homogeneous solution,
    w'/w = -c/L + c(c+1)/(a L^3) (from w ~ s^-c (1 - c(c+1)/(2 a s^2))), or w' = -sqrt(1+k) w
    when a = 0.  Returns callables p(s), p'(s).
    """
    p0, a = A.base_solution(k=k, p_star=p_star, eps_star=eps_star)
    pinf = -p0 / (1.0 + k)

    def fun(x, y):
        pr, dpr, ul, dul = y
        return np.vstack([dpr, a * x * dpr + (1 + k) * pr + p0,
                          dul, a * x * dul + (1 + k) * ul])

    lam = -math.sqrt(1 + k) if a == 0 else (-(1 + k) / a / L + (1 + k) / a * ((1 + k) / a + 1) / (a * L ** 3))

    def bc(ya, yb):
        return np.array([ya[0] - ya[2], ya[1] + ya[3],
                         yb[1] - lam * (yb[0] - pinf), yb[3] - lam * yb[2]])

    x = np.concatenate([np.linspace(0, 5, 200), np.linspace(5, L, 400)[1:]])
    y0 = np.zeros((4, x.size))
    y0[0] = pinf * (1 - 0.5 * np.exp(-x))
    y0[2] = pinf * 0.5 * np.exp(-x)
    sol = integrate.solve_bvp(fun, bc, x, y0, tol=tol, max_nodes=200000)
    assert sol.success, sol.message

    def p(s):
        s = np.asarray(s, float)
        Y = sol.sol(np.abs(s))
        return p0 + eta * np.where(s >= 0, Y[0], Y[2])

    def dp(s):
        s = np.asarray(s, float)
        Y = sol.sol(np.abs(s))
        return eta * np.where(s >= 0, Y[1], -Y[3])

    return p, dp


CASES = [
    dict(eta=0.3, k=1.0, p_star=0.15, eps_star=0.1),     # Fig. 4, c = 80 (integer)
    dict(eta=0.3, k=3.0, p_star=0.15, eps_star=0.1),     # Fig. 4, c = 106.67
    dict(eta=0.3, k=5.0, p_star=0.15, eps_star=0.1),     # Fig. 4, c = 144 (integer)
    dict(eta=0.2, k=1.0, p_star=2.1, eps_star=0.1),      # c = 2 exactly (a = 1)
    dict(eta=0.2, k=2.0, p_star=1.6, eps_star=0.1),      # c = 3 exactly
    dict(eta=0.1, k=1.0, p_star=8.1, eps_star=0.1),      # c = 0.5
    dict(eta=0.1, k=0.5, p_star=0.1, eps_star=0.1),      # a = 0 (p* = eps*)
]


def test_case_c_values():
    assert c_of(1, 0.15, 0.1) == pytest.approx(80)
    assert c_of(5, 0.15, 0.1) == pytest.approx(144)
    assert c_of(1, 2.1, 0.1) == pytest.approx(2)
    assert c_of(2, 1.6, 0.1) == pytest.approx(3)


@pytest.mark.parametrize("P", CASES)
def test_competition_matches_bvp(P):
    s = np.concatenate([np.linspace(-15, 15, 301), [0.0, 1e-9, -1e-9]])
    p_ref, dp_ref = bvp_competition(**P)
    p = A.competition_asymptotic(s, **P)
    dp = A.competition_pressure_gradient(s, **P)
    Dp = A.pressure_drop(**P)
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(dp))
    # collocation tol 1e-10 on p1 (relative to p0/(1+k)): 1e-8 of Delta p is a safe margin
    assert np.max(np.abs(p - p_ref(s))) < 1e-8 * Dp
    assert np.max(np.abs(dp - dp_ref(s))) < 1e-7 * Dp


def test_competition_base_solution():
    p0, a = A.base_solution(k=3.0, p_star=0.15, eps_star=0.1)
    assert p0 == pytest.approx((0.1 + 3 * 0.15) / 4)
    assert a == pytest.approx(0.05 / (1 + 1 / 3))
    assert a == pytest.approx(3.0 * (0.15 - p0))     # mass: a = k (p* - p0)
    assert a == pytest.approx(p0 - 0.1)             # growth: a = p0 - eps*
    assert A.base_solution(k=0.0, p_star=0.15, eps_star=0.1) == (0.1, 0.0)


@pytest.mark.parametrize("P", CASES[:5])
def test_competition_asymptotes_and_no_flux(P):
    p0, a = A.base_solution(k=P["k"], p_star=P["p_star"], eps_star=P["eps_star"])
    Dp = A.pressure_drop(**P)
    assert Dp == pytest.approx(P["eta"] * p0 / (1 + P["k"]))
    far = np.array([-1e6, 1e6])     # the tails decay algebraically, like |s|^-c
    p = A.competition_asymptotic(far, **P)
    dv = A.competition_velocity_gradient(far, **P)
    pK0, dvK0 = A.competition_no_flux(far, **P)
    np.testing.assert_allclose(p, [p0, p0 - Dp], rtol=0, atol=1e-12 * p0)
    np.testing.assert_allclose(p, pK0, rtol=0, atol=1e-12 * p0)
    np.testing.assert_allclose(dv, dvK0, rtol=0, atol=1e-12 * p0)
    np.testing.assert_allclose(dvK0, [a, a + P["eta"] * p0 / (1 + 1 / P["k"])], rtol=1e-14)
    # midpoint value and the odd symmetry of p - (p0 - Dp/2)
    assert A.competition_asymptotic(0.0, **P) == pytest.approx(p0 - Dp / 2, rel=1e-14)
    s = np.linspace(0.01, 10, 50)
    mid = p0 - Dp / 2
    np.testing.assert_allclose(A.competition_asymptotic(s, **P) - mid,
                               -(A.competition_asymptotic(-s, **P) - mid), rtol=0, atol=1e-14)


def test_integer_c_is_finite_and_continuous_in_c():
    """c = 2 and c = 80 (Fig. 4, k = 1) are regular points: nearby c give nearby p."""
    s = np.linspace(-5, 5, 41)
    for p_star, k in [(2.1, 1.0), (0.15, 1.0)]:
        base = dict(eta=0.3, k=k, eps_star=0.1)
        p = A.competition_asymptotic(s, p_star=p_star, **base)
        assert np.all(np.isfinite(p))
        for d in (1e-7, -1e-7):
            q = A.competition_asymptotic(s, p_star=p_star + d, **base)
            assert np.max(np.abs(q - p)) < 1e-7     # |dp/dp*| = O(eta): no blow-up at integer c


def test_paper_formula_equals_stable_form_at_noninteger_c():
    """eqn asymptotic-pressure as printed (csc prefactor, 1F1 for s < 0), in mpmath, equals ours
    where it is defined (non-integer c); it is 0*inf at integer c."""
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 50
    for P in [dict(eta=0.3, k=3.0, p_star=0.15, eps_star=0.1),     # c = 106.67
              dict(eta=0.2, k=1.0, p_star=2.6, eps_star=0.1)]:     # c = 1.6
        p0, a = A.base_solution(k=P["k"], p_star=P["p_star"], eps_star=P["eps_star"])
        c = mp.mpf(1 + P["k"]) / mp.mpf(a)
        pref = mp.pi * mp.csc(mp.pi * c) / (mp.gamma(c / 2) * mp.gamma(1 - c))
        for s in [-6.0, -1.0, -0.1, 0.1, 1.0, 6.0]:
            x = mp.mpf(s) * mp.sqrt(mp.mpf(a) / 2)
            th = 1 if s >= 0 else 0
            br = pref * mp.hermite(-c, x) - th - (1 - th) * mp.hyp1f1(c / 2, 0.5, x * x)
            paper = float(p0 + P["eta"] * p0 / (1 + P["k"]) * br)
            assert A.competition_asymptotic(s, **P) == pytest.approx(paper, rel=1e-13)
    # the printed prefactor does not evaluate at integer c in floating point
    with np.errstate(all="ignore"):
        c = 80.0
        val = np.pi / np.sin(np.pi * c) / (special.gamma(c / 2) * special.gamma(1 - c))
    assert not np.isfinite(val) or abs(val - math.exp(special.gammaln(c) - special.gammaln(c / 2))) > 1


# ----------------------------------------------------------------------------------------------
# expansion rate
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("P", CASES[:5])
def test_velocity_gradient_mass_equals_growth_form(P):
    """v' from the growth law (returned) equals p'' + k (p* - p) with p'' by finite differences."""
    h = 1e-3
    s = np.concatenate([np.linspace(-8, -0.05, 40), np.linspace(0.05, 8, 40)])
    p = lambda x: A.competition_asymptotic(x, **P)
    d2p = (p(s + h) - 2 * p(s) + p(s - h)) / h ** 2
    mass = d2p + P["k"] * (P["p_star"] - p(s))
    growth = A.competition_velocity_gradient(s, **P)
    # O(h^2) truncation of ~ Dp * sqrt(1+k)^4 h^2 / 12, plus round-off 4e-16 p0 / h^2
    assert np.max(np.abs(mass - growth)) < 2e-7 * P["eta"] * P["p_star"] + 1e-9


@pytest.mark.parametrize("k", [0.5, 1.0, 3.0, 5.0])
def test_velocity_jump_amplification(k):
    P = dict(eta=0.3, k=k, p_star=0.15, eps_star=0.1)
    p0, a = A.base_solution(k=k, p_star=0.15, eps_star=0.1)
    dv = A.competition_velocity_gradient(np.array([-1e-12, 0.0]), **P)
    jump = dv[1] - dv[0]
    assert jump == pytest.approx(A.velocity_gradient_jump(**P), rel=1e-9)
    assert jump == pytest.approx(0.3 * p0, rel=1e-9)
    _, dvK0 = A.competition_no_flux(np.array([-1.0, 1.0]), **P)
    assert jump / (dvK0[1] - dvK0[0]) == pytest.approx(A.jump_amplification(k), rel=1e-9)
    assert A.jump_amplification(k) == pytest.approx(1 + 1 / k)
    assert A.velocity_gradient_jump(**P, no_flux=True) == pytest.approx(dvK0[1] - dvK0[0])
    # minimum of v' at 0-, maximum at 0+ (as the paper says)
    s = np.linspace(-10, 10, 2001)
    v = A.competition_velocity_gradient(s, **P)
    assert np.argmin(v) == np.searchsorted(s, 0) - 1 and np.argmax(v) == np.searchsorted(s, 0)


# ----------------------------------------------------------------------------------------------
# limits
# ----------------------------------------------------------------------------------------------

def test_small_k_limit():
    s = np.linspace(-10, 10, 201)
    ref = A.competition_small_k(s, eta=0.3, eps_star=0.1)
    # closed form, with the eps* factor the paper lacks
    th = (s >= 0).astype(float)
    np.testing.assert_allclose(ref, 0.1 - 0.3 * 0.1 / 2 * ((1 - th) * np.exp(s) + th * (2 - np.exp(-s))),
                               rtol=1e-15)
    # k = 0 exactly (a = 0 branch) and k -> 0 through the Hermite form (c ~ 1e9)
    np.testing.assert_allclose(A.competition_asymptotic(s, eta=0.3, k=0.0, p_star=0.15, eps_star=0.1),
                               ref, rtol=0, atol=1e-16)
    for k in (1e-3, 1e-5, 1e-7):
        p = A.competition_asymptotic(s, eta=0.3, k=k, p_star=0.15, eps_star=0.1)
        assert np.max(np.abs(p - ref)) < 3 * k * 0.15
    dv = A.competition_velocity_gradient(s, eta=0.3, k=1e-7, p_star=0.15, eps_star=0.1)
    np.testing.assert_allclose(dv, A.competition_small_k_velocity_gradient(s, eta=0.3, eps_star=0.1),
                               rtol=0, atol=1e-7)
    # and against the independent BVP at a = 0
    p_ref, _ = bvp_competition(0.3, 0.0, 0.15, 0.1)
    assert np.max(np.abs(ref - p_ref(s))) < 1e-10


def test_transition_length():
    kw = dict(p_star=0.15, eps_star=0.1)
    L = [A.transition_length(k=k, **kw) for k in (1, 3, 5)]
    assert L[0] > L[1] > L[2]                    # L_c increases when k decreases
    assert all(0 < x <= 1 for x in L)            # L_c <= 1
    assert A.transition_length(k=1e-9, **kw) == pytest.approx(1.0, abs=1e-6)   # k -> 0: L_c -> 1
    assert A.transition_length(k=0.0, **kw) == 1.0
    inv = [A.transition_length(k=k, definition="paper_inverse", **kw) for k in (1, 3, 5)]
    np.testing.assert_allclose(inv, [1 / (4 * x) for x in L], rtol=1e-14)
    assert inv[0] < inv[1] < inv[2]              # the literal definition runs the other way
    # definition L_c = -Delta p / (2 p'(0)) against the BVP slope
    for k in (1.0, 3.0, 5.0):
        P = dict(eta=0.3, k=k, **kw)
        _, dp_ref = bvp_competition(**P)
        assert A.transition_length(**kw, k=k) == pytest.approx(
            -A.pressure_drop(**P) / (2 * float(dp_ref(0.0))), rel=1e-7)
        assert A.transition_length(**kw, k=k, eta=0.1) == A.transition_length(**kw, k=k)
    # a = 0: 1/sqrt(1+k)
    assert A.transition_length(k=3.0, p_star=0.1, eps_star=0.1) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="^definition"):
        A.transition_length(k=1.0, definition="inverse", **kw)


# ----------------------------------------------------------------------------------------------
# Hermite functions
# ----------------------------------------------------------------------------------------------

def test_hermite_against_mpmath():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    xs = np.array([-3.0, -1.0, -0.2, 0.0, 1e-3, 0.3, 1.0, 2.0, 3.0, 5.0, 10.0, 30.0])
    for c in [0.05, 0.5, 1.0, 2.0, 3.0, 7.5, 80.0, 144.0]:
        got = A.log_hermite_function(-c, xs)
        ref = np.array([float(mp.log(mp.hermite(-c, float(x)))) for x in xs])
        err = np.abs(got - ref) / np.maximum(1, np.abs(ref))
        assert err.max() < 1e-12, (c, err.max())
    v = A.hermite_function(-2.5, 1.3)
    assert v == pytest.approx(float(mp.hermite(-2.5, 1.3)), rel=1e-13)


def test_hermite_large_degree_against_mpmath_quadrature():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    c = mp.mpf(5000)

    def log_int(x):
        x = mp.mpf(x)
        ts = (-x + mp.sqrt(x * x + 2 * c)) / 2
        us, w = mp.log(ts), 1 / mp.sqrt(2 * ts ** 2 + c)
        phi = lambda u: c * u - mp.exp(2 * u) - 2 * x * mp.exp(u)
        f = lambda u: mp.exp(phi(u) - phi(us))
        return phi(us) + mp.log(mp.quad(f, [us - 30 * w, us - w, us, us + w, us + 30 * w]))

    for x in [0.5, 3.0, 40.0]:
        ref = float(log_int(x) - log_int(0))
        got = A.log_hermite_function(-5000.0, x) - A.log_hermite_function(-5000.0, 0.0)
        assert got == pytest.approx(ref, rel=1e-12)


def test_hermite_ode_and_recurrence():
    """y'' - 2 x y' + 2 nu y = 0 and H_nu' = 2 nu H_{nu-1}, by finite differences."""
    h = 1e-4
    x = np.linspace(-1.5, 2.5, 17)
    for nu in (-0.7, -2.0, -6.3):
        H = lambda z: A.hermite_function(nu, z)
        d1 = (H(x + h) - H(x - h)) / (2 * h)
        d2 = (H(x + h) - 2 * H(x) + H(x - h)) / h ** 2
        scale = np.abs(H(x)) + np.abs(d1) + 1
        assert np.max(np.abs(d2 - 2 * x * d1 + 2 * nu * H(x)) / scale) < 1e-5
        assert np.max(np.abs(d1 - 2 * nu * A.hermite_function(nu - 1, x)) / scale) < 1e-7


def test_hermite_alternative_forms():
    x = np.array([0.0, 0.1, 0.5, 1.0])
    for nu in (-0.5, -2.0, -3.0, -7.5):
        ref = A.hermite_function(nu, x)
        np.testing.assert_allclose(A.hermite_function(nu, x, method="kummer"), ref, rtol=1e-10)
        np.testing.assert_allclose(A.hermite_function(nu, x, method="tricomi"), ref, rtol=1e-10)
        xn = -np.linspace(0, 3, 7)   # Kummer's two terms add up for x <= 0: accurate there
        np.testing.assert_allclose(A.hermite_function(nu, xn, method="kummer"),
                                   A.hermite_function(nu, xn), rtol=1e-10)
    # Kummer's form cancels catastrophically for x > 0 at large degree (here: ~ all digits)
    good = A.hermite_function(-80.0, 3.0)
    bad = A.hermite_function(-80.0, 3.0, method="kummer")
    assert not abs(bad - good) < 1e-3 * good
    with pytest.raises(ValueError, match="^x"):
        A.hermite_function(-1.0, -1.0, method="tricomi")
    with pytest.raises(ValueError, match="^nu"):
        A.hermite_function(1.0, 0.5)
    with pytest.raises(ValueError, match="^method"):
        A.hermite_function(-1.0, 0.5, method="series")


# ----------------------------------------------------------------------------------------------
# tip growth
# ----------------------------------------------------------------------------------------------

def bvp_tip(k, eta, sigma, eps_star, p_star, threshold="exact", L_decay=35.0):
    """Free-boundary BVP of the first-order tip problem, solved directly with solve_bvp.

    Unknown parameter Sigma; growth zone s = Sigma xi, elastic zone s = Sigma + L xi (xi in
    [0, 1]).  Components: g = p1, g', V = v (growth zone, from the growth law
    v' = eta (p1 + p* e^(-s/sigma)) - (eps* - p*)), e = p1, e' (elastic zone).
    BCs: g'(0) = 0, V(0) = 0, g = e and g' = e' at Sigma, threshold at Sigma, e(L) = 0.
    """
    D = (eps_star - p_star) / eta
    eth = eps_star if threshold == "exact" else p_star
    L = L_decay / math.sqrt(k)
    Sig0 = A.tip_growth_large_k(eta=eta, sigma=sigma, eps_star=eps_star, p_star=p_star)[0]

    def fun(x, y, par):
        S = par[0]
        g, dg, V, e, de = y
        src = p_star * np.exp(-S * x / sigma)
        return np.vstack([S * dg, S * ((1 + k) * g + src - D),
                          S * (eta * (g + src) - (eps_star - p_star)),
                          L * de, L * k * e])

    def bc(ya, yb, par):
        S = par[0]
        return np.array([ya[1], ya[2], yb[0] - ya[3], yb[1] - ya[4],
                         yb[0] - (D - eth * math.exp(-S / sigma)), yb[3]])

    x = np.linspace(0, 1, 400)
    y0 = np.zeros((5, x.size))
    sol = integrate.solve_bvp(fun, bc, x, y0, p=[0.7 * Sig0], tol=1e-10, max_nodes=300000)
    assert sol.success, sol.message
    S = sol.p[0]

    def p(s):
        s = np.asarray(s, float)
        g = sol.sol(np.clip(s / S, 0, 1))[0]
        e = sol.sol(np.clip((s - S) / L, 0, 1))[3]
        return p_star + eta * np.where(s < S, g, e)

    return S, sol.sol(1.0)[2], p


TIP_CASES = [
    FIG5,
    dict(k=1.0, eta=0.3, sigma=0.5, eps_star=0.1, p_star=0.095),
    dict(k=3.0, eta=0.5, sigma=0.5, eps_star=0.1, p_star=0.095),    # resonance sqrt(1+k) sigma = 1
    dict(k=10.0, eta=0.2, sigma=2.0, eps_star=0.05, p_star=0.048),
]


@pytest.mark.parametrize("threshold", ["exact", "linear"])
@pytest.mark.parametrize("P", TIP_CASES)
def test_tip_growth_matches_free_boundary_bvp(P, threshold):
    r = A.tip_growth_asymptotic(**P, threshold=threshold)
    S, v_inf, p_ref = bvp_tip(**P, threshold=threshold)
    assert r.growing and r.consistent
    assert r.Sigma == pytest.approx(S, rel=1e-8)
    assert r.v_inf == pytest.approx(v_inf, rel=1e-7)
    assert r.v_far == r.v_inf
    s = np.linspace(0, 3 * r.Sigma + 5, 200)
    assert np.max(np.abs(r.pressure(s) - p_ref(s))) < 1e-8 * P["eta"] * P["p_star"]


@pytest.mark.parametrize("P", TIP_CASES)
def test_tip_growth_conditions(P):
    r = A.tip_growth_asymptotic(**P)
    S = r.Sigma
    assert r.pressure_gradient(0.0) == pytest.approx(0.0, abs=1e-15)       # no flux at the apex
    assert r.strain(S) == pytest.approx(P["eps_star"], rel=1e-12)          # threshold at Sigma
    d = 1e-10                                                              # C^1 at Sigma
    assert r.pressure(S - d) == pytest.approx(r.pressure(S + d) - 2 * d * r.pressure_gradient(S), abs=1e-14)
    assert r.pressure_gradient(S - d) == pytest.approx(r.pressure_gradient(S + d), abs=1e-10)
    # growth zone ODE and elastic-zone ODE, by finite differences
    h, eta, k, sig = 1e-3, P["eta"], P["k"], P["sigma"]
    D = (P["eps_star"] - P["p_star"]) / eta
    p1 = lambda s: (r.pressure(s) - P["p_star"]) / eta
    sg = np.linspace(0.05, 0.95, 7) * S
    se = S + np.linspace(0.1, 3, 7)
    d2 = lambda s: (p1(s + h) - 2 * p1(s) + p1(s - h)) / h ** 2
    np.testing.assert_allclose(d2(sg) - (1 + k) * p1(sg), P["p_star"] * np.exp(-sg / sig) - D, atol=1e-5)
    np.testing.assert_allclose(d2(se) - k * p1(se), 0.0, atol=1e-5)
    # v from the mass balance (closed form) vs quadrature of the growth-law v'
    sq = np.linspace(0, S * (1 - 1e-13), 4001)
    v_quad = integrate.trapezoid(r.velocity_gradient(sq), sq)
    assert r.v_inf == pytest.approx(v_quad, rel=1e-5)
    assert r.velocity(0.0) == pytest.approx(0.0, abs=1e-17) and r.velocity(10 * S + 50) == r.v_inf
    assert np.all(r.v >= 0)
    # result arrays
    assert r.s[0] == 0 and S in r.s and r.p.shape == r.eps.shape == r.s.shape
    np.testing.assert_allclose(r.eps, r.p / (1 - eta * np.exp(-r.s / sig)), rtol=1e-14)
    assert np.all(r.p <= P["p_star"] + 1e-15)                              # softening lowers p


def test_tip_growth_paper_figure_values():
    r = A.tip_growth_asymptotic(**FIG5)
    assert 0 < r.Sigma < A.tip_growth_large_k(**{k: v for k, v in FIG5.items() if k != "k"})[0]
    # elastic zone: p -> p* like exp(-sqrt(k) s)
    s1, s2 = r.Sigma + 5, r.Sigma + 10
    rate = -math.log((r.pressure(s2) - 0.095) / (r.pressure(s1) - 0.095)) / 5
    assert rate == pytest.approx(math.sqrt(0.1), rel=1e-10)
    # v_inf increases with k (inset of Fig. 5b)
    ks = [0.01, 0.1, 1, 10, 100]
    v = [A.tip_growth_asymptotic(**{**FIG5, "k": k}).v_inf for k in ks]
    assert all(np.diff(v) > 0)


def test_tip_growth_large_k_limit():
    base = dict(eta=0.5, sigma=1.0, eps_star=0.1, p_star=0.095)
    S_inf, v_inf = A.tip_growth_large_k(**base)
    assert S_inf == pytest.approx(math.log(10.0))
    assert v_inf == pytest.approx(0.095 * (0.95 - 1 + 0.5) + (0.095 - 0.1) * math.log(10.0))
    errS, errv = [], []
    for k in [1e1, 1e2, 1e3, 1e4, 1e6]:
        r = A.tip_growth_asymptotic(k=k, **base)
        errS.append(abs(r.Sigma - S_inf))
        errv.append(abs(r.v_inf - v_inf))
    assert all(np.diff(errS) < 0) and all(np.diff(errv) < 0)
    assert errS[-1] < 1e-4 * S_inf and errv[-1] < 1e-3 * v_inf
    # linear threshold: limit sigma log(eta p*/(eps* - p*)), O(eta) away
    r = A.tip_growth_asymptotic(k=1e6, threshold="linear", **base)
    assert r.Sigma == pytest.approx(math.log(0.5 * 0.095 / 0.005), rel=1e-3)


def test_tip_growth_large_k_v_inf_is_first_order_in_eta():
    """Paper's v_inf vs the exact p = p* problem (with v eps'): difference O(eta^2) when
    eps* - p* = O(eta)."""
    diffs = []
    for eta in (0.2, 0.1, 0.05):
        P = dict(eta=eta, sigma=1.0, eps_star=0.1, p_star=0.1 - 0.02 * eta)   # D = 0.02 fixed
        S, v1 = A.tip_growth_large_k(**P)
        S2, v = A.tip_growth_large_k(**P, exact=True)
        assert S2 == S
        diffs.append(abs(v - v1))
    ratios = np.array(diffs[:-1]) / np.array(diffs[1:])
    np.testing.assert_allclose(ratios, 4.0, rtol=0.15)


def test_tip_growth_small_k_linear_threshold():
    """threshold='linear': Sigma -> 0 and v_inf -> 0 as k -> 0 (as the paper says)."""
    base = dict(eta=0.5, sigma=1.0, eps_star=0.1, p_star=0.095, threshold="linear")
    S = [A.tip_growth_asymptotic(k=k, **base).Sigma for k in (1e-2, 1e-4, 1e-6, 1e-8)]
    v = [A.tip_growth_asymptotic(k=k, **base).v_inf for k in (1e-2, 1e-4, 1e-6, 1e-8)]
    assert all(np.diff(S) < 0) and all(np.diff(v) < 0) and S[-1] < 0.02 and v[-1] < 1e-5
    assert all(A.tip_growth_asymptotic(k=k, **base).consistent for k in (1e-2, 1e-6))
    # threshold='exact' becomes inconsistent there: reported, not hidden
    r = A.tip_growth_asymptotic(k=1e-8, **{**base, "threshold": "exact"})
    assert not r.consistent and "threshold='linear'" in r.message


def test_tip_growth_no_growth_zone():
    P = dict(k=1.0, eta=0.04, sigma=1.0, eps_star=0.1, p_star=0.095)   # eta < 1 - p*/eps* = 0.05
    r = A.tip_growth_asymptotic(**P)
    assert not r.growing and r.Sigma == 0 and r.v_inf == 0 and "no growth zone" in r.message
    np.testing.assert_allclose(r.p, 0.095)
    with pytest.raises(ValueError, match="no growth zone"):
        A.tip_growth_asymptotic(**P, no_growth="raise")
    assert A.tip_growth_large_k(eta=0.04, sigma=1.0, eps_star=0.1, p_star=0.095) == (0.0, 0.0)
    r = A.tip_growth_asymptotic(**{**P, "k": 0.0, "eta": 0.5})
    assert not r.growing and "k = 0" in r.message


# ----------------------------------------------------------------------------------------------
# validation
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("func, kw, name", [
    (A.competition_asymptotic, dict(eta=1.0, k=1, p_star=0.15, eps_star=0.1), "eta"),
    (A.competition_asymptotic, dict(eta=-0.1, k=1, p_star=0.15, eps_star=0.1), "eta"),
    (A.competition_asymptotic, dict(eta=0.3, k=-1, p_star=0.15, eps_star=0.1), "k"),
    (A.competition_asymptotic, dict(eta=0.3, k=np.nan, p_star=0.15, eps_star=0.1), "k"),
    (A.competition_asymptotic, dict(eta=0.3, k=1, p_star=np.inf, eps_star=0.1), "p_star"),
    (A.competition_asymptotic, dict(eta=0.3, k=1, p_star=0.05, eps_star=0.1), "p_star"),
    (A.competition_asymptotic, dict(eta=0.3, k=1, p_star=0.15, eps_star=-0.1), "eps_star"),
    (A.competition_asymptotic, dict(eta="a", k=1, p_star=0.15, eps_star=0.1), "eta"),
    (A.competition_asymptotic, dict(eta=[0.1, 0.2], k=1, p_star=0.15, eps_star=0.1), "eta"),
    (A.competition_small_k, dict(eta=0.3, eps_star=-1), "eps_star"),
    (A.pressure_drop, dict(eta=0.3, k=-1, p_star=0.15, eps_star=0.1), "k"),
    (A.base_solution, dict(k=1, p_star=np.nan, eps_star=0.1), "p_star"),
    (A.jump_amplification, dict(k=-2), "k"),
])
def test_validation_competition(func, kw, name):
    args = () if func in (A.pressure_drop, A.base_solution, A.jump_amplification) else (0.5,)
    with pytest.raises(ValueError, match=f"^{name}"):
        func(*args, **kw)


def test_validation_s():
    with pytest.raises(ValueError, match="^s"):
        A.competition_asymptotic([0.0, np.nan], eta=0.3, k=1, p_star=0.15, eps_star=0.1)
    with pytest.raises(ValueError, match="^s"):
        A.tip_growth_asymptotic(**FIG5, s=[-1.0, 0.0])


@pytest.mark.parametrize("kw, name", [
    (dict(k=-1), "k"), (dict(eta=1.2), "eta"), (dict(sigma=0.0), "sigma"),
    (dict(sigma=-1.0), "sigma"), (dict(eps_star=np.inf), "eps_star"),
    (dict(p_star=0.2), "p_star"), (dict(threshold="x"), "threshold"),
    (dict(no_growth="x"), "no_growth"),
])
def test_validation_tip(kw, name):
    with pytest.raises(ValueError, match=f"^{name}"):
        A.tip_growth_asymptotic(**{**FIG5, **kw})
    if name in ("eta", "sigma", "eps_star", "p_star"):
        with pytest.raises(ValueError, match=f"^{name}"):
            A.tip_growth_large_k(**{k: v for k, v in {**FIG5, **kw}.items() if k != "k"})


def test_scalar_and_array_outputs():
    P = dict(eta=0.3, k=1.0, p_star=0.15, eps_star=0.1)
    assert np.ndim(A.competition_asymptotic(0.5, **P)) == 0
    out = A.competition_asymptotic(np.zeros((2, 3)), **P)
    assert out.shape == (2, 3)
    p, dv = A.competition_no_flux(1.0, **P)
    assert np.ndim(p) == 0 and np.ndim(dv) == 0


# ----------------------------------------------------------------------------------------------
# the first-order claims against the full (nonlinear in eta) steady problems
# ----------------------------------------------------------------------------------------------

def full_competition(eta, k, p_star, eps_star, L=40.0):
    """eqn self-similar with f = 1 - eta theta(s), threshold ignored, exact strain p/f:
    p'' = p/f - eps* - k (p* - p) + v p'/f,  v' = p/f - eps* + v p'/f;  v(0) = 0,
    p, p' continuous at 0, p' = 0 at |s| = L.  Left half mirrored (xi = -s)."""
    f = 1 - eta

    def fun(x, y):
        p, dp, v, u, du, w = y
        return np.vstack([dp, p / f - eps_star - k * (p_star - p) + v * dp / f,
                          p / f - eps_star + v * dp / f,
                          du, u - eps_star - k * (p_star - u) - w * du,
                          -(u - eps_star - w * du)])

    def bc(a, b):
        return np.array([a[0] - a[3], a[1] + a[4], a[2], a[5], b[1], b[4]])

    p0, a = A.base_solution(k=k, p_star=p_star, eps_star=eps_star)
    x = np.linspace(0, L, 800)
    y = np.zeros((6, x.size))
    y[0] = y[3] = p0
    y[2], y[5] = a * x, -a * x
    sol = integrate.solve_bvp(fun, bc, x, y, tol=1e-10, max_nodes=500000)
    assert sol.success, sol.message
    return lambda s: np.where(np.asarray(s) >= 0, sol.sol(np.abs(s))[0], sol.sol(np.abs(s))[3])


def test_competition_error_is_second_order_in_eta():
    s = np.linspace(-10, 10, 201)
    errs = []
    for eta in (0.04, 0.02, 0.01):
        P = dict(eta=eta, k=1.0, p_star=0.15, eps_star=0.1)
        errs.append(np.max(np.abs(full_competition(**P)(s) - A.competition_asymptotic(s, **P))))
    assert errs[-1] < 0.01 * A.pressure_drop(eta=0.01, k=1.0, p_star=0.15, eps_star=0.1)
    np.testing.assert_allclose(np.array(errs[:-1]) / errs[1:], 4.0, rtol=0.05)


def full_tip(k, eta, sigma, eps_star, p_star, guess):
    """Full steady tip problem (ramp kept through the free boundary): growth zone
    v' = p/f - eps* + v eps', elastic zone v' = v eps', p'' = v' - k (p* - p) in both;
    p'(0) = v(0) = 0, p, p', v continuous at Sigma, p(Sigma)/f(Sigma) = eps*, p(far) = p*."""
    L = 35.0 / math.sqrt(k)
    fe = lambda s: 1 - eta * np.exp(-s / sigma)
    fp = lambda s: eta / sigma * np.exp(-s / sigma)

    def fun(x, y, par):
        S = par[0]
        p, dp, v, q, dq, w = y
        s1, s2 = S * x, S + L * x
        de1 = (dp * fe(s1) - p * fp(s1)) / fe(s1) ** 2
        de2 = (dq * fe(s2) - q * fp(s2)) / fe(s2) ** 2
        dv = p / fe(s1) - eps_star + v * de1
        dw = w * de2
        return np.vstack([S * dp, S * (dv - k * (p_star - p)), S * dv,
                          L * dq, L * (dw - k * (p_star - q)), L * dw])

    def bc(a, b, par):
        S = par[0]
        return np.array([a[1], a[2], b[0] - a[3], b[1] - a[4], b[2] - a[5],
                         b[0] / fe(S) - eps_star, b[3] - p_star])

    x = np.linspace(0, 1, 400)
    S0 = guess.Sigma
    y = np.vstack([guess.pressure(S0 * x), guess.pressure_gradient(S0 * x), guess.velocity(S0 * x),
                   guess.pressure(S0 + L * x), guess.pressure_gradient(S0 + L * x),
                   np.full(x.size, guess.v_inf)])
    sol = integrate.solve_bvp(fun, bc, x, y, p=[S0], tol=1e-9, max_nodes=500000)
    assert sol.success, sol.message
    return sol.p[0], sol.sol(1.0)[2], sol.sol(1.0)[5]


@pytest.mark.parametrize("threshold", ["exact", "linear"])
def test_tip_growth_error_is_first_order_in_eta(threshold):
    """Sigma and v_inf/v(Sigma) of the full problem are reproduced to O(eta) (with
    eps* - p* = O(eta)); the full v(inf) differs from v(Sigma) by the elastic recoil
    factor exp(p* - eps*)."""
    eS, ev = [], []
    for eta in (0.1, 0.05, 0.025):
        P = dict(k=1.0, eta=eta, sigma=1.0, eps_star=0.1, p_star=0.1 - 0.01 * eta)
        r = A.tip_growth_asymptotic(**P, threshold=threshold)
        S, vS, vfar = full_tip(**P, guess=r)
        eS.append(abs(r.Sigma - S))
        ev.append(abs(r.v_inf / vS - 1))
        assert vfar / vS == pytest.approx(math.exp(P["p_star"] - P["eps_star"]), rel=1e-3 * eta)
    np.testing.assert_allclose(np.array(eS[:-1]) / eS[1:], 2.0, rtol=0.1)
    np.testing.assert_allclose(np.array(ev[:-1]) / ev[1:], 2.0, rtol=0.1)
    assert ev[-1] < 0.02 and eS[-1] < 0.01
