"""General networks (2D/3D, lattices and Voronoi tissues): stage solvers and whole runs.

Four studies, peers side by side in the same run (the machine is shared: compare ratios):

1. ``solvers``: the per-step cost of the Rodas4 stage matrix ``diag(s) - L`` (one numeric
   factorisation and six solves; hydraulically stiff, ``kappa = 100``, ``h = 1e-2 tau``)
   for every candidate, on square/cubic lattices and Voronoi tissues, bounded and periodic:

   - ``superlu_mmd``: ``scipy.sparse.linalg.splu`` with ``MMD_AT_PLUS_A`` at every step
     (the former integrator; the ordering is recomputed each time);
   - ``superlu_colamd``: ``splu`` with ``COLAMD`` (an unsymmetric ordering, cheaper to compute);
   - ``superlu_nd``: ``splu`` on the matrix permuted once by METIS nested dissection,
     ``NATURAL`` ordering, no pivoting (scipy with a fixed permutation);
   - ``qdldl``: the ``qdldl`` package (AMD once, ``update`` refactorises numerically);
   - ``ldl_nd``: :mod:`cellnet.numerics._ldl` (METIS nested dissection and symbolic analysis once,
     compiled numeric refactorisation and solves; what the integrator uses: the kernel its
     rule picks, recorded in ``kernel``);
   - ``ldl_uplooking`` / ``chol_supernodal``: the same with each of its two kernels forced,
     the up-looking LDL^T (QDLDL's algorithm) and the supernodal Cholesky (dense blocks
     through BLAS);
   - ``amg``: CG preconditioned by a reused smoothed-aggregation hierarchy (pyamg), six
     solves to the integrator's 1e-12.

   scikit-sparse (CHOLMOD) is not a candidate: it builds from source only and needs the
   SuiteSparse headers from the system (``pip install scikit-sparse`` fails on a clean
   machine without apt), which CI does not have.
2. ``runs``: one ``tau`` of the network model at rtol 1e-6 (stiffness step, ``kappa = 100``,
   ``k = 1``) on periodic 2D Voronoi tissues (1e3 ... 1e5 cells) and 3D networks (cubic
   lattices, 3D Voronoi tissues, bounded and periodic), each in its own subprocess (its peak
   RSS is its own): wall time, steps, cost per cell per step against a chain's of the nearest
   size (same model, stiffness step and tolerance), peak RSS per cell, the per-step split
   (setup: Jacobian pieces and factorisation or V-cycle operators; solves; right-hand
   sides; ordering or hierarchy builds; the rest), the CG iterations per solve, and as peers
   the former paths (SuperLU per step, pyamg + scipy CG to 1e-12 in a Python loop) and
   scipy BDF with the analytic sparse Jacobian at 1e3 cells.
3. ``workprecision``: error against run time at several rtol on a periodic 2D Voronoi tissue
   of 2 000 cells (compiled LDL^T loop, former SuperLU loop, scipy BDF and Radau with the
   analytic sparse Jacobian; reference: the compiled loop at rtol 1e-11, checked against
   Radau at rtol 1e-10) and on 3D Voronoi tissues of 2 000 and 10 000 cells (compiled LDL^T,
   compiled AMG-CG, former Python AMG-CG, BDF; reference: LDL^T at rtol 1e-10).
4. ``factor`` (``--only factor``, about 3 minutes on an idle machine): the numeric
   factorisation alone, every kernel on the same matrix in one process, repeats
   interleaved (the fairest ratios on a shared machine): up-looking, supernodal, qdldl,
   SuperLU with the fixed nested-dissection permutation, on 2D (square lattice, periodic
   Voronoi; 10^4 and 10^5 cells) and 3D (cubic lattice, 3D Voronoi; 10^4 cells); then one
   tau in the compiled loop with each of the two kernels (periodic Voronoi 10^5, 3D
   Voronoi 10^4) with the per-step split measured inside the loop (``split_*`` columns,
   from the loop's cycle counters).

3D Voronoi tissues are the real cell complex, ``cellnet.voronoi_tissue(n, box=(1, 1, 1))``,
cached under ``$CELLNET_BENCH_CACHE`` (default ``/tmp/cellnet_bench_cache``) after the first
build (~30 s at 1e4 cells on an idle machine).

    OPENBLAS_NUM_THREADS=1 nice -n 19 python benchmarks/bench_network.py            # all
    ... python benchmarks/bench_network.py --quick                                  # smoke
    ... python benchmarks/bench_network.py --only solvers|factor|runs|workprecision  # one study
    ... python benchmarks/bench_network.py --quick --only runs,workprecision      # 3D, <= 5 min

Writes ``benchmarks/results/network_solvers.csv``, ``network_factor.csv``, ``network_runs.csv``,
``network_workprecision.csv`` and ``network.json`` (machine, versions, load averages).
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import resource
import subprocess
import sys
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")
STEP_H = 1e-2
KAPPA = 100.0


# ----------------------------------------------------------------------------------------------
# networks
# ----------------------------------------------------------------------------------------------

#: Built 3D Voronoi tissues are cached here (``voronoi_tissue`` in 3D takes tens of seconds
#: at 1e4 cells); delete the folder to rebuild.
CACHE = os.environ.get("CELLNET_BENCH_CACHE", "/tmp/cellnet_bench_cache")
_NET_FIELDS = ("volume", "position", "edges", "wall_area", "distance", "outer_area")


def voronoi_3d(n, periodic=False, seed=1):
    """A 3D Voronoi tissue of ``n`` cells in the unit cube, the real cell complex.

    ``cellnet.voronoi_tissue(n, box=(1, 1, 1), periodic=periodic, seed=seed)``, cached as an
    ``.npz`` under :data:`CACHE` (the network's arrays, not the cell complex: the model reads
    only those).
    """
    import cellnet

    path = os.path.join(CACHE, f"voronoi3d_{n}_{'p' if periodic else 'b'}_s{seed}.npz")
    if os.path.exists(path):
        d = np.load(path)
        extra = {}
        if periodic:
            extra = dict(periodic=True, lattice_vectors=d["lattice_vectors"],
                         offset=d["offset"])
        return cellnet.CellNetwork(*(d[k] for k in _NET_FIELDS), **extra)
    net = cellnet.voronoi_tissue(n, box=(1.0, 1.0, 1.0), seed=seed, periodic=periodic)
    os.makedirs(CACHE, exist_ok=True)
    arrays = {k: getattr(net, k) for k in _NET_FIELDS}
    if periodic:
        arrays.update(lattice_vectors=net.lattice_vectors, offset=net.offset)
    np.savez(path + ".tmp.npz", **arrays)
    os.replace(path + ".tmp.npz", path)
    return net


def build_network(kind, n):
    """``kind`` in square, square_periodic, voronoi, voronoi_periodic, cubic, cubic_periodic,
    voronoi3d, voronoi3d_periodic; ``n`` the approximate number of cells."""
    import cellnet

    if kind.startswith("square"):
        side = max(2, int(round(n ** 0.5)))
        return cellnet.square_lattice(side, side, periodic=kind.endswith("periodic"))
    if kind.startswith("cubic"):
        side = max(2, int(round(n ** (1.0 / 3.0))))
        return cellnet.cubic_lattice(side, side, side, periodic=kind.endswith("periodic"))
    if kind.startswith("voronoi3d"):
        return voronoi_3d(n, periodic=kind.endswith("periodic"))
    side = float(np.sqrt(n))
    return cellnet.voronoi_tissue(n, box=(side, side), seed=1,
                                  periodic=kind.endswith("periodic"))


def stage_matrix_parts(net):
    """Wall conductances and the diagonal shift ``s`` of a stiff step (``h = 1e-2``)."""
    cond = KAPPA * net.wall_area
    rng = np.random.default_rng(0)
    s = (1.0 / (STEP_H * 0.25)) * (1.0 + 0.1 * rng.uniform(size=net.n_cells))
    return cond, s


# ----------------------------------------------------------------------------------------------
# 1. stage solvers
# ----------------------------------------------------------------------------------------------

def _best(fn, repeats=3):
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


LDL_KERNELS = {"ldl_nd": "auto", "ldl_uplooking": "uplooking",
               "chol_supernodal": "supernodal"}


def stage_matrix_csc(net):
    """``(A, s, cond)``: the stiff stage matrix ``diag(s) - L`` of a network in CSC."""
    import scipy.sparse as sp

    n = net.n_cells
    cond, s = stage_matrix_parts(net)
    e = net.edges
    off = sp.coo_matrix((np.r_[cond, cond], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                        shape=(n, n)).tocsr()
    return (sp.diags(s + np.asarray(off.sum(axis=1)).ravel()) - off).tocsc(), s, cond


def factor_case(kind, n, repeats=None):
    """Numeric factorisation of one stage matrix by every kernel, in this process.

    Repeats are interleaved (kernel by kernel, round after round) and the best kept, so a
    burst of load on a shared machine hits all kernels alike. Returns one row per kernel:
    ``analyse_s`` (ordering + symbolic, once), ``factor_s`` (numeric, per step),
    ``solve_s`` (one solve), ``fill_per_cell`` and the relative residual.
    """
    import scipy.sparse.linalg as spla
    from cellnet.numerics import _ldl

    t = time.perf_counter()
    net = build_network(kind, n)
    build_s = time.perf_counter() - t
    n = net.n_cells
    if repeats is None:
        repeats = 7 if n <= 20_000 else 3
    A, s, cond = stage_matrix_csc(net)
    b = np.random.default_rng(1).uniform(size=n)
    work = {}  # name -> (factor(), solve(b), analyse_s, fill)
    for kernel in ("uplooking", "supernodal"):
        _ldl.StageMatrix(np.array([[0, 1], [1, 2]]), np.ones(2), 3,
                         kernel=kernel).factor(np.ones(3))  # compiled / loaded, not timed
        t = time.perf_counter()
        M = _ldl.StageMatrix(net.edges, cond, n, kernel=kernel)
        work[f"ldl_{kernel}"] = (lambda M=M: M.factor(s), M.solve, time.perf_counter() - t,
                                 M.fill)
    try:
        import qdldl

        t = time.perf_counter()
        q = qdldl.Solver(A)
        work["qdldl"] = (lambda: q.update(A), q.solve, time.perf_counter() - t, np.nan)
    except ImportError:
        pass
    t = time.perf_counter()
    perm = _ldl.fill_reducing_order(A)
    inv = np.empty(n, dtype=np.int64)
    inv[perm] = np.arange(n)
    Ap = A[perm][:, perm].tocsc()
    opts = dict(permc_spec="NATURAL", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    lu = [spla.splu(Ap, **opts)]

    def superlu_factor():
        lu[0] = spla.splu(Ap, **opts)

    work["superlu_nd"] = (superlu_factor, lambda b: lu[0].solve(b[perm])[inv],
                          time.perf_counter() - t, (lu[0].L.nnz + lu[0].U.nnz) / (2 * n))
    best = {name: np.inf for name in work}
    best_solve = dict(best)
    for _ in range(repeats):
        for name, (factor, solve, _, _) in work.items():
            t = time.perf_counter()
            factor()
            best[name] = min(best[name], time.perf_counter() - t)
            t = time.perf_counter()
            solve(b)
            best_solve[name] = min(best_solve[name], time.perf_counter() - t)
    rows = []
    for name, (factor, solve, analyse_s, fill) in work.items():
        x = solve(b)
        rows.append(dict(kind=kind, n=n, dim=net.dim, candidate=name, build_s=build_s,
                         analyse_s=analyse_s, factor_s=best[name], solve_s=best_solve[name],
                         vs_uplooking=best["ldl_uplooking"] / best[name],
                         fill_per_cell=fill,
                         residual=float(np.abs(A @ x - b).max() / np.abs(b).max())))
    return rows


def loop_split_case(kind, n, kernels=("supernodal", "uplooking")):
    """One tau in the compiled loop with each factorisation kernel, split measured inside.

    The split comes from :attr:`cellnet.numerics._ldl.StageMatrix.ticks` (processor cycles per phase
    of the loop), not from kernels timed again at the end state: shares of the loop's
    time spent in the numeric factorisation, the rest of the setup, the solves, the stage
    right-hand sides, the other stage work and the rest of the loop (error control, the
    accepted state's right-hand side, output). Returns one row per kernel.
    """
    from cellnet.numerics import _ldl
    from cellnet.numerics import integrate

    net = build_network(kind, n)
    small = make_tissue(build_network(kind, 200))
    rows = []
    for kernel in kernels:
        saved = _ldl.SUPERNODAL_MIN_FILL
        _ldl.SUPERNODAL_MIN_FILL = 0.0 if kernel == "supernodal" else np.inf
        try:  # the direct path even where the rule picks AMG
            small.simulate((0.0, 1e-3), strain0=0.02, t_eval=[1e-3], check_conservation=False,
                           solver="ldl")
            integrate._ANALYSED.clear()
            tissue = make_tissue(net)
            t = time.perf_counter()
            res = tissue.simulate((0.0, 1.0), strain0=0.02, rtol=1e-6, t_eval=[0.0, 1.0],
                                  solver="ldl")
            wall = time.perf_counter() - t
            M = next(iter(integrate._ANALYSED.values()))
        finally:
            _ldl.SUPERNODAL_MIN_FILL = saved
            integrate._ANALYSED.clear()
        tk = M.ticks
        loop = tk[_ldl.TICK_LOOP]
        tried = res.stats["steps"] + res.stats["rejected_steps"]
        row = dict(kind=kind, n=net.n_cells, dim=net.dim, candidate=f"loop_{kernel}",
                   wall_s=wall, steps=res.stats["steps"], rejected=res.stats["rejected_steps"],
                   fill_per_cell=M.fill, volume_end_mean=float(np.mean(res.volume[-1])))
        if loop > 0:  # a processor without a cycle counter reads 0
            per_s = loop / wall  # cycles per second, the loop being nearly all of the run
            row["factor_s"] = tk[_ldl.TICK_FACTOR] / per_s / max(tried, 1)
            names = {"factor": _ldl.TICK_FACTOR, "setup": _ldl.TICK_SETUP,
                     "solves": _ldl.TICK_SOLVE, "rhs": _ldl.TICK_RHS,
                     "stage_other": _ldl.TICK_STAGE}
            for name, slot in names.items():
                row[f"split_{name}"] = tk[slot] / loop
            row["split_loop_rest"] = 1.0 - sum(tk[slot] for slot in names.values()) / loop
        rows.append(row)
    return rows


LOOP_SPLIT_CASES = [("voronoi_periodic", 100_000), ("voronoi3d", 10_000)]
FACTOR_CASES = [("square_periodic", 10_000), ("voronoi_periodic", 10_000),
                ("square_periodic", 100_000), ("voronoi_periodic", 100_000),
                ("cubic", 10_000), ("voronoi3d", 10_000)]


def solver_case(kind, n, candidates, budget_s):
    """Per-step cost of each candidate on one network (this process)."""
    import scipy.sparse.linalg as spla
    from cellnet.numerics import _ldl

    t = time.perf_counter()
    net = build_network(kind, n)
    build_s = time.perf_counter() - t
    n = net.n_cells
    A, s, cond = stage_matrix_csc(net)
    e = net.edges
    rng = np.random.default_rng(1)
    B = rng.uniform(size=(6, n))
    rows = []
    ref = None
    for name in candidates:
        row = dict(kind=kind, n=n, dim=net.dim, nnz_per_row=A.nnz / n, candidate=name,
                   build_s=build_s)
        try:
            if name in LDL_KERNELS:
                kernel = LDL_KERNELS[name]
                _ldl.StageMatrix(np.array([[0, 1], [1, 2]]), np.ones(2), 3,
                                 kernel=kernel).factor(np.ones(3))
                t = time.perf_counter()
                M = _ldl.StageMatrix(e, cond, n, kernel=kernel)
                row["analyse_s"] = time.perf_counter() - t
                row["kernel"] = M.kernel
                row["factor_s"] = _best(lambda: M.factor(s))
                row["solves_s"] = _best(lambda: [M.solve(b) for b in B])
                X = np.array([M.solve(b) for b in B])
                row["fill_per_cell"] = M.fill
            elif name.startswith("superlu"):
                if name == "superlu_nd":
                    t = time.perf_counter()
                    perm = _ldl.fill_reducing_order(A)
                    Ap = A[perm][:, perm].tocsc()
                    row["analyse_s"] = time.perf_counter() - t
                    opts = dict(permc_spec="NATURAL", diag_pivot_thresh=0.0,
                                options=dict(SymmetricMode=True))
                    mat = Ap
                else:
                    row["analyse_s"] = 0.0
                    opts = dict(permc_spec="MMD_AT_PLUS_A" if name == "superlu_mmd"
                                else "COLAMD")
                    mat = A
                    perm = None
                t = time.perf_counter()
                lu = spla.splu(mat, **opts)
                once = time.perf_counter() - t
                row["factor_s"] = once if once > 0.2 * budget_s else min(
                    once, _best(lambda: spla.splu(mat, **opts), 2))
                if perm is None:
                    row["solves_s"] = _best(lambda: [lu.solve(b) for b in B])
                    X = np.array([lu.solve(b) for b in B])
                else:
                    inv = np.empty(n, dtype=np.int64)
                    inv[perm] = np.arange(n)
                    row["solves_s"] = _best(lambda: [lu.solve(b[perm])[inv] for b in B])
                    X = np.array([lu.solve(b[perm])[inv] for b in B])
                row["fill_per_cell"] = (lu.L.nnz + lu.U.nnz - n) / n
            elif name == "qdldl":
                import qdldl

                t = time.perf_counter()
                q = qdldl.Solver(A)
                row["analyse_s"] = time.perf_counter() - t
                row["factor_s"] = _best(lambda: q.update(A))
                row["solves_s"] = _best(lambda: [q.solve(b) for b in B])
                X = np.array([q.solve(b) for b in B])
            elif name == "amg":
                import pyamg

                csr = A.tocsr()
                t = time.perf_counter()
                ml = pyamg.smoothed_aggregation_solver(csr, symmetry="symmetric")
                pre = ml.aspreconditioner(cycle="V")
                row["analyse_s"] = time.perf_counter() - t
                row["factor_s"] = 0.0  # hierarchy reused: the integrator rebuilds it rarely

                def solves():
                    out = []
                    for b in B:
                        x, info = spla.cg(csr, b, rtol=1e-12, atol=0.0, M=pre, maxiter=500)
                        out.append(x)
                    return np.array(out)

                row["solves_s"] = _best(solves, 2)
                X = solves()
            else:
                raise ValueError(name)
            row["step_s"] = row["factor_s"] + row["solves_s"]
            row["step_us_per_cell"] = 1e6 * row["step_s"] / n
            resid = np.abs(A @ X.T - B.T).max() / np.abs(B).max()
            row["residual"] = float(resid)
            if ref is None:
                ref = row["step_s"]
        except Exception as exc:  # recorded, not hidden: a failing candidate is a result
            row["error"] = f"{type(exc).__name__}: {exc}"
        rows.append(row)
    return rows


SOLVER_CASES = [  # (kind, n, candidates)
    *[(k, n, ["superlu_mmd", "superlu_colamd", "superlu_nd", "qdldl", "ldl_uplooking",
               "chol_supernodal", "amg"])
      for k in ("square", "square_periodic", "voronoi", "voronoi_periodic", "cubic",
                "cubic_periodic", "voronoi3d") for n in (1_000, 10_000)],
    *[(k, 100_000, ["superlu_colamd", "superlu_nd", "qdldl", "ldl_uplooking",
                     "chol_supernodal", "amg"])
      for k in ("square_periodic", "voronoi_periodic")],
    *[(k, 100_000, ["chol_supernodal", "amg"]) for k in ("cubic", "voronoi3d")],
    ("voronoi_periodic", 1_000_000, ["chol_supernodal", "amg"]),
    ("cubic", 3_000, ["superlu_mmd", "ldl_uplooking", "chol_supernodal", "amg"]),
    ("voronoi3d", 3_000, ["superlu_mmd", "ldl_uplooking", "chol_supernodal", "amg"]),
]
QUICK_SOLVER_CASES = [("voronoi_periodic", 2_000, ["superlu_mmd", "qdldl", "ldl_nd", "amg"]),
                      ("cubic", 2_000, ["superlu_mmd", "ldl_uplooking", "chol_supernodal",
                                        "amg"])]


# ----------------------------------------------------------------------------------------------
# 2. runs
# ----------------------------------------------------------------------------------------------

def make_tissue(net):
    import cellnet

    x = net.position[:, 0]
    mid = 0.5 * (x.min() + x.max())
    return cellnet.Tissue(net, E=np.where(x < mid, 1.0, 0.7), kappa=KAPPA, k=1.0,
                          psi_star=0.05, eps_star=0.01, tau=1.0)


def run_case(kind, n, solver, rtol=1e-6, t_end=1.0):
    """One tau on one network in this process; returns a row (wall time, steps, RSS, split).

    ``solver``: ``ldl``, ``amg`` (compiled loop), ``amg_python`` / ``superlu`` (the former
    Python loop) or ``bdf`` (scipy BDF with the analytic sparse Jacobian). The per-step split
    (``split_*``: fractions of the wall time) is timed on the kernels at the run's end state
    and multiplied by the run's counts: ``setup`` (Jacobian pieces, stage coefficients, and the
    numeric factorisation or the V-cycle's operators), ``solves`` (LDL^T: six triangular
    solves per tried step; AMG: the run's CG iterations times the cost of one), ``rhs``,
    ``analysis`` (ordering or hierarchy builds, once or on drift) and the unaccounted rest.
    """
    import cellnet  # noqa: F401
    from cellnet.numerics import _kernels as K
    from cellnet.numerics import _ldl
    from cellnet.numerics import integrate

    net = build_network(kind, n)
    n = net.n_cells
    tissue = make_tissue(net)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    if solver == "bdf":
        v, wall, nfev, nlu, ok = scipy_run(tissue, "BDF", rtol, t_end, 0.02)
        rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return dict(kind=kind, n=n, dim=net.dim, solver="bdf", rtol=rtol, wall_s=wall,
                    rhs_evaluations=nfev, lu_factorisations=nlu,
                    us_per_cell_lu=1e6 * wall / (n * max(nlu, 1)),
                    peak_rss_mib=rss1 / 1024.0, peak_rss_kib_per_cell=rss1 / n,
                    linear_solver="scipy BDF (analytic sparse J): splu of I - h gamma J",
                    success=ok)
    small = make_tissue(build_network("cubic" if net.dim == 3 else kind, 216))
    small.simulate((0.0, 1e-3), strain0=0.02, t_eval=[1e-3], check_conservation=False,
                   solver=solver)
    integrate._ANALYSED.clear()
    integrate._HIERARCHY.clear()
    for key in integrate._AMG_STATS:
        integrate._AMG_STATS[key] = 0
    t = time.perf_counter()
    res = tissue.simulate((0.0, t_end), strain0=0.02, rtol=rtol, t_eval=[0.0, t_end],
                          solver=solver)
    wall = time.perf_counter() - t
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    st = res.stats
    tried = st["steps"] + st["rejected_steps"]
    row = dict(kind=kind, n=n, dim=net.dim, solver=solver, rtol=rtol, wall_s=wall,
               steps=st["steps"], rejected=st["rejected_steps"],
               us_per_cell_step=1e6 * wall / (n * max(tried, 1)),
               peak_rss_mib=rss1 / 1024.0, rss_growth_mib=(rss1 - rss0) / 1024.0,
               peak_rss_kib_per_cell=rss1 / n, water_balance=st["water_balance_error"],
               linear_solver=st["linear_solver"])
    if solver not in ("ldl", "amg"):
        return row
    # the per-step split, from the kernels at the end state of this run
    V = res.volume[-1].copy()
    G = res.grown_volume[-1].copy()
    P = tissue._parameter_array(tissue.pi * V)
    cond = tissue.conductance
    edges = np.ascontiguousarray(net.edges)
    jac = np.empty((6, n))
    coef = np.empty((4, n))
    sigma = 1.0 / (STEP_H * K.RODAS_GAMMA)

    def coefficients():
        K.jacobian_diagonals(V, G, P, False, False, jac)
        K.stage_coefficients(jac, sigma, coef)

    coefficients()
    b = np.random.default_rng(0).uniform(size=n)
    if solver == "ldl":
        t = time.perf_counter()
        M = _ldl.StageMatrix(net.edges, cond, n)
        analysis = time.perf_counter() - t
        setup = _best(lambda: (coefficients(), M.factor(coef[K.NCF_S])))
        solves = tried * 6 * _best(lambda: M.solve(b))
        row["fill_per_cell"] = M.fill
    else:
        t = time.perf_counter()
        H = integrate.amg_hierarchy(edges, cond, n, coef[K.NCF_S])
        build = time.perf_counter() - t
        analysis = build * integrate._AMG_STATS["setups"]
        setup = _best(lambda: (coefficients(), H.update(coef[K.NCF_S])))
        per_iteration = _best(lambda: H.solve(b, 0.0, maxiter=10)) / 10
        am = integrate._AMG_STATS
        solves = am["iterations"] * per_iteration
        row.update(amg_setups=am["setups"], cg_iterations_per_solve=am["iterations"] / max(
            am["solves"], 1), cg_max_iterations=am["max_iterations"],
            amg_build_s=build, amg_levels=H.levels, amg_complexity=H.complexity)
    fV, fG, psi = np.empty(n), np.empty(n), np.empty(n)
    rhs = st["rhs_evaluations"] * _best(
        lambda: K.network_rhs(V, G, edges, cond, P, False, False, fV, fG, psi))
    setup *= tried
    row.update(split_setup=setup / wall, split_solves=solves / wall, split_rhs=rhs / wall,
               split_analysis=analysis / wall,
               split_rest=max(0.0, 1.0 - (setup + solves + rhs + analysis) / wall),
               setup_ms_per_step=1e3 * setup / tried, solves_ms_per_step=1e3 * solves / tried)
    return row


def chain_cost(n=100_000):
    """Cost per cell per tried step of a chain, same model, stiffness step and tolerance."""
    import cellnet

    tissue = make_tissue(cellnet.chain(n))
    tissue.simulate((0.0, 1e-3), strain0=0.02, t_eval=[1e-3])
    t = time.perf_counter()
    res = tissue.simulate((0.0, 1.0), strain0=0.02, rtol=1e-6, t_eval=[0.0, 1.0])
    wall = time.perf_counter() - t
    tried = res.stats["steps"] + res.stats["rejected_steps"]
    return dict(kind="chain", n=n, dim=1, solver="thomas", rtol=1e-6, wall_s=wall,
                steps=res.stats["steps"], rejected=res.stats["rejected_steps"],
                us_per_cell_step=1e6 * wall / (n * tried),
                peak_rss_kib_per_cell=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / n)


#: (kind, n, solver); each in its own subprocess. The chain rows come first (its cost per
#: cell per step is the yardstick, at the same n).
RUN_CASES = [("chain", 10_000, "thomas"), ("chain", 100_000, "thomas"),
             ("voronoi_periodic", 1_000, "superlu"), ("voronoi_periodic", 1_000, "ldl"),
             ("voronoi_periodic", 10_000, "ldl"), ("voronoi_periodic", 10_000, "superlu"),
             ("voronoi_periodic", 100_000, "ldl"), ("voronoi_periodic", 100_000, "amg"),
             ("cubic", 1_000, "bdf"), ("voronoi3d", 1_000, "bdf"),
             ("voronoi3d", 1_000, "ldl"), ("voronoi3d", 1_000, "amg"),
             ("cubic", 10_000, "ldl"), ("cubic", 10_000, "amg"),
             ("cubic", 10_000, "amg_python"), ("cubic_periodic", 10_000, "amg"),
             ("voronoi3d", 10_000, "ldl"), ("voronoi3d", 10_000, "amg"),
             ("voronoi3d", 10_000, "amg_python"), ("voronoi3d_periodic", 10_000, "amg"),
             ("cubic", 100_000, "amg"), ("voronoi3d", 100_000, "amg"),
             ("voronoi3d", 100_000, "amg_python")]
#: The issue's targets with their peers (``--only targets``, ~5 min idle): one tau at rtol
#: 1e-6 of periodic 2D Voronoi tissues of 10^4 and 10^5 cells and 3D Voronoi tissues of 10^4
#: and 10^5 cells, on the path the rule picks and the other one, the former SuperLU path at
#: 10^4, scipy BDF at 10^3 and the chain of the same sizes for the cost per cell per step.
TARGET_RUN_CASES = [("chain", 10_000, "thomas"), ("chain", 100_000, "thomas"),
                    ("voronoi_periodic", 10_000, "ldl"), ("voronoi_periodic", 10_000, "amg"),
                    ("voronoi_periodic", 10_000, "superlu"),
                    ("voronoi_periodic", 1_000, "bdf"),
                    ("voronoi_periodic", 100_000, "ldl"), ("voronoi_periodic", 100_000, "amg"),
                    ("voronoi3d", 10_000, "ldl"), ("voronoi3d", 10_000, "amg"),
                    ("voronoi3d", 1_000, "bdf"),
                    ("voronoi3d", 100_000, "amg"), ("voronoi3d", 100_000, "ldl")]
#: ~3 min on an idle machine (plus ~30 s to build and cache the 3D Voronoi tissue once).
QUICK_RUN_CASES = [("chain", 10_000, "thomas"),
                   ("voronoi3d", 1_000, "bdf"), ("voronoi3d", 1_000, "amg"),
                   ("cubic", 10_000, "ldl"), ("cubic", 10_000, "amg"),
                   ("voronoi3d", 10_000, "ldl"), ("voronoi3d", 10_000, "amg"),
                   ("voronoi3d", 10_000, "amg_python")]


# ----------------------------------------------------------------------------------------------
# 3. work-precision
# ----------------------------------------------------------------------------------------------

def scipy_run(tissue, method, rtol, t_end, strain0):
    """scipy ``solve_ivp`` (BDF/Radau) with the analytic sparse Jacobian of the model."""
    import scipy.sparse as sp
    from scipy.integrate import solve_ivp
    from cellnet.numerics import _kernels as K

    net = tissue.network
    n = net.n_cells
    G0 = np.array(net.volume, dtype=float)
    V0 = G0 * (1.0 + strain0)
    P = tissue._parameter_array(tissue.pi * V0)
    edges = np.ascontiguousarray(net.edges)
    cond = tissue.conductance
    e = net.edges
    lap = sp.coo_matrix((np.r_[cond, cond], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                        shape=(n, n)).tocsr()
    lap = (lap - sp.diags(np.asarray(lap.sum(axis=1)).ravel())).tocsr()
    fV, fG, psi = np.empty(n), np.empty(n), np.empty(n)
    jac = np.empty((6, n))

    def f(t, y):
        K.network_rhs(y[:n], y[n:], edges, cond, P, False, False, fV, fG, psi)
        return np.concatenate([fV, fG])

    def J(t, y):
        K.jacobian_diagonals(y[:n], y[n:], P, False, False, jac)
        jvv = lap @ sp.diags(jac[K.NJ_WV]) + sp.diags(jac[K.NJ_DV])
        jvg = lap @ sp.diags(jac[K.NJ_WG]) + sp.diags(jac[K.NJ_DG])
        return sp.bmat([[jvv, jvg], [sp.diags(jac[K.NJ_GV]), sp.diags(jac[K.NJ_GG])]], format="csc")

    atol = 1e-3 * rtol * float(np.mean(G0))
    t = time.perf_counter()
    sol = solve_ivp(f, (0.0, t_end), np.concatenate([V0, G0]), method=method, rtol=rtol,
                    atol=atol, jac=J, t_eval=[t_end])
    wall = time.perf_counter() - t
    return sol.y[:n, -1], wall, int(sol.nfev), int(sol.nlu), sol.success


def workprecision(kind="voronoi_periodic", n=2_000, quick=False):
    """Error against wall time at several rtol, all methods on one tissue, one reference.

    The reference is the compiled LDL^T loop at rtol 1e-11 (2D) / 1e-10 (3D); the error is the
    max over cells of the relative difference of the final volumes. In 3D the compiled AMG
    path (stage solves stopped at ``AMG_SOLVE_FRACTION`` of the error unit) runs beside the
    direct one: its error at each rtol must be the direct solver's.
    """
    from cellnet.numerics import integrate

    net = build_network(kind, n)
    tissue = make_tissue(net)
    t_end, strain0 = 1.0, 0.02
    run = dict(strain0=strain0, t_eval=[t_end], check_conservation=False)
    tissue.simulate((0.0, 1e-3), **{**run, "t_eval": [1e-3]}, solver="ldl")
    ref_rtol = 1e-10 if net.dim == 3 else 1e-11
    ref = tissue.simulate((0.0, t_end), rtol=ref_rtol, **run, solver="ldl").volume[-1]
    rows = []
    ref_radau = None
    if not quick and net.dim == 2:
        v, wall, *_ = scipy_run(tissue, "Radau", 1e-10, t_end, strain0)
        ref_radau = float(np.max(np.abs(v - ref) / np.abs(ref)))
    if net.dim == 3:
        solvers = ("ldl", "amg", "amg_python")
        rtols = [1e-4, 1e-6, 1e-8] if quick else [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
        scipy_methods = ("BDF",)
    else:
        solvers = ("ldl", "superlu")
        rtols = [1e-3, 1e-5] if quick else [1e-3, 1e-4, 1e-5, 1e-6, 1e-7]
        scipy_methods = ("Radau",) if quick else ("BDF", "Radau")
    for rtol in rtols:
        for solver in solvers:
            integrate._HIERARCHY.clear()
            t = time.perf_counter()
            res = tissue.simulate((0.0, t_end), rtol=rtol, **run, solver=solver)
            wall = time.perf_counter() - t
            err = float(np.max(np.abs(res.volume[-1] - ref) / np.abs(ref)))
            rows.append(dict(kind=kind, n=net.n_cells, method=f"Rodas4 + {solver}", rtol=rtol,
                             wall_s=wall, error=err, steps=res.stats["steps"],
                             reference_rtol=ref_rtol, reference_vs_radau=ref_radau))
        for method in scipy_methods:
            if net.dim == 3 and rtol < 1e-6:
                continue  # BDF at tight rtol on 3D: minutes, and not a contender
            v, wall, nfev, nlu, ok = scipy_run(tissue, method, rtol, t_end, strain0)
            err = float(np.max(np.abs(v - ref) / np.abs(ref)))
            rows.append(dict(kind=kind, n=net.n_cells,
                             method=f"scipy {method} (analytic sparse J)", rtol=rtol,
                             wall_s=wall, error=err, steps=nfev, reference_rtol=ref_rtol,
                             reference_vs_radau=ref_radau))
    return rows


#: (kind, n) of the work-precision studies; quick: only the 3D one at 2 000 cells.
WORKPRECISION_CASES = [("voronoi_periodic", 2_000), ("voronoi3d", 2_000),
                       ("voronoi3d", 10_000)]
QUICK_WORKPRECISION_CASES = [("voronoi3d", 2_000)]


# ----------------------------------------------------------------------------------------------
# driver
# ----------------------------------------------------------------------------------------------

#: The stage-solver rule's table (``--only rule``): (model, kind, size), each case run one
#: tau at rtol 1e-6 with the solver forced each way and by the rule, in one process.
RULE_CASES = [("network", "voronoi_periodic", 10_000), ("network", "square_periodic", 10_000),
              ("network", "cubic", 2_744), ("network", "cubic", 4_913),
              ("network", "cubic", 10_648), ("network", "voronoi3d", 3_000),
              ("network", "voronoi3d", 5_000), ("network", "voronoi3d", 10_000),
              ("field", "field3d", 25), ("field", "field2d", 317),
              ("network", "square_periodic", 100_000),
              ("network", "voronoi_periodic", 100_000),
              ("vertex", "honeycomb", 32)]
QUICK_RULE_CASES = [("network", "voronoi_periodic", 2_000), ("network", "cubic", 4_913),
                    ("field", "field3d", 17), ("vertex", "honeycomb", 12)]


def rule_case(model, kind, size, rtol=1e-6, repeats=3):
    """One row of the rule's table: one tau with each candidate forced (``solver=``) and with
    ``"auto"``, in this process, each paying its own analysis (caches cleared), after a
    warm-up that compiles every path, ``repeats`` times interleaved (once when a forced run
    takes over 10 s); the best times, the rule's choice and its cost over the faster forced
    path's."""
    from cellnet.numerics import integrate

    if model == "vertex":
        import cellnet
        from cellnet.vertex import VertexTissue

        geo = cellnet.hex_lattice(size, size, spacing=np.sqrt(3.0)).geometry
        obj = VertexTissue(geo, Y=1.0, tau=1.0, e_star=0.01, kappa=1.0, k=1.0, psi_star=0.05,
                           outer_wall_factor=0.5)
        small = VertexTissue(cellnet.hex_lattice(3, 3, spacing=np.sqrt(3.0)).geometry, k=1.0)
        candidates = ("superlu", "superlu_full")
        args = dict(strain0=0.05, t_eval=[1.0])
        n = obj.complex.n_cells
    elif model == "field":
        import bench_field as F

        obj = F.build_3d(size) if kind == "field3d" else F.build(size * size)
        small = F.build_3d(5) if kind == "field3d" else F.build(100)
        candidates = ("ldl", "amg")
        args = dict(strain0=F.PROBLEM["strain0"], t_eval=[1.0])
        n = obj.n_nodes
    else:
        net = build_network(kind, size)
        obj, small = make_tissue(net), make_tissue(build_network("cubic", 216))
        candidates = ("ldl", "amg")
        args = dict(strain0=0.02, t_eval=[1.0], check_conservation=False)
        n = net.n_cells
    for solver in candidates:  # compile every path first
        small.simulate((0.0, 1e-2), **{**args, "t_eval": [1e-2]}, solver=solver)
    row = dict(model=model, kind=kind, n=n, rtol=rtol)
    results = {}
    times = {}
    for rep in range(repeats):  # interleaved, the best of each: the machine is shared
        for solver in candidates + ("auto",):
            for cache in (integrate._ANALYSED, integrate._HIERARCHY, integrate._COSTS,
                          integrate._CHOICES):
                cache.clear()
            t = time.perf_counter()
            res = obj.simulate((0.0, 1.0), rtol=rtol, solver=solver, **args)
            times.setdefault(solver, []).append(time.perf_counter() - t)
            row[f"{solver}_steps"] = res.stats["steps"]
            results[solver] = res
        if rep == 0 and min(times[candidates[0]] + times[candidates[1]]) > 10.0:
            break  # long runs: their noise is a smaller share
    for solver, ts in times.items():
        row[f"{solver}_s"] = min(ts)
    row["repeats"] = len(times["auto"])
    name = results["auto"].stats["linear_solver"]
    for solver in candidates:
        if results[solver].stats["linear_solver"].split(";")[0] == name.split(";")[0]:
            row["choice"] = solver
    row["rule"] = name.split("; rule: ", 1)[1] if "; rule: " in name else ""
    fastest = min(row[f"{s}_s"] for s in candidates)
    row["faster_path"] = min(candidates, key=lambda s: row[f"{s}_s"])
    row["choice_over_faster"] = row[f"{row.get('choice', candidates[0])}_s"] / fastest
    row["auto_over_faster"] = row["auto_s"] / fastest
    a, b = (results[s].volume[-1] for s in candidates)
    row["max_rel_difference"] = float(np.max(np.abs(a - b) / np.abs(b)))
    return row


#: The PARDISO peer table (``--only pardiso``): (kind, size) of every network and field
#: stage-matrix family (the vertex model's is in ``bench_vertex.py --only structure``).
PARDISO_CASES = [("voronoi_periodic", 10_000), ("voronoi_periodic", 100_000),
                 ("square_periodic", 100_000), ("cubic", 10_648), ("voronoi3d", 10_000),
                 ("field2d", 317), ("field3d", 25)]


def pardiso_case(kind, size, repeats=3):
    """The project's numeric factorisation (:class:`cellnet.numerics._ldl.StageMatrix`, the
    kernel its rule picks) beside MKL PARDISO's (pypardiso, the ``bench`` extra; mtype -2,
    symmetric indefinite LDL^T: through pypardiso mtype 2 returned wrong solutions, residual
    0.44 on a tridiagonal matrix, and crashed at exit; analysis once, single thread) of the
    same stage matrix
    ``diag(s) - L`` (stiff step), repeats interleaved in this process, the best of each; one
    solve each, the factors' nonzeros and the agreement of the two solutions."""
    import scipy.sparse as sp

    from bench_vertex import Pardiso
    from cellnet.numerics import _kernels as K
    from cellnet.numerics import _ldl

    if kind.startswith("field"):
        import bench_field as F

        field = F.build_3d(size) if kind == "field3d" else F.build(size * size)
        fr = field.free
        V0, G0 = field.initial_state(F.PROBLEM["strain0"])
        V, G = V0[fr].copy(), G0[fr].copy()
        P = field._parameter_array()
        edges, cond, n = field.edges, field.conductance, fr.size
        jac, coef = np.empty((K.N_NJ, n)), np.empty((K.N_NCF, n))
        K.jacobian_diagonals(V, G, P, False, False, jac)
        K.stage_coefficients(jac, 1.0 / (STEP_H * K.RODAS_GAMMA), coef)
        s = coef[K.NCF_S].copy()
    else:
        net = build_network(kind, size)
        cond, s = stage_matrix_parts(net)
        edges, n = net.edges, net.n_cells
    t = time.perf_counter()
    M = _ldl.StageMatrix(edges, cond, n)
    analysis = time.perf_counter() - t
    e = np.asarray(edges)
    off = sp.coo_matrix((np.r_[cond, cond], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                        shape=(n, n)).tocsr()
    A = (sp.diags(s + np.asarray(off.sum(axis=1)).ravel()) - off).tocsr()
    t = time.perf_counter()
    pardiso = Pardiso(A, -2)
    pardiso_analysis = time.perf_counter() - t
    b = np.random.default_rng(0).uniform(size=n)
    times = dict(project=[], pardiso=[], project_solve=[], pardiso_solve=[])
    for _ in range(repeats):
        t = time.perf_counter()
        M.factor(s)
        times["project"].append(time.perf_counter() - t)
        t = time.perf_counter()
        pardiso.factor()
        times["pardiso"].append(time.perf_counter() - t)
        t = time.perf_counter()
        x = M.solve(b)
        times["project_solve"].append(time.perf_counter() - t)
        t = time.perf_counter()
        xp = pardiso.solve(b)
        times["pardiso_solve"].append(time.perf_counter() - t)
    row = dict(kind=kind, n=n, kernel=M.kernel, fill_project=M.fill,
               fill_pardiso=int(pardiso.solver.iparm[17]) / n, analysis_s=analysis,
               pardiso_analysis_s=pardiso_analysis,
               agree=float(np.max(np.abs(x - xp)) / np.max(np.abs(xp))),
               residual=float(np.max(np.abs(A @ x - b)) / np.max(np.abs(b))))
    for key, ts in times.items():
        row[f"{key}_ms"] = 1e3 * min(ts)
    row["factor_over_pardiso"] = row["project_ms"] / row["pardiso_ms"]
    row["solve_over_pardiso"] = row["project_solve_ms"] / row["pardiso_solve_ms"]
    pardiso.free()
    return row


def _subprocess(call, timeout):
    code = ("import json, sys; sys.path.insert(0, %r); import bench_network as B; "
            "print('ROW' + json.dumps(%s))" % (HERE, call))
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout} s"}
    for line in out.stdout.splitlines():
        if line.startswith("ROW"):
            return json.loads(line[3:])
    return {"error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "no row"}


def write_csv(path, rows):
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--only", type=lambda v: set(v.split(",")),
                    help="comma-separated studies among solvers, factor, runs, workprecision, "
                         "targets, rule, pardiso")
    ap.add_argument("--timeout", type=float, default=240.0, help="per subprocess, seconds")
    args = ap.parse_args()
    os.makedirs(RESULTS, exist_ok=True)
    suffix = "_quick" if args.quick else ""
    meta = dict(machine=platform.platform(), python=sys.version.split()[0],
                load_before=os.getloadavg(), cpu_count=os.cpu_count())
    if args.only is None or "solvers" in args.only:
        rows = []
        for kind, n, cands in (QUICK_SOLVER_CASES if args.quick else SOLVER_CASES):
            got = []
            for cand in cands:  # one subprocess each: a slow candidate times out alone
                res = _subprocess(f"B.solver_case({kind!r}, {n}, {[cand]!r}, "
                                  f"{args.timeout})", args.timeout)
                got += res if isinstance(res, list) else [dict(kind=kind, n=n,
                                                               candidate=cand, **res)]
            for r in got:
                print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()
                       if k in ("kind", "n", "candidate", "analyse_s", "factor_s",
                                "solves_s", "fill_per_cell", "residual", "error")},
                      flush=True)
            rows += got
        write_csv(os.path.join(RESULTS, f"network_solvers{suffix}.csv"), rows)
    if args.only is None or "factor" in args.only:
        rows = []
        for kind, n in (FACTOR_CASES[:2] if args.quick else FACTOR_CASES):
            res = _subprocess(f"B.factor_case({kind!r}, {n})", args.timeout)
            got = res if isinstance(res, list) else [dict(kind=kind, n=n, **res)]
            for r in got:
                print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()
                       if k in ("kind", "n", "candidate", "analyse_s", "factor_s", "solve_s",
                                "vs_uplooking", "fill_per_cell", "residual", "error")},
                      flush=True)
            rows += got
        for kind, n in ([("voronoi_periodic", 2_000)] if args.quick else LOOP_SPLIT_CASES):
            res = _subprocess(f"B.loop_split_case({kind!r}, {n})", args.timeout)
            got = res if isinstance(res, list) else [dict(kind=kind, n=n, **res)]
            for r in got:
                print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()},
                      flush=True)
            rows += got
        write_csv(os.path.join(RESULTS, f"network_factor{suffix}.csv"), rows)
    for study, cases in (("runs", QUICK_RUN_CASES if args.quick else RUN_CASES),
                         ("targets", TARGET_RUN_CASES)):
        if study == "targets" and (args.only is None or "targets" not in args.only):
            continue  # the targets are a subset of the full runs study: run on request
        if study == "runs" and args.only is not None and "runs" not in args.only:
            continue
        rows = []
        for kind, n, solver in cases:
            call = (f"B.chain_cost({n})" if kind == "chain"
                    else f"B.run_case({kind!r}, {n}, {solver!r})")
            r = _subprocess(call, args.timeout)
            r.setdefault("kind", kind)
            r.setdefault("solver", solver)
            r.setdefault("n", n)
            rows.append(r)
            print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()
                   if k != "linear_solver"}, flush=True)
        chains = {r["n"]: r["us_per_cell_step"] for r in rows
                  if r.get("kind") == "chain" and "us_per_cell_step" in r}
        for r in rows:  # against the chain of the nearest size
            if chains and "us_per_cell_step" in r:
                near = min(chains, key=lambda m: abs(np.log(m / r["n"])))
                r["chain_n"] = near
                r["vs_chain"] = r["us_per_cell_step"] / chains[near]
        name = "network_runs_targets.csv" if study == "targets" else f"network_runs{suffix}.csv"
        write_csv(os.path.join(RESULTS, name), rows)
    if args.only is not None and "pardiso" in args.only:
        rows = []
        for kind, size in (PARDISO_CASES[:1] if args.quick else PARDISO_CASES):
            r = _subprocess(f"B.pardiso_case({kind!r}, {size})", args.timeout)
            r.setdefault("kind", kind)
            rows.append(r)
            print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()},
                  flush=True)
            write_csv(os.path.join(RESULTS, f"network_pardiso{suffix}.csv"), rows)
    if args.only is not None and "rule" in args.only:
        rows = []
        for model, kind, size in (QUICK_RULE_CASES if args.quick else RULE_CASES):
            r = _subprocess(f"B.rule_case({model!r}, {kind!r}, {size})", 4 * args.timeout)
            r.setdefault("model", model)
            r.setdefault("kind", kind)
            r.setdefault("size", size)
            rows.append(r)
            print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()},
                  flush=True)
            write_csv(os.path.join(RESULTS, f"stage_solver_rule{suffix}.csv"), rows)
    if args.only is None or "workprecision" in args.only:
        rows = []
        for kind, n in (QUICK_WORKPRECISION_CASES if args.quick else WORKPRECISION_CASES):
            got = _subprocess(f"B.workprecision({kind!r}, {n}, {args.quick})",
                              10 * args.timeout)
            rows += got if isinstance(got, list) else [dict(kind=kind, n=n, **got)]
        for r in rows:
            print(r, flush=True)
        write_csv(os.path.join(RESULTS, f"network_workprecision{suffix}.csv"), rows)
    meta["load_after"] = os.getloadavg()
    name = "network" if args.only is None else "network_" + "_".join(sorted(args.only))
    with open(os.path.join(RESULTS, f"{name}{suffix}.json"), "w") as fh:
        json.dump(meta, fh, indent=1)


if __name__ == "__main__":
    main()
