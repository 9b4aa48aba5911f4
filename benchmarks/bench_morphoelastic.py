"""Work-precision of the poromorphoelastic field (``continuum.MorphoelasticField``).

One semi-discretisation (Taylor-Hood P2/P1, G at the quadrature points) for every method,
so the error measured is the time-integration error: the largest over the outputs
(t = 0.25, 0.5, 0.75, 1) of the max over vertices of ``|u - u_ref|`` relative to
``max |u_ref|``, against Rodas4 at ``rtol = 1e-10``. Methods:

- ``rodas4``: :meth:`MorphoelasticField.simulate` (the index-1 DAE, Rodas4 with the singular
  mass matrix, exact Jacobian), rtol 1e-3 ... 1e-8;
- ``BDF``, ``Radau``: :func:`scipy.integrate.solve_ivp` on the same semi-discretisation
  written as an ODE in the differential unknowns (water contents, growth), the mechanics
  solved by Newton inside the right-hand side (warm-started), with the exact reduced
  Jacobian ``J_zz - J_zx J_xx^-1 J_xz`` (dense: the mechanics couples every point with every
  other), rtol 1e-3 ... 1e-7.

The problem (nondimensional, ``mu = tau = 1``): the unit square in plane strain, rollers on
the left and bottom, ``lam = 1``, isotropic growth with ``e* = 0.01``, ``K = 0.1``, Robin
water supply on the right and top (``k_b = 1``, ``psi_b = 0.5``), starting at the turgor 0.5
(in equilibrium with the supply); growth then draws water in from the two walls. One
``tau``. ``--n`` elements a side for the work-precision (default 6: 72 triangles, so that the
dense peers stay affordable), and one run at ``--big`` a side (default 71: 10 082 triangles)
at rtol 1e-6 with the time split into assembly, factorisations and stage solves.

One warm-up run (compiles the kernels), then the best of ``--repeat`` timings. Writes
``benchmarks/results/morphoelastic_workprecision.csv`` and ``morphoelastic.json`` (machine,
versions, the runs, the large run's split).

Run: ``python benchmarks/bench_morphoelastic.py [--n 6] [--big 71] [--quick]``.
"""
from __future__ import annotations

import argparse
import cProfile
import csv
import json
import os
import platform
import pstats
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg as sla  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from continuum import meshes  # noqa: E402
from continuum.morphoelastic import MorphoelasticField  # noqa: E402

OUT = Path(__file__).resolve().parent / "results"
T_EVAL = np.array([0.0, 0.25, 0.5, 0.75, 1.0])


def build(n):
    mesh = meshes.rectangle(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
    return MorphoelasticField(mesh, mu=1.0, lam=1.0, tau=1.0, e_star=0.01, K=0.1,
                              water={"right": ("robin", 1.0, 0.5), "top": ("robin", 1.0, 0.5)},
                              mechanics={"left": "symmetry", "bottom": "symmetry"})


def rodas(f, rtol):
    r = f.simulate((0.0, 1.0), t_eval=T_EVAL, rtol=rtol, p0=0.5)
    return r.displacement, r.stats


def scipy_peer(f, rtol, method):
    """The same semi-discretisation as an ODE in z = (w, G) for solve_ivp."""
    y0 = f.initial_state(p0=0.5)
    y0, _ = f._newton(y0)
    na = f.n_alg
    z_idx = np.arange(f.o_w, f.o_e)
    state = dict(y=y0.copy(), nfev=0, njev=0)

    def full(z):
        y = state["y"].copy()
        y[z_idx] = z
        y, _ = f._newton(y, tol=1e-12)
        state["y"] = y
        return y

    def rhs(t, z):
        state["nfev"] += 1
        y = full(z)
        return f.residual(y)[0][z_idx]

    def jac(t, z):
        state["njev"] += 1
        y = full(z)
        J = f.residual(y, jacobian=True)[2].full().tocsc()
        Jxx = J[:na, :na].toarray()
        Jxz = J[:na][:, z_idx].toarray()
        Jzx = J[z_idx][:, :na].toarray()
        Jzz = J[z_idx][:, z_idx].toarray()
        return Jzz - Jzx @ sla.solve(Jxx, Jxz)

    sol = solve_ivp(rhs, (0.0, 1.0), y0[z_idx], method=method, t_eval=T_EVAL, rtol=rtol,
                    atol=1e-3 * rtol * np.maximum(np.abs(y0[z_idx]), 1e-3), jac=jac)
    nv = f.mesh.nvertices
    disp = []
    for k in range(sol.t.size):
        y = full(sol.y[:, k])
        u = f._split(y)[0]
        disp.append(np.stack([u[f.disc.bu.nodal_dofs[c]] for c in range(f.dim)], axis=1)[:nv])
    return np.array(disp), dict(steps=int(sol.t.size), nfev=state["nfev"], njev=state["njev"],
                                success=bool(sol.success))


def best_time(fun, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fun()
        best = min(best, time.perf_counter() - t)
    return best, out


def error(disp, ref):
    return float(np.max(np.abs(disp - ref)) / np.max(np.abs(ref)))


def split_big(n, rtol):
    f = build(n)
    f.simulate((0.0, 0.01), t_eval=[0.0, 0.01], rtol=1e-3, p0=0.5)   # warm-up
    prof = cProfile.Profile()
    t = time.perf_counter()
    prof.enable()
    r = f.simulate((0.0, 1.0), t_eval=[0.0, 0.5, 1.0], rtol=rtol, p0=0.5)
    prof.disable()
    total = time.perf_counter() - t
    st = pstats.Stats(prof).stats

    def cum(name, file=""):
        """Cumulative seconds of the functions called ``name`` (in files matching)."""
        return sum(v[3] for k, v in st.items() if k[2] == name and file in k[0])
    return dict(triangles=int(f.mesh.t.shape[1]), unknowns=int(f.n_y), rtol=rtol,
                seconds=total, steps=r.stats["steps"], rejected=r.stats["rejected_steps"],
                assembly_seconds=cum("evaluate", "_morpho_assembly"),
                stage_matrix_seconds=cum("__init__", "morphoelastic.py"),
                factorisation_seconds=cum("splu"),
                stage_solve_seconds=cum("solve", "morphoelastic.py"),
                water_balance_error=r.stats["water_balance_error"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=6)
    ap.add_argument("--big", type=int, default=71)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    rodas_tols = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
    peer_tols = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7]
    if args.quick:
        rodas_tols, peer_tols, args.big, args.repeat = [1e-3, 1e-5, 1e-7], [1e-3, 1e-5], 0, 1
    f = build(args.n)
    rodas(f, 1e-3)                                   # warm-up: compiles the kernels
    ref, _ = rodas(f, 1e-10)
    rows = []
    for tol in rodas_tols:
        sec, (disp, stats) = best_time(lambda: rodas(f, tol), args.repeat)
        rows.append(dict(method="rodas4", rtol=tol, seconds=sec, error=error(disp, ref),
                         steps=stats["steps"], jacobians=stats["jacobian_evaluations"]))
        print(rows[-1], flush=True)
    for method in ("BDF", "Radau"):
        for tol in peer_tols:
            sec, (disp, stats) = best_time(lambda: scipy_peer(f, tol, method), 1)
            rows.append(dict(method=method, rtol=tol, seconds=sec, error=error(disp, ref),
                             steps=stats["nfev"], jacobians=stats["njev"]))
            print(rows[-1], flush=True)
    OUT.mkdir(exist_ok=True)
    suffix = "_quick" if args.quick else ""
    with open(OUT / f"morphoelastic_workprecision{suffix}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    meta = dict(machine=dict(platform=platform.platform(), cpu_count=os.cpu_count(),
                             processor=platform.processor(),
                             load_average=os.getloadavg()),
                versions=dict(numpy=np.__version__, scipy=scipy.__version__),
                problem=dict(n=args.n, triangles=int(f.mesh.t.shape[1]), unknowns=int(f.n_y)),
                runs=rows)
    if args.big:
        meta["large_run"] = split_big(args.big, 1e-6)
        print(meta["large_run"], flush=True)
    (OUT / f"morphoelastic{suffix}.json").write_text(json.dumps(meta, indent=2, default=str))


if __name__ == "__main__":
    main()
