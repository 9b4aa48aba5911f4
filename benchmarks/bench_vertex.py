"""Vertex model: work-precision against an independent formulation, and cost at 1e3 cells.

1. *Work-precision* on small honeycombs (6 x 6 and 10 x 10 cells) with a stiffness step
   (``Y`` halves across the middle), water supplied through the outer walls and threshold
   growth, over one ``tau``: :class:`cellnet.VertexTissue` (Rodas4 on the index-1 DAE, one
   sparse LU per step) against scipy's ``solve_ivp`` Radau on the same model written as an
   ODE in ``(V, L)`` whose right-hand side solves the equilibrium ``(x, p)`` by Newton at every
   call (warm-started, to 1e-12), with the exact reduced Jacobian
   ``J_dd - J_da J_aa^-1 J_ad`` (implicit function theorem) so that Radau does not difference.
   Error: the largest relative error of the volumes and rest lengths at ``t = tau`` against a
   VertexTissue run at rtol 1e-11 (Radau at rtol 1e-11 is checked against the same
   reference and reported).
2. *Scale*: a 32 x 32 honeycomb (1024 cells) over one ``tau`` at rtol 1e-6, and the network
   model (:class:`cellnet.Tissue`) on the same lattice with the mapped parameters
   (``E = Y/(2 sqrt(3) a)``) side by side: run time, steps and cost per cell per step.
   ``--large`` adds 100 x 100 (1e4 cells).

One warm-up run, the best of ``--repeat`` timings; machine, versions and load averages saved
with the tables in ``benchmarks/results/vertex_*.csv`` and ``vertex.json``, the figure in
``vertex_work_precision.png``.

    OPENBLAS_NUM_THREADS=1 nice -n 19 python benchmarks/bench_vertex.py          # ~3 min
    python benchmarks/bench_vertex.py --quick                                     # ~40 s
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import sys
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np
import scipy
import scipy.sparse.linalg as spla
from scipy.integrate import solve_ivp

import cellnet
from cellnet import vertex as vx

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")
STRAIN0 = 0.05


def scene(nx, ny):
    """A honeycomb with a stiffness step, water from the rim, threshold growth."""
    cx = cellnet.hex_lattice(nx, ny, spacing=np.sqrt(3.0)).geometry
    x_mid = 0.5 * np.sqrt(3.0) * (nx + 0.5)
    params = dict(Y=lambda m: np.where(m[:, 0] < x_mid, 1.0, 0.5), tau=1.0, e_star=0.01,
                  kappa=1.0, kappa_outer=1.0, psi_outer=0.05, pi=0.0)
    return cx, params


class NewtonODE:
    """The vertex model as an ODE in ``(V, L)``: Newton on ``(x, p)`` inside every call."""

    def __init__(self, model):
        self.model = model
        cx = model.complex
        X = cx.vertices
        l0 = np.hypot(*(X[cx.wall_vertices[:, 1]] - X[cx.wall_vertices[:, 0]]).T)
        self.asm = model._setup(X, model._osmolyte_values(model.volume))
        self.y = self.asm.state(X, np.zeros(cx.n_cells), model.volume, l0 / (1 + STRAIN0))
        self.y[self.asm.oP:self.asm.oP + cx.n_cells] = vx._pressure_guess(self.asm, self.y)
        vx._newton(self.asm, self.y, tol=1e-12, max_iterations=50, t=None, where="start")
        self.z0 = self.y[self.asm.oV:].copy()
        self.newton = 0
        self.calls = 0

    def _solve(self, z):
        a = self.asm
        self.y[a.oV:] = z
        self.newton += vx._newton(a, self.y, tol=1e-12, max_iterations=50, t=None,
                                  where="rhs")
        self.calls += 1

    def rhs(self, t, z):
        self._solve(z)
        F, _ = self.asm.residual(self.y)
        return F[self.asm.oV:].copy()

    def jac(self, t, z):
        self._solve(z)
        a = self.asm
        J = a.matrix(a.jacobian(self.y)).tocsc()
        na = a.na
        Jaa, Jad = J[:na, :na], J[:na, na:].toarray()
        Jda, Jdd = J[na:, :na], J[na:, na:].toarray()
        return Jdd - Jda @ vx._factor(Jaa).solve(Jad)


def run_vertex(model, rtol, t_end=1.0):
    res = model.simulate((0.0, t_end), strain0=STRAIN0, t_eval=[t_end], rtol=rtol)
    return res.volume[-1], res.rest_length[-1], res.stats


def run_radau(model, rtol, t_end=1.0):
    ode = NewtonODE(model)
    nc = model.complex.n_cells
    scale = np.concatenate([np.full(nc, np.mean(model.volume)), np.full(
        model.complex.n_walls, np.mean(ode.z0[nc:]))])
    sol = solve_ivp(ode.rhs, (0.0, t_end), ode.z0, method="Radau", rtol=rtol,
                    atol=1e-3 * rtol * scale, jac=ode.jac)
    if not sol.success:
        raise RuntimeError(sol.message)
    z = sol.y[:, -1]
    return z[:nc], z[nc:], dict(steps=int(sol.t.size - 1), rhs=sol.nfev, jac=sol.njev,
                                newton=ode.newton)


def best_time(fn, repeat):
    fn()  # warm-up
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def error(V, L, V_ref, L_ref):
    return float(max(np.max(np.abs(V / V_ref - 1)), np.max(np.abs(L / L_ref - 1))))


def work_precision(sizes, rtols, repeat):
    rows = []
    for nx in sizes:
        cx, params = scene(nx, nx)
        model = vx.VertexTissue(cx, **params)
        V_ref, L_ref, _ = run_vertex(model, 1e-11)
        Vr, Lr, _ = run_radau(model, 1e-11)
        rows.append(dict(cells=nx * nx, method="radau-check", rtol=1e-11,
                         error=error(Vr, Lr, V_ref, L_ref), seconds=np.nan, steps=0))
        for rtol in rtols:
            for method, fn in (("vertex-rodas4", run_vertex), ("radau-newton", run_radau)):
                sec, (V, L, st) = best_time(lambda: fn(model, rtol), repeat)
                rows.append(dict(cells=nx * nx, method=method, rtol=rtol,
                                 error=error(V, L, V_ref, L_ref), seconds=sec,
                                 steps=st["steps"]))
                print(rows[-1], flush=True)
    return rows


def scale(sides, repeat):
    rows = []
    for nx in sides:
        cx, params = scene(nx, nx)
        model = vx.VertexTissue(cx, **params)
        sec, (_, _, st) = best_time(lambda: run_vertex(model, 1e-6), repeat)
        n = nx * nx
        rows.append(dict(model="vertex", cells=n, unknowns=st["unknowns"], seconds=sec,
                         steps=st["steps"], rejected=st["rejected_steps"],
                         us_per_cell_step=1e6 * sec / (n * st["steps"])))
        print(rows[-1], flush=True)
        side = 1.0
        x_mid = 0.5 * np.sqrt(3.0) * (nx + 0.5)
        net = cellnet.hex_lattice(nx, nx, spacing=np.sqrt(3.0) * side / (1 + STRAIN0))
        E = lambda pos: np.where(pos[:, 0] < x_mid, 1.0, 0.5) / (2 * np.sqrt(3.0) * side)
        tissue = cellnet.Tissue(net, E=E, tau=1.0, eps_star=0.02, kappa=1.0,
                                kappa_outer=1.0, psi_outer=0.05)
        eps_A0 = (1 + STRAIN0) ** 2 - 1

        def network():
            return tissue.simulate((0.0, 1.0), strain0=eps_A0, t_eval=[1.0], rtol=1e-6)

        sec, res = best_time(network, repeat)
        st = res.stats
        rows.append(dict(model="network", cells=n, unknowns=2 * n, seconds=sec,
                         steps=st["steps"], rejected=st["rejected_steps"],
                         us_per_cell_step=1e6 * sec / (n * st["steps"])))
        print(rows[-1], flush=True)
    return rows


def write_csv(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for cells in sorted({r["cells"] for r in rows}):
        for method, marker in (("vertex-rodas4", "o-"), ("radau-newton", "s--")):
            sel = [r for r in rows if r["cells"] == cells and r["method"] == method]
            ax.loglog([r["error"] for r in sel], [r["seconds"] for r in sel], marker,
                      label=f"{method}, {cells} cells")
    ax.set_xlabel("max relative error of V, L at t = tau")
    ax.set_ylabel("run time (s)")
    ax.set_title("Vertex model work-precision (honeycomb, stiffness step)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--large", action="store_true", help="add 1e4 cells to the scale study")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    os.makedirs(RESULTS, exist_ok=True)
    sizes = [6] if args.quick else [6, 10]
    rtols = [1e-3, 1e-5, 1e-7] if args.quick else [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9]
    repeat = 1 if args.quick else args.repeat
    wp = work_precision(sizes, rtols, repeat)
    sc = scale([16] if args.quick else ([32, 100] if args.large else [32]), repeat)
    write_csv(os.path.join(RESULTS, "vertex_work_precision.csv"), wp)
    write_csv(os.path.join(RESULTS, "vertex_scale.csv"), sc)
    plot([r for r in wp if r["method"] != "radau-check"],
         os.path.join(RESULTS, "vertex_work_precision.png"))
    meta = dict(machine=platform.machine(), processor=platform.processor(),
                python=sys.version.split()[0], numpy=np.__version__, scipy=scipy.__version__,
                cellnet=cellnet.__version__, loadavg=os.getloadavg(), quick=args.quick,
                repeat=repeat, blas_threads=os.environ.get("OPENBLAS_NUM_THREADS"))
    with open(os.path.join(RESULTS, "vertex.json"), "w") as f:
        json.dump(meta, f, indent=2)
    return dict(work_precision=wp, scale=sc)


if __name__ == "__main__":
    main()
