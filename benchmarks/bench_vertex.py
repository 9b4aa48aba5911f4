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
   ``--large`` adds 100 x 100 (1e4 cells). The vertex rows carry the per-step split that
   the run records (``analysis_s`` once per topology; assembly, factorisation and solves in
   ms per tried step; the share of the rest: Newton at the start and at the outputs,
   residuals, step control).
3. *Stage*: one stage matrix (numeric LU and the six Rodas4 solves) on the same lattices,
   the former path (scipy reduction and SuperLU's own minimum-degree ordering every step)
   against the present one (pattern and METIS ordering once per topology), alternated in
   one process: the ratio, the fill per reduced unknown and the agreement of the solutions.

One warm-up run, the best of ``--repeat`` timings; machine, versions and load averages saved
with the tables in ``benchmarks/results/vertex_*.csv`` (``work_precision``, ``scale``,
``stage``) and ``vertex.json`` (``vertex_scale.json`` with ``--only scale``), the figure in
``vertex_work_precision.png``.

    OPENBLAS_NUM_THREADS=1 nice -n 19 python benchmarks/bench_vertex.py          # ~3 min
    python benchmarks/bench_vertex.py --quick                                     # ~40 s
    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_vertex.py --only scale --large --repeat 1
                                                       # 1e3 and 1e4 cells, ~1 min idle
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
import scipy.sparse as sp
from scipy.integrate import solve_ivp

import cellnet
from cellnet.vertex.assembly import _factor
from cellnet.vertex.model import VertexTissue
from cellnet.vertex.stepper import _newton, _pressure_guess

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
        self.y[self.asm.oP:self.asm.oP + cx.n_cells] = _pressure_guess(self.asm, self.y)
        _newton(self.asm, self.y, tol=1e-12, max_iterations=50, t=None, where="start")
        self.z0 = self.y[self.asm.oV:].copy()
        self.newton = 0
        self.calls = 0

    def _solve(self, z):
        a = self.asm
        self.y[a.oV:] = z
        self.newton += _newton(a, self.y, tol=1e-12, max_iterations=50, t=None,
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
        return Jdd - Jda @ _factor(Jaa).solve(Jad)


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
        model = VertexTissue(cx, **params)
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
        model = VertexTissue(cx, **params)
        sec, (_, _, st) = best_time(lambda: run_vertex(model, 1e-6), repeat)
        n = nx * nx
        tried = st["steps"] + st["rejected_steps"]
        rows.append(dict(model="vertex", cells=n, unknowns=st["unknowns"], seconds=sec,
                         steps=st["steps"], rejected=st["rejected_steps"],
                         us_per_cell_step=1e6 * sec / (n * st["steps"]),
                         analysis_s=st["analysis_seconds"],
                         assembly_ms_per_step=1e3 * st["assembly_seconds"] / tried,
                         factor_ms_per_step=1e3 * st["factor_seconds"] / tried,
                         solve_ms_per_step=1e3 * st["solve_seconds"] / tried,
                         rest_share=1.0 - (st["analysis_seconds"] + st["assembly_seconds"]
                                           + st["factor_seconds"] + st["solve_seconds"])
                         / st["run_seconds"]))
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


def stage_split(sides, repeat):
    """One stage matrix (factorisation and the six Rodas4 solves) on the initial state, the
    former path (scipy reduction and SuperLU's minimum-degree ordering at every step) and
    the present one (pattern and METIS ordering once, numeric LU only), alternated in this
    process so that the ratio survives a loaded machine."""
    rows = []
    for nx in sides:
        cx, params = scene(nx, nx)
        ode = NewtonODE(VertexTissue(cx, **params))
        asm, y = ode.asm, ode.y
        data = asm.jacobian(y)
        S = 100.0 * asm._mass_data - data  # sigma = 1 / (h gamma) for h ~ 4e-2 tau
        b = np.random.default_rng(0).standard_normal(asm.N)
        pattern = asm.stages(True)
        analysis = pattern.analysis_seconds  # built by the initial Newton solve

        def former():
            R = asm.matrix(S).tocsr()
            na = asm.na
            d_inv = 1.0 / R[na:, na:].diagonal()
            S_ad, S_da = R[:na, na:], R[na:, :na]
            lu = _factor(R[:na, :na] - S_ad @ sp.diags(d_inv) @ S_da)
            for _ in range(6):
                k_a = lu.solve(b[:na] - S_ad @ (d_inv * b[na:]))
                k = np.concatenate([k_a, d_inv * (b[na:] - S_da @ k_a)])
            return k, lu

        def present():
            lu = pattern.stage(S)
            for _ in range(6):
                k = lu.solve(b)
            return k, lu.lu

        times = {"former": [], "present": []}
        out = {}
        for _ in range(max(repeat, 2)):
            for name, fn in (("former", former), ("present", present)):
                t = time.perf_counter()
                out[name] = fn()
                times[name].append(time.perf_counter() - t)
        k_f, lu_f = out["former"]
        k_p, lu_p = out["present"]
        row = dict(cells=nx * nx, unknowns=asm.N, reduced=asm.na, analysis_once_s=analysis,
                   former_ms=1e3 * min(times["former"]), present_ms=1e3 * min(times["present"]),
                   fill_former=(lu_f.L.nnz + lu_f.U.nnz) / asm.na,
                   fill_present=(lu_p.L.nnz + lu_p.U.nnz) / asm.na,
                   agree=float(np.max(np.abs(k_f - k_p)) / np.max(np.abs(k_f))))
        row["speedup"] = row["former_ms"] / row["present_ms"]
        rows.append(row)
        print(row, flush=True)
    return rows


class Pardiso:
    """MKL PARDISO (pypardiso, the ``bench`` extra) on one matrix pattern: the analysis
    (phase 11) once, then the numeric factorisation (phase 22) and solves (phase 33) timed
    apart, as the integrator would use them. ``mtype`` 11 (real unsymmetric) takes the whole
    matrix, -2 (real symmetric indefinite) its upper triangle."""

    def __init__(self, A, mtype):
        from pypardiso import PyPardisoSolver

        self.mtype = mtype
        self.A = self._form(A)
        self.solver = PyPardisoSolver(mtype=mtype)
        self.solver._check_A(self.A)
        self.solver.set_phase(11)
        self.solver._call_pardiso(self.A, np.zeros(self.A.shape[0]))

    def _form(self, A):
        """CSR with every diagonal entry stored (PARDISO needs them, zero or not)."""
        T = (sp.triu(A) if self.mtype == -2 else sp.csr_matrix(A)).tocoo()
        n = A.shape[0]
        A = sp.csr_matrix((np.concatenate([T.data, np.zeros(n)]),
                           (np.concatenate([T.row, np.arange(n)]),
                            np.concatenate([T.col, np.arange(n)]))), shape=(n, n))
        A.sum_duplicates()
        A.sort_indices()
        return A

    def factor(self):
        self.solver.set_phase(22)
        self.solver._call_pardiso(self.A, np.zeros(self.A.shape[0]))

    def solve(self, b):
        self.solver.set_phase(33)
        return self.solver._call_pardiso(self.A, np.ascontiguousarray(b, dtype=float))

    def free(self):
        self.solver.free_memory(everything=True)


def _refined(solve, R, b, scale, R_max, its):
    """``R x = b`` by iterative refinement with ``solve`` (a symmetric factor of the scaled
    symmetric part) to a backward error of 1e-14 (SuperLU's order); the solves are counted
    in ``its``."""
    x = scale * solve(b * scale)
    b_max = np.max(np.abs(b))
    for it in range(1, 30):
        r = b - R @ x
        if np.max(np.abs(r)) <= 1e-14 * (R_max * np.max(np.abs(x)) + b_max):
            break
        x += scale * solve(r * scale)
    its.append(it)
    return x


def _version(name):
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return None


def _reduced_blocks(asm, S):
    """The reduced stage matrix ``R = S_aa - S_ad S_dd^-1 S_da`` (fixed osmolytes: ``S_dd``
    diagonal) on ``(x, p, mu)`` in the assembly's numbering, its symmetric counterpart (the
    ``(p, x)`` block replaced by the transpose of the ``(x, p)`` block, the pressures scaled
    by ``sqrt(d_V)`` so that ``-D_V^-1 Lap`` becomes ``-D_V^-1/2 Lap D_V^-1/2``) and the
    scaling."""
    M = asm.matrix(S).tocsr()
    na, nv, nc = asm.na, asm.nv, asm.nc
    d = M[na:, na:].diagonal()
    R = (M[:na, :na] - M[:na, na:] @ sp.diags(1.0 / d) @ M[na:, :na]).tocsr()
    R.eliminate_zeros()
    p = slice(asm.oP, asm.oP + nc)
    scale = np.ones(na)
    scale[p] = np.sqrt(d[:nc])  # the V rows come first in the differential block
    Rc = R.tocoo()
    is_px = (Rc.row >= asm.oP) & (Rc.row < asm.oP + nc) & (Rc.col < 2 * nv)
    keep = ~is_px
    xp = (Rc.col >= asm.oP) & (Rc.col < asm.oP + nc) & (Rc.row < 2 * nv)
    rows = np.concatenate([Rc.row[keep], Rc.col[xp]])
    cols = np.concatenate([Rc.col[keep], Rc.row[xp]])
    vals = np.concatenate([Rc.data[keep], Rc.data[xp]])
    Rsym = sp.csr_matrix((vals, (rows, cols)), shape=R.shape)
    Dh = sp.diags(scale)
    Rsym = (Dh @ Rsym @ Dh).tocsr()
    return R, Rsym, scale


def structure(sides, repeat):
    """The vertex stage system in the structure it has (issue 24 item 1), measured: the
    reduced stage matrix ``R`` (``(V, L)`` eliminated) factorised as it is now (SuperLU,
    METIS order once, numeric LU each step) and by PARDISO as the unsymmetric matrix it is
    (mtype 11), against the symmetric indefinite route: PARDISO's LDL^T (mtype -2) of the
    symmetric saddle-point part ``R_sym`` (the mechanics ``[[H', -B^T], [-B, -D^-1 Lap]]``,
    pressures scaled), with the unsymmetric rest (the water flux's dependence on the wall
    lengths, ``D^-1 dF_V/dx``) left to iterative refinement ``x += R_sym^-1 (b - R x)`` to a
    relative residual of 1e-13. One numeric factorisation and six solves each, the best of
    ``repeat`` alternated in one process; the fill, the refinement iterations per solve and
    the agreement of the solutions with SuperLU's (relative, max norm; the backward error
    each reaches is ~1e-14, the saddle point's condition number sets the forward error).
    ``own_sym``: the project's up-looking LDL^T with pivots of either sign and no pivoting
    (:class:`cellnet.numerics._ldl.IndefiniteLDL`) on the same symmetric part with the
    rigid-motion rows as an augmented Lagrangian, the same refinement."""
    rows = []
    for nx in sides:
        cx, params = scene(nx, nx)
        ode = NewtonODE(VertexTissue(cx, **params))
        asm, y = ode.asm, ode.y
        data = asm.jacobian(y)
        S = 100.0 * asm._mass_data - data  # sigma = 1 / (h gamma) for h ~ 4e-2 tau
        rng = np.random.default_rng(0)
        B = rng.standard_normal((6, asm.N))
        pattern = asm.stages(True)
        R, Rsym, scale = _reduced_blocks(asm, S)
        na = asm.na
        M = asm.matrix(S).tocsr()
        d_inv = 1.0 / M[na:, na:].diagonal()
        S_ad = M[:na, na:]
        Bred = [b[:na] - S_ad @ (d_inv * b[na:]) for b in B]  # what R x = b_red solves
        R_max = abs(R).max()
        asym = sp.linalg.norm(R - (sp.diags(1.0 / scale) @ Rsym @ sp.diags(1.0 / scale))
                              ) / sp.linalg.norm(R)
        unsym = Pardiso(R, 11)
        sym = Pardiso(Rsym, -2)
        # the rigid-motion rows C x = r0 added to the force rows with a weight rho (an
        # augmented Lagrangian: the same solution, and H' + rho C^T C has no rigid modes)
        nx2 = 2 * asm.nv
        C = sp.csr_matrix((asm.cval.ravel(), (np.repeat(np.arange(3), 2), asm.cidx.ravel())),
                          shape=(3, na))
        rho = float(abs(R[:nx2, :nx2].diagonal()).max())
        aug = rho * (C.T @ C).tocsr()
        R_aug = (R + aug).tocsr()
        from cellnet.numerics._ldl import IndefiniteLDL

        sym_aug = sp.triu(Rsym + aug).tocoo()
        own = IndefiniteLDL(sym_aug.row, sym_aug.col, na, last=np.arange(asm.oM, asm.oM + 3))
        mu = slice(asm.oM, asm.oM + 3)
        refine_its = []
        own_its = []
        own_status = []

        factor_s = {}

        def superlu():
            t = time.perf_counter()
            lu = pattern.stage(S)
            factor_s.setdefault("superlu", []).append(time.perf_counter() - t)
            return [lu.solve(b)[:na] for b in B], lu.lu

        def pardiso_unsym():
            t = time.perf_counter()
            unsym.factor()
            factor_s.setdefault("pardiso_unsym", []).append(time.perf_counter() - t)
            # the same reduced right-hand sides as the present path
            return [unsym.solve(b) for b in Bred], None

        def pardiso_sym():
            t = time.perf_counter()
            sym.factor()
            factor_s.setdefault("pardiso_sym", []).append(time.perf_counter() - t)
            return [_refined(sym.solve, R, b, scale, R_max, refine_its) for b in Bred], None

        def own_sym():
            t = time.perf_counter()
            own_status.append(own.factor(sym_aug.data))
            factor_s.setdefault("own_sym", []).append(time.perf_counter() - t)
            if own_status[-1] >= 0:
                return [np.full(na, np.nan) for _ in Bred], None
            # the mu rows read -C k = b_mu: rho C^T (C k + b_mu) = 0 added to the force rows
            return [_refined(own.solve, R_aug, b - rho * (C.T @ b[mu]), scale, R_max, own_its)
                    for b in Bred], None

        times = {name: [] for name in ("superlu", "pardiso_unsym", "pardiso_sym", "own_sym")}
        out = {}
        for _ in range(max(repeat, 2)):
            for name, fn in (("superlu", superlu), ("pardiso_unsym", pardiso_unsym),
                             ("pardiso_sym", pardiso_sym), ("own_sym", own_sym)):
                t = time.perf_counter()
                out[name] = fn()
                times[name].append(time.perf_counter() - t)
        xs_ref, lu = out["superlu"]
        row = dict(cells=nx * nx, reduced=na, nnz_R=R.nnz,
                   asymmetry=float(asym), fill_superlu=(lu.L.nnz + lu.U.nnz) / na,
                   pardiso_unsym_fill=int(unsym.solver.iparm[17]) / na,
                   pardiso_sym_fill=int(sym.solver.iparm[17]) / na,
                   refinement_per_solve=float(np.mean(refine_its)),
                   own_sym_fill=own.fill, own_sym_failed_column=int(own_status[-1]),
                   own_sym_negative_pivots=own.negative_pivots,
                   own_sym_refinement_per_solve=float(np.mean(own_its)) if own_its else None)
        for name in times:
            row[f"{name}_ms"] = 1e3 * min(times[name])
            row[f"{name}_factor_ms"] = 1e3 * min(factor_s[name])
            if name != "superlu":
                xs = out[name][0]
                row[f"{name}_agree"] = float(max(np.max(np.abs(a - b)) / np.max(np.abs(b))
                                                 for a, b in zip(xs, xs_ref)))
        row["pardiso_unsym_over_superlu"] = row["pardiso_unsym_ms"] / row["superlu_ms"]
        row["pardiso_sym_over_superlu"] = row["pardiso_sym_ms"] / row["superlu_ms"]
        unsym.free()
        sym.free()
        rows.append(row)
        print(row, flush=True)
    return rows


def solvers(sides, repeat):
    """One tau of the scene at rtol 1e-6 with each vertex stage solver (``solver=``:
    ``superlu``, the reduced LU now, and ``ldl``, the symmetric saddle point's L D L^T with
    refinement), alternated in one process, the best of each: wall time, the split, the
    refinement solves and the largest difference of the two runs' volumes."""
    rows = []
    for nx in sides:
        cx, params = scene(nx, nx)
        model = VertexTissue(cx, **params)
        model.simulate((0.0, 0.01), t_eval=[0.01], solver="ldl")  # compile
        best, runs = {}, {}
        for _ in range(max(repeat, 1)):
            for solver in ("superlu", "ldl"):
                t = time.perf_counter()
                res = model.simulate((0.0, 1.0), strain0=STRAIN0, rtol=1e-6, t_eval=[1.0],
                                     solver=solver)
                sec = time.perf_counter() - t
                if sec < best.get(solver, np.inf):
                    best[solver], runs[solver] = sec, res
        for solver, res in runs.items():
            st = res.stats
            tried = st["steps"] + st["rejected_steps"]
            rows.append(dict(cells=nx * nx, solver=solver, seconds=best[solver],
                             steps=st["steps"], rejected=st["rejected_steps"],
                             factor_ms_per_step=1e3 * st["factor_seconds"] / tried,
                             solve_ms_per_step=1e3 * st["solve_seconds"] / tried,
                             refinement_per_stage_solve=st["refinement_solves"]
                             / max(st["linear_solves"], 1),
                             max_volume_difference=float(np.max(np.abs(
                                 res.volume - runs["superlu"].volume))
                                 / np.max(np.abs(runs["superlu"].volume)))))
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
    ap.add_argument("--only", choices=("all", "work_precision", "scale", "structure",
                                       "solvers"),
                    default="all", help="scale: the scale and stage studies only; "
                    "structure: the stage system's factorisations against PARDISO")
    args = ap.parse_args(argv)
    os.makedirs(RESULTS, exist_ok=True)
    sizes = [6] if args.quick else [6, 10]
    rtols = [1e-3, 1e-5, 1e-7] if args.quick else [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9]
    repeat = 1 if args.quick else args.repeat
    wp = (work_precision(sizes, rtols, repeat) if args.only in ("all", "work_precision")
          else [])
    sides = [16] if args.quick else ([32, 100] if args.large else [32])
    if args.only == "solvers":
        rows = solvers(sides, repeat)
        write_csv(os.path.join(RESULTS, "vertex_solvers.csv"), rows)
        return dict(solvers=rows)
    if args.only == "structure":
        rows = structure(sides, repeat)
        write_csv(os.path.join(RESULTS, "vertex_structure.csv"), rows)
        meta = dict(machine=platform.machine(), python=sys.version.split()[0],
                    numpy=np.__version__, scipy=scipy.__version__, loadavg=os.getloadavg(),
                    repeat=repeat, blas_threads=os.environ.get("OPENBLAS_NUM_THREADS"),
                    mkl_threads=os.environ.get("MKL_NUM_THREADS"),
                    pypardiso=_version("pypardiso"), mkl=_version("mkl"))
        with open(os.path.join(RESULTS, "vertex_structure.json"), "w") as f:
            json.dump(meta, f, indent=2)
        return dict(structure=rows)
    sc, st = [], []
    if args.only != "work_precision":
        sc = scale(sides, repeat)
        st = stage_split(sides, repeat)
        write_csv(os.path.join(RESULTS, "vertex_scale.csv"), sc)
        write_csv(os.path.join(RESULTS, "vertex_stage.csv"), st)
    if wp:
        write_csv(os.path.join(RESULTS, "vertex_work_precision.csv"), wp)
        plot([r for r in wp if r["method"] != "radau-check"],
             os.path.join(RESULTS, "vertex_work_precision.png"))
    meta = dict(machine=platform.machine(), processor=platform.processor(),
                python=sys.version.split()[0], numpy=np.__version__, scipy=scipy.__version__,
                cellnet=cellnet.__version__, loadavg=os.getloadavg(), quick=args.quick,
                only=args.only, repeat=repeat, blas_threads=os.environ.get("OPENBLAS_NUM_THREADS"))
    name = "vertex.json" if args.only == "all" else f"vertex_{args.only}.json"
    with open(os.path.join(RESULTS, name), "w") as f:
        json.dump(meta, f, indent=2)
    return dict(work_precision=wp, scale=sc, stage=st)


if __name__ == "__main__":
    main()
