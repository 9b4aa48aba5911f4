"""continuum.Rod: the dynamic growing rod (paper Sec. 3) and its BTCS baseline.

Checks: compiled kernels against their numpy twins and finite differences; the frozen
(cellular) rod against cellnet's chain loop; water balance (ledger to round-off, quadrature
independently); measured spatial order 2 (uniform and non-uniform grids), temporal order 4
(Rodas4, fixed steps) and 1 (BTCS), BTCS -> Rodas4 as dt -> 0; convergence of a dynamic rod to
the self-similar competition solution with an O(eta^2) gap to the first-order asymptotics;
bad input refused naming the parameter. Osmolyte transport: off = the two-variable path bit
for bit; its Jacobian; uniform pi = the two-variable rod; osmolyte and water balances to
round-off (with and without advection, sources, a Dirichlet end); a diffusing cosine mode
against the discrete and continuous decay rates; water driven towards high pi, n >= 0.
"""
import numpy as np
import pytest
from scipy.integrate import simpson
from scipy.interpolate import CubicSpline

from continuum import rod as R

SMOOTH = dict(stiffness=lambda S: 1 - 0.3 * np.exp(-S**2), k=1.0, p_star=0.15, eps_star=0.05,
              left=("dirichlet", 0.12), right=("robin", 1.0, 0.14))


def eps0(S):
    return 0.12 + 0.02 * np.cos(S)


@pytest.fixture(scope="module")
def smooth_rod():
    return R.Rod(domain=(-5, 5), n_cells=40, **SMOOTH)


# -- kernels -------------------------------------------------------------------------------

@pytest.mark.parametrize("eulerian", [True, False])
@pytest.mark.parametrize("green", [False, True])
def test_kernels_match_numpy_and_finite_differences(eulerian, green):
    rod = R.Rod(domain=(-3, 3), n_cells=7, stiffness=lambda S: 1 + 0.3 * np.sin(S),
                permeability=lambda S: 1 + 0.2 * S, k=0.5, p_star=0.2, eps_star=0.05,
                left=("dirichlet", 0.1), right=("robin", 2.0, 0.3))
    V, G = rod.initial_state(lambda S: 0.1 + 0.05 * np.cos(S))
    n = V.size
    args = (rod.P, rod.bc, eulerian, rod.c0, green)
    fV, fG, psi, cond = np.empty(n), np.empty(n), np.empty(n), np.empty(n + 1)
    q = R.rod_rhs(V, G, *args, fV, fG, psi, cond)
    gV, gG, qq = R.rhs_numpy(V, G, *args)
    assert np.allclose(fV, gV, rtol=0, atol=1e-15) and np.allclose(fG, gG, rtol=0, atol=1e-15)
    assert abs(q - qq) < 1e-15 and abs(fV.sum() - q) < 1e-15
    J = np.empty((R.N_JAC, n))
    R.rod_jacobian(V, G, *args, psi, cond, J)
    Jb = R.jacobian_numpy(V, G, *args)
    assert np.max(np.abs(J - Jb)) < 1e-13
    y = np.concatenate([V, G])

    def F(y):
        a, b, qv = R.rhs_numpy(y[:n], y[n:], *args)
        return np.concatenate([a, b, [qv]])

    Jfd = np.empty((2 * n + 1, 2 * n))
    for j in range(2 * n):
        e = np.zeros(2 * n)
        e[j] = 1e-6
        Jfd[:, j] = (F(y + e) - F(y - e)) / 2e-6
    assert np.max(np.abs(R.jacobian_sparse(Jb).toarray() - Jfd[:-1])) < 1e-8
    assert np.max(np.abs(np.concatenate([Jb[R.DQ_V], Jb[R.DQ_G]]) - Jfd[-1])) < 1e-8


def test_uniform_rod_is_a_chain_with_kappa_K_over_h():
    h = 0.25
    rod = R.Rod(domain=(0, 2), n_cells=8, permeability=2.0, left=("dirichlet", 0.1),
                right=("robin", 4.0, 0.0), hydraulics="cellular")
    tissue = rod.to_tissue()
    assert np.allclose(tissue.kappa, 2.0 / h)                  # K/h per wall
    assert np.isclose(tissue.kappa_outer[0], 2 * 2.0 / h)      # Dirichlet: half cell, 2K/h
    assert np.isclose(tissue.kappa_outer[-1], 1 / (1 / 4.0 + h / (2 * 2.0)))  # Robin in series
    assert np.all(tissue.kappa_outer[1:-1] == 0)


def test_frozen_rod_loop_equals_cellnet_chain_loop():
    """With frozen conductances the rod's compiled loop and cellnet's are the same scheme."""
    rod = R.Rod(domain=(-5, 5), n_cells=30, hydraulics="cellular", **SMOOTH)
    t_eval = np.linspace(0, 2, 5)
    via_cellnet = rod.simulate((0, 2), strain0=eps0, t_eval=t_eval, rtol=1e-8)
    V, G = rod.initial_state(eps0)
    out_V, out_G = np.empty((5, 30)), np.empty((5, 30))
    counters = np.zeros(6)
    atol = via_cellnet.stats["atol"]
    from cellnet.numerics import _kernels as CK
    from cellnet.numerics import integrate as CI
    fV, fG, _ = R.rhs_numpy(V, G, rod.P, rod.bc, False, rod.c0, False)
    h0 = CI.initial_step(V, G, fV, fG, 1e-8, atol, 2.0)
    R.rod_integrate(V, G, rod.P, rod.bc, False, rod.c0, False, 0.0, 2.0, h0, 1e-8, atol,
                    1e-13 * 2, t_eval, 0, out_V, out_G, 10**6, counters, CK.RODAS_A,
                    CK.RODAS_C, CK.RODAS_M, CK.RODAS_GAMMA, 0.0)
    assert counters[0] == via_cellnet.stats["steps"]
    assert np.max(np.abs(out_V - via_cellnet.cell_length)) < 1e-12
    assert abs(counters[5] - via_cellnet.stats["exchanged_volume"]) < 1e-12


# -- water balance -------------------------------------------------------------------------

@pytest.mark.parametrize("method", ["rodas4", "btcs", "BDF"])
def test_water_balance(smooth_rod, method):
    t_eval = np.linspace(0, 2, 401)
    kw = dict(fixed_step=0.005) if method == "btcs" else dict(rtol=1e-9)
    res = smooth_rod.simulate((0, 2), strain0=eps0, t_eval=t_eval, method=method, **kw)
    gain = res.length[-1] - res.length[0]
    # the ledger: to round-off (BTCS: to the Newton tolerance)
    assert abs(res.stats["water_balance_error"]) < (1e-12 if method != "btcs" else 1e-9)
    assert abs(gain - res.stats["exchanged_volume"]) < 1e-11 * res.length[0] * (
        1 if method != "btcs" else 100)
    if method != "btcs":
        # independently: the integrated sources + boundary fluxes (Simpson, dt = 0.005;
        # BDF's outputs come from its low-order dense output, hence the looser bound)
        tol = 5e-8 if method == "rodas4" else 1e-6
        assert abs(gain - simpson(res.inflow, x=res.t)) < tol * gain
    assert 0.1 < gain / res.length[0] < 1.0   # the rod grows: a real test


def test_velocity_is_the_rate_of_the_positions(smooth_rod):
    dt = 1e-4
    t_eval = np.array([1 - dt, 1, 1 + dt])
    res = smooth_rod.simulate((0, 2), strain0=eps0, t_eval=t_eval, rtol=1e-11,
                              check_conservation=False)
    fd = (res.s_faces[2] - res.s_faces[0]) / (2 * dt)
    assert np.max(np.abs(res.v_faces[1] - fd)) < 1e-6
    i = np.searchsorted(res.faces0, 0.0)                  # reference S0 = 0 is a face
    assert res.faces0[i] == 0.0 and np.all(res.v_faces[:, i] == 0) and np.all(
        res.s_faces[:, i] == 0)
    assert np.allclose(res.length, res.s_faces[:, -1] - res.s_faces[:, 0])


# -- convergence orders --------------------------------------------------------------------

def _spatial_errors(mapping, ns=(60, 180, 540), n_ref=4860):
    def run(n):
        rod = R.Rod(mapping(np.linspace(-1, 1, n + 1)), **SMOOTH)
        res = rod.simulate((0, 1), strain0=eps0, rtol=1e-11, t_eval=[1.0])
        return rod.S0, res.p[-1]

    ref = CubicSpline(*run(n_ref))
    errs = []
    for n in ns:
        S, p = run(n)
        errs.append(np.max(np.abs(p - ref(S))))
    errs = np.array(errs)
    return errs, np.log(errs[:-1] / errs[1:]) / np.log(3)


def test_spatial_order_two_uniform():
    errs, orders = _spatial_errors(lambda x: 5 * x)
    assert orders[-1] > 1.9 and orders[0] > 1.7, (errs, orders)


def test_spatial_order_two_non_uniform():
    # sinh-stretched grid: cell sizes vary by a factor 2.4 over the rod
    errs, orders = _spatial_errors(lambda x: 5 * np.sinh(1.5 * x) / np.sinh(1.5))
    assert orders[-1] > 1.85 and orders[0] > 1.6, (errs, orders)


@pytest.fixture(scope="module")
def time_reference(smooth_rod):
    return smooth_rod.simulate((0, 1), strain0=eps0, rtol=1e-13, t_eval=[1.0]).p[-1]


def test_temporal_order_four(smooth_rod, time_reference):
    errs = np.array([np.max(np.abs(smooth_rod.simulate(
        (0, 1), strain0=eps0, fixed_step=dt, t_eval=[1.0]).p[-1] - time_reference))
        for dt in (0.2, 0.1, 0.05)])
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(orders > 3.8) and np.all(orders < 4.3), (errs, orders)


def test_btcs_order_one_and_agrees_with_rodas4(smooth_rod, time_reference):
    errs = np.array([np.max(np.abs(smooth_rod.simulate(
        (0, 1), strain0=eps0, fixed_step=dt, t_eval=[1.0], method="btcs").p[-1]
        - time_reference)) for dt in (0.1, 0.05, 0.025, 0.0125)])
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(np.abs(orders - 1) < 0.05), (errs, orders)
    assert errs[-1] < 1e-4        # -> the Rodas4 solution of the same semi-discrete system


def test_method_of_lines_agrees(smooth_rod, time_reference):
    res = smooth_rod.simulate((0, 1), strain0=eps0, rtol=1e-10, t_eval=[1.0], method="Radau")
    assert np.max(np.abs(res.p[-1] - time_reference)) < 1e-8


def test_green_law_runs_and_conserves():
    rod = R.Rod(domain=(-5, 5), n_cells=40, growth="green", **SMOOTH)
    a = rod.simulate((0, 1), strain0=eps0, rtol=1e-10, t_eval=[1.0])
    b = rod.simulate((0, 1), strain0=eps0, rtol=1e-10, t_eval=[1.0], method="BDF")
    assert np.max(np.abs(a.p - b.p)) < 1e-7
    lin = R.Rod(domain=(-5, 5), n_cells=40, **SMOOTH).simulate((0, 1), strain0=eps0,
                                                               t_eval=[1.0])
    assert a.length[-1] > lin.length[-1]   # (a^2 - a*^2)/2 > a - a* above the threshold
    assert abs(a.stats["water_balance_error"]) < 1e-12


# -- the competition problem ---------------------------------------------------------------

COMP = dict(k=1.0, p_star=0.15, eps_star=0.1)


def _competition(eta, t_eval):
    from continuum.asymptotics import competition_asymptotic
    rod = R.Rod(domain=(-12, 12), n_cells=240, stiffness=R.step_stiffness(eta), **COMP)
    p_start = competition_asymptotic(rod.S0, eta=eta, **COMP)
    res = rod.simulate((0, t_eval[-1]), strain0=p_start / rod.f, rtol=1e-9, t_eval=t_eval)
    err = [np.max(np.abs(res.p[j] - competition_asymptotic(res.s[j], eta=eta, **COMP)))
           for j in range(len(t_eval))]
    return res, np.array(err)


def test_competition_converges_to_self_similar_solution():
    """Started from the asymptotic profile, the rod settles on a steady profile p(s) that
    differs from the first-order formula by O(eta^2) (error ratio 4 when eta doubles)."""
    t_eval = [0.0, 12.0, 20.0]
    res5, e5 = _competition(0.05, t_eval)
    res10, e10 = _competition(0.1, t_eval)
    # steady in the interface frame: p(s) at t = 12 and t = 20 coincide
    s = np.linspace(-10, 10, 200)        # symmetric, avoids s = 0

    def on_s(res, j):
        # one spline per side: p'' jumps at the interface (a face, at s = 0 for all t)
        side = res.S0 > 0
        out = np.empty_like(s)
        for m, q in ((side, s > 0), (~side, s < 0)):
            out[q] = CubicSpline(res.s[j, m], res.p[j, m])(s[q])
        return out

    p0 = (COMP["eps_star"] + COMP["k"] * COMP["p_star"]) / (1 + COMP["k"])
    for res, eta in ((res5, 0.05), (res10, 0.1)):
        dp = eta * p0 / (1 + COMP["k"])          # the pressure drop across the interface
        # steady to 0.5 % of dp; what drifts is the discretisation error next to the
        # interface, whose material cells stretch (h grows by exp(a t))
        assert np.max(np.abs(on_s(res, 2) - on_s(res, 1))) < 5e-3 * dp
        i0 = np.searchsorted(res.faces0, 0.0)
        assert np.all(res.s_faces[:, i0] == 0) and np.all(res.v_faces[:, i0] == 0)
        # the frame: the interface stays at s = 0 with v = 0; far away v' = the K = 0 values
        a = COMP["k"] * (COMP["p_star"] - COMP["eps_star"]) / (1 + COMP["k"])
        dv = np.diff(res.v_faces[-1]) / np.diff(res.s_faces[-1])   # expansion rate v'
        assert np.allclose(dv[[0, -1]], [a, a + eta * p0 * COMP["k"] / (1 + COMP["k"])],
                           rtol=2 * eta**2)  # the K = 0 asymptotes (eq. after Fig. 4)
    ratio = e10[-1] / e5[-1]
    assert 3.6 < ratio < 4.4, (e5, e10)
    assert e5[-1] < 0.05 * 0.05**2
    dp = 0.1 * (0.1 + 0.15) / 2 / 2            # Delta p = eta p0/(1+k): the signal is larger
    assert e10[-1] < 0.1 * dp


# -- hormone profile -----------------------------------------------------------------------

def test_hormone_concentration():
    s = np.linspace(0, 5, 11)
    rho = R.hormone_concentration(s, D=0.0, v_a=2.0, beta=0.5)
    assert np.allclose(rho, np.exp(-s * 0.5 / 2.0))     # sigma = v_a/beta
    num = R.hormone_concentration(s, D=0.3, v_a=2.0, beta=0.5, v=lambda x: 0 * x)
    assert np.allclose(num, R.hormone_concentration(s, D=0.3, v_a=2.0, beta=0.5), atol=2e-5)
    # D = 0 with a velocity field: rho'/rho = -(v' + beta)/(v + v_a); v = 0.5 s gives
    # rho = (1 + s/4)^(-(0.5 + 0.5)/0.5) = (1 + s/4)^-2 for v_a = 2, beta = 0.5
    adv = R.hormone_concentration(s, D=0.0, v_a=2.0, beta=0.5, v=lambda x: 0.5 * x,
                                  dv=lambda x: 0.5 + 0 * x)
    assert np.allclose(adv, (1 + s / 4) ** -2, rtol=1e-5)
    f = R.hormone_stiffness(0.4, D=0.0, v_a=1.0, beta=1.0)
    assert np.allclose(f(s), 1 - 0.4 * np.exp(-s)) and f.interfaces == (0.0,)
    g = R.exponential_stiffness(0.4, 1.0)
    assert np.allclose(g(s), f(s))


# -- bad input -----------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, name", [
    (dict(stiffness=-1.0), "stiffness"),
    (dict(stiffness=lambda S: np.ones(3)), "stiffness"),
    (dict(permeability=0.0), "permeability"),
    (dict(k=-1.0), "k"),
    (dict(eps_star=-0.1), "eps_star"),
    (dict(p_star=np.nan), "p_star"),
    (dict(left="wet"), "left"),
    (dict(right=("robin", -1.0, 0.0)), "right"),
    (dict(growth="exponential"), "growth"),
    (dict(hydraulics="magic"), "hydraulics"),
    (dict(domain=(1.0, -1.0)), "domain"),
    (dict(n_cells=0), "n_cells"),
    (dict(reference=100.0), "reference"),
    (dict(faces=[0.0, 1.0, 0.5]), "faces"),
    (dict(faces=[-1.0, -0.3, 0.3, 1.0], stiffness=R.step_stiffness(0.1)), "faces"),
])
def test_bad_construction_names_the_parameter(kwargs, name):
    faces = kwargs.pop("faces", None)
    with pytest.raises(ValueError, match=f"^{name}"):
        R.Rod(faces, domain=kwargs.pop("domain", (-1.0, 1.0)), n_cells=kwargs.pop("n_cells", 4),
              **kwargs)


@pytest.mark.parametrize("kwargs, name", [
    (dict(t_span=(1.0, 0.0)), "t_span"),
    (dict(rtol=0.0), "rtol"),
    (dict(atol=-1.0), "atol"),
    (dict(method="euler"), "method"),
    (dict(method="btcs"), "fixed_step"),
    (dict(fixed_step=-0.1), "fixed_step"),
    (dict(t_eval=[0.5, 0.2]), "t_eval"),
    (dict(strain0=-2.0), "strain0"),
])
def test_bad_simulate_input_names_the_parameter(kwargs, name):
    rod = R.Rod(domain=(-1, 1), n_cells=4)
    t_span = kwargs.pop("t_span", (0.0, 1.0))
    with pytest.raises(ValueError, match=f"^{name}"):
        rod.simulate(t_span, **kwargs)


def test_bad_helpers():
    with pytest.raises(ValueError, match="^eta"):
        R.step_stiffness(1.0)
    with pytest.raises(ValueError, match="^sigma"):
        R.exponential_stiffness(0.1, 0.0)
    with pytest.raises(ValueError, match="^v_a"):
        R.hormone_concentration([0.0], D=0.0, v_a=0.0, beta=1.0)


# -- osmolyte transport --------------------------------------------------------------------

OSMO_BASE = dict(stiffness=lambda S: 1 - 0.3 * np.exp(-S**2), eps_star=0.05,
                 left=("dirichlet", 0.12), right=("robin", 1.0, 0.14))


def test_osmolytes_off_is_the_two_variable_path_bit_for_bit(smooth_rod):
    """osmolytes=None runs the untouched compiled loop: same numbers as calling it directly."""
    from cellnet.numerics import _kernels as CK
    from cellnet.numerics import integrate as CI
    rod = R.Rod(domain=(-5, 5), n_cells=40, osmolytes=None, **SMOOTH)
    t_eval = np.linspace(0, 2, 5)
    res = rod.simulate((0, 2), strain0=eps0, t_eval=t_eval, rtol=1e-8)
    assert res.pi is None and res.osmolyte is None and "osmolyte_balance_error" not in res.stats
    V, G = rod.initial_state(eps0)
    fV, fG, _ = R.rhs_numpy(V, G, rod.P, rod.bc, True, rod.c0, False)
    atol = res.stats["atol"]
    h0 = CI.initial_step(V, G, fV, fG, 1e-8, atol, 2.0)
    out_V, out_G, counters = np.empty((5, 40)), np.empty((5, 40)), np.zeros(6)
    R.rod_integrate(V, G, rod.P, rod.bc, True, rod.c0, False, 0.0, 2.0, h0, 1e-8, atol,
                    1e-13 * 2, t_eval, 0, out_V, out_G, 10**6, counters, CK.RODAS_A,
                    CK.RODAS_C, CK.RODAS_M, CK.RODAS_GAMMA, 0.0)
    assert np.array_equal(res.cell_length, out_V) and np.array_equal(res.grown_length, out_G)
    assert res.stats["exchanged_volume"] == counters[5] and res.stats["steps"] == counters[0]
    for method, kw in (("BDF", {}), ("btcs", dict(fixed_step=0.1))):
        a = rod.simulate((0, 1), strain0=eps0, t_eval=[1.0], method=method, **kw)
        b = smooth_rod.simulate((0, 1), strain0=eps0, t_eval=[1.0], method=method, **kw)
        assert np.array_equal(a.p, b.p) and np.array_equal(a.v_faces, b.v_faces)


def test_osmolyte_jacobian_matches_dense_finite_differences():
    rod = R.Rod(domain=(-3, 3), n_cells=7, permeability=lambda S: 1 + 0.2 * S, k=0.5,
                p_star=0.2, **OSMO_BASE,
                osmolytes=dict(pi0=lambda S: 0.3 + 0.1 * np.sin(S), D=lambda S: 0.2 + 0.05 * S,
                               source=0.1, left=("dirichlet", 0.25), right=("dirichlet", 0.4),
                               advection=0.7, pi_ref=0.3))
    O = rod.osmolytes
    V, G = rod.initial_state(lambda S: 0.1 + 0.05 * np.cos(S))
    n = V.size
    args = (rod.P, rod.bc, True, rod.c0, False, O.D, O.advection, O.obc, O.pi_ref, rod.h)

    def f(y):
        return R._osmolyte_pack(*R.osmolyte_rhs_numpy(y[0:3 * n:3], y[1:3 * n:3],
                                                      y[2:3 * n:3], O.source, *args))

    y = np.concatenate([np.stack([V, G, O.pi0 * V], axis=1).ravel(), [0.0, 0.0]])
    fv = f(y)
    assert abs(fv[0:3 * n:3].sum() - fv[-2]) < 1e-15 and abs(fv[2:3 * n:3].sum() - fv[-1]) < 1e-15
    J = R.osmolyte_jacobian_fd(f, y, fv, np.full(y.size, 1e-6)).toarray()
    Jfd = np.empty((y.size, y.size))
    for j in range(y.size):
        e = np.zeros(y.size)
        e[j] = 1e-6
        Jfd[:, j] = (f(y + e) - f(y - e)) / 2e-6
    assert np.max(np.abs(J - Jfd)) < 1e-5 * np.max(np.abs(Jfd))
    assert np.all(J[0:3 * n:3].sum(axis=0) == J[-2]) and np.all(J[:, -2:] == 0)


def test_uniform_osmotic_pressure_reproduces_the_two_variable_rod():
    """Uniform pi0 with no diffusion or source: advection with the face water fluxes keeps
    pi uniform exactly (inflow at the ends carries pi0), so the rod is the constant-pi one."""
    t_eval = np.linspace(0, 2, 5)
    plain = R.Rod(domain=(-5, 5), n_cells=40, k=0.0, **OSMO_BASE).simulate(
        (0, 2), strain0=eps0, t_eval=t_eval, rtol=1e-10)
    osmo = R.Rod(domain=(-5, 5), n_cells=40, k=0.0, **OSMO_BASE,
                 osmolytes=dict(pi0=0.3, pi_ref=0.3, left=("dirichlet", 0.3),
                                right=("dirichlet", 0.3))).simulate(
        (0, 2), strain0=eps0, t_eval=t_eval, rtol=1e-10)
    assert np.max(np.abs(osmo.pi - 0.3)) < 1e-14
    assert np.max(np.abs(osmo.p - plain.p)) < 1e-8
    assert np.max(np.abs(osmo.length - plain.length)) < 1e-8
    assert abs(osmo.stats["exchanged_volume"] - plain.stats["exchanged_volume"]) < 1e-8
    assert np.abs(np.diff(plain.cell_length, axis=0)).max() > 1e-3   # water moves
    # no-flux ends for the osmolytes and water too: same again, amounts fixed per rod
    closed = dict(OSMO_BASE, left="no-flux", right="no-flux")
    a = R.Rod(domain=(-5, 5), n_cells=40, **closed).simulate((0, 2), strain0=eps0,
                                                             t_eval=t_eval, rtol=1e-10)
    b = R.Rod(domain=(-5, 5), n_cells=40, **closed, osmolytes=dict(pi0=0.3, pi_ref=0.3)
              ).simulate((0, 2), strain0=eps0, t_eval=t_eval, rtol=1e-10)
    assert np.max(np.abs(a.p - b.p)) < 1e-8 and np.max(np.abs(b.pi - 0.3)) < 1e-14
    with pytest.raises(ValueError, match="^method"):
        R.Rod(domain=(-1, 1), n_cells=4, osmolytes=dict(pi0=0.3)).simulate((0, 1),
                                                                          method="rodas4")


@pytest.mark.parametrize("advection", [1.0, 0.0])
def test_osmolyte_balance(advection):
    """No source, no-flux osmolyte ends: the total amount is constant to round-off; with a
    source (and a Dirichlet end) it changes by exactly the ledgered uptake, which matches the
    integrated source independently."""
    rod_kw = dict(domain=(-5, 5), n_cells=40, k=1.0, p_star=0.15, **OSMO_BASE)
    osmo = dict(pi0=lambda S: 0.3 + 0.1 * np.tanh(S), D=0.2, advection=advection, pi_ref=0.3)
    t_eval = np.linspace(0, 2, 201)
    res = R.Rod(**rod_kw, osmolytes=osmo).simulate((0, 2), strain0=eps0, t_eval=t_eval,
                                                   rtol=1e-9)
    total = res.osmolyte.sum(axis=1)
    assert np.max(np.abs(total - total[0])) < 1e-13 * total[0]
    assert abs(res.stats["osmolyte_balance_error"]) < 1e-13
    assert abs(res.stats["water_balance_error"]) < 1e-12
    assert np.allclose(res.pi * res.cell_length, res.osmolyte, rtol=1e-14)
    assert 0.05 < res.length[-1] / res.length[0] - 1 < 1.0          # it grows: a real test
    # a uniform source per unit current length: uptake = xi * integral of L(t) dt
    xi = 0.05
    src = R.Rod(**rod_kw, osmolytes=dict(osmo, source=lambda t, S: xi + 0 * S)).simulate(
        (0, 2), strain0=eps0, t_eval=t_eval, rtol=1e-9)
    gain = src.osmolyte[-1].sum() - src.osmolyte[0].sum()
    assert abs(src.stats["osmolyte_balance_error"]) < 1e-13
    assert abs(gain - src.stats["exchanged_osmolyte"]) < 1e-13 * src.osmolyte[0].sum()
    assert abs(gain - simpson(xi * src.length, x=src.t)) < 1e-6 * gain
    # a Dirichlet end exchanges osmolytes (diffusion + the inflowing water): ledgered too
    dir_ = R.Rod(**rod_kw, osmolytes=dict(osmo, left=("dirichlet", 0.5))).simulate(
        (0, 2), strain0=eps0, t_eval=[0, 2], rtol=1e-9)
    gain = dir_.osmolyte[-1].sum() - dir_.osmolyte[0].sum()
    assert gain > 0.01 and abs(dir_.stats["osmolyte_balance_error"]) < 1e-13


def test_osmolyte_diffusion_cosine_mode():
    """A non-growing rod without water flux (K -> 0): pi - mean decays as a discrete cosine
    mode, exp(-lambda t) with lambda = 2D(1 - cos(q h))/h^2 -> D q^2 (O(h^2))."""
    L, n, D, q = 4.0, 40, 0.5, 2 * np.pi / 4.0
    rod = R.Rod(domain=(0, L), n_cells=n, permeability=1e-14, eps_star=10.0,
                osmolytes=dict(pi0=lambda S: 1 + 0.5 * np.cos(q * S), D=D))
    t_eval = np.linspace(0, 1, 5)
    res = rod.simulate((0, 1), t_eval=t_eval, rtol=1e-10)
    h = L / n
    lam = 2 * D * (1 - np.cos(q * h)) / h**2
    exact = 1 + 0.5 * np.cos(q * rod.S0)[None, :] * np.exp(-lam * t_eval)[:, None]
    assert np.max(np.abs(res.pi - exact)) < 1e-8
    cont = 1 + 0.5 * np.cos(q * rod.S0)[None, :] * np.exp(-D * q**2 * t_eval)[:, None]
    err = np.max(np.abs(res.pi - cont))
    # the O(h^2) gap: lambda = D q^2 (1 - (q h)^2/12 + ...), amplitude 0.5, largest at t = 1
    gap = 0.5 * np.exp(-D * q**2) * D * q**2 * (q * h)**2 / 12
    assert 0.95 * gap < err < 1.05 * gap, (err, gap)
    assert np.max(np.abs(res.cell_length - h)) < 1e-10                 # no water moved
    assert abs(res.stats["osmolyte_balance_error"]) < 1e-14


def test_osmotic_gradient_drives_water_towards_high_pi():
    """pi higher for S > 0: water flows right (psi = p - pi lower there), the right half
    swells more than its mirror image, the length balance still holds and n stays >= 0."""
    sym = dict(domain=(-5, 5), n_cells=40, k=1.0, p_star=0.15, eps_star=0.05,
               left=("dirichlet", 0.12), right=("dirichlet", 0.12))
    t_eval = np.linspace(0, 2, 801)    # resolves the initial boundary layer for Simpson
    res = R.Rod(**sym, osmolytes=dict(pi0=lambda S: 0.3 + 0.05 * np.tanh(2 * S), pi_ref=0.3)
                ).simulate((0, 2), strain0=0.1, t_eval=t_eval, rtol=1e-9)
    mid = 20                                             # the face at S0 = 0 (reference)
    assert res.faces0[mid] == 0.0
    l = res.cell_length[-1]
    assert np.all(l[20:] > l[:20][::-1])                # right cells longer than mirror ones
    assert res.s_faces[-1, -1] > -res.s_faces[-1, 0] + 0.1
    assert abs(res.stats["water_balance_error"]) < 1e-12
    gain = res.length[-1] - res.length[0]
    assert abs(gain - simpson(res.inflow, x=res.t)) < 1e-6 * gain
    # psi = p - pi + pi_ref decreases across S0 = 0, so the face flux c (psi_l - psi_r) > 0
    assert res.psi[0, 20] < res.psi[0, 19] and np.all(np.diff(res.psi[0]) < 0)
    # pure water into an osmolyte-free half: upwind advection keeps n >= 0 (here exactly 0)
    res0 = R.Rod(**sym, osmolytes=dict(pi0=lambda S: 0.3 * (S > 0), pi_ref=0.15)).simulate(
        (0, 2), strain0=0.1, t_eval=[0, 1, 2], rtol=1e-9)
    assert np.all(res0.osmolyte >= 0) and np.all(res0.osmolyte[:, :20] == 0)
    assert res0.osmolyte[-1, 20:].sum() > 0


@pytest.mark.parametrize("osmo, match", [
    (dict(pi0=-0.1), r"osmolytes\['pi0'\]"),
    (dict(D=-1.0), r"osmolytes\['D'\]"),
    (dict(advection=2.0), r"osmolytes\['advection'\]"),
    (dict(left=("dirichlet", -1.0)), r"osmolytes\['left'\]"),
    (dict(right="open"), r"osmolytes\['right'\]"),
    (dict(source=lambda t, S: np.ones(2)), r"osmolytes\['source'\]"),
    (dict(pi_ref=np.nan), r"osmolytes\['pi_ref'\]"),
    (dict(diffusivity=1.0), "osmolytes"),
    ("pi=0.3", "osmolytes"),
])
def test_bad_osmolytes_names_the_parameter(osmo, match):
    with pytest.raises(ValueError, match="^" + match):
        R.Rod(domain=(-1, 1), n_cells=4, osmolytes=osmo)


# -- progress ------------------------------------------------------------------------------

def _same_result(a, b):
    import dataclasses

    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y, equal_nan=True), f.name
        elif f.name == "stats":
            timing = ("run_seconds", "compile_seconds")
            np.testing.assert_equal({k: v for k, v in x.items() if k not in timing},
                                    {k: v for k, v in y.items() if k not in timing})
        else:
            assert x == y, f.name


OSMO_ROD = dict(domain=(-3, 3), n_cells=7, k=0.5, p_star=0.2, **OSMO_BASE,
                osmolytes=dict(pi0=0.3, D=0.2, left=("dirichlet", 0.25),
                               right=("dirichlet", 0.4)))


@pytest.mark.parametrize("rod_kw, kw, pieces", [
    ({}, {}, True),
    ({}, dict(fixed_step=0.01), True),
    ({}, dict(method="BDF"), True),
    ({}, dict(method="LSODA"), True),
    ({}, dict(method="btcs", fixed_step=0.05), False),
    (dict(hydraulics="cellular"), {}, True),
    ("osmolytes", {}, True),
])
def test_progress_reports_increasing_times_and_changes_nothing(monkeypatch, rod_kw, kw,
                                                               pieces):
    monkeypatch.setattr(R, "PROGRESS_STEPS", 3)  # many pieces of the compiled loops
    rod = R.Rod(**OSMO_ROD) if rod_kw == "osmolytes" else \
        R.Rod(domain=(-5, 5), n_cells=40, **SMOOTH, **rod_kw)
    args = dict(strain0=0.1, t_eval=np.linspace(0, 1.5, 4), rtol=1e-8, **kw)
    alone = rod.simulate((0.0, 1.5), **args)
    times = []
    reported = rod.simulate((0.0, 1.5), progress=times.append, **args)
    _same_result(alone, reported)
    assert times[0] == 0.0 and times[-1] == 1.5
    assert all(b > a for a, b in zip(times, times[1:]))
    assert (len(times) > 4) == pieces  # btcs: the start and the end only


def test_progress_with_a_step_budget_stops_where_the_plain_run_stops(monkeypatch):
    monkeypatch.setattr(R, "PROGRESS_STEPS", 3)
    rod = R.Rod(domain=(-5, 5), n_cells=40, **SMOOTH)
    errors, times = [], []
    for progress in (None, times.append):
        with pytest.raises(R.RodIntegrationError, match="max_steps=7 reached") as info:
            rod.simulate((0.0, 1.5), strain0=0.1, rtol=1e-8, max_steps=7, progress=progress)
        errors.append(info.value)
    _same_result(errors[0].partial, errors[1].partial)
    assert errors[0].partial.stats["steps"] == 7 and len(times) == 4  # 0, 3, 6, 7 steps
    assert times[-1] < 1.5
    with pytest.raises(ValueError, match="^progress"):
        rod.simulate((0.0, 1.0), progress="yes")


def test_water_balance_is_relative_to_the_water_that_moved_as_the_networks():
    """A rod growing 2e4-fold: the error is (L_end - L0 - exchanged) / (L0 + |exchanged|),
    the definition cellnet.Tissue reports, and closes to round-off without a warning."""
    import warnings

    from cellnet.numerics.integrate import WATER_BALANCE_DEFINITION

    rod = R.Rod(domain=(-5, 5), n_cells=20, k=1.0, p_star=0.5, eps_star=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        res = rod.simulate((0, 40), strain0=0.1, t_eval=np.linspace(0, 40, 11))
    st = res.stats
    L0, L1, moved = res.length[0], res.length[-1], st["exchanged_volume"]
    assert L1 / L0 > 1e4  # the old scale (L0) was 1e4 times too small
    assert st["water_balance_scale"] == pytest.approx(L0 + abs(moved), rel=1e-14)
    assert st["water_balance_error"] == pytest.approx((L1 - L0 - moved) / (L0 + abs(moved)),
                                                      abs=1e-18)
    assert abs(st["water_balance_error"]) < 1e-14
    assert st["water_balance_definition"] == WATER_BALANCE_DEFINITION
