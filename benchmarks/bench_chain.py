"""Work-precision benchmark of a chain of Lockhart cells: cellnet against scipy.

Problem (nondimensional: E0 = 1, tau = 1, cell length l = 1), the network model of docs/theory/network.rst:
a chain of ``n`` cells with a stiffness step in the middle (``E = 1`` for ``x < n/2``,
``E = 0.7`` beyond), ``L_h/l = 100`` (``kappa = 1e4``), bulk supply ``k = 1``,
``psi* = 0.05``, ``pi = 0``, ``eps* = 0``, linear growth, initial strain ``0.03``, grown over
one ``tau`` (``t_span = (0, 1)``, output at ``t = 1`` only).

Error of a run: ``max_i |V_i - V_ref,i| / V_ref,i`` at ``t = 1``; ``V_ref`` is cellnet at
``rtol = 1e-11``, checked against scipy's Radau at ``rtol = 1e-11`` for the smallest ``n``.

Methods, all in the same process and run (docs/conventions.rst: one warm-up, best of several timings):

- ``cellnet``: ``Tissue.simulate`` (compiled adaptive Rodas4, tridiagonal solves),
  timed by ``stats['run_seconds']`` (compile time excluded, reported apart);
- ``BDF-fd``, ``Radau-fd``: ``scipy.integrate.solve_ivp`` with ``jac_sparsity`` (finite-difference
  sparse Jacobians, state ``[V, G]``);
- ``BDF-jac``, ``Radau-jac``: the same with the analytic sparse (csc) Jacobian, the strongest
  scipy peer;
- ``LSODA-band``: LSODA with a banded finite-difference Jacobian, state interleaved
  ``[V0, G0, V1, G1, ...]`` (``lband = 2``, ``uband = 3``, verified at start-up).

Run ``python benchmarks/bench_chain.py`` (full, ~20 min on 2 cores) or with ``--quick``
(``n = 1e3, 1e4``, fewer tolerances, ~1-2 min). Writes
``benchmarks/results/chain_work_precision.{csv,json,png}`` (``--out`` to change the folder).
"""
from __future__ import annotations

import os

# single-threaded BLAS/LAPACK unless the caller says otherwise: on a small shared machine
# OpenBLAS threads make scipy's vector norms erratic (a 2e4-element dot product measured at
# 4 us to 1 ms), and cellnet's chain loop is single-threaded too. Set before numpy loads.
BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
for _var in BLAS_THREAD_VARS:
    os.environ.setdefault(_var, "1")

import argparse
import csv
import datetime
import json
import math
import platform
import sys
import time

import numpy as np
import scipy
import scipy.sparse as sp
from scipy.integrate import BDF, LSODA, Radau, solve_ivp

import cellnet
from cellnet.numerics import _kernels as K

# -- the scene -------------------------------------------------------------------------------
E_LEFT, E_RIGHT = 1.0, 0.7
LH_OVER_L = 100.0
KAPPA = LH_OVER_L ** 2          # K = kappa l, L_h = sqrt(K E0 tau) with l = E0 = tau = 1
K_BULK = 1.0
PSI_STAR = 0.05
PI = 0.0
EPS_STAR = 0.0
TAU = 1.0
STRAIN0 = 0.03
T_SPAN = (0.0, 1.0)
T_EVAL = [1.0]
REF_RTOL = 1e-11

# budget rules for scipy (seconds)
SKIP_IF_SMALLER_TOOK = 60.0
SKIP_IF_ESTIMATE = 120.0


def stiffness(n):
    """Per-cell modulus: 1 left of the middle (cell centre x < n/2), 0.7 beyond."""
    x = np.arange(n) + 0.5
    return np.where(x < n / 2, E_LEFT, E_RIGHT)


def make_tissue(n):
    return cellnet.Tissue(cellnet.chain(n), E=stiffness(n), tau=TAU, eps_star=EPS_STAR,
                          kappa=KAPPA, k=K_BULK, psi_star=PSI_STAR, pi=PI, growth="linear")


# -- the same ODE for scipy ------------------------------------------------------------------
class ChainODE:
    """``dV/dt = L psi + k V (psi* - psi)``, ``dG/dt = G (V/G - 1 - eps*)_+ / tau``.

    ``L`` is the chain Laplacian with conductance ``kappa`` per wall (unit wall area), no flux
    at the chain ends, ``psi = E (V/G - 1) - pi``. State ``[V, G]`` (``interleaved=False``) or
    ``[V0, G0, V1, G1, ...]`` (``interleaved=True``, banded Jacobian).
    """

    def __init__(self, n, interleaved=False):
        self.n = n
        self.E = stiffness(n)
        self.c = np.full(n - 1, KAPPA)
        self.interleaved = interleaved
        G0 = np.ones(n)
        V0 = G0 * (1.0 + STRAIN0)
        self.y0 = self.pack(V0, G0)
        self.nfev = 0

    def pack(self, V, G):
        if self.interleaved:
            y = np.empty(2 * self.n)
            y[0::2] = V
            y[1::2] = G
            return y
        return np.concatenate([V, G])

    def unpack(self, y):
        if self.interleaved:
            return y[0::2], y[1::2]
        return y[:self.n], y[self.n:]

    def rhs(self, t, y):
        V, G = self.unpack(y)
        a = V / G
        psi = self.E * (a - 1.0) - PI
        flow = self.c * (psi[1:] - psi[:-1])
        fV = K_BULK * V * (PSI_STAR - psi)
        fV[:-1] += flow
        fV[1:] -= flow
        fG = G * np.maximum(a - 1.0 - EPS_STAR, 0.0) / TAU
        if self.interleaved:
            out = np.empty(2 * self.n)
            out[0::2] = fV
            out[1::2] = fG
            return out
        return np.concatenate([fV, fG])

    def _blocks(self, y):
        """Tridiagonal/diagonal blocks of the Jacobian in the ``[V, G]`` ordering."""
        V, G = self.unpack(y)
        a = V / G
        psi = self.E * (a - 1.0) - PI
        wV = self.E / G                 # dpsi/dV
        wG = -self.E * a / G            # dpsi/dG
        csum = np.zeros(self.n)
        csum[:-1] += self.c
        csum[1:] += self.c
        active = (a - 1.0 - EPS_STAR) > 0.0
        # J_VV = L diag(wV) + diag(k (psi* - psi) - k V wV), J_VG = L diag(wG) - diag(k V wG)
        vv = (self.c * wV[:-1], -csum * wV + K_BULK * (PSI_STAR - psi) - K_BULK * V * wV,
              self.c * wV[1:])
        vg = (self.c * wG[:-1], -csum * wG - K_BULK * V * wG, self.c * wG[1:])
        gv = np.where(active, 1.0 / TAU, 0.0)
        gg = np.where(active, -(1.0 + EPS_STAR) / TAU, 0.0)
        return vv, vg, gv, gg

    def jac(self, t, y):
        """Analytic sparse Jacobian (csc)."""
        vv, vg, gv, gg = self._blocks(y)
        JVV = sp.diags([vv[0], vv[1], vv[2]], [-1, 0, 1], format="csr")
        JVG = sp.diags([vg[0], vg[1], vg[2]], [-1, 0, 1], format="csr")
        J = sp.bmat([[JVV, JVG], [sp.diags(gv), sp.diags(gg)]], format="csc")
        if self.interleaved:
            p = self.permutation()
            J = J[p][:, p].tocsc()
        return J

    def permutation(self):
        """Index map from the interleaved ordering to the ``[V, G]`` one."""
        p = np.empty(2 * self.n, dtype=np.int64)
        p[0::2] = np.arange(self.n)
        p[1::2] = self.n + np.arange(self.n)
        return p

    def sparsity(self):
        """Structural pattern of the Jacobian (csc of ones), the ramp taken as active."""
        n = self.n
        one = np.ones(n)
        tri = sp.diags([one[:-1], one, one[:-1]], [-1, 0, 1])
        S = sp.bmat([[tri, tri], [sp.eye(n), sp.eye(n)]], format="csc")
        if self.interleaved:
            p = self.permutation()
            S = S[p][:, p].tocsc()
        S.data[:] = 1.0
        return S


def counting(base):
    """A subclass of a scipy OdeSolver that counts accepted steps (class attribute)."""

    class Counting(base):
        steps = 0

        def _step_impl(self):
            ok, msg = super()._step_impl()
            if ok:
                type(self).steps += 1
            return ok, msg

    Counting.__name__ = f"Counting{base.__name__}"
    return Counting


SCIPY_METHODS = {
    # label: (solver class, use analytic jac, interleaved state)
    # (run in this order: when the time budget runs out, the finite-difference variants,
    # which cost about as much as the analytic ones, are the ones left out)
    "LSODA-band": (LSODA, False, True),
    "BDF-jac": (BDF, True, False),
    "Radau-jac": (Radau, True, False),
    "BDF-fd": (BDF, False, False),
    "Radau-fd": (Radau, False, False),
}


def run_scipy(label, n, rtol, ode=None):
    base, analytic, interleaved = SCIPY_METHODS[label]
    ode = ode or ChainODE(n, interleaved=interleaved)
    method = counting(base)
    method.steps = 0
    options = {}
    if base is LSODA:
        options.update(lband=2, uband=3)
    elif analytic:
        options.update(jac=ode.jac)
    else:
        options.update(jac_sparsity=ode.sparsity())
    start = time.perf_counter()
    sol = solve_ivp(ode.rhs, T_SPAN, ode.y0, method=method, t_eval=T_EVAL, rtol=rtol,
                    atol=1e-3 * rtol, **options)
    seconds = time.perf_counter() - start
    if not sol.success:
        raise RuntimeError(f"{label} n={n} rtol={rtol:g}: {sol.message}")
    V, _ = ode.unpack(sol.y[:, -1])
    return dict(V=V.copy(), seconds=seconds, steps=method.steps, nfev=sol.nfev,
                njev=sol.njev, nlu=sol.nlu)


def skip_reason(times, label, n, rtol, *, first_size, rtols, budget_left=None):
    """Why a scipy run is not attempted (None: run it).

    ``times[(label, n, rtol)]`` holds the measured seconds. Skipped: a method/rtol not run at
    ``n/10``, or that took more than ``SKIP_IF_SMALLER_TOOK`` there, or whose estimate exceeds
    ``SKIP_IF_ESTIMATE``; the estimate is the time at ``n/10`` times the growth factor
    observed from ``n/100`` to ``n/10`` (at least 10, linear cost). Also skipped: a tighter
    rtol at this ``n`` after a looser one of the same method took ``> SKIP_IF_SMALLER_TOOK``,
    and a run whose estimate exceeds ``budget_left`` (seconds left of ``--budget``).
    """
    for looser in rtols:
        if looser <= rtol:
            break
        t = times.get((label, n, looser))
        if t is not None and t > SKIP_IF_SMALLER_TOOK:
            return f"rtol={looser:g} took {t:.1f} s > {SKIP_IF_SMALLER_TOOK:g} s at this n"
    if n == first_size:
        return None
    prev = times.get((label, n // 10, rtol))
    if prev is None:
        return f"not run at n={n // 10}"
    if prev > SKIP_IF_SMALLER_TOOK:
        return f"took {prev:.1f} s > {SKIP_IF_SMALLER_TOOK:g} s at n={n // 10}"
    prev2 = times.get((label, n // 100, rtol))
    growth = max(10.0, prev / prev2) if prev2 else 10.0
    if growth * prev > SKIP_IF_ESTIMATE:
        return (f"estimated {growth * prev:.0f} s > {SKIP_IF_ESTIMATE:g} s "
                f"({growth:.0f} x {prev:.1f} s at n={n // 10})")
    if budget_left is not None and growth * prev > budget_left:
        return (f"time budget: estimated {growth * prev:.0f} s > {budget_left:.0f} s left "
                f"of --budget")
    return None


def run_cellnet(tissue, rtol):
    res = tissue.simulate(T_SPAN, strain0=STRAIN0, rtol=rtol, t_eval=T_EVAL)
    s = res.stats
    return dict(V=res.volume[-1].copy(), seconds=s["run_seconds"], steps=s["steps"],
                nfev=s["rhs_evaluations"], njev=s["jacobian_evaluations"],
                nlu=s["jacobian_evaluations"], rejected=s["rejected_steps"],
                compile_seconds=s["compile_seconds"],
                water_balance_error=s["water_balance_error"])


def rel_error(V, Vref):
    return float(np.max(np.abs(V - Vref) / Vref))


# -- start-up checks -------------------------------------------------------------------------
def check_rhs(n=1000):
    """Our numpy right-hand side against cellnet's compiled ``network_rhs``."""
    tissue = make_tissue(n)
    V, G = tissue._initial_state(STRAIN0)
    P = tissue._parameter_array(tissue.pi * V)
    fV, fG, psi = np.empty(n), np.empty(n), np.empty(n)
    K.network_rhs(V, G, np.ascontiguousarray(tissue.network.edges),
                  np.ascontiguousarray(tissue.conductance), P, False, False, fV, fG, psi)
    out = {}
    for interleaved in (False, True):
        ode = ChainODE(n, interleaved=interleaved)
        f = ode.rhs(0.0, ode.pack(V, G))
        fV2, fG2 = ode.unpack(f)
        scale = max(np.max(np.abs(fV)), np.max(np.abs(fG)))
        err = max(np.max(np.abs(fV2 - fV)), np.max(np.abs(fG2 - fG))) / scale
        out["interleaved" if interleaved else "blocked"] = float(err)
        if not err <= 1e-14:
            raise AssertionError(f"numpy rhs differs from cellnet network_rhs: {err:.3e}")
    return out


def check_jacobian(n=200):
    """Analytic Jacobian against central differences, the pattern, and LSODA's band."""
    rng = np.random.default_rng(0)
    ode = ChainODE(n)
    V, G = ode.unpack(ode.y0)
    y = ode.pack(V * (1 + 0.01 * rng.random(n)), G * (1 + 0.01 * rng.random(n)))
    J = ode.jac(0.0, y).toarray()
    h = 1e-7
    Jfd = np.empty_like(J)
    for j in range(2 * n):
        e = np.zeros(2 * n)
        e[j] = h
        Jfd[:, j] = (ode.rhs(0, y + e) - ode.rhs(0, y - e)) / (2 * h)
    jac_err = float(np.max(np.abs(J - Jfd)) / np.max(np.abs(J)))
    if not jac_err < 1e-6:
        raise AssertionError(f"analytic Jacobian vs finite differences: {jac_err:.3e}")
    S = ode.sparsity().toarray() != 0
    outside = bool(np.any((np.abs(Jfd) > 1e-9 * np.max(np.abs(J))) & ~S))
    if outside:
        raise AssertionError("finite-difference Jacobian has entries outside jac_sparsity")
    odei = ChainODE(n, interleaved=True)
    rows, cols = odei.sparsity().nonzero()
    lband, uband = int(np.max(rows - cols)), int(np.max(cols - rows))
    Ji = odei.jac(0.0, odei.pack(*ode.unpack(y))).toarray()
    p = odei.permutation()
    perm_err = float(np.max(np.abs(Ji - J[np.ix_(p, p)])))
    if (lband, uband) != (2, 3) or perm_err != 0.0:
        raise AssertionError(f"interleaved Jacobian band ({lband}, {uband}), perm {perm_err}")
    return dict(jacobian_vs_central_differences=jac_err, lband=lband, uband=uband,
                bandwidth=max(lband, uband))


# -- the benchmark ---------------------------------------------------------------------------
#: runs shorter than this are repeated beyond the nominal count (up to MAX_REPEATS) until
#: their timings add up to it: millisecond runs on a shared machine need more samples
MIN_TIMED_TOTAL = 0.5
MAX_REPEATS = 10


def best_of(fn, repeats, runs=None):
    """Best (least time) of ``repeats`` runs, more for very short runs (see MIN_TIMED_TOTAL)."""
    runs = list(runs or [])
    while len(runs) < repeats:
        runs.append(fn())
    if repeats >= 3:
        while (sum(r["seconds"] for r in runs) < MIN_TIMED_TOTAL
               and len(runs) < MAX_REPEATS):
            runs.append(fn())
    best = dict(min(runs, key=lambda r: r["seconds"]))
    best["all_seconds"] = [r["seconds"] for r in runs]
    return best


def scipy_repeats(seconds):
    """Best of 3 for runs under 1 s, of 2 under 5 s, a single timing beyond."""
    if seconds < 1.0:
        return 3
    if seconds < 5.0:
        return 2
    return 1


def reference(n, log):
    """cellnet at ``REF_RTOL`` on the ``n``-cell chain."""
    t0 = time.perf_counter()
    r = run_cellnet(make_tissue(n), REF_RTOL)
    log(f"  reference n={n}: cellnet rtol={REF_RTOL:g}, {r['steps']} steps, "
        f"{time.perf_counter() - t0:.1f} s")
    return r["V"], dict(kind="direct", steps=r["steps"], run_seconds=r["seconds"],
                        compile_seconds=r["compile_seconds"])


def embed(V_core, n):
    """Map a ``core``-cell solution with the step at ``core/2`` onto an ``n``-cell chain.

    Used for the reference above ``--core-n`` cells. Far from the step the chain is uniform
    (the no-flux ends see the same state as the bulk): a disturbance from the step decays like
    ``exp(-q |i - n/2|)`` with ``q ~ 1.4 / L_h`` per cell, below ``1e-30`` across the 5000 cells
    (50 ``L_h``) from the step to the ends of a ``1e4``-cell core. cellnet's max-norm error
    control is set by the step region, so the time steps are the same too. The ``n``-cell
    solution is then the core one with its end cells repeated; ``embedding_check`` in the JSON
    compares this map from ``core/10`` cells against the direct reference at ``core`` cells.
    """
    core = V_core.size
    idx = np.clip(np.arange(n) - n // 2 + core // 2, 0, core - 1)
    return V_core[idx]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="n = 1e3, 1e4, fewer tolerances")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                  "results"))
    ap.add_argument("--max-n", type=int, default=None, help="largest n (default 1e6)")
    ap.add_argument("--budget", type=float, default=1140.0,
                    help="wall-clock seconds for the whole run: a scipy run whose estimate "
                         "exceeds what is left is skipped (0: no budget; default 1140)")
    ap.add_argument("--core-n", type=int, default=100_000,
                    help="largest n whose reference is computed directly (default 1e5)")
    args = ap.parse_args(argv)

    if args.quick:
        sizes = [10**3, 10**4]
        cellnet_rtols = [1e-3, 1e-5, 1e-7, 1e-9]
        scipy_rtols = [1e-3, 1e-5, 1e-7]
    else:
        sizes = [10**3, 10**4, 10**5, 10**6]
        cellnet_rtols = [10.0 ** -e for e in range(3, 10)]
        scipy_rtols = [10.0 ** -e for e in range(3, 9)]
    if args.max_n:
        sizes = [n for n in sizes if n <= args.max_n]
    os.makedirs(args.out, exist_ok=True)
    t_start = time.perf_counter()

    def log(msg):
        print(f"[{time.perf_counter() - t_start:7.1f} s] {msg}", flush=True)

    import numba

    meta = dict(
        benchmark="chain_work_precision",
        date=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        quick=args.quick,
        machine=dict(platform=platform.platform(), processor=platform.processor(),
                     machine=platform.machine(), python=platform.python_version(),
                     cpu_count=os.cpu_count(), cpu_model=_cpu_model()),
        versions=dict(numpy=np.__version__, scipy=scipy.__version__, numba=numba.__version__,
                      cellnet=getattr(cellnet, "__version__", "unknown")),
        NUMBA_NUM_THREADS=int(numba.config.NUMBA_NUM_THREADS),
        NUMBA_NUM_THREADS_env=os.environ.get("NUMBA_NUM_THREADS"),
        blas_threads={v: os.environ.get(v) for v in BLAS_THREAD_VARS},
        load_average_at_start=_loadavg(),
        git_commit=_git_commit(),
        cellnet_source=_cellnet_source(),
        problem=dict(E=f"{E_LEFT} for x < n/2, {E_RIGHT} beyond", kappa=KAPPA,
                     L_h_over_l=LH_OVER_L, k=K_BULK, psi_star=PSI_STAR, pi=PI,
                     eps_star=EPS_STAR, tau=TAU, growth="linear", strain0=STRAIN0,
                     t_span=list(T_SPAN), t_eval=T_EVAL),
        error="max over cells of |V - V_ref| / V_ref at t = 1",
        reference=f"cellnet rtol={REF_RTOL:g} (atol = 1e-3 rtol)",
        timing=("cellnet: stats['run_seconds'] (compile excluded), one warm-up run per n, "
                "best of 3 (best of 2 at n = 1e6); scipy: wall time of solve_ivp, one "
                "warm-up per method, best of 3 below 1 s, of 2 below 5 s, else 1; a best-of-3 "
                f"run is repeated up to {MAX_REPEATS} times until its timings add up to "
                f"{MIN_TIMED_TOTAL} s"),
        scipy_atol="1e-3 rtol",
        skip_rules=(f"skip a scipy method/rtol at a size when it was not run or took "
                    f"> {SKIP_IF_SMALLER_TOOK:g} s at the previous size, or when its time "
                    f"there times the observed growth factor (at least 10) exceeds "
                    f"{SKIP_IF_ESTIMATE:g} s; skip tighter rtols at a size after a looser one "
                    f"took > {SKIP_IF_SMALLER_TOOK:g} s; skip a run whose estimate exceeds "
                    f"the time left of --budget={args.budget:g} s; at n = 1e6 scipy runs "
                    f"every other rtol only"),
    )
    log(f"machine: {meta['machine']}, NUMBA_NUM_THREADS={meta['NUMBA_NUM_THREADS']}")

    # start-up checks
    meta["rhs_check_vs_network_rhs"] = check_rhs(1000)
    meta["jacobian_check"] = check_jacobian(200)
    log(f"rhs check {meta['rhs_check_vs_network_rhs']}, jacobian check {meta['jacobian_check']}")

    rows = []
    skipped = []
    refs = {}
    ref_checks = {}
    compile_seconds = None
    scipy_time = {}  # (label, n, rtol) -> seconds

    core_n = min(args.core_n, max(sizes))
    for n in sizes:
        log(f"n = {n}")
        # -- reference
        if n <= core_n:
            Vref, info = reference(n, log)
            if compile_seconds is None:  # the first simulate() of the process
                compile_seconds = info["compile_seconds"]
        else:
            Vref = embed(refs[core_n], n)
            info = dict(kind=f"embedded from n={core_n}")
            log(f"  reference n={n}: {info['kind']}")
        refs[n] = Vref
        ref_checks.setdefault("references", {})[str(n)] = info
        if n == sizes[0]:
            t0 = time.perf_counter()
            r = run_scipy("Radau-jac", n, REF_RTOL)
            d = rel_error(r["V"], Vref)
            ref_checks["scipy_radau_rtol1e-11_vs_cellnet_ref"] = dict(
                n=n, max_rel_diff=d, radau_steps=r["steps"],
                radau_seconds=time.perf_counter() - t0)
            log(f"  reference check: Radau (analytic jac) rtol=1e-11 vs cellnet: {d:.3e}")
        if n > sizes[0] and n == core_n and n // 10 in refs and n // 10 >= 5000:
            d = rel_error(embed(refs[n // 10], n), Vref)
            ref_checks["embedding_check"] = dict(core=n // 10, n=n, max_rel_diff=d)
            log(f"  embedding check n={n // 10} -> {n}: {d:.3e}")

        # -- cellnet
        tissue = make_tissue(n)
        run_cellnet(tissue, cellnet_rtols[0])  # warm-up
        repeats = 2 if n >= 10**6 else 3
        for rtol in cellnet_rtols:
            r = best_of(lambda: run_cellnet(tissue, rtol), repeats)
            err = rel_error(r["V"], Vref)
            rows.append(dict(method="cellnet", n=n, rtol=rtol, error=err,
                             run_seconds=r["seconds"], steps=r["steps"],
                             ns_per_cell_step=r["seconds"] / (n * r["steps"]) * 1e9,
                             nfev=r["nfev"], njev=r["njev"], nlu=r["nlu"],
                             rejected=r["rejected"], repeats=len(r["all_seconds"]),
                             all_seconds=";".join(f"{s:.4g}" for s in r["all_seconds"])))
            log(f"  cellnet    rtol={rtol:.0e} err={err:.2e} {r['seconds']:.4g} s "
                f"steps={r['steps']} ({rows[-1]['ns_per_cell_step']:.0f} ns/cell/step)")

        # -- scipy
        # at n = 1e6 every other tolerance only (1e-3, 1e-5, 1e-7): each run costs minutes
        rtols_n = scipy_rtols[::2] if n >= 10**6 else scipy_rtols
        for label in SCIPY_METHODS:
            if n == sizes[0]:
                run_scipy(label, n, scipy_rtols[0])  # warm-up (imports, caches)
            for rtol in rtols_n:
                left = args.budget - (time.perf_counter() - t_start) if args.budget else None
                reason = skip_reason(scipy_time, label, n, rtol, first_size=sizes[0],
                                     rtols=rtols_n, budget_left=left)
                if reason:
                    skipped.append(dict(method=label, n=n, rtol=rtol, reason=reason))
                    log(f"  {label:10s} rtol={rtol:.0e} skipped: {reason}")
                    continue
                try:
                    first = run_scipy(label, n, rtol)
                except Exception as exc:  # a failed scipy run is a result, not a crash
                    skipped.append(dict(method=label, n=n, rtol=rtol,
                                        reason=f"failed: {exc}"))
                    log(f"  {label:10s} rtol={rtol:.0e} FAILED: {exc}")
                    continue
                rep = scipy_repeats(first["seconds"])
                r = best_of(lambda: run_scipy(label, n, rtol), rep, runs=[first])
                rep = len(r["all_seconds"])
                scipy_time[(label, n, rtol)] = r["seconds"]
                err = rel_error(r["V"], Vref)
                rows.append(dict(method=label, n=n, rtol=rtol, error=err,
                                 run_seconds=r["seconds"], steps=r["steps"],
                                 ns_per_cell_step=r["seconds"] / (n * r["steps"]) * 1e9,
                                 nfev=r["nfev"], njev=r["njev"], nlu=r["nlu"],
                                 rejected="", repeats=rep,
                                 all_seconds=";".join(f"{x:.4g}" for x in r["all_seconds"])))
                log(f"  {label:10s} rtol={rtol:.0e} err={err:.2e} {r['seconds']:.4g} s "
                    f"steps={r['steps']} nfev={r['nfev']} x{rep}")

    # -- derived numbers
    ratios = equal_error_ratios(rows)
    log("cold compile in a fresh process with an empty numba cache ...")
    cold = cold_compile_seconds()
    log(f"  compile: {compile_seconds:.2f} s in this process (first simulate), "
        f"cold (empty cache): {cold}")
    meta.update(compile_seconds=compile_seconds,
                compile_seconds_note=("stats['compile_seconds'] of the first simulate() in "
                                      "this process: a compile, or a load from numba's "
                                      "on-disk cache when that is warm; "
                                      "cold_compile_seconds: the same in a fresh process "
                                      "with an empty NUMBA_CACHE_DIR"),
                cold_compile_seconds=cold,
                reference_checks=ref_checks,
                load_average_at_end=_loadavg(),
                skipped=skipped, ratios=ratios, target=target_check(rows),
                total_seconds=time.perf_counter() - t_start)
    csv_path = os.path.join(args.out, "chain_work_precision.csv")
    fields = ["method", "n", "rtol", "error", "run_seconds", "steps", "ns_per_cell_step",
              "nfev", "njev", "nlu", "rejected", "repeats", "all_seconds"]
    with open(csv_path + ".tmp", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for row in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    os.replace(csv_path + ".tmp", csv_path)
    json_path = os.path.join(args.out, "chain_work_precision.json")
    with open(json_path + ".tmp", "w") as fh:
        json.dump(meta, fh, indent=2, default=float)
    os.replace(json_path + ".tmp", json_path)
    plot(rows, os.path.join(args.out, "chain_work_precision.png"), meta)
    log(f"wrote {csv_path}, {json_path} and the PNG")
    print_summary(ratios, meta["target"])
    print()
    print(markdown(rows, ratios, meta))
    return rows, meta


def markdown(rows, ratios, meta):
    """The README's result tables (markdown) from one run."""
    out = []
    methods = ["cellnet"] + list(SCIPY_METHODS)
    sizes = sorted({r["n"] for r in rows})
    out.append("Work-precision runs (time in s, error in parentheses; best timing):\n")
    rtols = sorted({r["rtol"] for r in rows}, reverse=True)
    for n in sizes:
        out.append(f"n = {n:.0e}\n")
        out.append("| rtol | " + " | ".join(methods) + " |")
        out.append("|---" * (len(methods) + 1) + "|")
        for rt in rtols:
            cells = []
            for m in methods:
                r = [x for x in rows if x["n"] == n and x["method"] == m and x["rtol"] == rt]
                sk = [x for x in meta["skipped"] if x["n"] == n and x["method"] == m
                      and x["rtol"] == rt]
                if r:
                    cells.append(f"{r[0]['run_seconds']:.3g} ({r[0]['error']:.1e})")
                elif sk:
                    cells.append("skipped")
                else:
                    cells.append("")
            out.append(f"| {rt:.0e} | " + " | ".join(cells) + " |")
        out.append("")
    out.append("scipy time / cellnet time at equal error, best run of each scipy method "
               "(`>=`: the scipy error is above cellnet's largest, so cellnet's loosest run, "
               "more accurate, is the comparison and the ratio a lower bound):\n")
    out.append("| n | " + " | ".join(SCIPY_METHODS) + " | fastest scipy at an interpolated "
               "error |")
    out.append("|---" * (len(SCIPY_METHODS) + 2) + "|")
    for n, d in ratios.items():
        cells = []
        for m in SCIPY_METHODS:
            b = d["best_per_method"].get(m)
            cells.append(f"{'>= ' if b['bound'] == '>=' else ''}{b['ratio']:.1f} "
                         f"(rtol {b['rtol']:.0e})" if b else "-")
        b = d["fastest_scipy_interpolated"]
        last = (f"{b['method']} rtol {b['rtol']:.0e}, err {b['error']:.1e}: "
                f"{b['scipy_seconds']:.3g} s vs {b['cellnet_seconds']:.3g} s, "
                f"ratio {b['ratio']:.1f}") if b else "-"
        out.append(f"| {int(n):.0e} | " + " | ".join(cells) + f" | {last} |")
    return "\n".join(out)


def cold_compile_seconds():
    """``stats['compile_seconds']`` of a first run in a fresh process with an empty cache."""
    import subprocess
    import tempfile

    code = ("import cellnet; print(cellnet.Tissue(cellnet.chain(4)).simulate((0, 1), "
            "t_eval=[1.0]).stats['compile_seconds'])")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        try:
            out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                 env=env, timeout=600, cwd=cache)
            return float(out.stdout.strip().splitlines()[-1])
        except Exception as exc:
            return f"failed: {exc!r}"


def equal_error_ratios(rows):
    """scipy time / cellnet time at the scipy run's error, per n.

    cellnet's time at error ``e`` is the log-log linear interpolation of its work-precision
    curve (runs sorted by error). A scipy error outside cellnet's range is not extrapolated:
    above cellnet's largest error, cellnet's loosest run (which is more accurate) is used,
    so the ratio is a lower bound (marked ``bound: ">="``); below its smallest error no
    ratio is given.
    """
    out = {}
    for n in sorted({r["n"] for r in rows}):
        cn = sorted((r for r in rows if r["n"] == n and r["method"] == "cellnet"),
                    key=lambda r: r["error"])
        if len(cn) < 2:
            continue
        le = np.log([r["error"] for r in cn])
        lt = np.log([r["run_seconds"] for r in cn])
        # monotone envelope: the time to reach error e is the least time among the runs
        # with error <= e (runs sorted by increasing error)
        lt = np.minimum.accumulate(lt)
        per = []
        for r in rows:
            if r["n"] != n or r["method"] == "cellnet":
                continue
            e = r["error"]
            if e < cn[0]["error"]:
                per.append(dict(method=r["method"], rtol=r["rtol"], error=e,
                                scipy_seconds=r["run_seconds"], cellnet_seconds=None,
                                ratio=None, bound="below cellnet's smallest error"))
                continue
            if e > cn[-1]["error"]:
                tc = math.exp(lt[-1])
                bound = ">="
            else:
                tc = math.exp(np.interp(math.log(e), le, lt))
                bound = "="
            per.append(dict(method=r["method"], rtol=r["rtol"], error=e,
                            scipy_seconds=r["run_seconds"], cellnet_seconds=tc,
                            ratio=r["run_seconds"] / tc, bound=bound))
        valid = [p for p in per if p["ratio"] is not None]
        best = min(valid, key=lambda p: p["ratio"]) if valid else None
        per_method = {}
        for p in valid:
            m = per_method.get(p["method"])
            if m is None or p["ratio"] < m["ratio"]:
                per_method[p["method"]] = p
        exact = [p for p in valid if p["bound"] == "="]
        out[str(n)] = dict(runs=per, fastest_scipy=best, best_per_method=per_method,
                           fastest_scipy_interpolated=(min(exact, key=lambda p: p["ratio"])
                                                       if exact else None))
    return out


def target_check(rows):
    r = [x for x in rows if x["method"] == "cellnet" and x["n"] == 10**6
         and abs(x["rtol"] - 1e-6) < 1e-12]
    if not r:
        return None
    r = r[0]
    return dict(n=10**6, rtol=1e-6, run_seconds=r["run_seconds"], target_seconds=10.0,
                meets_target=bool(r["run_seconds"] <= 10.0), steps=r["steps"],
                ns_per_cell_step=r["ns_per_cell_step"], error=r["error"])


def print_summary(ratios, target):
    print("\nscipy time / cellnet time at equal error (best scipy run per n):")
    for n, d in ratios.items():
        for key in ("fastest_scipy", "fastest_scipy_interpolated"):
            b = d[key]
            if b:
                print(f"  n={int(n):>8d} {key:27s}: {b['method']} rtol={b['rtol']:.0e} "
                      f"err={b['error']:.2e} {b['scipy_seconds']:.3g} s vs cellnet "
                      f"{b['cellnet_seconds']:.3g} s: ratio {b['bound']} {b['ratio']:.1f}")
    if target:
        print(f"cellnet n=1e6 rtol=1e-6: {target['run_seconds']:.2f} s (target 10 s), "
              f"{target['steps']} steps, {target['ns_per_cell_step']:.0f} ns/cell/step")


def plot(rows, path, meta):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted({r["n"] for r in rows})
    methods = ["cellnet"] + list(SCIPY_METHODS)
    styles = {"cellnet": ("k", "o", "-"), "BDF-fd": ("C0", "s", "--"),
              "Radau-fd": ("C1", "^", "--"), "LSODA-band": ("C2", "D", ":"),
              "BDF-jac": ("C0", "s", "-"), "Radau-jac": ("C1", "^", "-")}
    fig, axes = plt.subplots(1, len(sizes), figsize=(4.2 * len(sizes), 4.0), squeeze=False)
    for ax, n in zip(axes[0], sizes):
        for m in methods:
            pts = sorted(((r["run_seconds"], r["error"]) for r in rows
                          if r["n"] == n and r["method"] == m), key=lambda p: -p[1])
            if not pts:
                continue
            c, mk, ls = styles[m]
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], color=c, marker=mk,
                      ls=ls, ms=4, label=m, mfc="none" if m.endswith("-fd") else c)
        ax.set_title(f"n = {n:.0e} cells")
        ax.set_xlabel("run time [s]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel(r"max$_i$ |V - V$_{ref}$| / V$_{ref}$ at t = 1")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Chain with a stiffness step, L_h/l = 100: work-precision "
                 f"({meta['machine']['cpu_count']} cores, {meta['date'][:10]})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=120)
    os.replace(path + ".tmp.png", path)
    plt.close(fig)


def _loadavg():
    try:
        return list(os.getloadavg())
    except OSError:
        return None


def _cpu_model():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def _git_commit():
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=os.path.dirname(os.path.abspath(__file__)),
                              timeout=10).stdout.strip() or None
    except Exception:
        return None


def _cellnet_source():
    """Where the measured cellnet was imported from, with hashes of its kernel files."""
    import hashlib

    here = os.path.dirname(os.path.abspath(cellnet.__file__))
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = dict(path=here, sha256={})
    for name in ("_kernels.py", "integrate.py", "tissue.py"):
        try:
            with open(os.path.join(here, name), "rb") as fh:
                out["sha256"][name] = hashlib.sha256(fh.read()).hexdigest()
        except OSError:
            pass
    if os.path.samefile(os.path.dirname(here), repo):
        out["uncommitted_changes"] = _git_dirty("cellnet")
    return out


def _git_dirty(path):
    """Files under ``path`` that differ from the commit (the kernels may be edited live)."""
    import subprocess

    try:
        out = subprocess.run(["git", "status", "--porcelain", "--", path], capture_output=True,
                             text=True, timeout=10,
                             cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        return [line.strip() for line in out.stdout.splitlines()]
    except Exception:
        return None


if __name__ == "__main__":
    main(sys.argv[1:])
