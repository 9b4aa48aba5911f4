"""Work-precision of the growing rod (paper Sec. 3.2, the competition problem).

Same semi-discretisation for every method (the cell-centred finite-volume rod of
``continuum.rod``), so the error measured is the time-integration error: the max over cells
of ``|p(t_end) - p_ref(t_end)|`` against Rodas4 at ``rtol = 1e-12``. Methods:

- ``rodas4``: the compiled adaptive Rodas4 loop (``Rod.simulate``), rtol 1e-3 ... 1e-10;
- ``btcs``: the paper's baseline, backward Euler + Newton at a fixed step (``_btcs``);
- ``BDF`` / ``Radau``: ``scipy.integrate.solve_ivp`` method of lines, exact sparse Jacobian.

One warm-up run, then the best of ``--repeat`` timings (one timing for the slow BTCS runs).
Writes ``benchmarks/results/rod_workprecision.csv``, ``rod_workprecision.json`` (machine,
versions, setup, run time at error 1e-6 and the ratios) and ``rod_workprecision.png``.

Run: ``python benchmarks/bench_rod.py [--quick] [--repeat 3]``.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from continuum import rod as R
from continuum.asymptotics import competition_asymptotic

OUT = Path(__file__).resolve().parent / "results"
TARGET = 1e-6

# paper Fig. 4: eta = 0.3, p* - eps* = 0.05, k = 1
PROBLEM = dict(eta=0.3, k=1.0, p_star=0.15, eps_star=0.1, domain=(-12.0, 12.0), n_cells=240,
               t_end=5.0)


def build():
    P = PROBLEM
    rod = R.Rod(domain=P["domain"], n_cells=P["n_cells"], stiffness=R.step_stiffness(P["eta"]),
                k=P["k"], p_star=P["p_star"], eps_star=P["eps_star"])
    # start from the uniform base pressure p0 on both sides (not the self-similar profile):
    # a real transient towards the competition solution
    p_inf = competition_asymptotic(-30.0, eta=P["eta"], k=P["k"], p_star=P["p_star"],
                                   eps_star=P["eps_star"])
    strain0 = float(p_inf) / rod.f
    return rod, strain0


def timed(fn, repeat):
    best = np.inf
    out = None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def at_target(errors, seconds, target=TARGET):
    """Run time at ``target`` error: log-log interpolation between bracketing runs."""
    e = np.log(np.asarray(errors))
    s = np.log(np.asarray(seconds))
    order = np.argsort(e)
    e, s = e[order], s[order]
    lt = np.log(target)
    if not (e[0] <= lt <= e[-1]):
        return float("nan")
    return float(np.exp(np.interp(lt, e, s)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer points (smoke run)")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    rod, strain0 = build()
    T = PROBLEM["t_end"]
    span, t_eval = (0.0, T), np.array([T])

    compile_start = time.perf_counter()
    R._warm_up()
    compile_seconds = time.perf_counter() - compile_start
    ref = rod.simulate(span, strain0=strain0, t_eval=t_eval, rtol=1e-12)
    p_ref = ref.p[-1]

    rows = []

    def record(method, param, res, seconds):
        err = float(np.max(np.abs(res.p[-1] - p_ref)))
        rows.append(dict(method=method, parameter=param, error=err, seconds=seconds,
                         steps=res.stats["steps"], rhs=res.stats["rhs_evaluations"],
                         balance=res.stats["water_balance_error"]))
        print(f"{method:7s} {param:10.3g}  err {err:9.3e}  {seconds:9.4f} s  "
              f"steps {res.stats['steps']}", flush=True)

    rtols = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
    if args.quick:
        rtols = rtols[::2]
    for rtol in rtols:
        run = lambda: rod.simulate(span, strain0=strain0, t_eval=t_eval, rtol=rtol)  # noqa
        run()
        sec, res = timed(run, args.repeat)
        record("rodas4", rtol, res, sec)
    for method in ("BDF", "Radau"):
        for rtol in (rtols[:-2] if method == "BDF" else rtols[:-1]):
            run = lambda: rod.simulate(span, strain0=strain0, t_eval=t_eval, rtol=rtol,  # noqa
                                       method=method)
            sec, res = timed(run, 1 if rtol < 1e-7 else args.repeat)
            record(method, rtol, res, sec)
    dts = [0.5, 0.1, 0.02, 0.004, 0.001, 0.0004]
    if args.quick:
        dts = dts[:4]
    for dt in dts:
        run = lambda: rod.simulate(span, strain0=strain0, t_eval=t_eval, method="btcs",  # noqa
                                   fixed_step=dt)
        sec, res = timed(run, args.repeat if dt >= 0.02 else 1)
        record("btcs", dt, res, sec)
        if rows[-1]["error"] < 0.5 * TARGET:
            break

    with open(OUT / "rod_workprecision.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    at = {}
    for m in ("rodas4", "btcs", "BDF", "Radau"):
        sel = [r for r in rows if r["method"] == m]
        at[m] = at_target([r["error"] for r in sel], [r["seconds"] for r in sel])
    ratios = {f"{m}/rodas4": at[m] / at["rodas4"] for m in ("btcs", "BDF", "Radau")}
    import numba
    import scipy
    meta = dict(
        problem=PROBLEM, error="max over cells of |p(t_end) - p_ref|, p_ref: Rodas4 rtol 1e-12",
        target_error=TARGET, seconds_at_target=at, ratios_at_target=ratios,
        compile_seconds=compile_seconds, reference_steps=ref.stats["steps"],
        timing=f"one warm-up, best of {args.repeat} (single timing for slow runs)",
        machine=dict(platform=platform.platform(), processor=platform.processor(),
                     cpu_count=os.cpu_count(), python=platform.python_version()),
        versions=dict(numpy=np.__version__, scipy=scipy.__version__,
                      numba=numba.__version__))
    (OUT / "rod_workprecision.json").write_text(json.dumps(meta, indent=2))
    print(json.dumps(dict(seconds_at_target=at, ratios=ratios), indent=2))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for m, mk in (("rodas4", "o-"), ("btcs", "s-"), ("BDF", "^-"), ("Radau", "v-")):
        sel = [r for r in rows if r["method"] == m]
        ax.loglog([r["error"] for r in sel], [r["seconds"] for r in sel], mk, label=m)
    ax.axvline(TARGET, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("max error in p at t_end (units E0)")
    ax.set_ylabel("run time (s)")
    ax.set_title(f"rod, competition problem ({PROBLEM['n_cells']} cells)\n"
                 f"BTCS/Rodas4 at 1e-6: {ratios['btcs/rodas4']:.0f}x")
    ax.legend()
    fig.tight_layout()
    fig.savefig(OUT / "rod_workprecision.png", dpi=120)


if __name__ == "__main__":
    main()
