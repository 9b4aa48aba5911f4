"""Work-precision of the steady stem (continuum.cylinder), Sec. 4.

* one steady point (A = 6, dtau = 3): run time (best of 5, after a warm-up) against the error of
  zeta_dot, M_z and p(0) relative to a reference at N = 96, for fixed N = 2..24;
* the 41 x 41 map of Figs 5-6 (A in [0.2, 8], dtau in [0, 4]) on 2 worker processes at several
  tolerances, error of delta_T_z against the tol = 1e-12 map.
Writes benchmarks/results/cylinder_steady.csv, cylinder_map.csv, cylinder.json, cylinder.png.
"""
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


def main():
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


if __name__ == "__main__":
    main()
