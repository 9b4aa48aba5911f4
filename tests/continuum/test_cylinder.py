"""continuum.cylinder: the steady stem, its apparent modulus, the maps and the dynamics (Sec. 4)."""

import numpy as np
import pytest

from continuum.cylinder import (Cylinder, cheb, incremental_moduli, neo_hookean_stress,
                                steady_map)

P_A = 0.3


@pytest.fixture(scope="module")
def sol():
    return Cylinder(2.0, 1.0).steady(tol=1e-12)


def test_cheb_operators():
    s, D, w, Itail, _ = cheb(20)
    f = np.exp(s) * np.cos(3 * s)
    df = np.exp(s) * (np.cos(3 * s) - 3 * np.sin(3 * s))
    F = lambda x: np.exp(x) * (np.cos(3 * x) + 3 * np.sin(3 * x)) / 10
    assert np.max(np.abs(D @ f - df)) < 1e-10
    assert abs(w @ f - (F(1) - F(0))) < 1e-13
    assert np.max(np.abs(Itail @ f - (F(1) - F(s)))) < 1e-13


@pytest.mark.parametrize("A,dtau,xi_f", [(0.5, 0.0, 0.0), (2.0, 1.0, 0.0), (6.0, 3.0, 0.0),
                                         (3.0, 1.0, 0.01)])
def test_steady_pressure_is_the_parabola(A, dtau, xi_f):
    s = Cylinder(A, dtau, xi_f=xi_f).steady(tol=1e-11)
    parabola = P_A + 0.25 * (s.zeta_dot - xi_f) * (s.r ** 2 - s.a ** 2)
    assert np.max(np.abs(s.p - parabola)) < 1e-10
    assert s.R[0] == 0 and s.R[-1] == pytest.approx(A) and s.r[0] == 0
    assert s.p[-1] == pytest.approx(P_A, abs=1e-12)
    # mean pressure over the current cross-section, closed form p_a - (zd - xi) a^2/8
    assert s.mean_pressure == pytest.approx(P_A - (s.zeta_dot - xi_f) * s.a ** 2 / 8, abs=1e-11)


def test_steady_equations_hold(sol):
    """Growth law at every R, free end caps, traction-free surface, equilibrium (dense grid)."""
    q = sol.profile(np.linspace(0, sol.A, 401))
    tau = 1 + sol.dtau * (q["R"] / sol.A) ** 2
    assert np.allclose((q["alpha_z"] ** 2 - 1) / (2 * tau), sol.zeta_dot, rtol=0, atol=1e-14)
    assert abs(sol.axial_force(0.0)) < 1e-11
    assert abs(q["T_r"][-1]) < 1e-11
    # equilibrium dT_r/dr = (T_theta - T_r)/r in current coordinates, by finite differences
    r, Tr, Tt = q["r"], q["T_r"], q["T_theta"]
    lhs = np.gradient(Tr, r, edge_order=2)[1:-1]
    rhs = (Tt - Tr)[1:-1] / r[1:-1]
    assert np.max(np.abs(lhs - rhs)) < 1e-4
    # regular axis: alpha_r = alpha_theta, t_r = t_theta at R = 0
    assert q["alpha_r"][0] == pytest.approx(q["alpha_theta"][0], abs=1e-13)


def test_spectral_convergence_and_tolerance_control():
    ref = Cylinder(6.0, 3.0).steady(N=96)
    errs = []
    for N in (2, 3, 4, 5, 6):
        errs.append(abs(Cylinder(6.0, 3.0).steady(N=N).zeta_dot - ref.zeta_dot))
    errs = np.array(errs)
    # spectral (geometric) decay: measured 2e-6, 4e-9, 4e-11, 9e-13, 4e-15 with one BLAS
    # thread; with threaded OpenBLAS on a loaded machine the N = 6 value sits on the
    # round-off floor of the N = 96 reference (1.5e-12 seen), so the decay is checked where
    # the error is well above that floor and the last value only against the floor.
    assert errs[-1] < 1e-11 and 1e-7 < errs[0]
    assert np.all(np.diff(np.log(errs[:4])) < -3)
    # tolerance control checked above that floor too
    s = Cylinder(6.0, 3.0).steady(tol=1e-10)
    assert s.tail < 1e-10 and abs(s.zeta_dot - ref.zeta_dot) < 1e-10


def test_incremental_moduli_closed_forms():
    rng = np.random.default_rng(1)
    ar, at, az = 1 + 0.2 * rng.random((3, 10))
    J = ar * at * az
    Tr, Tt, Tz = incremental_moduli(ar, at, az, 1.3, 0.7)
    assert np.allclose(Tz, 2 * 1.3 * az ** 2 / J)
    assert np.allclose(Tr, -1.3 * ar ** 2 / J) and np.allclose(Tt, -1.3 * at ** 2 / J)
    # against finite differences of the stress under the incompressible increment
    d = 1e-6
    c = lambda e: (1 + e) ** -0.5
    f = lambda e: neo_hookean_stress(az * (1 + e), J, 1.3, 0.7) if False else None
    for i, ai in enumerate((ar, at, az)):
        def t_i(e):
            a = (ar * c(e), at * c(e), az * (1 + e))
            return neo_hookean_stress(a[i], a[0] * a[1] * a[2], 1.3, 0.7)
        fd = (t_i(d) - t_i(-d)) / (2 * d)
        assert np.allclose(fd, (Tr, Tt, Tz)[i], rtol=1e-7)


def test_apparent_modulus_unstressed_limit():
    # unit stretches: M_z^0 = 3 pi mu a^2 (lam drops out)
    Tr, Tt, Tz = incremental_moduli(1.0, 1.0, 1.0, 2.0, 5.0)
    assert Tz - (Tr + Tt) / 2 == pytest.approx(3 * 2.0)
    # a steady stem with vanishing turgor tends to the unstressed stem
    ratios = [Cylinder(1.0, 0.0, p_a=pa, mu=2.0).steady() for pa in (1e-3, 1e-5)]
    for s in ratios:
        assert s.M_z0 == pytest.approx(3 * np.pi * 2.0 * s.a ** 2)
    assert abs(ratios[1].M_z / ratios[1].M_z0 - 1) < 1e-4
    assert abs(ratios[1].M_z / ratios[1].M_z0 - 1) < abs(ratios[0].M_z / ratios[0].M_z0 - 1)


@pytest.mark.parametrize("A,dtau", [(1.0, 1.0), (4.0, 0.0), (7.0, 3.0)])
def test_apparent_modulus_is_derivative_of_axial_force(A, dtau):
    s = Cylinder(A, dtau).steady(tol=1e-12)
    d = 1e-4
    fd = (s.axial_force(d) - s.axial_force(-d)) / (2 * d)
    # central difference: O(d^2) truncation, about 1e-8 relative here
    assert fd == pytest.approx(s.M_z, rel=1e-6)
    # the uncorrected moduli (no stretch factors) would be off by far more than that
    assert abs(s.M_z / s.M_z0 - 1) > 1e-3


def test_inequality_predicts_negative_central_pressure():
    A = np.linspace(2.0, 10.0, 33)
    m = steady_map(A, [1.0], processes=1)
    p0 = m.central_pressure[0]
    viol = m.inequality[0]
    assert np.all(np.isfinite(p0)) and not m.messages
    assert np.any(p0 < 0) and np.any(p0 > 0)
    assert np.array_equal(p0 < 0, viol > 0)
    # the crossing A of p(0) = 0 and of a^2 = 4 p_a / zeta_dot coincide
    i = np.argmax(p0 < 0)
    A_p = np.interp(0.0, -p0[i - 1:i + 1], A[i - 1:i + 1])
    A_q = np.interp(0.0, viol[i - 1:i + 1], A[i - 1:i + 1])
    assert A_p == pytest.approx(A_q, rel=1e-3)


def test_map_parallel_and_failures():
    A = [0.5, 1.0, 2.0]
    d = [0.0, 1.0]
    m2 = steady_map(A, d, processes=2)
    m1 = steady_map(A, d, processes=1)
    assert m2.zeta_dot.shape == (2, 3)
    assert np.allclose(m1.zeta_dot, m2.zeta_dot, rtol=1e-9)
    assert np.allclose(m1.delta_T_z[0, 0], Cylinder(0.5, 0.0).steady().delta_T_z)
    # a point with no steady elongation (alpha* far above the swelling) is NaN + a message
    mf = steady_map([1.0], [0.0], processes=1, alpha_star=1.5)
    assert np.isnan(mf.zeta_dot[0, 0]) and (0, 0) in mf.messages


def test_map_physics_trends():
    """Fig. 5: uniform tau_z gives epidermal compression; dtau > 0 and thin gives tension."""
    m = steady_map([0.5, 4.0], [0.0, 2.0], processes=1)
    assert m.delta_T_z[0, 0] < 0 and m.delta_T_z[0, 1] < m.delta_T_z[0, 0]
    assert m.delta_T_z[1, 0] > 0
    assert m.zeta_dot[0, 1] < m.zeta_dot[0, 0]          # thicker stems elongate slower
    assert m.mean_pressure[0, 1] < m.mean_pressure[0, 0]


@pytest.mark.parametrize("kw,match", [(dict(A=-1.0, dtau=0.0), "^A"),
                                      (dict(A=1.0, dtau=-2.0), "^dtau"),
                                      (dict(A=1.0, dtau=0.0, mu=0.0), "^mu"),
                                      (dict(A=1.0, dtau=0.0, p_a=np.nan), "^p_a"),
                                      (dict(A=1.0, dtau=0.0, tau_r=-1.0), "^tau_r")])
def test_validation(kw, match):
    with pytest.raises(ValueError, match=match):
        Cylinder(**kw)


def test_dynamic_without_radial_growth_converges_to_steady():
    cyl = Cylinder(1.0, 1.0, tau_r=np.inf, tau_theta=np.inf)
    st = cyl.steady(tol=1e-12)
    start = Cylinder(1.0, 0.0).steady()                  # a different steady state
    d = cyl.simulate((0.0, 30.0), N=12, initial=start, t_eval=np.linspace(0, 30, 601),
                     rtol=1e-8, atol=1e-11)
    assert d.r.shape == (601, 13) and d.t[0] == 0 and d.R[0] == 0
    assert abs(d.zeta_dot[0] - start.zeta_dot) > 1e-3
    assert abs(d.zeta_dot[-1] - st.zeta_dot) < 1e-8
    prof = st.profile(d.R)
    assert np.max(np.abs(d.p[-1] - prof["p"])) < 1e-8
    assert np.max(np.abs(d.r[-1] - prof["r"])) < 1e-8
    assert np.max(np.abs(d.T_z[-1] - prof["T_z"])) < 1e-7   # gamma_z relaxes at rate ~1
    # water balance: volume change equals the integrated surface inflow
    assert d.water_balance_error() < 2e-4   # measured 7e-5 and 1.5e-5 (N=12)


def test_dynamic_with_radial_growth_fig7():
    cyl = Cylinder(1.0, 1.0, tau_r=10.0, tau_theta=10.0)
    d = cyl.simulate((0.0, 20.0), N=12, t_eval=np.linspace(0, 20, 401))
    assert np.all(np.diff(d.a) > 0)                      # the stem thickens
    assert d.central_pressure[-1] < d.central_pressure[0]
    assert np.all(d.zeta_dot > 0)
    assert np.all(d.gamma_r[-1] >= 1) and np.all(d.gamma_r[-1] > 1.0 + 1e-3)
    assert d.water_balance_error() < 2e-4   # measured 7e-5 and 1.5e-5 (N=12)


def test_default_outputs_give_the_tested_trajectory_and_a_clean_balance():
    """Default output times: the tested trajectory (a zeta_dot that stays bounded) and a clean
    water balance."""
    import warnings

    cyl = Cylinder(1.0, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = cyl.simulate((0.0, 5.0), N=12)
    assert d.stats["water_balance_error"] < 1e-4
    assert 0.0 < d.zeta_dot[-1] < 1.0


def test_simulate_progress_reports_increasing_times_and_changes_nothing():
    import dataclasses

    cyl = Cylinder(1.0, 0.5)
    t_eval = np.linspace(0.0, 0.5, 6)
    alone = cyl.simulate((0.0, 0.55), N=4, t_eval=t_eval)
    times = []
    reported = cyl.simulate((0.0, 0.55), N=4, t_eval=t_eval, progress=times.append)
    for f in dataclasses.fields(alone):
        x, y = getattr(alone, f.name), getattr(reported, f.name)
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y), f.name
        else:
            assert x == y, f.name
    assert times == [*t_eval, 0.55]  # t0, each output row, the end of t_span
    with pytest.raises(ValueError, match="^progress"):
        cyl.simulate((0.0, 0.5), N=4, progress=1.0)
