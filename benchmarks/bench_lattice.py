"""Lattices: sparse direct (SuperLU) against AMG-preconditioned CG (pyamg), scaling and crossover.

Two studies, one run (docs/conventions.rst: one warm-up, best of several, machine and versions saved):

1. *Stage solver scaling* (issue #7): the Rodas4 stage matrix ``diag(s) - L`` of a square
   (2D, ``n = 10^2 ... 4 x 10^6``) or cubic (3D, ``n = 10^3 ... 10^6``) lattice of ``n`` cells,
   hydraulically stiff (``L_h/l = 100``, step ``h = 1e-2 tau``), solved through the
   integrator's own ``cellnet.numerics.integrate._SparseStageSolver`` (SuperLU with the MMD_AT_PLUS_A
   ordering; CG to the integrator's relative residual 1e-12 with a smoothed-aggregation V-cycle).
   Per size, each solver runs in its own subprocess (so its peak RSS is its own), LU and AMG
   side by side, and the script records: LU factorisation and six stage solves, nnz(L + U) and
   the peak RSS growth; AMG hierarchy setup, the matrix assembly and six CG solves (iterations,
   residual). A *step* costs ``factor + 6 solves`` (LU), ``setup + assembly + 6 solves`` (AMG,
   fresh hierarchy) or ``assembly + 6 solves`` (AMG, hierarchy reused: the integrator keeps it
   until the diagonal shift changes by 2x, so most steps are of this kind). Before an LU run
   its fill is extrapolated from the smaller sizes of the same dimension; a size whose
   estimated LU memory exceeds ``--max-lu-gib`` or whose estimated time exceeds what is left of
   ``--budget`` is skipped with the reason recorded.
2. *Work-precision* on a 128 x 128 lattice with a stiffness step and water supplied from the
   rim, grown over one ``tau``: run time against error (reference: sparse LU at rtol 1e-10) for
   both solvers (the AMG path is forced by lowering the threshold).

Writes ``benchmarks/results/lattice_solvers.csv`` (scaling table), ``lattice_workprecision.csv``,
``lattice.json`` (machine, versions, load averages, crossovers, skips) and ``lattice.png``.

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 \\
        nice -n 19 python benchmarks/bench_lattice.py            # full run, ~30 min
    ... python benchmarks/bench_lattice.py --quick               # smoke test, ~2 min
    ... python benchmarks/bench_lattice.py --h-scan              # CG iterations against h
    python benchmarks/bench_lattice.py --replot                  # redraw lattice.png only
"""
from __future__ import annotations

import argparse
import csv
import importlib
import json
import math
import os
import platform
import subprocess
import sys
import time

# One BLAS thread: on a shared 2-core machine threaded OpenBLAS made the sparse solvers
# 5-20x slower and erratic (measured). Set before numpy/scipy load; an explicit setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")
STEP_H = 1e-2            # step size (units of tau) that sets the diagonal shift s
BYTES_PER_NNZ = 12       # SuperLU stores a double and (at most) one int32 index per entry

SIDES_2D = [10, 32, 100, 178, 316, 447, 707, 1000, 1414, 2000]
SIDES_3D = [10, 16, 22, 32, 46, 63, 79, 100]
QUICK_2D = [10, 32, 100, 178, 316]
QUICK_3D = [10, 16, 22, 32]


def best_of(fn, repeats):
    fn()
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def lattice_tissue(side, dim=2):
    import cellnet

    net = (cellnet.square_lattice(side, side) if dim == 2
           else cellnet.cubic_lattice(side, side, side))
    x = net.position[:, 0]
    return cellnet.Tissue(net, E=np.where(x < side / 2, 1.0, 0.7), kappa=100.0**2,
                          kappa_outer=1.0, psi_outer=0.05, eps_star=0.0)


# ---------------------------------------------------------------------------------------------
# child process: one solver at one size


def _max_rss_bytes():
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024   # KiB on Linux


def child(dim, side, solver_name, repeats, mem_limit_gib):
    """Time one solver on one lattice; print one JSON line."""
    import resource

    if mem_limit_gib > 0:     # a hard guard: SuperLU/numpy raise MemoryError instead of OOM
        lim = int(mem_limit_gib * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (lim, lim))
    importlib.import_module("pyamg")    # imported here, not inside the first timed setup
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from cellnet.numerics import _kernels as K
    from cellnet.numerics import integrate

    iterations = []

    class _CountingSpla:      # the integrator's CG call, with its iterations counted
        def __getattr__(self, name):
            return getattr(spla, name)

        def cg(self, A, b, **kw):
            count = [0]

            def cb(_xk):
                count[0] += 1

            out = spla.cg(A, b, callback=cb, **kw)
            iterations.append(count[0])
            return out

    integrate.spla = _CountingSpla()

    t0 = time.perf_counter()
    tissue = lattice_tissue(side, dim)
    net = tissue.network
    n = net.n_cells
    V = net.volume * 1.03
    G = np.array(net.volume, dtype=float)
    P = tissue._parameter_array(None)
    jac, coef = np.empty((6, n)), np.empty((4, n))
    K.jacobian_diagonals(V, G, P, False, False, jac)
    K.stage_coefficients(jac, 1.0 / (STEP_H * K.RODAS_GAMMA), coef)
    s = coef[K.NCF_S]
    rhs = np.random.default_rng(0).normal(size=(6, n))
    solver = integrate._SparseStageSolver(net.edges, tissue.conductance, n,
                                          use_amg=solver_name != "LU")
    A = (-solver.laplacian + sp.diags(s)).tocsr()
    build_seconds = time.perf_counter() - t0
    rss_before = _max_rss_bytes()
    xs = [None] * 6

    def solves():
        for k, b in enumerate(rhs):
            xs[k] = solver.solve(b)

    out = dict(dim=dim, side=side, n=n, solver=solver_name, repeats=repeats,
               build_seconds=build_seconds)
    if solver_name == "LU":
        def factor():
            solver.factor(s)

        def step():
            factor()
            solves()

        if repeats > 1:
            step()                                        # warm-up
        f_best, s_best, st_best, cpu_best = np.inf, np.inf, np.inf, np.inf
        for _ in range(repeats):
            c = time.process_time()
            t = time.perf_counter()
            factor()
            t1 = time.perf_counter()
            solves()
            t2 = time.perf_counter()
            cpu_best = min(cpu_best, time.process_time() - c)
            f_best, s_best, st_best = min(f_best, t1 - t), min(s_best, t2 - t1), min(st_best,
                                                                                    t2 - t)
        lu = solver._solve.__self__
        nnz = int(lu.L.nnz + lu.U.nnz)
        out.update(factor_seconds=f_best, solve6_seconds=s_best, step_seconds=st_best,
                   step_cpu_seconds=cpu_best,
                   lu_nnz=nnz, lu_nnz_bytes=nnz * BYTES_PER_NNZ)
    else:
        def setup():
            solver._amg = None                            # force a fresh hierarchy
            solver.factor(s)

        if repeats > 1:
            setup()
            solves()                                      # warm-up
        su_best, as_best, s_best = np.inf, np.inf, np.inf
        csu_best, cre_best = np.inf, np.inf
        for _ in range(repeats):
            c = time.process_time()
            t = time.perf_counter()
            setup()
            t1 = time.perf_counter()
            c1 = time.process_time()
            solver.factor(s)                              # hierarchy reused: assembly only
            t2 = time.perf_counter()
            del iterations[:]
            solves()
            t3 = time.perf_counter()
            c3 = time.process_time()
            csu_best, cre_best = min(csu_best, c1 - c), min(cre_best, c3 - c1)
            su_best, as_best, s_best = min(su_best, t1 - t), min(as_best, t2 - t1), min(s_best,
                                                                                       t3 - t2)
        out.update(setup_seconds=su_best, assembly_seconds=as_best, solve6_seconds=s_best,
                   step_seconds=su_best + s_best, step_reused_seconds=as_best + s_best,
                   step_cpu_seconds=csu_best + cre_best, step_reused_cpu_seconds=cre_best,
                   cg_iterations=float(np.mean(iterations)))
    res = max(float(np.linalg.norm(A @ x - b) / np.linalg.norm(b)) for x, b in zip(xs, rhs))
    out.update(residual=res, rss_before_bytes=rss_before, rss_peak_bytes=_max_rss_bytes(),
               rss_growth_bytes=_max_rss_bytes() - rss_before)
    print("RESULT " + json.dumps(out), flush=True)


def h_scan(cases, hs=(1e-3, 1e-2, 1e-1, 1.0)):
    """CG iterations and six-solve time of the AMG path against the step size ``h``."""
    import scipy.sparse.linalg as spla

    from cellnet.numerics import _kernels as K
    from cellnet.numerics import integrate

    iterations = []
    cg = spla.cg

    def counting_cg(A, b, **kw):
        count = [0]

        def cb(_xk):
            count[0] += 1

        out = cg(A, b, callback=cb, **kw)
        iterations.append(count[0])
        return out

    rows = []
    integrate.spla.cg = counting_cg
    try:
        for dim, side in cases:
            tissue = lattice_tissue(side, dim)
            net = tissue.network
            n = net.n_cells
            V, G = net.volume * 1.03, np.array(net.volume, dtype=float)
            jac, coef = np.empty((6, n)), np.empty((4, n))
            K.jacobian_diagonals(V, G, tissue._parameter_array(None), False, False, jac)
            rhs = np.random.default_rng(0).normal(size=(6, n))
            solver = integrate._SparseStageSolver(net.edges, tissue.conductance, n,
                                                  use_amg=True)
            for h in hs:
                K.stage_coefficients(jac, 1.0 / (h * K.RODAS_GAMMA), coef)
                solver._amg = None
                solver.factor(coef[K.NCF_S])
                del iterations[:]
                t = time.perf_counter()
                for b in rhs:
                    solver.solve(b)
                rows.append(dict(dim=dim, n=n, h=h, median_shift=float(np.median(coef[K.NCF_S])),
                                 cg_iterations=float(np.mean(iterations)),
                                 solve6_seconds=time.perf_counter() - t))
                print(rows[-1], flush=True)
    finally:
        integrate.spla.cg = cg
    return rows


# ---------------------------------------------------------------------------------------------
# parent: scaling study


def _extrapolate(points, n, default_exponent):
    """log-log extrapolation of ``y(n)`` from the last two ``(n, y)`` points."""
    points = [p for p in points if p[1] and p[1] > 0 and math.isfinite(p[1])]
    if not points:
        return None
    if len(points) == 1:
        (n0, y0), e = points[0], default_exponent
    else:
        (n1, y1), (n0, y0) = points[-2], points[-1]
        e = max(math.log(y0 / y1) / math.log(n0 / n1), default_exponent)
    return y0 * (n / n0) ** e


def run_child(dim, side, solver, repeats, timeout, mem_limit_gib):
    cmd = [sys.executable, os.path.abspath(__file__), "--child", str(dim), str(side), solver,
           str(repeats), str(mem_limit_gib)]
    t = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, f"timed out after {timeout:.0f} s", time.perf_counter() - t
    wall = time.perf_counter() - t
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:]), None, wall
    err = (proc.stderr.strip().splitlines() or ["no output"])[-1]
    return None, f"failed (rc {proc.returncode}): {err[:200]}", wall


def scaling(cases, budget, max_lu_gib, mem_limit_gib):
    """Run LU and AMG side by side at each case, in order; return rows and skips."""
    t_start = time.perf_counter()
    rows, skips = [], []
    history = {}     # (dim, solver) -> [(n, wall, nnz, rss_growth, repeats, step_seconds)]
    for dim, side in cases:
        n = side**dim
        for solver in ("LU", "AMG"):
            left = budget - (time.perf_counter() - t_start)
            hist = history.setdefault((dim, solver), [])
            # LU: factor cost ~ n^1.5 (2D) or n^2 (3D) with nested dissection, fill
            # n log n or n^(4/3); extrapolate from the measured sizes, never below those rates.
            t_exp = (1.4 if dim == 2 else 2.0) if solver == "LU" else 1.0
            est_step = _extrapolate([(h[0], h[5]) for h in hist], n, t_exp)
            # warm-up + best of 3 for steps under 2 s, best of 2 under 20 s, else one timing
            repeats = (3 if est_step is None or est_step < 2.0 else
                       (2 if est_step < 20.0 else 1))
            # child wall time: passes (warm-up included) x step, plus start-up and lattice
            # construction (taken as growing linearly with n from the last measured size)
            passes = repeats + (repeats > 1)
            est_wall = None
            if hist:
                n0, wall0, passes0, step0 = hist[-1][0], hist[-1][1], hist[-1][4], hist[-1][5]
                passes0 += passes0 > 1
                overhead = max(wall0 - passes0 * step0, 0.5) * max(n / n0, 1.0)
                est_wall = overhead + passes * est_step
            reason = None
            est_gib = None
            if solver == "LU":
                est_nnz = _extrapolate([(h[0], h[2]) for h in hist], n,
                                       1.1 if dim == 2 else 1.3)
                if est_nnz is not None:
                    # peak RSS per stored entry at the largest measured size (>= 12 bytes)
                    per = max(BYTES_PER_NNZ, hist[-1][3] / hist[-1][2])
                    est_gib = est_nnz * per / 2**30
                    if est_gib > max_lu_gib:
                        reason = (f"estimated LU memory {est_gib:.1f} GiB (nnz(L+U) ~ "
                                  f"{est_nnz:.2e}) > {max_lu_gib} GiB")
            if reason is None and est_wall is not None and est_wall > left:
                reason = f"estimated {est_wall:.0f} s > {left:.0f} s left of the budget"
            if reason is None and left < 5:
                reason = "budget spent"
            if reason is not None:
                skips.append(dict(dim=dim, n=n, solver=solver, reason=reason))
                print("skip", skips[-1], flush=True)
                continue
            timeout = max(30.0, left)
            res, err, wall = run_child(dim, side, solver, repeats, timeout, mem_limit_gib)
            if res is None:
                skips.append(dict(dim=dim, n=n, solver=solver, reason=err))
                print("skip", skips[-1], flush=True)
                continue
            res["wall_seconds"] = wall
            res["est_lu_gib"] = est_gib
            rows.append(res)
            hist.append((n, wall, res.get("lu_nnz"), res["rss_growth_bytes"], repeats,
                         res["step_seconds"]))
            print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in res.items()},
                  flush=True)
    return rows, skips


def crossover(rows, dim, amg_key, lu_key="step_seconds"):
    """Smallest n where AMG (``amg_key``) beats LU, log-log interpolated between sizes."""
    lu = {r["n"]: r[lu_key] for r in rows if r["dim"] == dim and r["solver"] == "LU"}
    amg = {r["n"]: r[amg_key] for r in rows if r["dim"] == dim and r["solver"] == "AMG"}
    ns = sorted(set(lu) & set(amg))
    ratio = [(n, amg[n] / lu[n]) for n in ns]
    for (n0, r0), (n1, r1) in zip(ratio, ratio[1:]):
        if r0 >= 1.0 > r1:
            f = math.log(r0) / (math.log(r0) - math.log(r1))
            return dict(n=float(math.exp(math.log(n0) + f * (math.log(n1) - math.log(n0)))),
                        between=[n0, n1], ratios=[r0, r1])
    if ratio and ratio[0][1] < 1.0:
        return dict(n=None, note=f"AMG faster already at the smallest size {ratio[0][0]}",
                    ratios=[r for _, r in ratio])
    if ratio:
        return dict(n=None, note=f"LU faster at every size measured with both (up to "
                                 f"{ratio[-1][0]})", ratios=[r for _, r in ratio])
    return dict(n=None, note="no size with both solvers")


# ---------------------------------------------------------------------------------------------
# parent: work-precision


def work_precision(side, rtols, repeats):
    rows = []
    ref_t = lattice_tissue(side)
    ref = ref_t.simulate((0.0, 1.0), strain0=0.03, rtol=1e-10, t_eval=[1.0]).volume[-1]
    for name, solver in (("sparse LU", "ldl"), ("AMG-CG", "amg")):
        tissue = lattice_tissue(side)
        for rtol in rtols:
            runs = [tissue.simulate((0.0, 1.0), strain0=0.03, rtol=rtol, t_eval=[1.0],
                                    solver=solver)
                    for _ in range(repeats + 1)]
            err = float(np.max(np.abs(runs[0].volume[-1] / ref - 1.0)))
            rows.append(dict(solver=name, n=side * side, rtol=rtol, error=err,
                             run_seconds=min(r.stats["run_seconds"] for r in runs[1:]),
                             steps=runs[0].stats["steps"]))
            print(rows[-1], flush=True)
    return rows


def _read_csv(path):
    def num(v):
        try:
            return float(v) if v not in ("", "None") else None
        except ValueError:
            return v

    with open(path) as fh:
        return [{k: num(v) for k, v in r.items()} for r in csv.DictReader(fh)]


def plot(rows, wp, path, extra=()):
    """Scaling, cost per cell, memory, work-precision; ``extra``: supplementary rows (open)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 8), constrained_layout=True)
    (a1, a2), (a3, a4) = axes
    styles = {2: "-", 3: "--"}
    colors = {"LU": "C0", "AMG": "C1", "AMG reused": "C2"}
    for dim in (2, 3):
        for label, solver, key in (("LU", "LU", "step_seconds"),
                                   ("AMG", "AMG", "step_seconds"),
                                   ("AMG reused", "AMG", "step_reused_seconds")):
            r = [x for x in rows if x["dim"] == dim and x["solver"] == solver]
            if not r:
                continue
            ns = [x["n"] for x in r]
            ys = [x[key] for x in r]
            lab = {"LU": "SuperLU", "AMG": "AMG-CG, fresh setup",
                   "AMG reused": "AMG-CG, hierarchy reused"}[label]
            a1.loglog(ns, ys, "o" + styles[dim], color=colors[label], label=f"{dim}D {lab}")
            a2.semilogx(ns, [y / n * 1e6 for y, n in zip(ys, ns)], "o" + styles[dim],
                        color=colors[label], label=f"{dim}D {lab}")
        r = [x for x in rows if x["dim"] == dim and x["solver"] == "LU"]
        if r:
            a3.loglog([x["n"] for x in r], [x["lu_nnz_bytes"] / 2**30 for x in r],
                      "o" + styles[dim], color="C0", label=f"{dim}D LU: 12 B x nnz(L+U)")
            a3.loglog([x["n"] for x in r], [max(x["rss_growth_bytes"], 1) / 2**30 for x in r],
                      "s" + styles[dim], color="C3", label=f"{dim}D LU: peak RSS growth")
        r = [x for x in rows if x["dim"] == dim and x["solver"] == "AMG"]
        if r:
            a3.loglog([x["n"] for x in r], [max(x["rss_growth_bytes"], 1) / 2**30 for x in r],
                      "^" + styles[dim], color="C1", label=f"{dim}D AMG: peak RSS growth")
    for label, solver, key in (("LU", "LU", "step_seconds"), ("AMG", "AMG", "step_seconds"),
                               ("AMG reused", "AMG", "step_reused_seconds")):
        r = [x for x in extra if x["solver"] == solver]
        if r:
            a1.loglog([x["n"] for x in r], [x[key] for x in r], "o", mfc="none", ms=9,
                      color=colors[label], label="2D supplement" if label == "LU" else None)
    a1.set(xlabel="cells n", ylabel="seconds per step (setup + 6 stage solves)",
           title="stage solver cost per Rodas4 step (solid 2D, dashed 3D)")
    a1.legend(fontsize=7)
    a2.set(xlabel="cells n", ylabel="us per cell per step", title="cost per cell")
    a2.set_yscale("log")
    a3.set(xlabel="cells n", ylabel="GiB", title="memory")
    a3.legend(fontsize=7)
    for name in ("sparse LU", "AMG-CG"):
        r = [x for x in wp if x["solver"] == name]
        a4.loglog([x["run_seconds"] for x in r], [x["error"] for x in r], "o-", label=name)
    if wp:
        a4.set(xlabel="run time (s)", ylabel="max relative volume error",
               title=f"work-precision, 2D, {int(wp[0]['n'])} cells, one tau")
        a4.legend()
    fig.savefig(path, dpi=120)


def main(argv=None):
    from cellnet.numerics import integrate

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes only (~2 min)")
    parser.add_argument("--budget", type=float, default=None,
                        help="wall seconds for the scaling study (default 1500, quick 120)")
    parser.add_argument("--max-lu-gib", type=float, default=12.0,
                        help="skip an LU size whose estimated memory exceeds this")
    parser.add_argument("--mem-limit-gib", type=float, default=18.0,
                        help="address-space limit of each child process (0: none)")
    parser.add_argument("--no-work-precision", action="store_true",
                        help="keep the committed work-precision table, rerun only scaling")
    parser.add_argument("--dims", default="2,3")
    parser.add_argument("--h-scan", action="store_true",
                        help="only: CG iterations against the step size h at n ~ 1e5, "
                             "written to results/lattice_hscan.csv")
    parser.add_argument("--replot", action="store_true",
                        help="only redraw lattice.png from the saved tables (and "
                             "lattice_supplement.json, as open markers)")
    parser.add_argument("--child", nargs=5, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        d, side, solver, repeats, mem = args.child
        child(int(d), int(side), solver, int(repeats), float(mem))
        return
    os.makedirs(RESULTS, exist_ok=True)
    if args.replot:
        rows = _read_csv(os.path.join(RESULTS, "lattice_solvers.csv"))
        wp = _read_csv(os.path.join(RESULTS, "lattice_workprecision.csv"))
        extra = []
        sup = os.path.join(RESULTS, "lattice_supplement.json")
        if os.path.exists(sup):
            with open(sup) as fh:
                d = json.load(fh)
            extra = d["confirmation"]["rows"] + [d["amg_4e6"]["row"]]
        plot(rows, wp, os.path.join(RESULTS, "lattice.png"), extra)
        return
    load_start = os.getloadavg()
    if args.h_scan:
        rows = h_scan([(2, 100), (3, 22)] if args.quick else [(2, 316), (3, 46)])
        with open(os.path.join(RESULTS, "lattice_hscan.csv"), "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        print("load average start", load_start, "end", os.getloadavg())
        return
    t0 = time.perf_counter()
    dims = [int(x) for x in args.dims.split(",")]
    budget = args.budget if args.budget is not None else (120.0 if args.quick else 1500.0)
    cases = []
    if 2 in dims:
        cases += [(2, s) for s in (QUICK_2D if args.quick else SIDES_2D)]
    if 3 in dims:
        cases += [(3, s) for s in (QUICK_3D if args.quick else SIDES_3D)]
    cases.sort(key=lambda c: c[1] ** c[0])
    rows, skips = scaling(cases, budget, args.max_lu_gib, args.mem_limit_gib)
    scaling_seconds = time.perf_counter() - t0
    load_mid = os.getloadavg()
    wp_path = os.path.join(RESULTS, "lattice_workprecision.csv")
    if args.no_work_precision and os.path.exists(wp_path):
        with open(wp_path) as fh:
            wp = [dict(r, n=int(r["n"]), rtol=float(r["rtol"]), error=float(r["error"]),
                       run_seconds=float(r["run_seconds"]), steps=int(r["steps"]))
                  for r in csv.DictReader(fh)]
        wp_rerun = False
    else:
        wp = work_precision(48 if args.quick else 128, (1e-4, 1e-6, 1e-8),
                            repeats=1 if args.quick else 2)
        wp_rerun = True
    import numba
    import pyamg
    import scipy

    import cellnet

    try:
        commit = subprocess.run(["git", "-C", HERE, "rev-parse", "HEAD"], capture_output=True,
                                text=True).stdout.strip()
    except OSError:
        commit = None

    cross = {f"{d}D": dict(amg_fresh_setup=crossover(rows, d, "step_seconds"),
                           amg_hierarchy_reused=crossover(rows, d, "step_reused_seconds"),
                           cpu_amg_fresh_setup=crossover(rows, d, "step_cpu_seconds",
                                                         "step_cpu_seconds"),
                           cpu_amg_hierarchy_reused=crossover(rows, d,
                                                              "step_reused_cpu_seconds",
                                                              "step_cpu_seconds"))
             for d in dims}
    meta = dict(machine=platform.platform(), processor=platform.processor(),
                cpus=os.cpu_count(), numba_threads=numba.config.NUMBA_NUM_THREADS,
                python=platform.python_version(), numpy=np.__version__,
                scipy=scipy.__version__, numba=numba.__version__, pyamg=pyamg.__version__,
                date=time.strftime("%Y-%m-%d %H:%M"), quick=args.quick,
                cellnet_file=cellnet.__file__, repository_head=commit,
                command=" ".join([os.path.basename(sys.executable)] + sys.argv),
                blas_threads={v: os.environ.get(v) for v in
                              ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")},
                niceness=os.nice(0), budget_seconds=budget, max_lu_gib=args.max_lu_gib,
                step_h=STEP_H, cg_rtol=1e-12, lu_ordering="MMD_AT_PLUS_A",
                amg="pyamg.smoothed_aggregation_solver(symmetry='symmetric'), V-cycle",
                loadavg_start=load_start, loadavg_after_scaling=load_mid,
                loadavg_end=os.getloadavg(), scaling_seconds=scaling_seconds,
                total_seconds=time.perf_counter() - t0, work_precision_rerun=wp_rerun,
                crossover=cross, skipped=skips,
                integrator_rule=dict(amg_iterations=integrate.AMG_ITERATIONS,
                                     cost_factor_flop=integrate.COST_FACTOR_FLOP,
                                     cost_amg_entry=integrate.COST_AMG_ENTRY))
    solver_fields = ["dim", "side", "n", "solver", "step_seconds", "step_reused_seconds",
                     "us_per_cell", "step_cpu_seconds", "step_reused_cpu_seconds", "factor_seconds", "setup_seconds", "assembly_seconds",
                     "solve6_seconds", "cg_iterations", "residual", "lu_nnz", "lu_nnz_bytes",
                     "rss_growth_bytes", "rss_peak_bytes", "est_lu_gib", "repeats",
                     "wall_seconds"]
    for r in rows:
        r["us_per_cell"] = r["step_seconds"] / r["n"] * 1e6
    with open(os.path.join(RESULTS, "lattice_solvers.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=solver_fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    if wp_rerun:
        with open(wp_path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(wp[0]))
            w.writeheader()
            w.writerows(wp)
    with open(os.path.join(RESULTS, "lattice.json"), "w") as fh:
        json.dump(meta, fh, indent=1)
    plot(rows, wp, os.path.join(RESULTS, "lattice.png"))
    print(json.dumps(cross, indent=1))
    print("skipped:", json.dumps(skips, indent=1))
    print("load average start", load_start, "end", meta["loadavg_end"])
    print("wrote", RESULTS)


if __name__ == "__main__":
    main()
