"""The compiled AMG-preconditioned CG (cellnet.numerics._amg) and the network loop that runs it."""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import cellnet
from cellnet.numerics import _amg
from cellnet.numerics import integrate


def _stage_matrix(net, s, kappa=100.0):
    cond = kappa * net.wall_area
    neg_lap, _ = _amg.laplacian_parts(net.edges, cond, net.n_cells)
    return cond, (neg_lap + sp.diags(s)).tocsc()


@pytest.fixture(scope="module")
def voronoi3d():
    return cellnet.voronoi_tissue(300, box=(1.0, 1.0, 1.0), seed=3, periodic=False)


@pytest.mark.parametrize("kind", ["cubic", "cubic_periodic", "voronoi3d"])
def test_pcg_matches_a_direct_solve(kind, voronoi3d):
    """Against scipy's sparse LU, within the bound max|r|/min(s) the stopping rule relies on,
    for shifts the hierarchy was built for and shifts it was not (a drift of 10x either way);
    the residual sums to zero to round-off (the water a solve would create)."""
    if kind == "voronoi3d":
        net = voronoi3d
    else:
        net = cellnet.cubic_lattice(9, 9, 9, periodic=kind.endswith("periodic"))
    n = net.n_cells
    rng = np.random.default_rng(0)
    s_ref = 40.0 * (1.0 + rng.uniform(size=n))
    cond, _ = _stage_matrix(net, s_ref)
    hier = _amg.Hierarchy(net.edges, cond, n, s_ref)
    assert hier.levels >= 2
    for factor in (1.0, 10.0, 0.1):
        s = factor * s_ref * (1.0 + 0.2 * rng.uniform(size=n))
        _, A = _stage_matrix(net, s)
        assert hier.update(s)
        b = rng.normal(size=n)
        tol = 1e-9 * np.abs(b).max()
        x, it = hier.solve(b, tol)
        assert 0 < it < 40
        exact = spla.spsolve(A, b)
        assert np.abs(x - exact).max() <= 1.01 * tol / s.min() + 1e-12 * np.abs(exact).max()
        r = b - A @ x
        assert abs(r.sum()) < 1e-12 * np.abs(b).sum()


def test_pcg_reports_non_convergence():
    net = cellnet.cubic_lattice(8, 8, 8)
    s = np.full(net.n_cells, 0.01)  # Laplacian-dominated: needs many iterations
    cond, _ = _stage_matrix(net, s)
    hier = _amg.Hierarchy(net.edges, cond, net.n_cells, s)
    hier.update(s)
    x, it = hier.solve(np.random.default_rng(1).normal(size=net.n_cells), 1e-14, maxiter=1)
    assert it == -1


def _tissue(net, **kw):
    x = net.position[:, 0]
    return cellnet.Tissue(net, E=np.where(x < np.median(x), 1.0, 0.7), kappa=100.0, k=1.0,
                          psi_star=0.05, eps_star=0.01, **kw)


def _run(monkeypatch, tissue, solver, **kw):
    integrate._HIERARCHY.clear()
    return tissue.simulate((0.0, 1.0), strain0=0.02, t_eval=[0.0, 0.5, 1.0], solver=solver,
                           **kw)


@pytest.mark.parametrize("kind", ["cubic", "voronoi3d"])
def test_amg_run_agrees_with_the_direct_solver(kind, monkeypatch, voronoi3d):
    """A 3D tissue run on the compiled AMG path against the LDL^T path: the stage solves'
    errors are bounded by AMG_SOLVE_FRACTION of the error control's unit, so the two runs
    take the same steps and differ far below rtol; the water balance stays at round-off."""
    net = voronoi3d if kind == "voronoi3d" else cellnet.cubic_lattice(8, 8, 8)
    tissue = _tissue(net, kappa_outer=1.0, psi_outer=0.05)
    rtol = 1e-6
    ldl = _run(monkeypatch, tissue, "ldl", rtol=rtol)
    amg = _run(monkeypatch, tissue, "amg", rtol=rtol)
    assert amg.stats["linear_solver"].startswith("CG + smoothed-aggregation AMG (pyamg): "
                                                 "compiled V-cycle")
    assert amg.stats["steps"] == ldl.stats["steps"]
    rel = np.abs(amg.volume - ldl.volume).max() / np.abs(ldl.volume).max()
    assert rel < 1e-3 * rtol
    assert abs(amg.stats["water_balance_error"]) < 1e-13
    assert abs(amg.stats["exchanged_volume"]) > 1e-3 * amg.volume[0].sum()


def test_solve_failure_is_raised_with_the_time(monkeypatch):
    tissue = _tissue(cellnet.cubic_lattice(6, 6, 6))
    monkeypatch.setattr(integrate, "AMG_MAXITER", 1)
    monkeypatch.setattr(integrate, "AMG_SOLVE_FRACTION", 1e-12)
    with pytest.raises(integrate.LinearSolveError, match=r"did not converge in 1 iterations "
                                                         r"in the step from t=0\b"):
        _run(monkeypatch, tissue, "amg", rtol=1e-6)


class _Pauses:
    """A callback that only makes the loop pause every ``steps`` accepted steps."""

    def __init__(self, steps):
        self.steps = steps
        self.pauses = 0

    def __call__(self, t, state):
        self.pauses += state["kind"] == "pause"


def test_rebuilds_and_pauses_change_no_bit(monkeypatch):
    """With a small drift limit the hierarchy is rebuilt several times (the loop returns,
    Python rebuilds, the loop resumes); pausing every 3 steps (progress tracker) reuses the
    cached hierarchy and gives the uninterrupted run's result bit for bit."""
    tissue = _tissue(cellnet.cubic_lattice(7, 7, 7))
    monkeypatch.setattr(integrate, "AMG_REBUILD_DRIFT", 1.5)
    before = integrate._AMG_STATS["setups"]
    plain = _run(monkeypatch, tissue, "amg", rtol=1e-6)
    setups = integrate._AMG_STATS["setups"] - before
    assert setups >= 3
    pauses = _Pauses(3)
    paused = _run(monkeypatch, tissue, "amg", rtol=1e-6, callbacks=[pauses])
    assert pauses.pauses >= 3
    assert integrate._AMG_STATS["setups"] - before == 2 * setups
    np.testing.assert_array_equal(paused.volume, plain.volume)
    np.testing.assert_array_equal(paused.grown_volume, plain.grown_volume)
    assert paused.stats["steps"] == plain.stats["steps"]


def test_solver_is_chosen_per_call_and_checked_by_name():
    """``simulate(solver=...)`` forces a stage solver for that call only: every path gives
    the same trajectory far below rtol, a chain forced onto the general path agrees with
    its tridiagonal solve, and an unknown name is refused by the parameter's name before
    any work."""
    net = cellnet.square_lattice(12, 10)
    tissue = _tissue(net, kappa_outer=1.0, psi_outer=0.05)
    rtol = 1e-7
    runs = {s: tissue.simulate((0.0, 1.0), strain0=0.02, t_eval=[1.0], rtol=rtol, solver=s)
            for s in ("auto", "ldl", "amg", "superlu", "amg_python")}
    assert runs["auto"].stats["linear_solver"].startswith("sparse LU, symmetric (LDL^T")
    assert runs["amg"].stats["linear_solver"].startswith("CG + smoothed-aggregation AMG "
                                                         "(pyamg): compiled")
    assert runs["superlu"].stats["linear_solver"] == "sparse LU (SuperLU)"
    assert runs["amg_python"].stats["linear_solver"] == "CG + smoothed-aggregation AMG (pyamg)"
    for s, res in runs.items():
        rel = np.abs(res.volume - runs["ldl"].volume).max() / runs["ldl"].volume.max()
        assert rel < 1e-2 * rtol, s
    # the choice is the call's: the next default run is back on the rule's solver
    again = tissue.simulate((0.0, 1.0), strain0=0.02, t_eval=[1.0], rtol=rtol)
    assert again.stats["linear_solver"] == runs["auto"].stats["linear_solver"]
    chain = cellnet.Tissue(cellnet.chain(40), kappa=30.0, k=1.0, psi_star=0.05)
    thomas = chain.simulate((0.0, 1.0), strain0=0.02, t_eval=[1.0])
    general = chain.simulate((0.0, 1.0), strain0=0.02, t_eval=[1.0], solver="ldl")
    assert thomas.stats["linear_solver"] == "tridiagonal (compiled Thomas)"
    assert general.stats["linear_solver"].startswith("sparse LU, symmetric (LDL^T")
    np.testing.assert_allclose(general.volume, thomas.volume, rtol=1e-12)
    with pytest.raises(ValueError, match="^solver: expected one of"):
        tissue.simulate((0.0, 1.0), solver="cholmod")
    with pytest.raises(ValueError, match="^solver: a dividing chain"):
        cellnet.Tissue(cellnet.chain(4), division=True).simulate((0.0, 1.0), solver="amg")
    with pytest.raises(ValueError, match="^solver: expected one of"):
        integrate.stage_solver(None, solver=None)


def test_stage_solver_rule_decides_from_the_analysis_and_probes_in_between():
    """The rule compares the estimated cost per step of the LDL^T (flops and nonzeros of the
    factor, from the column counts alone) with AMG-CG's at a number of CG iterations: the
    counts decide when AMG would lose even at the low end of the iteration range or win
    even at its high end; in between one probe step measures the iterations."""
    from cellnet.numerics import _ldl

    def no_probe():
        raise AssertionError("the counts alone decide this case")

    # the column counts are the factor's: the ordering and fill StageMatrix then uses
    net = cellnet.voronoi_tissue(400, box=(20.0, 20.0), seed=1, periodic=True)
    cond = net.wall_area * 3.0
    perm, counts = _ldl.factor_counts(net.edges, cond, net.n_cells)
    M = _ldl.StageMatrix(net.edges, cond, net.n_cells, perm=perm)
    assert np.array_equal(counts - 1, M.Lnz) and np.array_equal(M.perm, perm)
    assert np.array_equal(_ldl.StageMatrix(net.edges, cond, net.n_cells).perm, perm)
    # a 2D tissue: the direct solver costs less than one CG iteration per solve
    costs = integrate.stage_costs(net.edges, cond, net.n_cells)
    assert costs.fill == pytest.approx(M.fill) and costs.nnz_A == 400 + 2 * net.n_walls
    assert costs.flops == pytest.approx(np.sum((counts - 1.0) ** 2))
    assert integrate.stage_solver(costs, "auto", no_probe)[0] == "ldl"
    # a factor that fills in far beyond a lattice's: AMG without a probe
    dense = integrate.StageCosts(1000, 7000, 1e6, 1e10, np.arange(1000))
    assert dense.direct() > dense.amg(integrate.AMG_ITERATIONS[1])
    assert integrate.stage_solver(dense, "auto", no_probe)[0] == "amg"
    # a cubic lattice of 4 913 cells lies in between: the probe decides, either way
    cube = cellnet.cubic_lattice(17, 17, 17)
    costs = integrate.stage_costs(cube.edges, cube.wall_area * 100.0, cube.n_cells)
    low, high = integrate.AMG_ITERATIONS
    assert low < costs.crossover() < high
    assert integrate.stage_solver(costs, "auto", lambda: (low, 1.3))[0] == "amg"
    choice, reason = integrate.stage_solver(costs, "auto", lambda: (high - 1.0, 1.3))
    assert choice == "ldl" and "probed" in reason
    assert integrate.stage_solver(costs, "ldl", no_probe) == ("ldl", "")


def test_amg_probe_measures_the_runs_iterations_and_keeps_its_hierarchy():
    """The probe step's CG iterations per solve are those of an AMG run (the same stopping
    rule), and the hierarchy it built stays cached for the run that may follow."""
    net = cellnet.cubic_lattice(10, 10, 10)
    tissue = _tissue(net)
    V, G = net.volume * 1.02, np.array(net.volume, dtype=float)
    P = tissue._parameter_array(tissue.pi * V)
    integrate._HIERARCHY.clear()
    its, complexity = integrate.amg_probe(V, G, net.edges, tissue.conductance, P, False,
                                          False, 0.03, rtol=1e-6, atol=1e-9)
    assert 1.0 <= its <= 10.0 and 1.0 < complexity < 2.0
    assert integrate.amg_hierarchy(net.edges, tissue.conductance, net.n_cells) is not None
    for key in ("iterations", "solves"):
        integrate._AMG_STATS[key] = 0
    tissue.simulate((0.0, 0.1), strain0=0.02, t_eval=[0.1], rtol=1e-6, solver="amg")
    run_its = integrate._AMG_STATS["iterations"] / integrate._AMG_STATS["solves"]
    assert abs(run_its - its) < 2.0
