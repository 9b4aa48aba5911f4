"""The hydraulic continuum on 2D/3D meshes (continuum.field): convergence, closed forms,
the rod and the disc, water balance, callbacks and input checks."""
import numpy as np
import pytest

from cellnet.tissue import IntegrationError
from continuum import meshes
from continuum import rod as R
from continuum.field import HydraulicField


def _order(h, err):
    """Least-squares slope of log(err) against log(h)."""
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


# -- manufactured solutions ----------------------------------------------------------------

def _heat_error(mesh, Kdiag, T=0.1, amp=0.1):
    """psi = amp exp(-pi^2 tr(K) T) prod sin(pi x_d) solves dpsi/dt = div(K grad psi) with
    E = 1, no growth, psi = 0 on the boundary (the linear regime of the model)."""
    dim = len(Kdiag)
    f = HydraulicField(mesh, E=1.0, tau=np.inf, K=np.diag(Kdiag), boundary=("dirichlet", 0.0))

    def shape(x):
        return amp * np.prod(np.sin(np.pi * x[:, :dim]), axis=1)

    res = f.simulate((0.0, T), strain0=shape, rtol=1e-10, t_eval=[T])
    exact = shape(f.x) * np.exp(-np.pi ** 2 * sum(Kdiag) * T)
    assert abs(res.stats["water_balance_error"]) < 1e-12
    return f.h, np.max(np.abs(res.pressure[-1] - exact))


def test_heat_2d_second_order():
    hs, errs = zip(*[_heat_error(meshes.rectangle(np.linspace(0, 1, n + 1),
                                                  np.linspace(0, 1, n + 1)), (1.0, 0.5))
                     for n in (8, 16, 32)])
    assert errs[-1] < 6e-5
    assert _order(hs, errs) == pytest.approx(2.0, abs=0.1)


def test_heat_3d_second_order():
    hs, errs = zip(*[_heat_error(meshes.box(*[np.linspace(0, 1, n + 1)] * 3),
                                 (1.0, 0.5, 0.25)) for n in (4, 8, 12)])
    assert errs[-1] < 1e-3
    assert _order(hs, errs) == pytest.approx(2.0, abs=0.15)


def test_full_tensor_steady_manufactured_second_order():
    """-div(K grad psi) = q with an off-diagonal K on unstructured-diagonal meshes (negative
    'conductances' present); psi = sin(pi x) sin(pi y)."""
    import skfem

    K = np.array([[1.0, 0.4], [0.4, 0.6]])

    def exact(x):
        return np.sin(np.pi * x[:, 0]) * np.sin(np.pi * x[:, 1])

    def supply(x):
        s, c = np.sin(np.pi * x), np.cos(np.pi * x)
        return np.pi ** 2 * ((K[0, 0] + K[1, 1]) * s[:, 0] * s[:, 1]
                             - 2 * K[0, 1] * c[:, 0] * c[:, 1])

    hs, errs = [], []
    for r in (3, 4, 5):
        f = HydraulicField(skfem.MeshTri.init_sqsymmetric().refined(r), tau=np.inf, K=K,
                           boundary=("dirichlet", 0.0))
        assert np.any(f.conductance < 0)
        st = f.steady_state(source=supply)
        assert st.newton_iterations <= 2  # linear problem: one step, one to confirm
        hs.append(f.h)
        errs.append(np.max(np.abs(st.water_potential - exact(f.x))))
    assert errs[-1] < 2.5e-3
    assert _order(hs[-2:], errs[-2:]) > 1.75


def test_rotated_strip_flux_is_exact():
    """A strip along e with no-flux sides and Dirichlet ends, K anisotropic at an angle: the
    potential is linear (grad psi ~ K^-1 e, no flux across the sides), which P1 elements
    reproduce exactly, so the flux is w dpsi / (L e.K^-1 e) to round-off on any mesh. The
    isotropic guess e.K.e is wrong by a factor (e.K.e)(e.K^-1.e)."""
    theta = 0.6
    c, s = np.cos(theta), np.sin(theta)
    Rm = np.array([[c, -s], [s, c]])
    K = Rm @ np.diag([3.0, 0.5]) @ Rm.T
    L, w = 4.0, 1.0
    e = np.array([1.0, 0.0])
    Kinv_e = np.linalg.solve(K, e)
    g = -Kinv_e / (L * (e @ Kinv_e))  # grad psi: a drop of 1 over L, K g parallel to e

    def linear(x):
        return 1.0 + x @ g

    mesh = meshes.rectangle(np.linspace(0, L, 21), np.linspace(0, w, 7))
    f = HydraulicField(mesh, tau=np.inf, K=K,
                       boundary={"left": ("dirichlet", linear), "right": ("dirichlet", linear)})
    st = f.steady_state()
    assert np.max(np.abs(st.water_potential - linear(f.x))) < 1e-13
    expected = w / (L * (e @ Kinv_e))
    assert st.boundary_inflow["left"] == pytest.approx(expected, rel=1e-12)
    assert st.boundary_inflow["right"] == pytest.approx(-expected, rel=1e-12)
    assert (e @ K @ e) * (e @ np.linalg.solve(K, e)) > 1.5  # the anisotropy matters here


# -- against the rod and the stem ----------------------------------------------------------

COMP = dict(k=1.0, p_star=0.15, eps_star=0.1)


def _strip(rod, eta, diagonal, width=0.5):
    from continuum.asymptotics import competition_asymptotic

    def f_of(x):
        return np.where(x[:, 0] >= 0.0, 1.0 - eta, 1.0)

    mesh = meshes.rectangle(rod.S0, [0.0, width], diagonal=diagonal)
    field = HydraulicField(mesh, E=f_of, tau=1.0, eps_star=COMP["eps_star"], k=COMP["k"],
                           psi_star=COMP["p_star"], K=1.0)

    def strain0(x):
        return competition_asymptotic(x[:, 0], eta=eta, **COMP) / f_of(x)

    return field, strain0


def test_thin_strip_is_the_cellular_rod_on_the_competition_problem():
    """Nodes at the rod's cell centres, one element across, right triangles cut the same way:
    the P1 stiffness is the rod's chain of conductances K/h and the lumped masses are its
    cell lengths (up to the end nodes, where the profile is flat), so the two agree to the
    tolerance; with alternating diagonals the lumped masses alternate and the strip is a
    different second-order scheme of the same continuum."""
    from continuum.asymptotics import competition_asymptotic

    eta, T = 0.1, 4.0
    rods = {}
    for n in (120,):
        rod = R.Rod(domain=(-12, 12), n_cells=n, stiffness=R.step_stiffness(eta),
                    hydraulics="cellular", **COMP)
        p0 = competition_asymptotic(rod.S0, eta=eta, **COMP)
        rods[n] = (rod, rod.simulate((0, T), strain0=p0 / rod.f, rtol=1e-10, t_eval=[0, T]))
    rod, ref = rods[120]
    field, strain0 = _strip(rod, eta, "uniform")
    res = field.simulate((0, T), strain0=strain0, rtol=1e-10, t_eval=[0, T])
    bottom = np.flatnonzero(field.x[:, 1] == 0.0)
    bottom = bottom[np.argsort(field.x[bottom, 0])]
    assert np.max(np.abs(res.pressure[-1, bottom] - ref.p[-1])) < 1e-8
    assert abs(res.stats["water_balance_error"]) < 1e-12
    # the profile has moved from the first-order asymptotics by O(eta^2) only
    mid = np.abs(rod.S0) < 8
    assert np.max(np.abs(ref.p[-1][mid] - competition_asymptotic(ref.s[-1][mid], eta=eta,
                                                                 **COMP))) < 1e-3
    # alternating diagonals (alternating lumped masses: another scheme) on a smooth
    # softening converge to the fine cellular rod
    def soft(s):
        return 1.0 - eta * (1.0 + np.tanh(s)) / 2.0

    fine_rod = R.Rod(domain=(-12, 12), n_cells=1920, stiffness=soft, hydraulics="cellular",
                     **COMP)
    fine = fine_rod.simulate((0, T), strain0=COMP["p_star"] / fine_rod.f, rtol=1e-10,
                             t_eval=[T])
    errs, hs = [], []
    for n in (30, 60, 120):
        S0 = R.Rod(domain=(-12, 12), n_cells=n).S0
        fld = HydraulicField(meshes.rectangle(S0, [0.0, 0.5], diagonal="alternate"),
                             E=lambda x: soft(x[:, 0]), tau=1.0, eps_star=COMP["eps_star"],
                             k=COMP["k"], psi_star=COMP["p_star"])
        out = fld.simulate((0, T), strain0=lambda x: COMP["p_star"] / soft(x[:, 0]),
                           rtol=1e-10, t_eval=[T])
        inner = np.abs(fld.x[:, 0]) < 8
        pf = np.interp(fld.x[:, 0], fine_rod.S0, fine.p[-1])
        errs.append(np.max(np.abs(out.pressure[-1] - pf)[inner]))
        hs.append(24.0 / n)
    assert errs[-1] < 6e-6
    assert _order(hs[-2:], errs[-2:]) > 1.5


def test_disc_against_the_stem_parabola():
    """The stem's steady cross-section (continuum.cylinder): water enters at the rim where
    p = p_a and is taken up at the rate q = zeta_dot - xi_f per unit area, so p = p_a -
    q (a^2 - r^2)/(4 K). The polygonal disc converges at second order; the rim inflow equals
    the uptake of the mesh area to round-off."""
    from continuum.cylinder import Cylinder

    st = Cylinder(A=1.0, dtau=0.5).steady()
    q = st.zeta_dot - st.params["xi_f"]
    a, p_a = st.a, st.params["p_a"]
    # the stem's own pressure is this parabola
    assert np.max(np.abs(st.p - (p_a - q * (a ** 2 - st.r ** 2) / 4.0))) < 1e-6
    hs, errs = [], []
    for r in (3, 4, 5):
        f = HydraulicField(meshes.disc(a, refinements=r), tau=np.inf,
                           boundary={"rim": ("dirichlet", p_a)})
        s = f.steady_state(source=-q)
        rr = np.hypot(f.x[:, 0], f.x[:, 1])
        exact = p_a - q * (a * a - rr ** 2) / 4.0
        hs.append(f.h)
        errs.append(np.max(np.abs(s.pressure - exact)) / (q * a * a / 4.0))
        assert s.boundary_inflow["rim"] == pytest.approx(q * f.node_volume.sum(), rel=1e-12)
    assert errs[-1] < 1.5e-3
    assert _order(hs, errs) > 1.7


# -- growth, exchange, balance ------------------------------------------------------------

@pytest.mark.parametrize("growth", ["linear", "green"])
def test_uniform_field_grows_as_one_cell(growth):
    """No flux and no exchange: every node is one closed Lockhart cell, V fixed, G from the
    scalar ODE (solved here with scipy at tight tolerance)."""
    from scipy.integrate import solve_ivp

    eps0, eps_star, tau = 0.2, 0.05, 2.0
    f = HydraulicField(meshes.rectangle(np.linspace(0, 1, 5), np.linspace(0, 1, 4)),
                       tau=tau, eps_star=eps_star, growth=growth)
    t_eval = np.linspace(0, 3, 7)
    res = f.simulate((0, 3), strain0=eps0, rtol=1e-10, t_eval=t_eval)

    def rhs(t, g):
        a = (1 + eps0) / g
        rate = (a - 1 - eps_star) if growth == "linear" else (a * a - (1 + eps_star) ** 2) / 2
        return g * max(rate, 0.0) / tau

    ref = solve_ivp(rhs, (0, 3), [1.0], t_eval=t_eval, rtol=1e-12, atol=1e-14).y[0]
    assert np.max(np.abs(res.growth - ref[:, None])) < 1e-8
    assert np.allclose(res.volume, res.volume[0])


def test_water_balance_with_robin_bulk_growth_and_dirichlet():
    mesh = meshes.rectangle(np.linspace(0, 2, 17), np.linspace(0, 1, 9))
    f = HydraulicField(mesh, E=lambda x: 1.0 + 0.5 * (x[:, 0] > 1.0), tau=1.0, eps_star=0.02,
                       K=np.array([[1.0, 0.3], [0.3, 0.5]]), k=0.5, psi_star=0.1,
                       boundary={"left": ("robin", 2.0, 0.2), "top": ("dirichlet", 0.05)})
    t_eval = np.r_[0.0, np.geomspace(1e-6, 2.0, 800)]  # resolves the start-up transient
    res = f.simulate((0, 2), strain0=0.01, rtol=1e-8, t_eval=t_eval)
    assert abs(res.stats["water_balance_error"]) < 1e-12
    # independent check: the exchange of the free nodes integrated by the trapezoidal rule
    fr = f.free
    psi = res.water_potential[:, fr]
    V = res.volume[:, fr]
    rate = (np.sum(f.k[fr] * V * (f.psi_star[fr] - psi), axis=1)
            + np.sum(f.outer_conductance * (f.outer_potential - psi), axis=1))
    dt = np.diff(t_eval)
    integral = float(np.sum(0.5 * (rate[1:] + rate[:-1]) * dt))
    assert integral == pytest.approx(res.stats["exchanged_volume"], rel=1e-4)
    assert V[-1].sum() - V[0].sum() == pytest.approx(res.stats["exchanged_volume"], rel=1e-11)
    # Dirichlet nodes keep their potential and grow at the closed-form rate
    d = f.dirichlet
    assert np.allclose(res.water_potential[:, d], 0.05, atol=1e-14)


def test_steady_state_equals_the_long_run_and_robin_tends_to_dirichlet():
    mesh = meshes.rectangle(np.linspace(0, 1, 9), np.linspace(0, 1, 9))
    kw = dict(E=2.0, tau=np.inf, K=np.diag([1.0, 0.3]), k=1.5, psi_star=0.3)
    f = HydraulicField(mesh, boundary={"left": ("robin", 3.0, -0.2)}, **kw)
    st = f.steady_state()
    assert st.newton_iterations > 2  # k V (psi* - psi) is nonlinear in psi
    run = f.simulate((0, 60), rtol=1e-10, t_eval=[60])
    assert np.max(np.abs(run.water_potential[-1] - st.water_potential)) < 1e-8
    # global balance of the steady state: inflow at the wall = uptake lost to the bulk
    bulk = np.sum(f.k * st.volume * (f.psi_star - st.water_potential))
    assert st.boundary_inflow["left"] + bulk == pytest.approx(0.0, abs=1e-12)
    dir_ = HydraulicField(mesh, boundary={"left": ("dirichlet", -0.2)}, **kw).steady_state()
    big = HydraulicField(mesh, boundary={"left": ("robin", 1e7, -0.2)}, **kw).steady_state()
    inf = HydraulicField(mesh, boundary={"left": ("robin", np.inf, -0.2)}, **kw).steady_state()
    assert np.max(np.abs(big.water_potential - dir_.water_potential)) < 1e-6
    assert np.array_equal(inf.water_potential, dir_.water_potential)


# -- meshes --------------------------------------------------------------------------------

def test_meshio_file_and_point_cell_pair_give_the_same_field(tmp_path):
    import meshio

    mesh = meshes.rectangle(np.linspace(0, 1, 6), np.linspace(0, 1, 5))
    pts, tri = mesh.p.T, mesh.t.T
    path = tmp_path / "square.vtu"
    meshio.write(path, meshio.Mesh(np.c_[pts, np.zeros(len(pts))], [("triangle", tri)]))
    kw = dict(tau=np.inf, k=1.0, psi_star=0.1)
    a = HydraulicField(mesh, **kw).steady_state()
    b = HydraulicField(str(path), **kw).steady_state()
    c = HydraulicField((pts, tri), **kw).steady_state()
    assert np.allclose(a.water_potential, b.water_potential, atol=1e-14)
    assert np.allclose(a.water_potential, c.water_potential, atol=1e-14)


def test_gmsh_style_tagged_boundary_from_meshio(tmp_path):
    """Line cells in a cell set become a boundary part usable by name."""
    import meshio

    mesh = meshes.rectangle(np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    pts = mesh.p.T
    left = mesh.facets[:, mesh.boundaries["left"]].T
    m = meshio.Mesh(pts, [("triangle", mesh.t.T), ("line", left)],
                    cell_sets={"inlet": [np.array([], dtype=int), np.arange(len(left))]})
    f = HydraulicField(m, tau=np.inf, boundary={"inlet": ("dirichlet", 0.3)}, k=1.0)
    st = f.steady_state()
    assert np.allclose(st.water_potential[pts[:, 0] == 0.0], 0.3)


# -- callbacks and errors ------------------------------------------------------------------

def test_callbacks_see_every_output_and_can_stop_the_run():
    mesh = meshes.rectangle(np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    f = HydraulicField(mesh, tau=1.0, k=1.0, psi_star=0.1)
    seen = []
    t_eval = np.linspace(0, 1, 6)
    plain = f.simulate((0, 1), t_eval=t_eval)
    res = f.simulate((0, 1), t_eval=t_eval,
                     callbacks=[lambda t, s: seen.append((t, s["pressure"].copy()))])
    assert [t for t, _ in seen] == list(t_eval)
    assert np.array_equal(res.pressure, plain.pressure)  # same steps with callbacks
    assert np.allclose(seen[3][1], res.pressure[3])

    def stop(t, s):
        if t > 0.5:
            raise RuntimeError("enough")

    with pytest.raises(IntegrationError) as info:
        f.simulate((0, 1), t_eval=t_eval, callbacks=[stop])
    assert isinstance(info.value.__cause__, RuntimeError)
    assert info.value.partial.t.size == 3  # 0, 0.2, 0.4 completed
    assert np.array_equal(info.value.partial.pressure, plain.pressure[:3])


@pytest.mark.parametrize("kwargs, match", [
    (dict(K=np.array([[1.0, 0.5], [0.0, 1.0]])), "K: must be symmetric"),
    (dict(K=np.array([[1.0, 2.0], [2.0, 1.0]])), "K: must be positive semi-definite"),
    (dict(K=np.ones(3)), "K: expected"),
    (dict(E=0.0), "E: must be > 0"),
    (dict(tau=-1.0), "tau: must be > 0"),
    (dict(boundary={"nowhere": ("dirichlet", 0.0)}), "boundary: unknown part 'nowhere'"),
    (dict(boundary={"left": ("dirichlet",)}), r"boundary\['left'\]"),
    (dict(boundary={"left": ("dirichlet", -5.0)}), "needs a stretch"),
    (dict(growth="cubic"), "growth:"),
])
def test_bad_input_is_refused_by_name(kwargs, match):
    mesh = meshes.rectangle(np.linspace(0, 1, 3), np.linspace(0, 1, 3))
    with pytest.raises(ValueError, match=match):
        HydraulicField(mesh, **kwargs)


def test_bad_meshes_are_refused_by_name():
    with pytest.raises(ValueError, match="mesh: cells must be"):
        HydraulicField((np.zeros((3, 2)), np.array([[0, 1]])))
    with pytest.raises(ValueError, match="mesh: element 0 is degenerate"):
        HydraulicField((np.array([[0, 0], [1, 0], [2, 0]]), np.array([[0, 1, 2]])))
    with pytest.raises(ValueError, match="mesh: expected"):
        HydraulicField(42)
    f = HydraulicField(meshes.rectangle([0, 1], [0, 1]))
    with pytest.raises(ValueError, match="steady_state: needs"):
        f.steady_state()
    with pytest.raises(ValueError, match="rtol"):
        f.simulate((0, 1), rtol=2.0)


def test_scipy_bdf_on_the_same_semi_discretisation_agrees():
    """An independent integrator (scipy BDF with the exact sparse Jacobian) gives the same
    trajectory and its own water ledger closes too."""
    mesh = meshes.rectangle(np.linspace(0, 2, 13), np.linspace(0, 1, 7))
    f = HydraulicField(mesh, E=lambda x: 1.0 + 0.5 * (x[:, 0] > 1.0), tau=1.0, eps_star=0.02,
                       K=np.array([[1.0, 0.3], [0.3, 0.5]]), k=0.5, psi_star=0.1,
                       boundary={"left": ("robin", 2.0, 0.2), "top": ("dirichlet", 0.05)})
    a = f.simulate((0, 2), strain0=0.01, rtol=1e-9, t_eval=[0, 1, 2])
    b = f.simulate((0, 2), strain0=0.01, rtol=1e-9, t_eval=[0, 1, 2], method="BDF")
    assert np.max(np.abs(a.pressure - b.pressure)) < 1e-6
    assert abs(b.stats["water_balance_error"]) < 1e-10
    with pytest.raises(ValueError, match="method"):
        f.simulate((0, 1), method="euler")


def test_field_on_a_tissue_outline():
    """The continuum runs on the outline of a bounded hexagonal tissue cut from its cells."""
    import cellnet

    net = cellnet.hex_lattice(4, 4, spacing=0.5)
    mesh, _ = meshes.from_cell_complex(net, refinements=1)
    f = HydraulicField(mesh, tau=np.inf, boundary={"outline": ("dirichlet", 0.1)}, k=1.0,
                       psi_star=0.1)
    st = f.steady_state()
    assert np.allclose(st.water_potential, 0.1, atol=1e-13)  # uniform: exact
    assert f.node_volume.sum() == pytest.approx(net.volume.sum(), rel=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
def test_closed_form_p1_assembly_is_scikit_fems(dim):
    """The vectorised stiffness and lumped mass (K constant per element) equal scikit-fem's
    generic assembly (taken for a K given as a callable, sampled at quadrature points) on a
    distorted mesh with an anisotropic tensor."""
    from continuum import meshes
    from continuum.field import HydraulicField

    rng = np.random.default_rng(3)
    g = np.linspace(0.0, 1.0, 5)
    mesh = meshes.rectangle(g, 2 * g) if dim == 2 else meshes.box(g, g, g)
    mesh = type(mesh)(mesh.p + 0.05 * rng.uniform(-1, 1, mesh.p.shape), mesh.t)
    A = rng.normal(size=(dim, dim))
    K = A @ A.T + 0.1 * np.eye(dim)
    closed = HydraulicField(mesh, K=K)
    generic = HydraulicField(mesh, K=lambda x: np.broadcast_to(K, (len(x), dim, dim)))
    S0, S1 = generic.stiffness, closed.stiffness
    assert abs(S0 - S1).max() <= 1e-13 * abs(S0).max()
    assert np.allclose(generic.node_volume, closed.node_volume, rtol=1e-14, atol=0)


def test_stage_solver_is_chosen_per_call():
    """The direct and the AMG-CG stage solvers on one 3D field give the same run far below
    rtol (the stage solves' error is kept below 1e-3 of the error control's unit); an
    unknown solver is refused by name."""
    mesh = meshes.box(*(np.linspace(0, 1, 6),) * 3)
    f = HydraulicField(mesh, E=1.0, tau=1.0, eps_star=0.01, K=np.diag([1.0, 0.5, 0.2]),
                       k=1.0, psi_star=0.1, boundary=("robin", 2.0, 0.1))
    kw = dict(strain0=0.02, rtol=1e-6, t_eval=[0.5])
    ldl = f.simulate((0.0, 0.5), solver="ldl", **kw)
    amg = f.simulate((0.0, 0.5), solver="amg", **kw)
    assert ldl.stats["linear_solver"].startswith("sparse LU, symmetric (LDL^T")
    assert amg.stats["linear_solver"].startswith("CG + smoothed-aggregation AMG")
    assert np.abs(amg.volume - ldl.volume).max() < 1e-9 * np.abs(ldl.volume).max()
    with pytest.raises(ValueError, match="^solver: expected one of"):
        f.simulate((0.0, 0.5), solver="pardiso")
