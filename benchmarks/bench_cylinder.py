"""Work-precision of the stem (continuum.cylinder), Sec. 4.

Steady (``--only steady``):

* one steady point (A = 6, dtau = 3): run time (best of 5, after a warm-up) against the error of
  zeta_dot, M_z and p(0) relative to a reference at N = 96, for fixed N = 2..24;
* the 41 x 41 map of Figs 5-6 (A in [0.2, 8], dtau in [0, 4]) on 2 worker processes at several
  tolerances, error of delta_T_z against the tol = 1e-12 map.
Writes benchmarks/results/cylinder_steady.csv, cylinder_map.csv, cylinder.json, cylinder.png.

Dynamic (``--only dynamic``; Fig. 7: A = 1, dtau = 1, tau_r = tau_theta = 10, t in [0, 20], 21
output times, N = 12):

* work-precision, the new path and the former one side by side in one process: the index-1 DAE
  on the compiled Rodas4 loop (``method="rodas4"``, weak and strong surface condition) and the
  former nested-Newton ODE under scipy BDF and Radau (``method="nested"``/``"Radau"``), each at
  rtol 1e-3 ... 1e-10; error = the largest relative error of zeta_dot, the mean pressure and
  T_z(a) - T_z(0) over the outputs t >= 1 against the weak DAE at N = 24, rtol 1e-12 (the
  first output is left out: there the strong surface, which the former path shares, is off by
  O(N^-2), see the convergence table); time = best of ``--repeat`` after a warm-up; the water
  balance and the step counts beside;
* convergence in N (fixed steps of 0.01 on [0, 5], the same time discretisation for every N):
  errors of zeta_dot, T_z(a) - T_z(0) and the mean pressure at t = 5 against N = 128, the
  water balance, the surface pressure defect and the run time, N = 4 ... 128; and zeta_dot(0)
  of the weak and the strong surface against the weak one at N = 96.
Writes cylinder_dynamic_workprecision.csv, cylinder_dynamic_convergence.csv,
cylinder_dynamic_initial.csv, cylinder_dynamic.json and cylinder_dynamic.png.

Run: ``python benchmarks/bench_cylinder.py [--only steady|dynamic] [--repeat 2]``.
"""
import argparse
import csv
import json
import os
import platform
import time

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import scipy

from continuum.cylinder import Cylinder, steady_map

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")


def best_time(f, k=5):
    f()
    ts = []
    for _ in range(k):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def steady_study():
    os.makedirs(OUT, exist_ok=True)
    cyl = Cylinder(6.0, 3.0)
    ref = cyl.steady(N=96)
    rows = []
    for N in (2, 3, 4, 6, 8, 12, 16, 24):
        s = cyl.steady(N=N)
        t = best_time(lambda: cyl.steady(N=N))
        rows.append((N, t, abs(s.zeta_dot - ref.zeta_dot) / ref.zeta_dot,
                     abs(s.M_z - ref.M_z) / ref.M_z, abs(s.central_pressure - ref.central_pressure)))
    t_adapt = best_time(lambda: cyl.steady(tol=1e-10))
    np.savetxt(os.path.join(OUT, "cylinder_steady.csv"), np.array(rows), delimiter=",",
               header="N,seconds,rel_err_zeta_dot,rel_err_M_z,abs_err_p0", comments="")
    A = np.linspace(0.2, 8.0, 41)
    D = np.linspace(0.0, 4.0, 41)
    mref = steady_map(A, D, processes=2, tol=1e-12)
    mrows = []
    for tol in (1e-4, 1e-6, 1e-8, 1e-10):
        m = steady_map(A, D, processes=2, tol=tol)
        ts = [m.elapsed] + [steady_map(A, D, processes=2, tol=tol).elapsed for _ in range(2)]
        mrows.append((tol, min(ts), float(np.nanmax(np.abs(m.delta_T_z - mref.delta_T_z))),
                      float(np.nanmax(np.abs(m.zeta_dot - mref.zeta_dot))), len(m.messages)))
    np.savetxt(os.path.join(OUT, "cylinder_map.csv"), np.array(mrows), delimiter=",",
               header="tol,seconds,max_err_delta_T_z,max_err_zeta_dot,failed", comments="")
    info = dict(machine=platform.platform(), processor=platform.processor(),
                cpus=os.cpu_count(), python=platform.python_version(), numpy=np.__version__,
                scipy=scipy.__version__, steady_point_adaptive_seconds=t_adapt,
                map_41x41_2proc=[dict(zip(("tol", "seconds", "err_dTz", "err_zd", "failed"), r))
                                 for r in mrows])
    with open(os.path.join(OUT, "cylinder.json"), "w") as f:
        json.dump(info, f, indent=1)
    r = np.array(rows)
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].loglog(r[:, 1], np.maximum(r[:, 2], 1e-17), "o-", label="zeta_dot")
    ax[0].loglog(r[:, 1], np.maximum(r[:, 3], 1e-17), "s-", label="M_z")
    ax[0].set_xlabel("time per steady point [s]"); ax[0].set_ylabel("relative error")
    ax[0].legend(); ax[0].set_title("one point (A=6, dtau=3), N=2..24")
    mr = np.array(mrows)
    ax[1].loglog(mr[:, 1], np.maximum(mr[:, 2], 1e-17), "o-")
    ax[1].set_xlabel("41x41 map wall time, 2 processes [s]")
    ax[1].set_ylabel("max error of T_z(A)-T_z(0)")
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "cylinder.png"), dpi=110)
    print(open(os.path.join(OUT, "cylinder_steady.csv")).read())
    print(open(os.path.join(OUT, "cylinder_map.csv")).read())
    print("adaptive tol=1e-10 point:", t_adapt)


# ------------------------------------------------------------------------------------------
# dynamic stem (Fig. 7)
# ------------------------------------------------------------------------------------------

FIG7 = dict(A=1.0, dtau=1.0, tau_r=10.0, tau_theta=10.0)
SPAN = (0.0, 20.0)
T_EVAL = np.linspace(0.0, 20.0, 21)
QUANTITIES = ("zeta_dot", "mean_pressure", "delta_T_z")
DYNAMIC_METHODS = (("rodas4 weak", dict(method="rodas4", boundary="weak")),
                   ("rodas4 strong", dict(method="rodas4", boundary="strong")),
                   ("nested BDF (former)", dict(method="nested")),
                   ("nested Radau (former)", dict(method="Radau")))


def _stem():
    return Cylinder(FIG7["A"], FIG7["dtau"], tau_r=FIG7["tau_r"], tau_theta=FIG7["tau_theta"])


def _rel_error(d, ref, rows=slice(1, None)):
    return max(float(np.max(np.abs(getattr(d, q)[rows] / getattr(ref, q)[rows] - 1.0)))
               for q in QUANTITIES)


def dynamic_work_precision(repeat, quick=False):
    cyl = _stem()
    ref = cyl.simulate(SPAN, N=24, t_eval=T_EVAL, rtol=1e-12, atol=1e-15)
    tols = (1e-3, 1e-5, 1e-7) if quick else (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
    rows = []
    for name, kw in DYNAMIC_METHODS:
        for rtol in tols:
            if kw["method"] != "rodas4" and rtol < 1e-9:
                continue   # the nested path's Newton noise (1e-15) and BDF stall there
            run = (lambda: cyl.simulate(SPAN, N=12, t_eval=T_EVAL, rtol=rtol,
                                        atol=rtol * 1e-3, **kw))
            try:
                d = run()                                   # warm-up (and compilation)
                t = np.inf
                for _ in range(repeat):
                    start = time.perf_counter()
                    run()
                    t = min(t, time.perf_counter() - start)
            except Exception as exc:  # noqa: BLE001 - a failed run is a row saying so
                rows.append(dict(method=name, rtol=rtol, seconds=float("nan"), error=float("nan"),
                                 water_balance=float("nan"), steps="", note=repr(exc)[:80]))
                continue
            st = d.stats
            steps = st.get("steps", st.get("nfev", ""))
            rows.append(dict(method=name, rtol=rtol, seconds=t, error=_rel_error(d, ref),
                             water_balance=st["water_balance_error"], steps=steps, note=""))
            print(f"{name:24s} rtol {rtol:.0e}: {t:7.3f} s  error {rows[-1]['error']:.2e}  "
                  f"water {rows[-1]['water_balance']:.1e}  steps/nfev {steps}")
    return rows


def dynamic_convergence(quick=False):
    cyl = _stem()
    Ns = (4, 6, 8, 12, 16, 32) if quick else (4, 6, 8, 10, 12, 16, 24, 32, 48, 64, 96, 128)
    runs = {}
    for N in Ns:
        t = time.perf_counter()
        d = cyl.simulate((0.0, 5.0), N=N, t_eval=[0.0, 2.5, 5.0], fixed_step=0.01)
        runs[N] = (d, time.perf_counter() - t)
        print(f"N = {N:3d}: {runs[N][1]:6.2f} s  zeta_dot(5) {d.zeta_dot[-1]:.15f}")
    ref = runs[Ns[-1]][0]
    rows = []
    for N in Ns:
        d, t = runs[N]
        row = dict(N=N, seconds=t)
        for q in QUANTITIES:
            row[f"abs_err_{q}"] = abs(float(getattr(d, q)[-1] - getattr(ref, q)[-1]))
        row["water_balance"] = d.stats["water_balance_error"]
        row["surface_pressure_error"] = d.stats["surface_pressure_error"]
        row["axial_force_error"] = d.stats["axial_force_error"]
        rows.append(row)
    # zeta_dot(0): the weak surface against the strong one (radial growth switches on at t = 0)
    Ni = (8, 16, 32) if quick else (8, 12, 16, 24, 48, 96)
    z = {}
    for N in Ni:
        for b in ("weak", "strong"):
            d = cyl.simulate((0.0, 1e-3), N=N, t_eval=[0.0, 1e-3], rtol=1e-10, atol=1e-13,
                             boundary=b)
            z[(N, b)] = float(d.zeta_dot[0])
    zref = z[(Ni[-1], "weak")]
    initial = [dict(N=N, rel_err_weak=abs(z[(N, "weak")] / zref - 1),
                    rel_err_strong=abs(z[(N, "strong")] / zref - 1)) for N in Ni]
    return rows, initial


def _write_csv(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def dynamic_study(repeat, quick=False):
    os.makedirs(OUT, exist_ok=True)
    wp = dynamic_work_precision(repeat, quick)
    conv, initial = dynamic_convergence(quick)
    suffix = "_quick" if quick else ""
    _write_csv(os.path.join(OUT, f"cylinder_dynamic_workprecision{suffix}.csv"), wp)
    _write_csv(os.path.join(OUT, f"cylinder_dynamic_convergence{suffix}.csv"), conv)
    _write_csv(os.path.join(OUT, f"cylinder_dynamic_initial{suffix}.csv"), initial)
    info = dict(machine=platform.platform(), cpus=os.cpu_count(),
                load_average=os.getloadavg(), python=platform.python_version(),
                numpy=np.__version__, scipy=scipy.__version__, problem=FIG7, span=SPAN,
                outputs=len(T_EVAL), N_work_precision=12,
                reference="weak DAE, N = 24, rtol 1e-12",
                error="max over outputs t >= 1 and over zeta_dot, mean pressure, "
                      "T_z(a) - T_z(0) of the relative error",
                convergence="fixed steps 0.01 on [0, 5], errors at t = 5 against N = 128",
                repeat=repeat)
    with open(os.path.join(OUT, f"cylinder_dynamic{suffix}.json"), "w") as f:
        json.dump(info, f, indent=1)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, _ in DYNAMIC_METHODS:
        r = [x for x in wp if x["method"] == name and np.isfinite(x["seconds"])]
        ax[0].loglog([x["seconds"] for x in r], [max(x["error"], 1e-16) for x in r], "o-",
                     label=name)
    ax[0].set_xlabel("run time [s]"); ax[0].set_ylabel("max relative error, t >= 1")
    ax[0].set_title("Fig. 7 stem, N = 12, t in [0, 20]"); ax[0].legend(fontsize=8)
    Nv = [x["N"] for x in conv[:-1]]
    for q in QUANTITIES:
        ax[1].semilogy(Nv, [max(x[f"abs_err_{q}"], 1e-17) for x in conv[:-1]], "o-", label=q)
    ax[1].semilogy([x["N"] for x in conv], [x["water_balance"] for x in conv], "k--",
                   label="water balance")
    ax[1].set_xlabel("N"); ax[1].set_ylabel(f"error at t = 5 against N = {conv[-1]['N']}")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, f"cylinder_dynamic{suffix}.png"), dpi=110)
    plt.close(fig)
    for name in ("workprecision", "convergence", "initial"):
        print(open(os.path.join(OUT, f"cylinder_dynamic_{name}{suffix}.csv")).read())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=("steady", "dynamic"), default=None)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="fewer tolerances and N (dynamic)")
    args = ap.parse_args(argv)
    if args.only in (None, "steady"):
        steady_study()
    if args.only in (None, "dynamic"):
        dynamic_study(args.repeat, args.quick)


if __name__ == "__main__":
    main()
