"""Tests of the growing hollow sphere (paper Sec. 5, eqn sphere-bc)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, fsolve

from continuum.sphere import (Sphere, flow_through_potential, neo_hookean_stress,
                              quasi_steady_osmolytes, quasi_steady_osmolytes_homogeneous,
                              uniform_swelling)

FLOW = dict(A=0.3, B=1.0, pi_a=0.2, psi_a=0.0, psi_ev=-0.2, k_b=2.0)


def _order(h, e):
    return float(np.polyfit(np.log(h), np.log(e), 1)[0])


# --------------------------------------------------------------------------- independent solve
def _shoot(A, B, pi_a, psi_a, psi_ev, k_b, mu=1.0, lam=1.0):
    """Ungrown flow-through equilibrium by shooting: ODE in (r, alpha_r) over R, unknowns (a, b).

    p(r) = pi_a + psi_a + C (1/a - 1/r) (closed form, v = 0), t_r(a) = p(a), t_r(b) = p(b).
    """
    def t_r(ar, at):
        return neo_hookean_stress(ar, ar * at * at, mu, lam)

    def run(a, b, dense=False):
        _, C = flow_through_potential(np.array([a]), a, b, psi_a=psi_a, psi_ev=psi_ev, k_b=k_b)
        p = lambda r: pi_a + psi_a + C * (1 / a - 1 / r)   # noqa: E731
        ar0 = brentq(lambda x: t_r(x, a / A) - p(a), 1e-3, 10.0)

        def f(R, y):
            r, ar = y
            at = r / R
            J = ar * at * at
            dtr_dar = mu * (2 * ar / J - (ar * ar - 1) / (J * ar)) + lam * at * at
            dtr_dat = -2 * mu * (ar * ar - 1) / (J * at) + 2 * lam * ar * at
            d = mu * (at * at - ar * ar) / J
            dtr_dR = ar * (C / r ** 2 + 2 * d / r)
            return [ar, (dtr_dR - dtr_dat * (ar - at) / R) / dtr_dar]

        sol = solve_ivp(f, (A, B), [a, ar0], rtol=1e-12, atol=1e-14, dense_output=dense)
        rb, arb = sol.y[:, -1]
        return sol, rb, t_r(arb, rb / B) - p(rb)

    al = uniform_swelling(pi_a + psi_a, mu, lam)
    a, b = fsolve(lambda x: [run(*x)[2], run(*x)[1] - x[1]], [al * A, al * B], xtol=1e-13)
    return a, b, run(a, b, dense=True)[0]


# --------------------------------------------------------------------------- closed forms
def test_uniform_swelling_is_exact():
    """psi_ev = psi_a: the ungrown shell swells homogeneously, r = alpha0 R (closed form)."""
    sph = Sphere(0.03, 0.1, pi_a=0.2, psi_ev=0.0)
    st = sph.elastic_steady(N=8)
    al = uniform_swelling(0.2)
    assert neo_hookean_stress(al, al ** 3) == pytest.approx(0.2, abs=1e-14)
    assert st.inner_radius == pytest.approx(al * 0.03, rel=1e-12)
    assert st.outer_radius == pytest.approx(al * 0.1, rel=1e-12)
    np.testing.assert_allclose(st.p, 0.2, atol=1e-12)
    np.testing.assert_allclose(st.T_r, 0.0, atol=1e-12)
    assert abs(st.flow) < 1e-12


def test_elastic_flow_through_against_shooting_second_order():
    """Ungrown shell with water flowing from the cavity to the outside (psi_ev < psi_a).

    psi = closed form c1 + c2/r exactly (spherical conductances); the radii converge to the
    independent shooting solve at order 2 (measured 1.95-2.00).
    """
    A, B = FLOW["A"], FLOW["B"]
    kw = {k: v for k, v in FLOW.items() if k not in ("A", "B")}
    a_ex, b_ex, sol = _shoot(A, B, **kw)
    sph = Sphere(A, B, **kw)
    Ns = (8, 16, 32)
    ea, eb, ef = [], [], []
    for N in Ns:
        st = sph.elastic_steady(N=N)
        psi, C = flow_through_potential(st.r, st.inner_radius, st.outer_radius,
                                        psi_a=kw["psi_a"], psi_ev=kw["psi_ev"], k_b=kw["k_b"])
        np.testing.assert_allclose(st.psi, psi, atol=1e-12)
        assert st.flow == pytest.approx(-4 * np.pi * C, rel=1e-10)
        np.testing.assert_allclose(st.pi, kw["pi_a"], atol=1e-14)
        ea.append(abs(st.inner_radius - a_ex))
        eb.append(abs(st.outer_radius - b_ex))
        ef.append(np.sqrt(np.mean((st.r_faces - sol.sol(st.R_faces)[0]) ** 2)))
    h = 1.0 / np.array(Ns)
    assert ea[-1] < 2e-6 and eb[-1] < 2e-6
    for e in (ea, eb, ef):
        assert 1.8 < _order(h, e) < 2.3, e


def test_quasi_steady_osmolytes_closed_form():
    """Fixed geometry, homogeneous expansion v = g r: the FV profile vs the erf closed form."""
    a, b, g, D, pi_a = 0.5, 1.0, 1.0, 0.1, 0.3
    errs, Ns = [], (16, 32, 64)
    for N in Ns:
        rf = np.linspace(a, b, N + 1)
        rc = 0.5 * (rf[1:] + rf[:-1])
        pi, M = quasi_steady_osmolytes(rf, rc, g * rf ** 3, D=D, pi_a=pi_a)
        ex, Mex = quasi_steady_osmolytes_homogeneous(rc, a, b, g=g, D=D, pi_a=pi_a)
        errs.append(np.max(np.abs(pi - ex)))
        assert M == pytest.approx(Mex, rel=5e-3)
    # the closed form itself: ODE residual and boundary conditions
    r = np.linspace(a, b, 2001)
    ex, Mex = quasi_steady_osmolytes_homogeneous(r, a, b, g=g, D=D, pi_a=pi_a)
    d = np.gradient(ex, r, edge_order=2)
    np.testing.assert_allclose(r ** 2 * (ex * g * r - D * d), Mex, rtol=1e-5)
    assert ex[0] == pytest.approx(pi_a, rel=1e-14) and abs(d[-1]) < 1e-5
    assert ex[-1] < 0.8 * pi_a          # a real (Peclet ~ 5) profile, not a flat one
    assert 1.9 < _order(1.0 / np.array(Ns), errs) < 2.1
    assert errs[-1] < 1e-4


# --------------------------------------------------------------------------- dynamics
@pytest.fixture(scope="module")
def fig8_runs():
    t = np.linspace(0.0, 10.0, 11)
    qs = Sphere(0.03, 0.1).simulate((0.0, 10.0), N=8, t_eval=t)
    tr = Sphere(0.03, 0.1, osmolytes="transient").simulate((0.0, 10.0), N=8, t_eval=t)
    return qs, tr


def test_water_and_osmolyte_balance(fig8_runs):
    """Water: exact discrete conservation (~1e-12).  Osmolytes: exact in the transient model;
    the paper's quasi-steady model has a defect (here ~1e-4) that is the neglected d pi/dt."""
    qs, tr = fig8_runs
    assert qs.volume[-1] > 2.5 * qs.volume[0]              # it grew
    for res in (qs, tr):
        assert res.water_balance_error() < 1e-9
        np.testing.assert_allclose(res.volume, 4 * np.pi / 3 * (res.outer_radius ** 3
                                                                - res.inner_radius ** 3))
    assert tr.osmolyte_balance_error() < 1e-12
    assert qs.osmolyte_balance_error() < 2e-3
    # quasi-steady vs transient osmolytes: the same growth to within the quasi-steady defect
    np.testing.assert_allclose(qs.p, tr.p, atol=2e-4)
    np.testing.assert_allclose(qs.outer_radius, tr.outer_radius, rtol=1e-4)


def test_fig8_behaviour_and_boundary_conditions(fig8_runs):
    qs, _ = fig8_runs
    # turgor decreases away from the inner source, and the outer turgor drops with growth
    assert np.all(np.diff(qs.p[-1]) < 0)
    assert np.all(np.diff(qs.outer_pressure) < 1e-12)
    assert qs.outer_pressure[-1] < qs.outer_pressure[0] - 1e-3
    # traction-free faces (T_r at the cell centres -> 0 at the faces) and pi(a) = pi_a
    assert abs(qs.T_r[-1, 0]) < 1e-2 and abs(qs.T_r[-1, -1]) < 1e-2
    assert np.all(qs.pi <= 0.2 + 1e-12) and np.all(qs.pi > 0.19)
    # growth stretches follow the growth law ordering (alpha* = 1, positive strains)
    assert np.all(qs.gamma_r[-1] > 1) and np.all(qs.gamma_theta[-1] > 1)


def test_no_growth_stays_at_elastic_steady_state():
    sph = Sphere(**FLOW, tau_r=math.inf, tau_theta=math.inf, osmolytes="transient")
    st = sph.elastic_steady(N=8)
    res = sph.simulate((0.0, 1.0), N=8, t_eval=[0.0, 1.0])
    np.testing.assert_allclose(res.r[-1], st.r, rtol=1e-7)
    np.testing.assert_allclose(res.water_in[-1], st.flow, rtol=1e-6)   # steady through-flow
    np.testing.assert_allclose(res.water_out[-1], st.flow, rtol=1e-6)


def _dynamic_differences(Ns):
    sph = Sphere(**FLOW, osmolytes="transient")
    out = []
    for N in Ns:
        r = sph.simulate((0.0, 2.0), N=N, t_eval=[0.0, 2.0], rtol=1e-10)
        out.append(np.array([r.inner_radius[-1], r.outer_radius[-1], r.volume[-1]]))
    return [np.abs(out[i] - out[i + 1]) for i in range(len(out) - 1)]


def test_dynamic_grid_convergence_second_order():
    """Growing flow-through shell: successive differences in a, b, volume fall ~4x per halving
    (measured ratios 3.4, 4.2, 4.1 for N = 8 -> 16 -> 32)."""
    d = _dynamic_differences((8, 16, 32))
    ratio = d[0] / d[1]
    assert np.all(ratio > 3.0) and np.all(ratio < 5.0), ratio


@pytest.mark.slow
def test_dynamic_grid_convergence_second_order_fine():
    d = _dynamic_differences((16, 32, 64))
    ratio = d[0] / d[1]
    assert np.all(ratio > 3.5) and np.all(ratio < 4.5), ratio


# --------------------------------------------------------------------------- the DAE path
def _dae_point(osmolytes, N=6, seed=0):
    """A generic (non-equilibrium) state of the DAE: cells swollen unevenly, grown unevenly,
    the algebraic unknowns off their equations."""
    from continuum.sphere import _SphereDAE
    sph = Sphere(**FLOW, osmolytes=osmolytes)
    dae = _SphereDAE(sph, N)
    st = sph.elastic_steady(N=N)
    rng = np.random.default_rng(seed)
    y = dae.state(st.state[:N] * (1.05 + 0.1 * rng.random(N)), st.inner_radius)
    y[dae.nv:dae.nv + 2 * N] = 1.0 + 0.05 * rng.random(2 * N)
    y[dae.nv + 2 * N:] = 1.0 + rng.random(6)
    y[dae.alg] *= 1.0 + 0.01 * rng.random(dae.alg.size)
    return dae, y


@pytest.mark.parametrize("osmolytes", ["quasi-steady", "transient"])
def test_dae_residual_and_jacobian_against_numpy_twin(osmolytes):
    """The compiled right-hand side equals its numpy twin to round-off, and its complex-step
    Jacobian (and the inflow's gradient) equals the twin's central differences column by
    column (relative to each row's largest entry: the difference's own error ~1e-10)."""
    from continuum import _sphere_kernels as SK
    from continuum._sphere_numpy import rhs_numpy
    dae, y = _dae_point(osmolytes)
    f, flux, Jm, dflux = SK.sphere_rhs_jacobian(y, *dae.ops)
    f2, flux2 = rhs_numpy(y, *dae.ops)
    np.testing.assert_allclose(f, f2, rtol=1e-12, atol=1e-12 * np.max(np.abs(f)))
    assert flux == pytest.approx(flux2, rel=1e-12)
    Jc, Jn = np.empty_like(Jm), np.empty_like(Jm)
    dc, dn = np.empty(y.size), np.empty(y.size)
    for j in range(y.size):
        yc = y.astype(complex)
        yc[j] += 1e-30j
        fc, qc = rhs_numpy(yc, *dae.ops)
        Jc[:, j], dc[j] = fc.imag / 1e-30, qc.imag / 1e-30
        e = np.zeros(y.size)
        e[j] = 1e-6 * max(abs(y[j]), 1.0)
        fp, qp = rhs_numpy(y + e, *dae.ops)
        fm, qm = rhs_numpy(y - e, *dae.ops)
        Jn[:, j] = (fp - fm) / (2 * e[j])
        dn[j] = (qp - qm) / (2 * e[j])
    # against the twin's complex step: round-off, row by row
    scale = np.maximum(np.max(np.abs(Jm), axis=1, keepdims=True), 1e-300)
    assert np.max(np.abs(Jm - Jc) / scale) < 1e-10
    assert np.max(np.abs(dflux - dc)) < 1e-11 * np.max(np.abs(dflux))
    # against central differences (their own error ~1e-10 of the largest entry)
    assert np.max(np.abs(Jm - Jn)) < 1e-7 * np.max(np.abs(Jm))
    assert np.max(np.abs(dflux - dn)) < 1e-7 * np.max(np.abs(dflux))
    # the algebraic block is regular (index 1)
    a = dae.alg
    assert np.linalg.cond(Jm[np.ix_(a, a)]) < 1e12


@pytest.mark.parametrize("N", [12, 24])
def test_rodas4_agrees_with_the_nested_path(N):
    """Fig. 8(b)'s shell on the DAE path and the former nested one (BDF at rtol 1e-9): the
    radii, turgor and osmotic pressure agree to the former path's accuracy; the water ledger
    closes to round-off on the new path."""
    sph = Sphere(0.03, 0.1)
    t = np.linspace(0.0, 20.0, 5)
    new = sph.simulate((0.0, 20.0), N=N, t_eval=t, rtol=1e-8)
    old = sph.simulate((0.0, 20.0), N=N, t_eval=t, method="nested", rtol=1e-9)
    assert new.outer_radius[-1] > 2.0 * new.outer_radius[0]
    np.testing.assert_allclose(new.outer_radius, old.outer_radius, rtol=1e-8)
    np.testing.assert_allclose(new.inner_radius, old.inner_radius, rtol=1e-8)
    np.testing.assert_allclose(new.p, old.p, atol=1e-8)
    np.testing.assert_allclose(new.pi, old.pi, atol=1e-8)
    np.testing.assert_allclose(new.water_out, old.water_out, atol=1e-8 * new.volume[-1])
    assert new.stats["water_balance_error"] < 1e-13
    assert new.water_balance_error() < 1e-12
    # the per-face flows: their difference is the ledger's exchange
    np.testing.assert_allclose(new.water_in - new.water_out, new.volume - new.volume[0],
                               atol=1e-12 * new.volume[0])


def test_rodas4_fixed_steps_converge_at_second_order():
    """Fixed steps (no error control) on Fig. 8(b)'s shell to t = 4: the outer turgor's error
    falls ~4x per halving of the step. Rodas4's fourth order is reduced to ~2 here: the rate
    unknowns da/dt and M depend on dV/dt, the rate of the water's stiff relaxation, whose
    stage values carry the stiff modes' errors (the reference, steps of 0.005, equals the
    adaptive run at rtol 1e-11 to 3e-13)."""
    sph = Sphere(0.03, 0.1)
    ref = sph.simulate((0.0, 4.0), N=8, t_eval=[0.0, 4.0], fixed_step=0.005)
    hs = (0.125, 0.0625, 0.03125)
    errs = [abs(sph.simulate((0.0, 4.0), N=8, t_eval=[0.0, 4.0], fixed_step=h).p[-1, -1]
                - ref.p[-1, -1]) for h in hs]
    assert errs[-1] < 1e-8
    assert 1.7 < _order(np.array(hs), errs) < 2.6, errs


@pytest.mark.slow
def test_rodas4_grid_convergence_to_N64():
    """Fig. 8(b)'s shell to t = 10 at N = 8 ... 64 on the DAE path, fixed steps of 0.02 (the
    same time discretisation for every N): successive differences of the radii and the volume
    fall ~4x per halving (second order in space; measured 3.74, 3.93, 3.98 for a and 3.99,
    4.00, 4.00 for b up to N = 128). The cell-centre values move with N (the first centre
    sits h/2 from the face), so the turgor there converges at first order, as sampled."""
    sph = Sphere(0.03, 0.1)
    vals = []
    for N in (8, 16, 32, 64):
        r = sph.simulate((0.0, 10.0), N=N, t_eval=[0.0, 10.0], fixed_step=0.02)
        assert r.stats["water_balance_error"] < 1e-13
        vals.append(np.array([r.inner_radius[-1], r.outer_radius[-1], r.volume[-1]]))
    d = [np.abs(vals[i] - vals[i + 1]) for i in range(3)]
    for k in range(2):
        ratio = d[k] / d[k + 1]
        assert np.all(ratio > 3.5) and np.all(ratio < 4.5), ratio


def test_rodas4_steady_start_stays_steady_without_growth():
    """Growth off in both directions: the DAE run started on the elastic steady state with
    flow through it stays there (radii to 1e-10) and the steady through-flow crosses both
    faces."""
    sph = Sphere(**FLOW, tau_r=math.inf, tau_theta=math.inf)
    st = sph.elastic_steady(N=8)
    res = sph.simulate((0.0, 1.0), N=8, t_eval=[0.0, 0.5, 1.0], rtol=1e-9)
    np.testing.assert_allclose(res.r[-1], st.r, rtol=1e-10)
    np.testing.assert_allclose(res.water_in[-1], st.flow, rtol=1e-8)
    np.testing.assert_allclose(res.water_out[-1], st.flow, rtol=1e-8)
    np.testing.assert_allclose(res.pi, sph.pi_a, atol=1e-12)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw, name", [
    (dict(A=-0.1), "A"), (dict(A=0.0), "A"), (dict(B=0.02), "B"), (dict(B=float("nan")), "B"),
    (dict(pi_a=-1.0), "pi_a"), (dict(psi_a=float("inf")), "psi_a"), (dict(k_b=-0.5), "k_b"),
    (dict(psi_ev="x"), "psi_ev"), (dict(alpha_star=0.0), "alpha_star"), (dict(mu=0.0), "mu"),
    (dict(lam=-1.0), "lam"), (dict(D=0.0), "D"), (dict(tau_r=0.0), "tau_r"),
    (dict(tau_theta=-1.0), "tau_theta"), (dict(osmolytes="fast"), "osmolytes"),
    (dict(mu=[1.0, 2.0]), "mu"), (dict(k_b=True), "k_b"),
])
def test_bad_parameters_are_refused_by_name(kw, name):
    args = dict(A=0.03, B=0.1)
    args.update(kw)
    A, B = args.pop("A"), args.pop("B")
    with pytest.raises(ValueError, match=name):
        Sphere(A, B, **args)


@pytest.mark.parametrize("kw, name", [
    (dict(N=2), "N"), (dict(N=8.5), "N"), (dict(rtol=0.0), "rtol"),
    (dict(initial="hot"), "initial"), (dict(method="RK45"), "method"),
    (dict(t_eval=[0.0, 2.0]), "t_eval"), (dict(fixed_step=0.0), "fixed_step"),
    (dict(fixed_step=0.1, method="nested"), "fixed_step"), (dict(max_steps=0), "max_steps"),
    (dict(atol=-1.0), "atol"),
])
def test_bad_simulate_arguments_are_refused_by_name(kw, name):
    with pytest.raises(ValueError, match=name):
        Sphere(0.03, 0.1).simulate((0.0, 1.0), **kw)
    with pytest.raises(ValueError, match="t_span"):
        Sphere(0.03, 0.1).simulate((1.0, 0.0))
