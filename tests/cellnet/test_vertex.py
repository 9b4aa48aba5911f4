"""The vertex model: kernels against their numpy twin and finite differences, an isolated
regular polygon against its two-ODE reduction, a honeycomb against the network model,
water balance, equilibrium at every output, pressures as energy derivatives, invariance,
temporal order, loss of stability and bad input."""
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import cellnet
from cellnet.vertex import LossOfStability, VertexTissue
from cellnet.vertex import _kernels as VK
from cellnet.vertex import _reference as ref
from cellnet.vertex.division import _divide_cell, errera_cut
from cellnet.vertex.model import network_parameters
from cellnet.vertex.stepper import _newton, _pressure_guess, _Rodas
from cellnet.vertex.topology import _regular_polygon_complex


def honeycomb(nx=3, ny=3, side=1.0):
    """The cell complex of a bounded hexagonal tissue of wall length ``side``."""
    return cellnet.hex_lattice(nx, ny, spacing=np.sqrt(3.0) * side).geometry


def ref_args(model, asm):
    return asm.args


def random_state(model, strain0=0.05, seed=0):
    """An equilibrium state of ``model`` moved off the manifold by a random perturbation."""
    rng = np.random.default_rng(seed)
    cx = model.complex
    X = cx.vertices
    l0 = np.hypot(*(X[cx.wall_vertices[:, 1]] - X[cx.wall_vertices[:, 0]]).T)
    asm = model._setup(X, model._osmolyte_values(model.volume))
    y = asm.state(X, np.zeros(cx.n_cells), model.volume, l0 / (1 + strain0))
    y[asm.oP:asm.oP + cx.n_cells] = _pressure_guess(asm, y)
    _newton(asm, y, tol=1e-12, max_iterations=30, t=None, where="test")
    y += 1e-3 * rng.standard_normal(y.size) * np.abs(y).mean()
    return asm, y


def wavy_model(osmolytes="conserved", **kw):
    cx = honeycomb(3, 2)
    params = dict(Y=lambda m: 1.0 + 0.3 * np.sin(m[:, 0]), tau=lambda m: 1.0 + 0.2 * m[:, 1],
                  e_star=0.01, kappa=lambda m: 0.5 + 0.1 * m[:, 0], kappa_outer=0.3,
                  psi_outer=np.linspace(-0.1, 0.1, 6), k=0.2, psi_star=0.05, pi=0.3,
                  osmolytes=osmolytes)
    params.update(kw)
    return VertexTissue(cx, **params)


# -- kernels ---------------------------------------------------------------------------------

@pytest.mark.parametrize("osmolytes", ["fixed", "conserved"])
def test_residual_and_jacobian_match_numpy_twin(osmolytes):
    model = wavy_model(osmolytes)
    asm, y = random_state(model)
    F, ex = asm.residual(y)
    F_ref, ex_ref = ref.residual(y, *asm.args, asm.cidx, asm.cval, asm.r0)
    np.testing.assert_allclose(F, F_ref, rtol=1e-12, atol=1e-13)
    assert ex == pytest.approx(ex_ref, rel=1e-12)
    J = asm.matrix(asm.jacobian(y)).toarray()
    J_ref = ref.jacobian(y, *asm.args, asm.cidx, asm.cval).toarray()
    np.testing.assert_allclose(J, J_ref, rtol=1e-12, atol=1e-12)


def test_jacobian_matches_finite_differences():
    model = wavy_model("conserved", e_star=0.0)  # ramp active everywhere: differentiable
    asm, y = random_state(model)
    J = asm.matrix(asm.jacobian(y)).toarray()
    eps = 1e-6
    J_fd = np.empty_like(J)
    for c in range(y.size):
        d = np.zeros(y.size)
        d[c] = eps * max(1.0, abs(y[c]))
        J_fd[:, c] = (asm.residual(y + d)[0] - asm.residual(y - d)[0]) / (2 * d[c])
    np.testing.assert_allclose(J, J_fd, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("osmolytes", ["fixed", "conserved"])
def test_stage_solves_on_the_fixed_pattern_match_a_dense_solve(osmolytes):
    """The stage matrix scattered into the once-ordered pattern (the (V, L) block
    eliminated with fixed osmolytes, the whole matrix otherwise) solves as numpy's dense
    solver does, and the Newton factor is that of -J_aa."""
    model = wavy_model(osmolytes)
    asm, y = random_state(model)
    data = asm.jacobian(y)
    S = 37.0 * asm._mass_data - data
    S_dense = asm.matrix(S).toarray()
    b = np.random.default_rng(3).standard_normal(asm.N)
    stepper = _Rodas(asm, y, rtol=1e-6, atol=1e-9, counters=dict(
        rhs_evaluations=0, assembly_seconds=0.0, factor_seconds=0.0, solve_seconds=0.0))
    assert stepper.reduce == (osmolytes == "fixed")
    x = stepper._factor_stage(S).solve(b)
    np.testing.assert_allclose(x, np.linalg.solve(S_dense, b), rtol=1e-9, atol=1e-12)
    na = asm.na
    J_aa = asm.matrix(data).toarray()[:na, :na]
    dz = asm.stages(True).newton(data).solve(b[:na])
    np.testing.assert_allclose(dz, np.linalg.solve(-J_aa, b[:na]), rtol=1e-9, atol=1e-12)


def test_mass_matrix_is_identity_on_volumes_and_rest_lengths():
    model = wavy_model()
    asm, y = random_state(model)
    asm.jacobian(y)
    M = asm.matrix(asm._mass_data).toarray()
    expected = np.zeros(asm.N)
    expected[asm.oV:] = 1.0
    np.testing.assert_array_equal(M, np.diag(expected))


# -- an isolated regular polygon against its two-ODE reduction ----------------------------------

def polygon_ode(n, Y, tau, e_star, k, psi_star, pi0, V0, kappa_outer, psi_outer, conserved):
    tn = np.tan(np.pi / n)

    def rhs(t, z):
        V, L = z
        l = np.sqrt(4.0 * tn * V / n)
        e = l / L - 1.0
        p = 2.0 * tn * Y * e / l  # T = p l / (2 tan(pi/n))
        pi = pi0 * V0 / V if conserved else pi0
        psi = p - pi
        dV = k * V * (psi_star - psi) + kappa_outer * n * l * (psi_outer - psi)
        dL = L / tau * max(e - e_star, 0.0)
        return [dV, dL]

    return rhs


@pytest.mark.parametrize("n,conserved,solver", [(3, False, "auto"), (5, True, "auto"),
                                               (6, False, "auto"), (8, True, "auto"),
                                               (3, False, "ldl"), (6, False, "ldl")])
def test_regular_polygon_matches_two_ode_reduction(n, conserved, solver):
    side, Y, tau, e_star, k, psi_star = 1.0, 2.0, 1.5, 0.02, 0.7, 0.02
    kappa_outer, psi_outer, pi0, strain0 = 0.2, 0.1, 0.3, 0.06
    model = VertexTissue(_regular_polygon_complex(n, side, centre=(3.0, -2.0)), Y=Y,
                         tau=tau, e_star=e_star, k=k, psi_star=psi_star, pi=pi0,
                         kappa_outer=kappa_outer, psi_outer=psi_outer,
                         osmolytes="conserved" if conserved else "fixed")
    t_eval = np.linspace(0.0, 3.0, 7)
    res = model.simulate((0.0, 3.0), strain0=strain0, t_eval=t_eval, rtol=1e-9,
                         solver=solver)
    V0 = model.volume[0]
    ode = solve_ivp(polygon_ode(n, Y, tau, e_star, k, psi_star, pi0, V0, kappa_outer,
                                psi_outer, conserved),
                    (0.0, 3.0), [V0, side / (1 + strain0)], method="Radau", rtol=1e-12,
                    atol=1e-14, t_eval=t_eval)
    np.testing.assert_allclose(res.volume[:, 0], ode.y[0], rtol=2e-8)
    np.testing.assert_allclose(res.rest_length, np.repeat(ode.y[1][:, None], n, 1), rtol=2e-8)
    l = np.sqrt(4 * np.tan(np.pi / n) * ode.y[0] / n)
    p = 2 * np.tan(np.pi / n) * Y * (l / ode.y[1] - 1) / l
    np.testing.assert_allclose(res.pressure[:, 0], p, rtol=1e-7)
    # the polygon stays regular and keeps its centre
    np.testing.assert_allclose(res.wall_length, np.repeat(l[:, None], n, 1), rtol=1e-7)
    np.testing.assert_allclose(res.vertices.mean(axis=1), [[3.0, -2.0]] * t_eval.size,
                               atol=1e-10)


# -- a honeycomb against the network model -------------------------------------------------------

def honeycomb_pair(strain, nx=4, ny=4, side=1.0):
    """Vertex and network runs of the same uniform honeycomb, strains ~ ``strain``."""
    Y, tau, e_star = 1.0, 1.0, 0.5 * strain
    k, psi_star, pi = 1.0, 0.5 * strain, 0.0
    model = VertexTissue(honeycomb(nx, ny, side), Y=Y, tau=tau, e_star=e_star, k=k,
                         psi_star=psi_star, pi=pi, outer_wall_factor=0.5)
    t_eval = np.linspace(0.0, 2.0, 5)
    res = model.simulate((0.0, 2.0), strain0=strain, t_eval=t_eval, rtol=1e-9)
    # the network's grown volume is the vertex tissue's rest area: sides shorter by 1 + strain
    net = cellnet.hex_lattice(nx, ny, spacing=np.sqrt(3.0) * side / (1.0 + strain))
    mapped = network_parameters(Y, tau, e_star, side)
    tissue = cellnet.Tissue(net, k=k, psi_star=psi_star, pi=pi, **mapped)
    eps_A0 = (1.0 + strain) ** 2 - 1.0  # areal strain of walls strained by `strain`
    net_res = tissue.simulate((0.0, 2.0), strain0=eps_A0, t_eval=t_eval, rtol=1e-9)
    return model, res, net_res


def test_free_honeycomb_with_half_modulus_outer_walls_stays_regular():
    model, res, _ = honeycomb_pair(0.04)
    np.testing.assert_allclose(res.vertices[0], model.complex.vertices, atol=1e-10)
    for arr in (res.volume, res.pressure):
        np.testing.assert_allclose(arr, arr[:, :1] * np.ones_like(arr), rtol=1e-9)
    # T = sqrt(3) a p on the inner walls, half of it on the outer ones
    inner = model.inner
    np.testing.assert_allclose(res.tension[:, inner],
                               np.sqrt(3) * res.wall_length[:, inner] * res.pressure[:, :1],
                               rtol=1e-9)
    np.testing.assert_allclose(res.tension[:, ~inner],
                               0.5 * np.sqrt(3) * res.wall_length[:, ~inner]
                               * res.pressure[:, :1], rtol=1e-9)


def test_honeycomb_matches_network_model_to_first_order_in_strain():
    diffs = []
    for strain in (0.04, 0.02, 0.01):
        _, res, net_res = honeycomb_pair(strain)
        p_scale = np.abs(net_res.pressure).max()
        dp = np.abs(res.pressure - net_res.pressure).max() / p_scale
        np.testing.assert_allclose(net_res.volume[0], res.volume[0], rtol=1e-12)
        change = np.abs(net_res.volume / net_res.volume[0] - 1).max()
        dV = np.abs(res.volume / net_res.volume - 1).max() / change
        diffs.append((dp, dV))
    diffs = np.array(diffs)
    # the relative differences shrink like the strain (ratio 2 per halving)
    ratios = diffs[:-1] / diffs[1:]
    assert np.all(ratios > 1.7) and np.all(ratios < 2.4), diffs
    assert diffs[-1, 0] < 0.02


# -- conservation, equilibrium, pressures ------------------------------------------------------

def test_water_balance_to_round_off_and_equilibrium_at_every_output():
    model = wavy_model("conserved")
    res = model.simulate((0.0, 2.0), strain0=0.05, rtol=1e-6)
    assert abs(res.stats["water_balance_error"]) < 1e-13
    assert res.stats["exchanged_volume"] != 0.0
    total = res.volume.sum(axis=1)
    assert total[-1] - total[0] == pytest.approx(res.stats["exchanged_volume"], rel=1e-12)
    # recompute the residual of every output with the numpy twin
    cx = model.complex
    asm = model._setup(res.vertices[0], model._osmolyte_values(res.volume[0]))
    for i in range(res.t.size):
        y = asm.state(res.vertices[i], res.pressure[i], res.volume[i], res.rest_length[i])
        y[asm.oM:asm.oM + 3] = 0.0
        F, _ = ref.residual(y, *asm.args, asm.cidx, asm.cval, asm.r0)
        T = np.abs(res.tension[i]).max()
        assert np.abs(F[:2 * cx.n_vertices]).max() < 1e-10 * T
        assert np.all(np.abs(F[asm.oP:asm.oP + cx.n_cells]) < 1e-10 * res.volume[i])
    assert res.stats["equilibrium_residual"] < 1e-10


def elastic_energy(model, X, L):
    wv = model.complex.wall_vertices
    l = np.hypot(*(X[wv[:, 1]] - X[wv[:, 0]]).T)
    return float(np.sum(model.Y * L * (l / L - 1.0) ** 2 / 2.0))


def test_pressures_are_energy_derivatives_at_fixed_rest_lengths():
    model = VertexTissue(honeycomb(3, 3), Y=np.linspace(1.0, 2.0, 9))  # per cell
    X = model.complex.vertices
    wv = model.complex.wall_vertices
    L = np.hypot(*(X[wv[:, 1]] - X[wv[:, 0]]).T) / 1.05
    V = model.volume * np.linspace(0.99, 1.02, 9)
    _, p = model.equilibrium(V, L)
    h = 1e-5
    for i in range(model.complex.n_cells):
        W = []
        for s in (-1, 1):
            Vi = V.copy()
            Vi[i] += s * h * V[i]
            Xi, _ = model.equilibrium(Vi, L)
            W.append(elastic_energy(model, Xi, L))
        assert (W[1] - W[0]) / (2 * h * V[i]) == pytest.approx(p[i], rel=1e-6)


# -- invariance ----------------------------------------------------------------------------------

def permuted(cx, seed=1):
    """The same complex with vertices, walls and cells renumbered (and inner walls turned)."""
    rng = np.random.default_rng(seed)
    nv, nw, nc = cx.vertices.shape[0], cx.wall_vertices.shape[0], cx.n_cells
    pv, pw, pc = rng.permutation(nv), rng.permutation(nw), rng.permutation(nc)
    iv, ic = np.argsort(pv), np.argsort(pc)  # old -> new
    wv = iv[cx.wall_vertices[pw]]
    wc = cx.wall_cells[pw]
    wc = np.where(wc >= 0, ic[np.maximum(wc, 0)], -1)
    turn = wc[:, 1] >= 0  # an inner wall seen from its other cell: reversed
    wv[turn] = wv[turn, ::-1]
    wc[turn] = wc[turn, ::-1]
    return cellnet.CellComplex(cx.vertices[pv], wv, wc, nc), pv, pw, pc


def test_invariant_under_relabelling():
    cx = honeycomb(3, 2)
    Yc = np.linspace(1.0, 1.6, 6)
    kw = dict(tau=1.0, e_star=0.01, kappa_outer=0.3, psi_outer=0.1, k=0.2, psi_star=0.05)
    run = dict(t_span=(0.0, 1.0), t_eval=[0.0, 0.5, 1.0], strain0=0.05, fixed_step=0.05)
    res = VertexTissue(cx, Y=Yc, **kw).simulate(**run)
    new, pv, pw, pc = permuted(cx)
    res2 = VertexTissue(new, Y=Yc[pc], **kw).simulate(**run)
    np.testing.assert_allclose(res2.vertices, res.vertices[:, pv], rtol=0, atol=1e-11)
    np.testing.assert_allclose(res2.pressure, res.pressure[:, pc], rtol=1e-10)
    np.testing.assert_allclose(res2.volume, res.volume[:, pc], rtol=1e-12)
    np.testing.assert_allclose(res2.rest_length, res.rest_length[:, pw], rtol=1e-12)


def test_invariant_under_rigid_motion():
    cx = honeycomb(3, 2)
    th = 0.7
    Rm = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    moved = cellnet.CellComplex(cx.vertices @ Rm.T + [5.0, -3.0], cx.wall_vertices,
                                cx.wall_cells, cx.n_cells)
    kw = dict(Y=np.linspace(1.0, 1.6, 6), e_star=0.01, kappa_outer=0.3, k=0.2, psi_star=0.05)
    run = dict(t_span=(0.0, 1.0), t_eval=[0.0, 1.0], strain0=0.05, rtol=1e-8)
    res = VertexTissue(cx, **kw).simulate(**run)
    res2 = VertexTissue(moved, **kw).simulate(**run)
    np.testing.assert_allclose(res2.pressure, res.pressure, rtol=1e-10)
    np.testing.assert_allclose(res2.vertices, res.vertices @ Rm.T + [5.0, -3.0], atol=1e-9)
    assert res2.stats["steps"] == res.stats["steps"]


# -- order in time ---------------------------------------------------------------------------------

def test_fourth_order_in_time():
    model = wavy_model("conserved", e_star=0.0)  # ramp active throughout: smooth solution
    t_end = 1.0
    ref_run = model.simulate((0.0, t_end), t_eval=[t_end], strain0=0.05, rtol=1e-12)
    errs = []
    hs = [0.25, 0.125, 0.0625]
    for h in hs:
        r = model.simulate((0.0, t_end), t_eval=[t_end], strain0=0.05, fixed_step=h)
        errs.append(max(np.abs(r.volume[-1] - ref_run.volume[-1]).max() / ref_run.volume.max(),
                        np.abs(r.rest_length[-1] / ref_run.rest_length[-1] - 1).max()))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.5), (errs, orders)


# -- stability, callbacks, input -------------------------------------------------------------------

def test_loss_of_tension_stops_with_a_named_wall_and_partial_result():
    model = VertexTissue(honeycomb(2, 2), k=5.0, psi_star=-0.2, tau=np.inf)
    with pytest.raises(LossOfStability) as info:
        model.simulate((0.0, 5.0), strain0=0.05, t_eval=np.linspace(0, 5, 51))
    msg = str(info.value)
    assert "wall" in msg and "t=" in msg and "tension" in msg
    part = info.value.partial
    assert part is not None and not part.success and 0 < part.t.size < 51
    assert np.all(part.wall_strain > 0)


def test_unpressurised_start_is_reported_not_a_traceback():
    model = VertexTissue(_regular_polygon_complex(6))
    with pytest.raises(LossOfStability, match="initial equilibrium"):
        model.simulate((0.0, 1.0), strain0=0.0)


def test_callbacks_see_every_output_and_can_stop_the_run():
    model = VertexTissue(honeycomb(2, 2), k=1.0, psi_star=0.05)
    seen = []
    model.simulate((0.0, 1.0), t_eval=[0.0, 0.5, 1.0],
                   callbacks=[lambda t, s: seen.append((t, s["pressure"].copy()))])
    assert [t for t, _ in seen] == [0.0, 0.5, 1.0]

    class Enough(Exception):
        pass

    def stop(t, state):
        if t > 0.4:
            raise Enough("enough")

    with pytest.raises(cellnet.IntegrationError) as info:
        model.simulate((0.0, 1.0), t_eval=[0.0, 0.5, 1.0], callbacks=[stop])
    assert isinstance(info.value.__cause__, Enough)
    assert info.value.partial.t.tolist() == [0.0, 0.5]


@pytest.mark.parametrize("kw,match", [
    (dict(Y=-1.0), "^Y:"), (dict(tau=0.0), "^tau:"), (dict(e_star=-0.1), "^e_star:"),
    (dict(kappa=np.ones(3)), "^kappa:"), (dict(k=-1.0), "^k:"), (dict(pi=np.nan), "^pi:"),
    (dict(osmolytes="pumped"), "^osmolytes:"), (dict(outer_wall_factor=0.0),
                                                "^outer_wall_factor"),
])
def test_bad_parameters_are_named(kw, match):
    with pytest.raises(ValueError, match=match):
        VertexTissue(honeycomb(2, 2), **kw)


def test_bad_geometry_is_named():
    cx = honeycomb(2, 1)
    cw = SimpleNamespace(dim=2, periodic=False, vertices=cx.vertices,
                         wall_vertices=cx.wall_vertices, wall_cells=cx.wall_cells,
                         cell_vertices=[c[::-1] for c in cx.cell_vertices],
                         cell_walls=[np.roll(w[::-1], -1) for w in cx.cell_walls])
    with pytest.raises(ValueError, match="^geometry:"):
        VertexTissue(cw)
    with pytest.raises(ValueError, match="^geometry: this CellNetwork has no cell complex"):
        VertexTissue(cellnet.chain(3))


@pytest.mark.parametrize("kw,match", [(dict(strain0=np.ones(2)), "^strain0:"),
                                      (dict(rtol=0.0), "^rtol:"), (dict(atol=-1.0), "^atol:"),
                                      (dict(callbacks=[1]), "^callbacks:"),
                                      (dict(t_span=(1.0, 0.0)), "^t_span:")])
def test_bad_run_arguments_are_named(kw, match):
    args = dict(t_span=(0.0, 1.0))
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        VertexTissue(honeycomb(2, 2)).simulate(**args)


def test_stage_solver_is_chosen_per_call():
    """The reduced (``(V, L)`` eliminated) and the whole stage matrix give the same run;
    a solver the model does not have, or a reduction it cannot do, is refused by name."""
    model = wavy_model("fixed")
    kw = dict(strain0=0.05, rtol=1e-7, t_eval=[0.0, 0.5, 1.0])
    reduced = model.simulate((0.0, 1.0), solver="superlu", **kw)
    full = model.simulate((0.0, 1.0), solver="superlu_full", **kw)
    auto = model.simulate((0.0, 1.0), **kw)
    assert "eliminated" in reduced.stats["linear_solver"]
    assert "whole stage matrix" in full.stats["linear_solver"]
    assert auto.stats["linear_solver"] == reduced.stats["linear_solver"]
    np.testing.assert_allclose(full.volume, reduced.volume, rtol=1e-10)
    np.testing.assert_allclose(full.vertices, reduced.vertices, rtol=0, atol=1e-10)
    with pytest.raises(ValueError, match="^solver: expected one of"):
        model.simulate((0.0, 1.0), solver="ldl_amg")
    with pytest.raises(ValueError, match="^solver: 'superlu' eliminates"):
        wavy_model("conserved").simulate((0.0, 1.0), solver="superlu")
    with pytest.raises(ValueError, match="^solver: 'ldl' eliminates"):
        wavy_model("conserved").simulate((0.0, 1.0), solver="ldl")


def test_symmetric_saddle_point_stage_solver_reproduces_the_lu_run():
    """``solver="ldl"``: the reduced stage matrix's symmetric saddle-point part by an
    L D L^T without pivoting (rigid motions as an augmented Lagrangian, multipliers last)
    and iterative refinement for the flux's wall-length dependence: the same trajectory as
    the LU's to round-off (every stage solve to a backward error of 1e-14), the pivots with
    the saddle point's inertia, the water balance at round-off."""
    model = wavy_model("fixed", psi_outer=np.linspace(-0.2, 0.3, 6))
    kw = dict(strain0=0.05, rtol=1e-8, t_eval=np.linspace(0.0, 2.0, 5))
    lu = model.simulate((0.0, 2.0), solver="superlu", **kw)
    ldl = model.simulate((0.0, 2.0), solver="ldl", **kw)
    assert ldl.stats["linear_solver"].startswith("LDL^T of the stage matrix's symmetric")
    assert ldl.stats["steps"] == lu.stats["steps"]
    assert 0 < ldl.stats["refinement_solves"] <= 6 * ldl.stats["linear_solves"]
    np.testing.assert_allclose(ldl.volume, lu.volume, rtol=1e-12)
    np.testing.assert_allclose(ldl.rest_length, lu.rest_length, rtol=1e-12)
    np.testing.assert_allclose(ldl.vertices, lu.vertices, rtol=0, atol=1e-11)
    np.testing.assert_allclose(ldl.pressure, lu.pressure, rtol=1e-10)
    assert abs(ldl.stats["water_balance_error"]) < 1e-13
    # one stage matrix: the symmetric factor's inertia and a solve against the LU's
    asm, y = random_state(model)
    S = 30.0 * asm._mass_data - asm.jacobian(y)
    pattern = asm.stages(True)
    stage = pattern.symmetric(S)
    assert pattern._symmetric["ldl"].negative_pivots == asm.nc + 3
    b = np.random.default_rng(3).standard_normal(asm.N)
    ref = pattern.stage(S).solve(b)
    np.testing.assert_allclose(stage.solve(b), ref, rtol=0, atol=1e-10 * np.abs(ref).max())


# -- division (Errera's rule) ------------------------------------------------------------------

def test_errera_cut_is_the_shortest_chord_through_the_centroid():
    side = 1.3
    cx = _regular_polygon_complex(6, side)
    length, (j1, lam1), (j2, lam2) = errera_cut(cx.vertices[cx.cell_vertices[0]])
    assert length == pytest.approx(np.sqrt(3.0) * side, rel=1e-9)  # between opposite edges
    assert lam1 == pytest.approx(0.5, abs=1e-6) and lam2 == pytest.approx(0.5, abs=1e-6)
    rect = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [0.0, 1.0]])
    length, _, _ = errera_cut(rect)
    assert length == pytest.approx(1.0, rel=1e-9)


def test_division_conserves_water_osmolytes_and_rest_lengths():
    model = VertexTissue(honeycomb(2, 2), Y=np.array([1.0, 1.5, 2.0, 1.2]), k=1.0,
                         psi_star=0.05, pi=0.2, osmolytes="conserved", division=True)
    asm, y = random_state(model, seed=3)
    _newton(asm, y, tol=1e-12, max_iterations=30, t=None, where="test")
    osm = model._osmolyte_values(model.volume)
    birth = model.volume.copy()
    nc, nw = model.complex.n_cells, model.complex.n_walls
    strain = np.empty(nw)
    VK.wall_strain(y, asm.nv, nc, model.complex.wall_vertices, strain)
    i = 1
    cx, params, (X, p, V, L), osm2, birth2, _ = _divide_cell(model, y, osm, birth, i)
    child = model._divided(cx, **params)
    V0 = y[asm.oV:asm.oV + nc]
    assert child.complex.n_cells == nc + 1 and child.complex.n_walls == nw + 3
    assert V.sum() == pytest.approx(V0.sum(), rel=1e-15)
    assert osm2.sum() == pytest.approx(osm.sum(), rel=1e-15)
    np.testing.assert_allclose(V, child.volume, rtol=1e-9)  # water = the daughters' areas
    np.testing.assert_allclose(osm2[[i, nc]] / V[[i, nc]], osm[i] / V0[i], rtol=1e-12)
    # every old wall keeps its strain (split walls: both pieces), the new one gets the mean
    wv = child.complex.wall_vertices
    e = np.hypot(*(X[wv[:, 1]] - X[wv[:, 0]]).T) / L - 1.0
    old = np.arange(nw)
    mother_walls = model.complex.cyc_walls[model.complex.ptr[i]:model.complex.ptr[i + 1]]
    np.testing.assert_allclose(e[old], strain, rtol=1e-9)
    split = np.flatnonzero(L[:nw] != y[asm.oL:])  # the two walls the cut crosses
    assert split.size == 2 and np.all(np.isin(split, mother_walls))
    np.testing.assert_allclose(np.sort(e[nw:nw + 2]), np.sort(strain[split]), rtol=1e-9)
    assert e[-1] == pytest.approx(strain[mother_walls].mean(), rel=1e-12)
    assert L[:nw].sum() + L[nw:nw + 2].sum() == pytest.approx(y[asm.oL:].sum(), rel=1e-14)


def test_dividing_tissue_keeps_its_water_balance_and_equilibrium():
    model = VertexTissue(honeycomb(2, 2), Y=np.linspace(1.0, 2.0, 4), k=2.0, psi_star=0.3,
                         tau=0.5, kappa=0.5, kappa_outer=0.2, psi_outer=0.1, division=True)
    res = model.simulate((0.0, 3.0), strain0=0.05, t_eval=np.linspace(0.0, 3.0, 13))
    assert res.divided and res.stats["divisions"] >= 4
    assert np.all(np.diff(res.n_cells) >= 0) and res.n_cells[-1] == 4 + res.stats["divisions"]
    assert abs(res.stats["water_balance_error"]) < 1e-13
    assert res.stats["equilibrium_residual"] < 1e-10
    assert all(np.all(e > 0) for e in res.wall_strain)
    for i in range(res.t.size):
        assert len(res.polygons(i)) == res.n_cells[i] == res.volume[i].size
        areas = [0.5 * np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1])
                 for P in res.polygons(i)]
        np.testing.assert_allclose(areas, res.volume[i], rtol=1e-9)
    # no cell much beyond twice its birth size: the largest is below twice the initial one
    # plus what one step adds
    assert max(v.max() for v in res.volume) < 2.2 * model.volume.max()


def test_division_returns_the_complex_and_state_not_a_model():
    # issue 21 item 6: the division module computes, the model builds
    import inspect

    from cellnet.vertex import division
    from cellnet.vertex.topology import _Complex

    source = inspect.getsource(division)
    assert "__new__" not in source and "VertexTissue" not in source
    model = VertexTissue(honeycomb(2, 2), k=1.0, psi_star=0.05, division=True)
    asm, y = random_state(model, seed=3)
    _newton(asm, y, tol=1e-12, max_iterations=30, t=None, where="test")
    cx, params, state, osm, birth, cut = _divide_cell(model, y, model.volume.copy(),
                                                      model.volume.copy(), 0)
    assert isinstance(cx, _Complex) and set(params) == {"per_wall", "per_cell"}
    w1, w1b, w2, w2b, new, n1, n2 = cut
    assert new == cx.n_walls - 1 and (n1, n2) == (asm.nv, asm.nv + 1)
    assert set(cx.wall_vertices[new]) == {n1, n2}


def _irregular(seed):
    return VertexTissue(cellnet.voronoi_tissue(12, periodic=False, seed=seed), k=2.0,
                        psi_star=0.3, tau=0.5, kappa=0.5, kappa_outer=0.2, psi_outer=0.1,
                        division=True)


def test_division_on_an_irregular_tissue_keeps_it_in_tension():
    """issue 23 deliverable 6: this Voronoi tissue once lost its tension after its first
    division (t = 3.4, 14 cells: the new wall pulled a new vertex along a crossed wall until
    one piece went slack); the new wall born in tension (rule 2) carries it on."""
    res = _irregular(2).simulate((0.0, 6.0), strain0=0.05, t_eval=np.linspace(0.0, 6.0, 7))
    assert res.success and res.n_cells[-1] >= 24  # doubled
    assert abs(res.stats["water_balance_error"]) < 1e-13
    assert res.stats["equilibrium_residual"] < 1e-10
    assert all(np.all(e > 0) for e in res.wall_strain)


def test_a_new_wall_born_in_tension_has_its_target_strain_at_equilibrium():
    from cellnet.vertex.division import _born_in_tension, _mean_mother_strain

    model = _irregular(2)
    cx, X = model.complex, model.complex.vertices
    l0 = np.hypot(*(X[cx.wall_vertices[:, 1]] - X[cx.wall_vertices[:, 0]]).T)
    asm = model._setup(X, model._osmolyte_values(model.volume))
    y = asm.state(X, np.zeros(cx.n_cells), model.volume, l0 / 1.05)
    y[asm.oP:asm.oP + cx.n_cells] = _pressure_guess(asm, y)
    _newton(asm, y, tol=1e-12, max_iterations=50, t=None, where="test")
    cx, params, (X, p, V, L), osm, birth, cut = _divide_cell(
        model, y, model._osmolyte_values(model.volume), model.volume.copy(), 3)
    child = model._divided(cx, **params)
    a = child._setup(X, osm)
    target = 0.5 * _mean_mother_strain(L, X, cx, cut)
    z, problem = _born_in_tension(a, a.state(X, p, V, L), cut, target, 0.0)
    assert problem is None
    e = np.empty(a.nw)
    VK.wall_strain(z, a.nv, a.nc, a.args[2], e)
    assert e[cut[4]] == pytest.approx(target, rel=0.01) and np.all(e > 0)
    assert a.scaled_residual(z) < 1e-10
    assert V.sum() == pytest.approx(y[asm.oV:asm.oV + 12].sum(), rel=1e-15)  # water kept


@pytest.mark.slow
def test_irregular_tissues_and_the_meristem_grow_fourfold_by_division():
    res = _irregular(2).simulate((0.0, 14.0), strain0=0.05, t_eval=np.linspace(0, 14, 8))
    assert res.n_cells[-1] >= 4 * 12 and abs(res.stats["water_balance_error"]) < 1e-12
    from cellnet.data import meristem_image
    from cellnet.tissues.label_image import from_label_image

    lab, sp = meristem_image()
    net = from_label_image(lab, spacing=sp, polygons=True, outline_tolerance=1.5)
    m = VertexTissue(net, k=2.0, psi_star=0.3, tau=0.5, kappa=0.5, kappa_outer=0.2,
                     psi_outer=0.1, division=True)
    res = m.simulate((0.0, 3.0), strain0=0.05, t_eval=np.linspace(0, 3, 4))
    assert res.n_cells[-1] >= 4 * 148 and abs(res.stats["water_balance_error"]) < 1e-12
