"""``cellnet bench``: a quick version of the benchmark suite that prints the ratios.

Measures, in one run on this machine (the protocol of :doc:`/conventions`: one warm-up, best of several):

1. the memory bandwidth of a streaming triad kernel ``a = b + s c`` (the physical limit);
2. the chain of the issue benchmark (stiffness step, ``L_h/l = 100``, grown over one ``tau``)
   with cellnet at several tolerances and with scipy's BDF (analytic sparse Jacobian) in the
   same run, the error of each against cellnet at ``rtol = 1e-11``; the ratio of run times at
   equal error (log-log interpolation of cellnet's work-precision curve);
3. cellnet's cost per cell per step as a multiple of the time it takes just to stream that
   step's working set once (every array the compiled loop touches, see ``working_set``),
   and the floor that the six dependent tridiagonal solves of a step put under that cost
   (:func:`tridiagonal_floor`);
4. start-up: ``import cellnet`` and a cached ``cellnet run`` of the default scene, in fresh
   processes.

The full work-precision studies live in ``benchmarks/``.
"""
from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time

import numpy as np

#: float64 values per cell the compiled chain loop touches in one step, not counting the
#: parameter rows: the state and its swap buffers V, G, V1, G1 (4), 6+6 stage rows, 3 Jacobian
#: and 3 coefficient rows, the Thomas factors (2), the work vectors psi, Q, x, YV, YG, fV0, fG0,
#: fV1, fG1 (9) and the wall conductance (1). Each parameter row that varies between cells adds
#: one (a uniform row is read at one index, see ``cellnet.numerics._kernels.parameter_steps``).
WORKING_SET = 4 + 12 + 3 + 3 + 2 + 9 + 1


def working_set(tissue):
    """float64 values per cell one chain step streams: ``WORKING_SET`` plus varying rows."""
    from cellnet.numerics import _kernels as K

    V0, _ = tissue._initial_state(0.0)
    P = tissue._parameter_array(tissue.pi * V0)
    return WORKING_SET + int(K.parameter_steps(P).sum())


def _best(fn, repeats):
    fn()  # warm-up
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def stream_bandwidth(n=20_000_000, repeats=5):
    """Triad bandwidth in bytes/s (counts 3 x 8 bytes per element: two reads, one write)."""
    from numba import njit

    @njit(cache=False)
    def triad(a, b, c, s):
        for i in range(a.size):
            a[i] = b[i] + s * c[i]

    a, b, c = np.zeros(n), np.ones(n), np.full(n, 2.0)
    seconds = _best(lambda: triad(a, b, c, 3.0), repeats)
    return 24.0 * n / seconds


def bare_tridiagonal_solver():
    """The compiled bare Thomas solve ``x = (diag - L)^-1 b`` from precomputed factors.

    ``solve(diag_inv, upper, cond, b, x)``: forward ``y_i = (b_i + cond_{i-1} y_{i-1})
    diag_inv_i`` (``cond[i-1]`` couples cells ``i-1`` and ``i``; ``cond[-1]`` is not used),
    backward ``x_i = y_i - upper_i x_{i+1}``, the factors as :func:`cellnet.numerics._kernels.chain_setup`
    makes them.
    """
    from numba import njit

    @njit(cache=False)
    def solve(diag_inv, upper, cond, b, x):
        m = b.size
        prev = 0.0
        for i in range(m):
            prev = (b[i] + (cond[i - 1] * prev if i > 0 else 0.0)) * diag_inv[i]
            x[i] = prev
        nxt = 0.0
        for i in range(m - 1, -1, -1):
            nxt = x[i] - (upper[i] * nxt if i < m - 1 else 0.0)
            x[i] = nxt
        return x[0]

    return solve


def tridiagonal_floor(n=1000, repeats=200):
    """Seconds per cell of one bare tridiagonal solve: the forward and backward recurrences.

    A Rodas4 step on a chain needs six such solves one after the other (each stage's
    right-hand side needs the previous stage), and each recurrence is a chain of dependent
    floating-point operations that no compiler can overlap: six times this, at ``n = 1000``
    where everything is in cache, is a floor on the cost per cell per step of the method,
    whatever else is optimised.
    """
    solve = bare_tridiagonal_solver()
    rng = np.random.default_rng(0)
    diag_inv, upper, cond, b = (rng.uniform(0.1, 0.4, n) for _ in range(4))
    x = np.empty(n)

    def many():
        for _ in range(repeats):
            solve(diag_inv, upper, cond, b, x)

    return _best(many, 5) / (repeats * n)


def benchmark_tissue(n):
    """The issue's benchmark chain: E = 1 | 0.7 at the middle, L_h/l = 100, bulk supply."""
    import cellnet

    E = np.where(np.arange(n) < n // 2, 1.0, 0.7)
    return cellnet.Tissue(cellnet.chain(n), E=E, kappa=100.0**2, k=1.0, psi_star=0.05)


def _scipy_bdf(tissue, rtol, strain0):
    """scipy BDF on the same ODE with the analytic sparse Jacobian; final volumes and seconds."""
    import scipy.sparse as sp
    from scipy.integrate import solve_ivp

    from cellnet.numerics import _kernels as K

    n = tissue.network.n_cells
    V0, G0 = tissue._initial_state(strain0)
    P = tissue._parameter_array(tissue.pi * V0)
    edges, cond = tissue.network.edges, tissue.conductance
    lap = tissue.network.laplacian(cond)
    fV, fG, psi, jac = np.empty(n), np.empty(n), np.empty(n), np.empty((K.N_NJ, n))

    def f(t, y):
        K.network_rhs(y[:n], y[n:], edges, cond, P, False, False, fV, fG, psi)
        return np.concatenate([fV, fG])

    def jacobian(t, y):
        K.jacobian_diagonals(y[:n], y[n:], P, False, False, jac)
        return sp.bmat([[lap @ sp.diags(jac[K.NJ_WV]) + sp.diags(jac[K.NJ_DV]),
                         lap @ sp.diags(jac[K.NJ_WG]) + sp.diags(jac[K.NJ_DG])],
                        [sp.diags(jac[K.NJ_GV]), sp.diags(jac[K.NJ_GG])]], format="csc")

    start = time.perf_counter()
    sol = solve_ivp(f, (0.0, 1.0), np.concatenate([V0, G0]), method="BDF", jac=jacobian,
                    rtol=rtol, atol=1e-3 * rtol, t_eval=[1.0])
    return sol.y[:n, -1], time.perf_counter() - start


def chain_study(n, rtols=(1e-3, 1e-4, 1e-5, 1e-6, 1e-7), scipy_rtols=(1e-4, 1e-5, 1e-6),
                repeats=3, strain0=0.03):
    """Work-precision rows ``(method, rtol, error, seconds, steps)`` for one chain size."""
    tissue = benchmark_tissue(n)
    kw = dict(strain0=strain0, t_eval=[1.0], check_conservation=False)
    ref = tissue.simulate((0.0, 1.0), rtol=1e-11, **kw).volume[-1]
    rows = []
    for rtol in rtols:
        # run_seconds excludes compilation; the first run is the warm-up
        runs = [tissue.simulate((0.0, 1.0), rtol=rtol, **kw) for _ in range(repeats + 1)]
        best = min(r.stats["run_seconds"] for r in runs[1:])
        err = float(np.max(np.abs(runs[0].volume[-1] / ref - 1.0)))
        rows.append(("cellnet", rtol, err, best, runs[0].stats["steps"]))
    for rtol in scipy_rtols:
        V, seconds = _scipy_bdf(tissue, rtol, strain0)
        rows.append(("scipy BDF", rtol, float(np.max(np.abs(V / ref - 1.0))), seconds, -1))
    return rows


def equal_error_ratio(rows):
    """scipy time / cellnet time at scipy's errors, cellnet's curve interpolated in log-log."""
    ours = sorted((e, s) for m, _, e, s, _ in rows if m == "cellnet")
    e_ours = np.log([e for e, _ in ours])
    s_ours = np.log([s for _, s in ours])
    ratios = []
    for m, rtol, e, s, _ in rows:
        if m == "cellnet" or not (e_ours.min() <= np.log(e) <= e_ours.max()):
            continue
        ratios.append((rtol, e, s / float(np.exp(np.interp(np.log(e), e_ours, s_ours)))))
    return ratios


def startup_seconds(repeats=3):
    """Fresh-process times of ``import cellnet`` and of a cached default ``cellnet run``."""
    import tempfile

    def timed(cmd, cwd):
        return _best(lambda: subprocess.run(cmd, cwd=cwd, check=True, capture_output=True),
                     repeats)

    with tempfile.TemporaryDirectory() as tmp:
        imp = timed([sys.executable, "-c", "import cellnet"], tmp)
        run = timed([sys.executable, "-m", "cellnet.app.cli", "run", "-q", "--no-plot", "-o",
                     os.path.join(tmp, "d.h5")], tmp)
    return imp, run


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="cellnet bench", description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000, help="chain size (default 1e5)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    import numba
    import scipy

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cpus, "
          f"numba threads {numba.config.NUMBA_NUM_THREADS}; numpy {np.__version__}, "
          f"scipy {scipy.__version__}, numba {numba.__version__}")
    bw = stream_bandwidth()
    print(f"streaming triad bandwidth: {bw / 1e9:.1f} GB/s")
    rows = chain_study(args.n, repeats=args.repeats)
    print(f"\nchain n = {args.n}, L_h/l = 100, one tau (error: max relative volume error)")
    print(f"{'method':10s} {'rtol':>7s} {'error':>9s} {'seconds':>9s} {'steps':>6s}")
    for m, rtol, e, s, steps in rows:
        print(f"{m:10s} {rtol:7.0e} {e:9.2e} {s:9.4f} {steps:6d}")
    for rtol, e, ratio in equal_error_ratio(rows):
        print(f"scipy BDF (rtol {rtol:.0e}, error {e:.1e}) takes {ratio:.1f}x cellnet's time "
              "at equal error")
    m, rtol, e, s, steps = next(r for r in rows if r[0] == "cellnet" and r[1] == 1e-6)
    per_cell_step = s / (args.n * steps)
    doubles = working_set(benchmark_tissue(args.n))
    stream = doubles * 8.0 / bw
    print(f"\ncellnet at rtol 1e-6: {per_cell_step * 1e9:.0f} ns per cell per step = "
          f"{per_cell_step / stream:.1f} x the time to stream the step's working set once "
          f"({doubles} doubles per cell, {stream * 1e9:.1f} ns)")
    floor = 6 * tridiagonal_floor()
    print(f"floor of any Rodas4 chain step (six bare tridiagonal solves in cache): "
          f"{floor * 1e9:.0f} ns per cell per step")
    imp, run = startup_seconds()
    print(f"start-up: import cellnet {imp:.2f} s, cached `cellnet run` (default scene, no "
          f"plot) {run:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
