"""The poromorphoelastic field (continuum.MorphoelasticField): pointwise laws, Jacobian,
free growth, manufactured solutions, the stem of continuum.Cylinder, conservation, errors."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from continuum import _morpho_forms as mf
from continuum import meshes
from continuum.morphoelastic import InvertedElementError, MorphoelasticField

ALL = [(i, j) for i in range(3) for j in range(3)]


def _random_state(rng, n=6):
    F = np.eye(3) + 0.2 * rng.standard_normal((n, 3, 3))
    G = np.eye(3) + 0.2 * rng.standard_normal((n, 3, 3))
    return F, G


def test_pointwise_derivatives_match_central_differences():
    rng = np.random.default_rng(1)
    F, G = _random_state(rng)
    n = F.shape[0]
    p, mu, lam = rng.random(n), np.full(n, 1.3), np.full(n, 2.1)
    P, dPdF, _, dPdG, _ = mf.piola(F, G, p, mu, lam, g_comps=ALL)
    D = np.broadcast_to(np.diag([1.0, 0.5, 0.2]), (n, 3, 3)).copy()
    Es = np.broadcast_to(0.01 * np.eye(3), (n, 3, 3)).copy()
    rate, dRF, dRG = mf.growth_rate(F, G, D, Es, f_comps=ALL, g_comps=ALL)
    K = rng.standard_normal((n, 3, 3))
    K = K @ np.swapaxes(K, 1, 2)
    g = rng.standard_normal((n, 3))
    q, _, dq, _ = mf.darcy_flux(F, K, g)

    def energy(F):   # J_G Psi_s(F G^-1) - p J per reference volume: P = dW/dF
        A = F @ np.linalg.inv(G)
        JA = np.linalg.det(A)
        return np.linalg.det(G) * (0.5 * mu * (np.einsum("nij,nij->n", A, A) - 3
                                               - 2 * np.log(JA))
                                   + 0.5 * lam * (JA - 1) ** 2) - p * np.linalg.det(F)

    h = 1e-6
    for m, (k, l) in enumerate(ALL):
        dF = np.zeros((n, 3, 3))
        dF[:, k, l] = h

        def cd(fun):
            return (fun(+dF) - fun(-dF)) / (2 * h)
        np.testing.assert_allclose(cd(lambda e: energy(F + e)), P[:, k, l], atol=2e-8)
        np.testing.assert_allclose(
            cd(lambda e: mf.piola(F + e, G, p, mu, lam, tangent=False)[0]),
            dPdF[..., k, l], atol=2e-8)
        np.testing.assert_allclose(
            cd(lambda e: mf.piola(F, G + e, p, mu, lam, tangent=False)[0]), dPdG[:, m],
            atol=2e-8)
        rate_of = lambda FF, GG: mf.growth_rate(FF, GG, D, Es, f_comps=[], g_comps=[],  # noqa
                                               derivatives=False)[0]
        np.testing.assert_allclose(cd(lambda e: rate_of(F + e, G)), dRF[:, m], atol=2e-8)
        np.testing.assert_allclose(cd(lambda e: rate_of(F, G + e)), dRG[:, m], atol=2e-8)
        np.testing.assert_allclose(
            cd(lambda e: mf.darcy_flux(F + e, K, g, derivatives=False)[0]), dq[:, :, k, l],
            atol=2e-8)


def test_compiled_kernels_match_the_numpy_reference():
    from continuum import _morpho_kernels as mk
    rng = np.random.default_rng(4)
    F, G = _random_state(rng, 50)
    n = F.shape[0]
    p, mu, lam = rng.random(n), np.full(n, 1.3), np.full(n, 2.1)
    comps = np.array(ALL)
    D = np.broadcast_to(np.diag([1.0, 0.5, 0.2]), (n, 3, 3)).copy()
    Es = np.broadcast_to(0.01 * np.eye(3), (n, 3, 3)).copy()
    K = rng.standard_normal((n, 3, 3))
    K = K @ np.swapaxes(K, 1, 2)
    g = rng.standard_normal((n, 3))
    F[0] = np.diag([1.1, 1.1, 0.9])     # repeated eigenvalues of the strain
    G[0] = np.eye(3)
    pairs = [(mf.piola(F, G, p, mu, lam, g_comps=ALL), mk.piola(F, G, p, mu, lam, comps, True)),
             (mf.growth_rate(F, G, D, Es, f_comps=ALL, g_comps=ALL),
              mk.growth_rate(F, G, D, Es, comps, comps, True)),
             (mf.darcy_flux(F, K, g), mk.darcy_flux(F, K, g, True))]
    for ref, got in pairs:
        for a, b in zip(ref, got):
            np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)


def test_tensor_ramp_acts_on_eigenvalues():
    rng = np.random.default_rng(2)
    Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    S = Q @ np.diag([0.3, -0.2, 0.05]) @ Q.T
    np.testing.assert_allclose(mf.ramp(S[None])[0], Q @ np.diag([0.3, 0, 0.05]) @ Q.T,
                               atol=1e-14)


def _square(n=4):
    return meshes.rectangle(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))


@pytest.mark.parametrize("mode", ["plane_strain", "axisymmetric", "3d"])
def test_jacobian_matches_finite_differences(mode):
    rng = np.random.default_rng(3)
    K = np.array([[1.0, 0.2, 0.1], [0.2, 0.6, 0.0], [0.1, 0.0, 0.8]])
    if mode != "3d":
        K = K[:2, :2]
    if mode == "3d":
        g = np.linspace(0, 1, 2)
        mesh = meshes.box(g, g, g)
        mech = {"left": "symmetry", "bottom": "symmetry", "front": "symmetry"}
        water = {"right": ("robin", 0.7, 0.3), "top": ("dirichlet", 0.2)}
    else:
        mesh = _square(3)
        mech = {"bottom": "symmetry", "top": ("plate", 1)}
        if mode == "plane_strain":
            mech["left"] = "symmetry"
        water = {"right": ("robin", 0.7, 0.3), "top": ("dirichlet", 0.2)}
    f = MorphoelasticField(mesh, mu=1.0, lam=1.5, tau=(1.0, 2.0, 0.5), e_star=0.01,
                           K=K, k=0.4, psi_star=0.5, pi=0.1,
                           water=water, mechanics=mech,
                           geometry="axisymmetric" if mode == "axisymmetric" else "auto")
    y = f.initial_state(p0=0.1)
    y[:f.o_w] += 1e-2 * rng.standard_normal(f.o_w)
    y[f.o_G:f.o_e] += 1e-2 * rng.standard_normal(f.o_e - f.o_G)
    Fv, _, Jm = f.residual(y, jacobian=True)
    v = rng.standard_normal(y.size)
    h = 1e-7
    fd = (f.residual(y + h * v)[0] - f.residual(y - h * v)[0]) / (2 * h)
    assert np.max(np.abs(fd - Jm @ v)) < 1e-6 * max(1.0, np.max(np.abs(fd)))


def _uniform_reference(mode, t_eval, mu, lam, tau, e_star, k, psi_star):
    """One material point of the uniform state: the (J, g) ODE with the turgor from the
    free-traction condition (independent of the finite elements)."""
    def turgor(J, g):
        if mode == "plane_strain":   # A = diag(a, a, 1), G = diag(g, g, 1)
            a2 = J / g ** 2
            JA = a2
            return (mu * (a2 - 1) + lam * JA * (JA - 1)) / JA, a2
        a2 = (J / g ** 3) ** (2 / 3)
        JA = a2 ** 1.5
        return (mu * (a2 - 1) + lam * JA * (JA - 1)) / JA, a2

    def rhs(t, s):
        J, g = s
        p, a2 = turgor(J, g)
        return [J * k * (psi_star - p), g * max(0.5 * (a2 - 1) - e_star, 0.0) / tau]
    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), [1.0, 1.0], t_eval=t_eval, method="Radau",
                    rtol=1e-11, atol=1e-13)
    return sol.y[0], sol.y[1], turgor(*sol.y)[0]


@pytest.mark.parametrize("mode", ["plane_strain", "axisymmetric"])
def test_free_uniform_growth_stays_stress_free(mode):
    mu, lam, tau, e_star, k, psi_star = 1.0, 2.0, 1.0, 0.02, 1.0, 0.5
    mech = {"bottom": "symmetry"}
    if mode == "plane_strain":
        mech["left"] = "symmetry"
    f = MorphoelasticField(_square(3), mu=mu, lam=lam, tau=tau, e_star=e_star, K=1.0, k=k,
                           psi_star=psi_star, mechanics=mech,
                           geometry="axisymmetric" if mode == "axisymmetric" else "auto")
    t_eval = np.linspace(0.0, 2.0, 5)
    r = f.simulate((0.0, 2.0), t_eval=t_eval, rtol=1e-8)
    pf = f.point_fields(r.final_state)
    T = pf["T"]
    if mode == "plane_strain":    # F_33 = 1: the out-of-plane stress is not zero
        assert np.max(np.abs(T[:, :2, :2])) < 1e-10
    else:
        assert np.max(np.abs(T)) < 1e-10
    np.testing.assert_allclose(pf["J"], pf["J_A"] * pf["J_G"], rtol=1e-14)
    J_ref, g_ref, p_ref = _uniform_reference(mode, t_eval, mu, lam, tau, e_star, k, psi_star)
    V0 = r.volume[0]
    np.testing.assert_allclose(r.volume / V0, J_ref, rtol=2e-7)
    np.testing.assert_allclose(r.growth[:, :, 0, 0].mean(axis=1), g_ref, rtol=2e-7)
    np.testing.assert_allclose(r.pressure.mean(axis=1), p_ref, rtol=2e-6, atol=1e-9)
    assert np.ptp(r.pressure[-1]) < 1e-9
    assert abs(r.stats["water_balance_error"]) < 1e-13
    assert r.stats["volume_error"] < 1e-10
    np.testing.assert_allclose(r.water - r.water[0], r.exchanged, atol=1e-12)


@pytest.mark.slow
def test_free_uniform_growth_stays_stress_free_3d():
    mu, lam, tau, e_star, k, psi_star = 1.0, 2.0, 1.0, 0.02, 1.0, 0.5
    g = np.linspace(0, 1, 3)
    f = MorphoelasticField(meshes.box(g, g, g), mu=mu, lam=lam, tau=tau, e_star=e_star,
                           K=1.0, k=k, psi_star=psi_star,
                           mechanics={"left": "symmetry", "bottom": "symmetry",
                                      "front": "symmetry"})
    t_eval = np.linspace(0.0, 2.0, 3)
    r = f.simulate((0.0, 2.0), t_eval=t_eval, rtol=1e-8)
    pf = f.point_fields(r.final_state)
    assert np.max(np.abs(pf["T"])) < 1e-10
    np.testing.assert_allclose(pf["J"], pf["J_A"] * pf["J_G"], rtol=1e-14)
    J_ref, g_ref, _ = _uniform_reference("3d", t_eval, mu, lam, tau, e_star, k, psi_star)
    np.testing.assert_allclose(r.volume / r.volume[0], J_ref, rtol=2e-7)
    np.testing.assert_allclose(r.growth[:, :, 1, 1].mean(axis=1), g_ref, rtol=2e-7)
    assert abs(r.stats["water_balance_error"]) < 1e-13


# ------------------------------------------------------------------------------ errors
def test_bad_input_is_refused_by_name():
    m = _square(2)
    mech = {"left": "symmetry", "bottom": "symmetry"}
    with pytest.raises(ValueError, match="lam"):
        MorphoelasticField(m, mu=1.0, lam=0.0, mechanics=mech)
    with pytest.raises(ValueError, match="mu"):
        MorphoelasticField(m, mu=-1.0, lam=1.0, mechanics=mech)
    with pytest.raises(ValueError, match="rigid motion.*translation along y"):
        MorphoelasticField(m, mu=1.0, lam=1.0, mechanics={"left": "symmetry"})
    with pytest.raises(ValueError, match="rigid motion"):
        MorphoelasticField(m, mu=1.0, lam=1.0)
    with pytest.raises(ValueError, match="translation along y"):   # a plate carries no load
        MorphoelasticField(m, mu=1.0, lam=1.0, mechanics={"left": ("roller", 0),
                                                          "bottom": ("plate", 1)})
    with pytest.raises(ValueError, match="unknown part"):
        MorphoelasticField(m, mu=1.0, lam=1.0, mechanics={"nowhere": "fixed"})
    with pytest.raises(ValueError, match="tau"):
        MorphoelasticField(m, mu=1.0, lam=1.0, tau=0.0, mechanics=mech)


def test_inverted_element_is_named():
    m = _square(2)
    f = MorphoelasticField(m, mu=1.0, lam=1.0, mechanics={"left": "fixed", "right": (
        "displacement", lambda x: np.stack([-1.5 * np.ones(len(x)), 0 * x[:, 1]], axis=1))})
    with pytest.raises(InvertedElementError, match="element [0-9]+ is inverted"):
        f.simulate((0.0, 1.0))


# ------------------------------------------------------------------ manufactured solutions
# A finite-strain solution (u, p) with a fixed, non-uniform growth tensor G; the body force
# -Div P and the water source -Div q it needs come from the pointwise laws, F by complex step
# (exact) and the divergences by fourth-order central differences (error ~1e-10).
MMS_MU, MMS_LAM = 1.0, 1.5


def _mms_u(X):
    x = X.T
    if X.shape[1] == 2:
        return np.stack([0.1 * np.sin(np.pi * x[0]) * np.cos(np.pi * x[1]) + 0.05 * x[0],
                         0.08 * np.cos(np.pi * x[0]) * np.sin(np.pi * x[1])
                         - 0.03 * x[1] * x[0]], axis=1)
    return np.stack([0.1 * np.sin(np.pi * x[0]) * np.cos(np.pi * x[1])
                     * np.cos(0.5 * np.pi * x[2]) + 0.05 * x[0],
                     0.08 * np.cos(np.pi * x[0]) * np.sin(np.pi * x[1]) - 0.03 * x[1] * x[2],
                     0.06 * np.sin(np.pi * x[2]) * np.cos(np.pi * x[0] * x[1])], axis=1)


def _mms_p_varying(X):
    x = X.T
    extra = 0.05 * x[2] if X.shape[1] == 3 else 0.0
    return 0.2 + 0.1 * np.sin(np.pi * x[0]) * np.cos(0.7 * np.pi * x[1]) + extra


def _mms_p_uniform(X):
    return 0.2 + 0.0 * X[:, 0]


def _mms_G(X):
    x = X.T
    G = np.broadcast_to(np.eye(3), (X.shape[0], 3, 3)).copy()
    G[:, 0, 0] += 0.1 * x[0]
    G[:, 1, 1] += 0.05 * x[1]
    G[:, 0, 1] += 0.04 * x[0] * x[1]
    if X.shape[1] == 3:
        G[:, 2, 2] += 0.07 * x[2]
        G[:, 2, 0] += 0.03 * x[1]
    return G


def _mms_K(dim):
    return np.array([[1.0, 0.2, 0.1], [0.2, 0.6, 0.0], [0.1, 0.0, 0.8]])[:dim, :dim]


def _grad_cs(f, X, h=1e-30):
    out = []
    for k in range(X.shape[1]):
        Xc = X.astype(complex)
        Xc[:, k] += 1j * h
        out.append(np.imag(f(Xc)) / h)
    return np.stack(out, axis=-1)


def _mms_F(X):
    d = X.shape[1]
    F = np.broadcast_to(np.eye(3), (X.shape[0], 3, 3)).copy()
    F[:, :d, :d] += _grad_cs(_mms_u, X)
    return F


def _div_fd(fun, X, h=1e-3):
    tot = 0.0
    for k in range(X.shape[1]):
        e = np.zeros(X.shape[1])
        e[k] = h
        f = lambda s: fun(X + s * e)[..., k]   # noqa: E731
        tot = tot + (-f(2) + 8 * f(1) - 8 * f(-1) + f(-2)) / (12 * h)
    return tot


def _mms_errors(n, dim, p_ex):
    d_ = dim
    N_ = lambda X: X.shape[0]   # noqa: E731

    def P_of(X):
        return mf.piola(_mms_F(X), _mms_G(X), p_ex(X), np.full(N_(X), MMS_MU),
                        np.full(N_(X), MMS_LAM), tangent=False)[0][:, :d_, :d_]

    def q_of(X):
        K3 = np.zeros((N_(X), 3, 3))
        K3[:, :d_, :d_] = _mms_K(d_)
        gp = np.zeros((N_(X), 3))
        gp[:, :d_] = _grad_cs(p_ex, X)
        return mf.darcy_flux(_mms_F(X), K3, gp, derivatives=False)[0][:, :d_]

    g = np.linspace(0, 1, n + 1)
    mesh = meshes.rectangle(g, g) if dim == 2 else meshes.box(g, g, g)
    parts = list(mesh.boundaries)
    f = MorphoelasticField(mesh, mu=MMS_MU, lam=MMS_LAM, tau=np.inf, K=_mms_K(dim), k=0.0,
                           water={pt: ("dirichlet", p_ex) for pt in parts},
                           mechanics={pt: ("displacement", _mms_u) for pt in parts},
                           body_force=lambda X, t: -_div_fd(P_of, X),
                           water_source=lambda X, t: -_div_fd(q_of, X))
    u, p = f.steady_state(G0=_mms_G)
    d = f.disc
    uq = np.einsum("na,nai->ni", np.repeat(u[d.udofs], d.n_q, axis=0), d.Vu)
    e_u = np.sqrt(np.sum(d.w[:, None] * (uq - _mms_u(d.xq)) ** 2))
    e_F = np.sqrt(np.sum(d.w[:, None, None] * (d.deformation(u) - _mms_F(d.xq)) ** 2))
    e_p = np.sqrt(np.sum(d.w * (d.p1_at_points(p) - p_ex(d.xq)) ** 2))
    return np.array([e_u, e_F, e_p])


def _orders(ns, dim, p_ex):
    E = np.array([_mms_errors(n, dim, p_ex) for n in ns])
    with np.errstate(divide="ignore", invalid="ignore"):   # a uniform turgor is exact
        rates = np.log(E[:-1] / E[1:]) / np.log(np.array(ns[1:]) / np.array(ns[:-1]))[:, None]
    return E, rates


def test_manufactured_solution_2d_converges_at_the_elements_orders():
    # mechanics at a uniform turgor: P2 displacement, L2 error h^3, gradient h^2
    E, rates = _orders([4, 8, 16], 2, _mms_p_uniform)
    assert rates[-1, 0] > 2.9 and rates[-1, 1] > 1.95
    assert E[-1, 2] < 1e-12   # a uniform turgor is represented exactly
    # coupled water and mechanics (Darcy through F): F and p at h^2; the displacement's L2
    # error is held at h^2 by the Darcy tensor's dependence on F (2.78, 2.49 measured,
    # 2.21 from 16 to 32)
    E, rates = _orders([4, 8, 16], 2, _mms_p_varying)
    assert np.all(rates[:, 1] > 1.95) and np.all(rates[:, 2] > 1.95)
    assert np.all(rates[:, 0] > 2.0)
    assert E[-1, 2] < 3e-4


@pytest.mark.slow
def test_manufactured_solution_3d_converges_at_the_elements_orders():
    E, rates = _orders([2, 4, 6], 3, _mms_p_uniform)
    assert rates[-1, 0] > 2.9 and rates[-1, 1] > 1.9     # measured 3.05, 1.95
    E, rates = _orders([2, 4], 3, _mms_p_varying)
    assert rates[-1, 1] > 1.8 and rates[-1, 2] > 1.8     # measured 1.87, 1.85


# ------------------------------------------------------------------ the stem (Sec. 4)
def _stem(A, dtau, nR, t_end=50.0, rtol=1e-8):
    """The axisymmetric field on a slice of the stem, run from a uniform turgor to its steady
    elongation; returns the errors against continuum.Cylinder(A, dtau).steady():
    zeta_dot (relative), max |T_z| (mu), the mean pressure (mu), M_z (relative)."""
    import continuum
    ref = continuum.Cylinder(A, dtau).steady(tol=1e-12)
    H = A / nR      # z-uniform: one layer of elements, a rigid plate on top (free end cap)
    mesh = meshes.rectangle(np.linspace(0, A, nR + 1), np.array([0.0, H]))

    def tau_z(X):
        return 1.0 + dtau * (X[:, 0] / A) ** 2
    kw = dict(mu=1.0, lam=1.0, tau=(np.inf, tau_z, np.inf), e_star=0.0, K=1.0,
              geometry="axisymmetric")
    f = MorphoelasticField(mesh, water={"right": ("dirichlet", ref.params["p_a"])},
                           mechanics={"bottom": "symmetry", "top": ("plate", 1)}, **kw)
    r = f.simulate((0.0, t_end), t_eval=[0.0, t_end - 1.0, t_end], rtol=rtol, p0=0.3)
    y = r.final_state
    pf = f.point_fields(y)
    F, G = pf["F"], pf["G"]
    A_el = F @ np.linalg.inv(G)
    rate = 0.5 * (A_el[:, 1, 1] ** 2 - 1.0) / tau_z(pf["X"])   # dG_zz/dt / G_zz
    area = pf["w"] * F[:, 2, 2] * F[:, 0, 0]                    # current cross-section
    zeta = np.sum(area * rate) / np.sum(area)
    prof = ref.profile(pf["X"][:, 0])
    e_T = np.max(np.abs(pf["T"][:, 1, 1] - prof["T_z"]))
    e_p = abs(np.sum(area * pf["p"]) / np.sum(area) - ref.mean_pressure)
    # apparent axial modulus: growth frozen, water trapped (no flux anywhere), a force +-df
    # on the plate; M_z = dF / (dl/l)
    lengths = []
    df = 1e-4
    for force in (df, -df):
        f2 = MorphoelasticField(mesh, mechanics={"bottom": "symmetry",
                                                 "top": ("plate", 1, force)}, **kw)
        y2 = np.zeros(f2.n_y)
        y2[:f2.o_w] = y[:f.o_w]
        y2[f2.o_w:f2.o_G] = f2.disc.water_content(f2._split(y2)[0])[0]
        y2[f2.o_G:f2.o_e] = y[f.o_G:f.o_e]
        z, _ = f2._newton(y2)
        lengths.append(H + f2.plate_displacements(z)[0])
    l0 = H + f.plate_displacements(y)[0]
    M_z = 2 * df / ((lengths[0] - lengths[1]) / l0)
    assert abs(r.stats["water_balance_error"]) < 1e-13
    assert np.ptp(r.growth[-2:, :, 1, 1].mean(axis=1) / np.exp(ref.zeta_dot * np.array(
        [t_end - 1.0, t_end]))) / r.growth[-1, :, 1, 1].mean() < 1e-3   # steady elongation
    return np.array([abs(zeta / ref.zeta_dot - 1), e_T, e_p, abs(M_z / ref.M_z - 1)])


def test_stem_steady_elongation_matches_the_cylinder():
    # measured at nR = 8: 2.6e-5, 1.5e-4, 7.4e-6, 1.4e-6
    e = _stem(1.0, 2.0, 8)
    assert e[0] < 1e-4 and e[1] < 3e-4 and e[2] < 2e-5 and e[3] < 5e-6


@pytest.mark.slow
@pytest.mark.parametrize("A, dtau", [(0.5, 0.0), (1.0, 2.0), (2.0, 5.0)])
def test_stem_converges_to_the_cylinder_at_second_order(A, dtau):
    E = np.array([_stem(A, dtau, n) for n in (4, 8, 16)])
    rates = np.log2(E[:-1] / E[1:])
    assert np.all(rates[-1, [0, 2, 3]] > 1.8), rates    # zeta_dot, mean p, M_z
    assert rates[-1, 1] > 1.4, rates     # T_z in the max norm at the points (1.54-1.97)


# ------------------------------------------------------------------ the hollow sphere (Sec. 5)
def _shell_mesh(A, B, nr, nt):
    """Quarter annulus of the shell in (R, Z) (polar grid, straight-sided triangles) with the
    parts inner, outer, equator (Z = 0) and axis (R = 0)."""
    import skfem
    m = meshes.rectangle(np.linspace(A, B, nr + 1), np.linspace(0, np.pi / 2, nt + 1))
    rho, th = m.p
    p = np.stack([rho * np.sin(th), rho * np.cos(th)])
    p[0, np.abs(p[0]) < 1e-15] = 0.0
    t = m.t.copy()
    e1, e2 = p[:, t[1]] - p[:, t[0]], p[:, t[2]] - p[:, t[0]]
    neg = e1[0] * e2[1] - e1[1] * e2[0] < 0
    t[:, neg] = t[[0, 2, 1]][:, neg]
    dr = (B - A) / nr
    return skfem.MeshTri(p, t).with_boundaries({
        "inner": lambda x: np.hypot(x[0], x[1]) < A + dr / 4,
        "outer": lambda x: np.hypot(x[0], x[1]) > B - dr / 4,
        "equator": lambda x: np.abs(x[1]) < 1e-12, "axis": lambda x: np.abs(x[0]) < 1e-12})


def test_hollow_sphere_flow_through_state_matches_the_sphere():
    """The ungrown shell with water flowing from the inner face to a drier outside (Fig. 8's
    shell, psi_ev = -0.1): inner and outer radii and the turgor profile of
    continuum.Sphere.elastic_steady (finite volumes, N = 128: its radii within 3e-10 of N = 512) at second
    order. The sphere's osmolytes move with the solid; with growth frozen they stay at pi_a,
    which is what the field (pi fixed) assumes."""
    import continuum
    A, B = 0.03, 0.1
    ref = continuum.Sphere(A, B, psi_ev=-0.1).elastic_steady(N=128)
    errs = []
    for nr in (2, 4, 8):
        m = _shell_mesh(A, B, nr, 4 * nr)
        f = MorphoelasticField(m, mu=1.0, lam=1.0, tau=np.inf, K=1.0, pi=0.2,
                               geometry="axisymmetric", mechanics={"equator": "symmetry"},
                               water={"inner": ("dirichlet", 0.0),
                                      "outer": ("robin", 0.5, -0.1)})
        u, p = f.steady_state(p_guess=0.2)
        nd = f.disc.bu.nodal_dofs

        def vertex(R, Z):
            return int(np.argmin(np.hypot(m.p[0] - R, m.p[1] - Z)))
        a = A + u[nd[0, vertex(A, 0.0)]]
        b = B + u[nd[0, vertex(B, 0.0)]]
        a_pole = A + u[nd[1, vertex(0.0, A)]]         # spherical symmetry: the same radius
        eq = np.flatnonzero((np.abs(m.p[1]) < 1e-12) & (m.p[0] >= ref.R[0])
                            & (m.p[0] <= ref.R[-1]))   # inside the reference's cell centres
        e_p = np.max(np.abs(p[eq] - np.interp(m.p[0, eq], ref.R, ref.p)))
        errs.append([abs(a - ref.inner_radius), abs(b - ref.outer_radius),
                     abs(a_pole - ref.inner_radius), e_p])
    errs = np.array(errs)
    rates = np.log2(errs[:-1] / errs[1:])
    # measured: a 1.3e-5, 3.7e-6, 9.4e-7; b 3.4e-5, 1.0e-5, 2.8e-6; p 1.5e-3, 4.6e-4, 1.3e-4
    assert np.all(rates[-1] > 1.8), rates
    assert errs[-1, 0] < 2e-6 and errs[-1, 1] < 5e-6 and errs[-1, 3] < 3e-4


def _dynamic_stem(nR, A=1.0, dtau=1.0, T=2.0):
    """Fig. 7's dynamics: the stem from its steady state with radial and hoop growth on
    (tau_r = tau_theta = 10 tau_z), against Cylinder.simulate (Chebyshev N = 12, rtol 1e-10).
    Returns the largest errors over the outputs of the surface radius a(t) and of the
    elongation zeta(t) - zeta(0)."""
    import continuum
    cyl = continuum.Cylinder(A, dtau, tau_r=10.0, tau_theta=10.0)
    t_eval = np.linspace(0.0, T, 5)
    ref = cyl.simulate((0.0, T), t_eval=t_eval, rtol=1e-10, atol=1e-12)
    st = cyl.steady(tol=1e-12)
    H = A / nR
    mesh = meshes.rectangle(np.linspace(0, A, nR + 1), np.array([0.0, H]))

    def tau_z(X):
        return 1.0 + dtau * (X[:, 0] / A) ** 2

    def G0(X):     # the steady state at l/L = 1: gamma_z = 1/alpha_z(R)
        G = np.broadcast_to(np.eye(3), (X.shape[0], 3, 3)).copy()
        G[:, 1, 1] = 1.0 / st.profile(X[:, 0])["alpha_z"]
        return G
    f = MorphoelasticField(mesh, mu=1.0, lam=1.0, e_star=0.0, K=1.0, geometry="axisymmetric",
                           tau=(lambda X: 10 * tau_z(X), tau_z, lambda X: 10 * tau_z(X)),
                           water={"right": ("dirichlet", 0.3)},
                           mechanics={"bottom": "symmetry", "top": ("plate", 1)})
    r = f.simulate((0.0, T), t_eval=t_eval, rtol=1e-8, G0=G0,
                   p0=lambda x: st.profile(x[:, 0])["p"])
    assert abs(r.stats["water_balance_error"]) < 1e-13
    surface = int(np.argmin(np.hypot(mesh.p[0] - A, mesh.p[1])))
    top = int(np.argmin(np.hypot(mesh.p[0], mesh.p[1] - H)))
    a = A + r.displacement[:, surface, 0]
    zeta = np.log((H + r.displacement[:, top, 1]) / H)
    assert ref.zeta[-1] > 0.08 and ref.a[-1] - ref.a[0] > 8e-3   # it grows
    return np.max(np.abs(a - ref.a)), np.max(np.abs(zeta - zeta[0] - ref.zeta))


def test_dynamic_stem_follows_cylinder_simulate():
    e_a, e_z = _dynamic_stem(4)
    assert e_a < 4e-5 and e_z < 1e-5     # measured 2.8e-5, 7.2e-6 (8: 6.6e-6, 1.8e-6; 16: 1.6e-6, 4.4e-7)


@pytest.mark.slow
def test_dynamic_stem_converges_at_second_order():
    E = np.array([_dynamic_stem(n) for n in (4, 8, 16)])
    rates = np.log2(E[:-1] / E[1:])
    assert np.all(rates[-1] > 1.8), (E, rates)


def test_time_error_follows_the_tolerance():
    """Rodas4's error control: a growing square fed through two walls (non-uniform in space
    and time), the displacement against rtol 1e-9."""
    mesh = _square(3)
    f = MorphoelasticField(mesh, mu=1.0, lam=1.0, tau=1.0, e_star=0.01, K=0.1,
                           water={"right": ("robin", 1.0, 0.5), "top": ("robin", 1.0, 0.5)},
                           mechanics={"left": "symmetry", "bottom": "symmetry"})
    t_eval = [0.0, 0.5, 1.0]
    ref = f.simulate((0.0, 1.0), t_eval=t_eval, rtol=1e-9, p0=0.5).displacement
    errs = [np.max(np.abs(f.simulate((0.0, 1.0), t_eval=t_eval, rtol=tol,
                                     p0=0.5).displacement - ref)) / np.max(np.abs(ref))
            for tol in (1e-3, 1e-5, 1e-7)]
    # measured 2.0e-6, 2.8e-7, 2.2e-10 (and 1.9e-6, 3.7e-9, 1.1e-11 at rtol 1e-4, 1e-6,
    # 1e-8 against rtol 1e-10)
    assert errs[0] < 1e-4 and errs[1] < 2e-6 and errs[2] < 2e-9, errs
    assert errs[0] / errs[1] > 4 and errs[1] / errs[2] > 100, errs


# ------------------------------------------------------------------ the rod as a strip (Sec. 3)
def _strip_vs_rod(eps0, nx=40, T=2.0, L=4.0):
    """A strip confined laterally (rollers on its long sides, plane strain), growing only
    along its axis, fed at its tip: its kinematics are the rod's (J = alpha g = l/L, Darcy
    along the current length, the same Green growth law), its turgor the neo-Hookean
    confined law p = [mu (a^2 - 1) + lam a (a - 1)]/a, whose linearisation (2 mu + lam) eps
    is the rod's Hooke law. Returns the relative distances of the length increment and of
    the turgor profile (by eps0) at the last output."""
    import continuum
    mu, lam = 0.25, 0.5                      # 2 mu + lam = 1, the rod's stiffness
    es = 0.4 * eps0
    t_eval = np.linspace(0.0, T, 5)
    rod = continuum.Rod(domain=(0.0, L), n_cells=400, stiffness=1.0, permeability=1.0,
                        eps_star=es, growth="green", left="no-flux",
                        right=("dirichlet", eps0)).simulate((0.0, T), strain0=eps0,
                                                           t_eval=t_eval, rtol=1e-9)
    mesh = meshes.rectangle(np.linspace(0.0, L, nx + 1), np.array([0.0, 0.1]))
    a_star = 1.0 + es
    f = MorphoelasticField(mesh, mu=mu, lam=lam, tau=(1.0, np.inf, np.inf),
                           e_star=(0.5 * (a_star ** 2 - 1.0), 0.0, 0.0), K=1.0,
                           water={"right": ("dirichlet", eps0)},
                           mechanics={"left": "symmetry", "bottom": "symmetry",
                                      "top": ("roller", 1)})
    r = f.simulate((0.0, T), t_eval=t_eval, rtol=1e-9, p0=eps0)
    tip = np.flatnonzero(np.isclose(mesh.p[0], L) & np.isclose(mesh.p[1], 0.0))[0]
    length = L + r.displacement[:, tip, 0]
    d_len = abs((length[-1] - length[0]) / (rod.length[-1] - rod.length[0]) - 1.0)
    bottom = np.flatnonzero(np.isclose(mesh.p[1], 0.0) & (mesh.p[0] >= rod.S0[0])
                            & (mesh.p[0] <= rod.S0[-1]))
    d_p = np.max(np.abs(r.pressure[-1, bottom] - np.interp(mesh.p[0, bottom], rod.S0,
                                                          rod.p[-1]))) / eps0
    return d_len, d_p


@pytest.mark.slow
def test_confined_strip_is_the_rod_up_to_the_linearised_law():
    # measured (nx = 40): eps0 = 0.05: 1.08 %, 2.7e-3; 0.01: 0.26 %, 6.5e-4; 0.002: 0.10 %,
    # 2.9e-4 (the floor of the strip's discretisation)
    big = _strip_vs_rod(0.05)
    small = _strip_vs_rod(0.01)
    assert big[0] < 0.015 and big[1] < 4e-3
    assert small[0] < 0.004 and small[1] < 1e-3
    assert big[0] / small[0] > 3 and big[1] / small[1] > 3     # O(eps): the linearisation


def test_dead_traction_drained_and_undrained_closed_forms():
    """A block in plane strain pulled by a dead load t0 per reference area on its right face
    (rollers left and bottom). Homogeneous F = diag(l1, l2, 1). Drained (turgor held at 0):
    P_22 = 0 and P_11 = t0 with P = mu (F - F^-T) + lam J (J - 1) F^-T. Undrained (water
    trapped, J = 1, the turgor its multiplier): l2 = 1/l1, p = mu (l2^2 - 1) and
    t0 = mu (l1 - l1^-3)."""
    from scipy.optimize import brentq, fsolve
    mu, lam, t0 = 1.0, 2.0, 0.3
    f = MorphoelasticField(_square(2), mu=mu, lam=lam, tau=np.inf,
                           mechanics={"left": "symmetry", "bottom": "symmetry",
                                      "right": ("traction", (t0, 0.0))})
    y = f.initial_state(p0=0.0)
    F = f.point_fields(y)["F"]

    def drained(lv):
        l1, l2 = lv
        J = l1 * l2
        return [mu * (l1 - 1 / l1) + lam * J * (J - 1) / l1 - t0,
                mu * (l2 - 1 / l2) + lam * J * (J - 1) / l2]
    l1, l2 = fsolve(drained, [1.1, 1.0], xtol=1e-14)
    np.testing.assert_allclose(F[:, 0, 0], l1, rtol=1e-10)
    np.testing.assert_allclose(F[:, 1, 1], l2, rtol=1e-10)
    # undrained: the reference water contents, the same load
    y[f.o_w:f.o_G] = f.disc.water_content(np.zeros(f.disc.n_u))[0][f.wet]
    z, _ = f._newton(y)
    pf = f.point_fields(z)
    l1 = brentq(lambda l: mu * (l - l ** -3) - t0, 1.0, 2.0, xtol=1e-15)
    np.testing.assert_allclose(pf["F"][:, 0, 0], l1, rtol=1e-10)
    np.testing.assert_allclose(pf["F"][:, 1, 1], 1 / l1, rtol=1e-10)
    np.testing.assert_allclose(pf["p"], mu * (l1 ** -2 - 1), rtol=1e-9)
    np.testing.assert_allclose(pf["T"][:, 0, 0], t0 * l1, rtol=1e-9)   # Cauchy = P F^T / J
