"""2D lattices: sparse direct (SuperLU) against AMG-preconditioned CG (pyamg), and scaling.

Two studies, one run (DESIGN.md §4: one warm-up, best of several, machine and versions saved):

1. *Stage solver scaling*: the Rodas4 stage matrix ``diag(s) - L`` of a square lattice of
   ``n`` cells (hydraulically stiff: ``L_h/l = 100``, step ``h = 1e-2 tau``): time to factorise
   (LU) or set up the hierarchy (AMG) and to solve the six stage systems of one step, for
   ``n = 10^2 ... 10^6``, with the residual reached.
2. *Work-precision* on a 128 x 128 lattice with a stiffness step and water supplied from the
   rim, grown over one ``tau``: run time against error (reference: sparse LU at rtol 1e-10) for
   both solvers (the AMG path is forced by lowering the threshold).

Writes ``benchmarks/results/lattice_solvers.csv``, ``lattice_workprecision.csv``,
``lattice.json`` and ``lattice.png``.  ``--quick`` runs a reduced version in about a minute.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import time

# One BLAS thread: on a shared 2-core machine threaded OpenBLAS made the sparse solvers
# 5-20x slower and erratic (measured). Set before numpy/scipy load; an explicit setting wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np

import cellnet
from cellnet import _kernels as K
from cellnet import integrate

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")


def best_of(fn, repeats):
    fn()
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def lattice_tissue(side, amg=False):
    net = cellnet.square_lattice(side, side)
    x = net.position[:, 0]
    return cellnet.Tissue(net, E=np.where(x < side / 2, 1.0, 0.7), kappa=100.0**2,
                          kappa_outer=1.0, psi_outer=0.05, eps_star=0.0)


def stage_solver_times(side, repeats):
    """Seconds for one step's factorisation + six stage solves, LU and AMG, and residuals."""
    tissue = lattice_tissue(side)
    net = tissue.network
    n = net.n_cells
    V = net.volume * 1.03
    G = np.array(net.volume, dtype=float)
    P = tissue._parameter_array(None)
    jac, coef = np.empty((6, n)), np.empty((4, n))
    K.jacobian_diagonals(V, G, P, False, False, jac)
    K.stage_coefficients(jac, 1.0 / (1e-2 * K.RODAS_GAMMA), coef)
    rhs = np.random.default_rng(0).normal(size=(6, n))
    out = {}
    for name, threshold in (("LU", 10**12), ("AMG", 0)):
        if name == "LU" and n > 300_000:
            continue
        integrate.AMG_THRESHOLD = threshold
        solver = integrate._SparseStageSolver(net.edges, tissue.conductance, n)

        def step():
            solver.factor(coef[3])
            for b in rhs:
                solver.solve(b)

        seconds = best_of(step, repeats)
        solver.factor(coef[3])
        x = solver.solve(rhs[0])
        A = (-solver.laplacian + np.diag(coef[3]) if n <= 2000 else None)
        res = (np.linalg.norm(A @ x - rhs[0]) / np.linalg.norm(rhs[0]) if A is not None
               else float("nan"))
        out[name] = (seconds, res)
    integrate.AMG_THRESHOLD = 200_000
    return out


def work_precision(side, rtols, repeats):
    rows = []
    ref_t = lattice_tissue(side)
    ref = ref_t.simulate((0.0, 1.0), strain0=0.03, rtol=1e-10, t_eval=[1.0]).volume[-1]
    for name, threshold in (("sparse LU", 10**12), ("AMG-CG", 0)):
        integrate.AMG_THRESHOLD = threshold
        tissue = lattice_tissue(side)
        for rtol in rtols:
            runs = [tissue.simulate((0.0, 1.0), strain0=0.03, rtol=rtol, t_eval=[1.0])
                    for _ in range(repeats + 1)]
            err = float(np.max(np.abs(runs[0].volume[-1] / ref - 1.0)))
            rows.append(dict(solver=name, n=side * side, rtol=rtol, error=err,
                             run_seconds=min(r.stats["run_seconds"] for r in runs[1:]),
                             steps=runs[0].stats["steps"]))
            print(rows[-1], flush=True)
    integrate.AMG_THRESHOLD = 200_000
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    os.makedirs(RESULTS, exist_ok=True)
    sides = [10, 32, 100, 316] if args.quick else [10, 32, 100, 316, 1000]
    solver_rows = []
    for side in sides:
        times = stage_solver_times(side, repeats=2 if side >= 316 else 3)
        for name, (seconds, res) in times.items():
            solver_rows.append(dict(solver=name, n=side * side, step_seconds=seconds,
                                    ns_per_cell=seconds / (side * side) * 1e9, residual=res))
            print(solver_rows[-1], flush=True)
    wp = work_precision(48 if args.quick else 128, (1e-4, 1e-6, 1e-8), repeats=1 if args.quick
                        else 2)
    import numba
    import pyamg
    import scipy

    meta = dict(machine=platform.platform(), processor=platform.processor(),
                cpus=os.cpu_count(), numba_threads=numba.config.NUMBA_NUM_THREADS,
                numpy=np.__version__, scipy=scipy.__version__, numba=numba.__version__,
                pyamg=pyamg.__version__, date=time.strftime("%Y-%m-%d %H:%M"),
                loadavg=os.getloadavg(), quick=args.quick,
                blas_threads=os.environ.get("OPENBLAS_NUM_THREADS"))
    for name, rows in (("lattice_solvers.csv", solver_rows), ("lattice_workprecision.csv", wp)):
        with open(os.path.join(RESULTS, name), "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    with open(os.path.join(RESULTS, "lattice.json"), "w") as fh:
        json.dump(meta, fh, indent=1)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for name in ("LU", "AMG"):
        r = [x for x in solver_rows if x["solver"] == name]
        a1.loglog([x["n"] for x in r], [x["step_seconds"] for x in r], "o-", label=name)
    a1.set(xlabel="cells", ylabel="seconds per step (setup + 6 solves)",
           title="stage solver scaling")
    a1.legend()
    for name in ("sparse LU", "AMG-CG"):
        r = [x for x in wp if x["solver"] == name]
        a2.loglog([x["run_seconds"] for x in r], [x["error"] for x in r], "o-", label=name)
    a2.set(xlabel="run time (s)", ylabel="max relative volume error",
           title=f"work-precision, {wp[0]['n']} cells")
    a2.legend()
    fig.savefig(os.path.join(RESULTS, "lattice.png"), dpi=120)
    print("wrote", RESULTS)


if __name__ == "__main__":
    main()
