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


# ------------------------------------------------------------------------------------------
# dynamics: the index-1 DAE on the Rodas4 loop
# ------------------------------------------------------------------------------------------

def _balances_closed(d, water=None):
    """Water ledger and free end caps closed to round-off. The ledger's round-off grows as
    eps N^4 / A^2 (the surface row of the stage matrix holds the collocation's second
    derivative times the Darcy factor 4/A^2): measured 2e-15 at N = 12, 7e-13 at N = 40
    (A = 1), 6e-11 at N = 12, A = 0.05."""
    if water is None:
        water = 1e-13 * max(d.stats["N"] / 12.0, 1.0) ** 4
    assert d.stats["water_balance_error"] < water, d.stats["water_balance_error"]
    assert d.water_balance_error() == d.stats["water_balance_error"]
    assert d.stats["axial_force_error"] < 1e-12, d.stats["axial_force_error"]
    assert np.all(np.isfinite(d.exchanged))


@pytest.mark.parametrize("boundary", ["weak", "strong"])
@pytest.mark.parametrize("xi_f,tau", [(0.0, 10.0), (0.02, 3.0), (0.0, np.inf)])
def test_dae_jacobian_is_exact(boundary, xi_f, tau):
    """The compiled Jacobian and inflow gradient against the complex-step derivative of the
    plain numpy right-hand side, on a state away from equilibrium with every growth active."""
    from continuum import _cylinder_kernels as K
    from continuum._cylinder_numpy import rhs_numpy
    from continuum.cylinder import _StemDAE, _initial_nodes

    cyl = Cylinder(1.5, 2.0, xi_f=xi_f, tau_r=tau, tau_theta=tau, alpha_star=1.01)
    dae = _StemDAE(cyl, 9, boundary)
    y = dae.state(*_initial_nodes(cyl, dae.s, "steady"))
    rng = np.random.default_rng(3)
    y[:-1] *= 1.0 + 0.02 * rng.random(y.size - 1)
    f, flux, Jm, dflux, _ = K.cylinder_rhs_jacobian(y, *dae.ops)
    f2, flux2 = rhs_numpy(y, *dae.ops)
    assert np.max(np.abs(f - f2)) < 1e-13 and flux == pytest.approx(flux2, rel=1e-14)
    h = 1e-30
    Jc = np.empty_like(Jm)
    gc = np.empty(y.size)
    for j in range(y.size):
        yc = y.astype(complex)
        yc[j] += 1j * h
        fc, qc = rhs_numpy(yc, *dae.ops)
        Jc[:, j] = fc.imag / h
        gc[j] = qc.imag / h
    # row by row, relative to the row's largest entry (the water rows reach ~N^4 / A^2)
    row_scale = np.maximum(np.max(np.abs(Jc), axis=1, keepdims=True), 1e-300)
    assert np.max(np.abs(Jm - Jc) / row_scale) < 1e-11
    assert np.max(np.abs(dflux - gc)) < 1e-11 * np.max(np.abs(gc))
    radial_hoop = Jm[dae.n1:3 * dae.n1]
    assert np.all(radial_hoop == 0.0) if tau == np.inf else np.any(radial_hoop != 0.0)


def test_dense_lu_kernel():
    from continuum import _cylinder_kernels as K

    rng = np.random.default_rng(0)
    for n in (5, 31, 32, 33, 97):
        M = rng.standard_normal((n, n))
        M[0, 0] = 0.0                                  # needs pivoting
        b = rng.standard_normal(n)
        LU = M.copy()
        piv = np.empty(n, np.int64)
        assert K.lu_factor(LU, piv)
        x = np.empty(n)
        K.lu_solve(LU, piv, b, x)
        assert np.max(np.abs(M @ x - b)) < 1e-12 * np.max(np.abs(M)) * np.max(np.abs(x))
    assert not K.lu_factor(np.zeros((4, 4)), np.empty(4, np.int64))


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
    _balances_closed(d)


@pytest.mark.parametrize("N", [12, 16, 40])
def test_steady_start_with_growth_off_stays_steady(N):
    """tau_r = tau_theta = inf and the steady state as start: the run stays on it (the former
    path failed here at N = 12 and 16)."""
    cyl = Cylinder(1.0, 1.0, tau_r=np.inf, tau_theta=np.inf)
    st = cyl.steady(tol=1e-13)
    d = cyl.simulate((0.0, 10.0), N=N, t_eval=np.linspace(0, 10, 11), rtol=1e-9, atol=1e-12)
    # to the time integration's error (measured: 1.4e-8 at N = 40, 3e-10 at N = 12)
    np.testing.assert_allclose(d.zeta_dot, st.zeta_dot, rtol=5e-8)
    np.testing.assert_allclose(d.mean_pressure, st.mean_pressure, rtol=1e-10)
    np.testing.assert_allclose(d.delta_T_z, st.delta_T_z, rtol=5e-8)
    np.testing.assert_allclose(d.zeta, st.zeta_dot * d.t, rtol=5e-8, atol=1e-12)
    np.testing.assert_array_equal(d.gamma_r, 1.0)
    assert d.stats["surface_pressure_error"] < 1e-10
    _balances_closed(d)


def test_dynamic_with_radial_growth_fig7():
    cyl = Cylinder(1.0, 1.0, tau_r=10.0, tau_theta=10.0)
    d = cyl.simulate((0.0, 20.0), N=12, t_eval=np.linspace(0, 20, 401))
    assert np.all(np.diff(d.a) > 0)                      # the stem thickens
    assert d.central_pressure[-1] < d.central_pressure[0]
    assert np.all(d.zeta_dot > 0)
    assert np.all(d.gamma_r[-1] >= 1) and np.all(d.gamma_r[-1] > 1.0 + 1e-3)
    assert np.all(np.abs(d.T_r[:, -1]) < 1e-12)          # traction-free surface
    # the water is the tissue volume pi a^2 l/L
    np.testing.assert_allclose(d.water, np.pi * d.a ** 2 * np.exp(d.zeta), rtol=1e-13)
    _balances_closed(d)


def test_default_outputs_give_the_tested_trajectory_and_a_clean_balance():
    """Default output times: the tested trajectory (a zeta_dot that stays bounded) and a clean
    water balance."""
    import warnings

    cyl = Cylinder(1.0, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = cyl.simulate((0.0, 5.0), N=12)
    assert d.t.size == 201
    assert 0.0 < d.zeta_dot[-1] < 1.0
    _balances_closed(d)


def test_coarse_outputs_change_nothing():
    """The loop steps to every output time: coarse outputs give the same rows (to the error
    control) and the same closed balances."""
    cyl = Cylinder(1.0, 1.0)
    fine = cyl.simulate((0.0, 6.0), N=10, t_eval=np.linspace(0, 6, 61), rtol=1e-9)
    coarse = cyl.simulate((0.0, 6.0), N=10, t_eval=[0.0, 3.0, 6.0], rtol=1e-9)
    for name in ("zeta_dot", "mean_pressure", "a", "water", "exchanged"):
        # two step sequences at rtol 1e-9: measured 7e-8 apart in zeta_dot
        np.testing.assert_allclose(getattr(coarse, name), getattr(fine, name)[::30],
                                   rtol=5e-7, err_msg=name)
    _balances_closed(coarse)


def test_weak_and_strong_surface_conditions_converge_together():
    """Both ways of imposing p(a) = p_a converge spectrally in N to one solution: the weak
    surface's pressure defect and the strong surface's water-balance defect fall
    geometrically, while the other stays at round-off."""
    cyl = Cylinder(1.0, 1.0)
    kw = dict(t_eval=[0.0, 1.0, 2.0], rtol=1e-10, atol=1e-13)
    p_def, w_def, zd = [], [], []
    for N in (6, 8, 10, 12):
        weak = cyl.simulate((0.0, 2.0), N=N, **kw)
        strong = cyl.simulate((0.0, 2.0), N=N, boundary="strong", **kw)
        _balances_closed(weak)
        assert strong.stats["surface_pressure_error"] < 1e-12
        p_def.append(weak.stats["surface_pressure_error"])
        w_def.append(strong.stats["water_balance_error"])
        zd.append((weak.zeta_dot[-1], strong.zeta_dot[-1]))
    # measured: p(a) - p_a 1.3e-8, 2.6e-10, 5.6e-12, 6.5e-13 (round-off at N = 12)
    assert np.all(np.diff(np.log10(p_def[:3])) < -1.5) and p_def[-1] < 2e-12
    assert np.all(np.diff(np.log10(w_def)) < -1.0) and w_def[-1] < 1e-7
    assert abs(zd[-1][0] - zd[-1][1]) < 1e-9


def test_former_nested_path_agrees_at_small_N():
    """Where the former path was right (N <= 19), the DAE reproduces it (to its tolerance
    and its water balance, ~1e-5); it keeps its limit on N."""
    cyl = Cylinder(1.0, 1.0)
    t_eval = np.linspace(0.0, 5.0, 51)
    new = cyl.simulate((0.0, 5.0), N=10, t_eval=t_eval, rtol=1e-9, atol=1e-12)
    old = cyl.simulate((0.0, 5.0), N=10, t_eval=t_eval, method="nested", rtol=1e-9,
                       atol=1e-12)
    assert old.stats["method"].startswith("nested")
    # from t = 0.1 on: at t = 0 radial growth switches on and the surface answers in a
    # diffusive layer that the weak surface resolves over its last node (zeta_dot(0) differs
    # from the strong surface's by 3.9e-4, 1.5e-4, 6.8e-5 at N = 10, 16, 24; gone by
    # t ~ 1e-3)
    for name, tol in (("zeta_dot", 1e-6), ("mean_pressure", 1e-7), ("a", 1e-8),
                      ("delta_T_z", 1e-6)):
        np.testing.assert_allclose(getattr(new, name)[1:], getattr(old, name)[1:], rtol=tol,
                                   err_msg=name)
    np.testing.assert_allclose(new.T_z[1:], old.T_z[1:], atol=1e-7)
    assert new.zeta_dot[0] == pytest.approx(old.zeta_dot[0], rel=1e-3)
    assert old.water_balance_error() > 1e3 * new.water_balance_error()
    with pytest.raises(ValueError, match="N must be <= 19 with method='nested'"):
        cyl.simulate((0.0, 1.0), N=20, method="nested")


def test_apparent_modulus_of_the_dynamic_stem():
    """M_z of the dynamic state: the steady stem's at the start, its unstressed value
    3 pi mu a^2 as the turgor vanishes."""
    st = Cylinder(2.0, 1.0).steady(tol=1e-12)
    d = Cylinder(2.0, 1.0).simulate((0.0, 1.0), N=16, t_eval=[0.0, 1.0])
    assert d.M_z[0] == pytest.approx(st.M_z, rel=1e-9)
    assert d.M_z0[0] == pytest.approx(st.M_z0, rel=1e-9)
    ratios = []
    for p_a in (1e-2, 1e-4):
        dd = Cylinder(1.0, 1.0, p_a=p_a, mu=2.0).simulate((0.0, 1.0), N=8, t_eval=[0.0, 1.0])
        np.testing.assert_allclose(dd.M_z0, 3 * np.pi * 2.0 * dd.a ** 2, rtol=1e-14)
        ratios.append(abs(dd.M_z[-1] / dd.M_z0[-1] - 1))
    assert ratios[1] < 1e-4 and ratios[1] < 0.02 * ratios[0]


def test_failed_run_names_the_reason_and_keeps_the_rows():
    import cellnet

    cyl = Cylinder(1.0, 1.0)
    with pytest.raises(cellnet.IntegrationError, match="max_steps") as info:
        cyl.simulate((0.0, 5.0), N=8, t_eval=np.linspace(0, 5, 6), max_steps=3)
    part = info.value.partial
    assert 1 <= part.t.size < 6 and np.all(np.isfinite(part.zeta_dot))


@pytest.mark.parametrize("tau_r,tau_theta", [(np.inf, 10.0), (5.0, 20.0)])
def test_anisotropic_growth_on_the_axis_warns(tau_r, tau_theta):
    """tau_r != tau_theta: the hoop and radial stresses differ on the axis (a logarithmic
    singularity of T_r there); the run says so."""
    cyl = Cylinder(1.0, 1.0, tau_r=tau_r, tau_theta=tau_theta)
    with pytest.warns(RuntimeWarning, match="singularity"):
        d = cyl.simulate((0.0, 5.0), N=8, t_eval=[0.0, 5.0])
    assert abs(d.T_r[-1, 0] - d.T_theta[-1, 0]) > 1e-3     # what the warning is about
    _balances_closed(d)


@pytest.mark.parametrize("kw,match", [(dict(boundary="dirichlet"), "^boundary"),
                                      (dict(fixed_step=0.0), "^fixed_step"),
                                      (dict(max_steps=0), "^max_steps"),
                                      (dict(initial="flat"), "^initial"),
                                      (dict(method="nested", fixed_step=0.1), "^fixed_step")])
def test_simulate_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        Cylinder(1.0, 1.0).simulate((0.0, 1.0), N=4, **kw)


@pytest.mark.slow
@pytest.mark.parametrize("A,dtau", [(0.05, 0.0), (0.05, 10.0), (20.0, 0.0), (20.0, 10.0)])
def test_extreme_stems_close_their_balances(A, dtau):
    """The stationarity grid of the stress tests with radial growth on and off: balances
    closed, the steady start stationary when radial and hoop growth are off."""
    off = Cylinder(A, dtau, tau_r=np.inf, tau_theta=np.inf)
    st = off.steady()
    d = off.simulate((0.0, 2.0), t_eval=np.linspace(0.0, 2.0, 21), rtol=1e-9, atol=1e-12)
    # the thin stem's Darcy factor 4/A^2 = 1600 stiffens the water rows: zeta_dot's time error
    # (measured 2.5e-7 at rtol 1e-9) and the ledger's round-off (6e-11) grow with it
    thin = A < 1.0
    np.testing.assert_allclose(d.zeta_dot, st.zeta_dot, rtol=1e-6 if thin else 1e-7)
    np.testing.assert_allclose(d.mean_pressure, st.mean_pressure, rtol=1e-9)
    _balances_closed(d, water=1e-9 if thin else None)
    on = Cylinder(A, dtau).simulate((0.0, 2.0), t_eval=np.linspace(0.0, 2.0, 21))
    _balances_closed(on, water=1e-9 if thin else None)


@pytest.mark.slow
def test_convergence_in_N_to_128():
    """Fixed steps (the same time discretisation for every N): zeta_dot, T_z(a) - T_z(0) and
    the mean pressure converge geometrically in N, and N = 128 runs with closed balances and
    agrees. zeta_dot goes through the collocation's second derivative and carries its
    round-off, ~eps N^4 (benchmarks/README.md: 5e-8 at N = 128), so N = 128 is compared at
    that level and the geometric decay below N = 24."""
    cyl = Cylinder(1.0, 1.0)
    runs = {N: cyl.simulate((0.0, 4.0), N=N, t_eval=[0.0, 4.0], fixed_step=0.05)
            for N in (4, 6, 8, 24, 128)}
    ref = runs[24]
    for name in ("zeta_dot", "delta_T_z", "mean_pressure"):
        err = [abs(getattr(runs[N], name)[-1] - getattr(ref, name)[-1]) for N in (4, 6, 8)]
        assert err[0] > 3 * err[1] > 9 * err[2], (name, err)
    big = runs[128]
    _balances_closed(big)
    assert big.stats["surface_pressure_error"] < 1e-10
    assert abs(big.mean_pressure[-1] - ref.mean_pressure[-1]) < 1e-12
    assert abs(big.delta_T_z[-1] - ref.delta_T_z[-1]) < 1e-10
    assert abs(big.zeta_dot[-1] / ref.zeta_dot[-1] - 1) < 1e-5
