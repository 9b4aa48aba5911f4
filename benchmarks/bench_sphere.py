"""Work-precision of the growing hollow sphere (continuum.sphere, Sec. 5, Fig. 8(b)).

The problem: Fig. 8(b)'s shell (A = 0.03, B = 0.1, pi_a = 0.2, k_b = 0.5, psi_a = psi_ev = 0,
alpha* = 1, lambda = 1, D = 1, tau_r = tau_theta = 1, quasi-steady osmolytes), t in [0, T]
with 21 output times (``--t1``, default 80: the figure script's span, over which the outer
radius grows 18-fold).

* Work-precision, the new path and the former one side by side in one process, at N = 12 and
  24 (``--N``): the index-1 DAE on cellnet's compiled Rodas4 loop (``method="rodas4"``) at
  rtol 1e-4 ... 1e-9 and the former nested-Newton ODE under scipy BDF (``method="nested"``) at
  rtol 1e-4 ... 1e-8; error = the largest of the relative error of the outer radius and the
  absolute error of the turgor (all cells) over the outputs, against the DAE at rtol 1e-10
  (same N); time = best of ``--repeat`` after a warm-up; water balance (the loop's ledger for
  the new path, the face-flow balance for the former) and step counts beside.
* Convergence in N (``--only convergence``): the DAE with fixed steps of 0.02 on [0, 10]
  (the same time discretisation for every N) for N = 8 ... 128: the inner and outer radius and the inner and outer turgor at t = 10, their
  differences to N = 128 and the observed order, the ledger and the run time.

Writes benchmarks/results/sphere_workprecision.csv, sphere_convergence.csv, sphere.json and
sphere.png. Run: ``python benchmarks/bench_sphere.py [--only workprecision|convergence]
[--N 12 24] [--t1 80] [--repeat 2]``.
"""
import argparse
import csv
import json
import os
import platform
import time

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import scipy  # noqa: E402

from continuum.sphere import Sphere  # noqa: E402

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
FIG8 = dict(pi_a=0.2, psi_a=0.0, k_b=0.5, psi_ev=0.0, alpha_star=1.0, lam=1.0, D=1.0)


def shell():
    return Sphere(0.03, 0.1, **FIG8)


def best_time(f, repeat):
    res = f()
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        res = f()
        ts.append(time.perf_counter() - t)
    return min(ts), res


def error(res, ref):
    return float(max(np.max(np.abs(res.outer_radius / ref.outer_radius - 1.0)),
                     np.max(np.abs(res.p - ref.p))))


def workprecision(Ns, t1, repeat):
    sph = shell()
    t = np.linspace(0.0, t1, 21)
    rows = []
    for N in Ns:
        ref = sph.simulate((0.0, t1), N=N, t_eval=t, rtol=1e-10, atol=1e-13)
        for method, rtols in (("rodas4", (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)),
                              ("nested", (1e-4, 1e-5, 1e-6, 1e-7, 1e-8))):
            for rtol in rtols:
                try:
                    sec, res = best_time(lambda: sph.simulate((0.0, t1), N=N, t_eval=t,
                                                              rtol=rtol, method=method),
                                         repeat)
                except Exception as exc:  # a failed run is a result of the benchmark
                    rows.append(dict(N=N, method=method, rtol=rtol, seconds=float("nan"),
                                     error=float("nan"), water=float("nan"), steps=-1,
                                     note=f"failed: {exc}"[:120]))
                    print(N, method, rtol, "failed", exc, flush=True)
                    continue
                water = (res.stats["water_balance_error"] if method == "rodas4"
                         else res.water_balance_error())
                steps = res.stats.get("steps", res.stats.get("nfev"))
                rows.append(dict(N=N, method=method, rtol=rtol, seconds=sec,
                                 error=error(res, ref), water=water, steps=int(steps),
                                 note="steps" if method == "rodas4" else "rhs evaluations"))
                print(rows[-1], flush=True)
    return rows


def convergence(Ns=(8, 16, 32, 64, 128), t1=10.0):
    sph = shell()
    vals, rows = [], []
    for N in Ns:
        tic = time.perf_counter()
        r = sph.simulate((0.0, t1), N=N, t_eval=[0.0, t1], fixed_step=0.02)
        sec = time.perf_counter() - tic
        vals.append(np.array([r.inner_radius[-1], r.outer_radius[-1], r.volume[-1],
                              r.p[-1, -1]]))
        rows.append(dict(N=N, seconds=sec, water=r.stats["water_balance_error"],
                         steps=r.stats["steps"], a=vals[-1][0], b=vals[-1][1],
                         volume=vals[-1][2], p_outer=vals[-1][3]))
        print(rows[-1], flush=True)
    for row, v in zip(rows, vals):
        d = np.abs(v - vals[-1])
        row.update(err_a=d[0], err_b=d[1], err_volume=d[2], err_p_outer=d[3])
    for k in range(1, len(rows) - 1):
        for key in ("err_a", "err_b", "err_volume", "err_p_outer"):
            rows[k]["order_" + key[4:]] = float(np.log2(rows[k - 1][key] / rows[k][key]))
    return rows


def write_csv(path, rows):
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def plot(rows, path):
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for N in sorted({r["N"] for r in rows}):
        for method, mk in (("rodas4", "o-"), ("nested", "s--")):
            sel = [r for r in rows if r["N"] == N and r["method"] == method
                   and np.isfinite(r["seconds"])]
            ax.loglog([r["seconds"] for r in sel], [max(r["error"], 1e-16) for r in sel], mk,
                      label=f"{method}, N = {N}")
    ax.set_xlabel("run time (s)")
    ax.set_ylabel("max error (b relative, p absolute)")
    ax.set_title("Fig. 8(b) sphere: DAE on Rodas4 vs the nested path (BDF)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("workprecision", "convergence"))
    ap.add_argument("--N", type=int, nargs="+", default=[12, 24])
    ap.add_argument("--t1", type=float, default=80.0)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    os.makedirs(OUT, exist_ok=True)
    meta = dict(machine=platform.machine(), processor=platform.processor(),
                python=platform.python_version(), numpy=np.__version__,
                scipy=scipy.__version__, load_average=os.getloadavg(),
                date=time.strftime("%Y-%m-%d %H:%M"))
    summary = {"meta": meta}
    path = os.path.join(OUT, "sphere.json")
    if os.path.exists(path):
        with open(path) as fh:
            summary = {**json.load(fh), "meta": meta}
    if args.only in (None, "workprecision"):
        rows = workprecision(args.N, args.t1, args.repeat)
        write_csv(os.path.join(OUT, "sphere_workprecision.csv"), rows)
        plot(rows, os.path.join(OUT, "sphere.png"))
        summary["workprecision"] = dict(t1=args.t1, rows=rows)
    if args.only in (None, "convergence"):
        rows = convergence()
        write_csv(os.path.join(OUT, "sphere_convergence.csv"), rows)
        summary["convergence"] = rows
    with open(path, "w") as fh:
        json.dump(summary, fh, indent=1, default=float)
    print("wrote", path)


if __name__ == "__main__":
    main()
