"""Work-precision of the 2D hydraulic field (``continuum.HydraulicField``).

One semi-discretisation (P1 triangles, lumped mass) for every method, so the error measured
is the time-integration error: the max over nodes of ``|p(t_end) - p_ref(t_end)|`` (units
``E0``) against Rodas4 at ``rtol = 1e-10`` (``--ref-rtol``). Methods:

- ``rodas4``: cellnet's network Rodas4 loop (``HydraulicField.simulate``), rtol 1e-3 ... 1e-8;
- ``rodas4-superlu``: the same loop forced onto the former per-step SuperLU factorisation
  (``HydraulicField.simulate(..., solver="superlu")``), the previous path as a peer;
- ``BDF``: ``scipy.integrate.solve_ivp`` on the same system with its exact sparse Jacobian
  (``HydraulicField.semi_discretisation``), rtol 1e-3 ... 1e-7.

(tolerance lists and the reference tolerance: ``--rodas4``, ``--bdf``, ``--ref-rtol``).

The problem (nondimensional: ``E0 = tau = 1``, lengths in ``L_h`` of ``K = 1``): the square
``[0, 4]^2``, a smooth soft patch ``E = 1 - 0.3 exp(-|x - c|^2 / 0.5)`` at the centre, an
anisotropic ``K = [[1.5, 0.3], [0.3, 0.7]]`` (negative "conductances" on some edges), bulk
exchange ``k = 1`` towards ``psi* = 0.15``, growth threshold ``eps* = 0.1``, a Robin wall on the
left (``k_out = 1``, ``psi_out = 0.2``), no flux elsewhere; start at strain 0.1, run one
``tau``. Sizes: ``--n`` nodes (default 1e5; a grid of ``ceil(sqrt(n))^2`` nodes).

One warm-up run (compiles the kernels), then the best of ``--repeat`` timings.
Writes ``benchmarks/results/field_workprecision.csv``, ``field_workprecision.json``
(machine, versions, setup, run time at error 1e-6 and the ratio) and
``field_workprecision.png``.

Run: ``python benchmarks/bench_field.py [--n 100000] [--quick] [--repeat 1]``; at large
sizes ``--at 1e-6`` times one run of each method at that tolerance, without a reference
(``field_timing_<n>.json``, with the runs' largest pressure difference to rodas4, the setup
split into mesh generation and the field's setup, and the Rodas4 run split into the
once-per-mesh analysis, factorisations, stage solves, right-hand sides and the rest); BDF
there runs in a child process given up after ``--bdf-timeout`` seconds (recorded).
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # both sides on one core (see benchmarks/README.md)

import numpy as np  # noqa: E402

from continuum import meshes  # noqa: E402
from continuum.field import HydraulicField  # noqa: E402

OUT = Path(__file__).resolve().parent / "results"
TARGET = 1e-6
PROBLEM = dict(side=4.0, eta=0.3, width2=0.5, K=[[1.5, 0.3], [0.3, 0.7]], k=1.0,
               psi_star=0.15, eps_star=0.1, k_out=1.0, psi_out=0.2, strain0=0.1, t_end=1.0)


def build(n_nodes, split=None):
    """The benchmark field on ``ceil(sqrt(n))^2`` nodes; ``split`` (a dict) receives the
    seconds of the mesh generation and of the field's setup (assembly, boundary, conductance
    list)."""
    P = PROBLEM
    start, cpu = time.perf_counter(), time.process_time()
    m = int(np.ceil(np.sqrt(n_nodes)))
    g = np.linspace(0.0, P["side"], m)
    mesh = meshes.rectangle(g, g)
    c = P["side"] / 2
    t_mesh, cpu_mesh = time.perf_counter(), time.process_time()

    def stiffness(x):
        return 1.0 - P["eta"] * np.exp(-((x[:, 0] - c) ** 2 + (x[:, 1] - c) ** 2) / P["width2"])

    field = HydraulicField(mesh, E=stiffness, tau=1.0, eps_star=P["eps_star"],
                           K=np.array(P["K"]), k=P["k"], psi_star=P["psi_star"],
                           boundary={"left": ("robin", P["k_out"], P["psi_out"])})
    if split is not None:
        split.update(mesh_s=t_mesh - start, field_setup_s=time.perf_counter() - t_mesh,
                     mesh_cpu_s=cpu_mesh - cpu, field_setup_cpu_s=time.process_time() - cpu_mesh)
    return field


#: The 3D field of the stage-solver rule's table (issue 24): P1 tetrahedra on the box
#: ``[0, 4]^3`` of ``m^3`` nodes (25^3: 15 625), the soft patch at the centre, a full
#: anisotropic ``K`` (positive off-diagonal stiffness entries on 16 % of the edges), growth
#: above ``eps* = 0.1``, bulk exchange and a Robin wall on the left.
PROBLEM_3D = dict(PROBLEM, K=[[1.5, 0.3, 0.1], [0.3, 0.7, 0.2], [0.1, 0.2, 1.0]])


def build_3d(m):
    """The benchmark's 3D field (:data:`PROBLEM_3D`) on ``m^3`` nodes."""
    P = PROBLEM_3D
    g = np.linspace(0.0, P["side"], m)
    c = P["side"] / 2

    def stiffness(x):
        return 1.0 - P["eta"] * np.exp(-((x[:, 0] - c) ** 2 + (x[:, 1] - c) ** 2
                                         + (x[:, 2] - c) ** 2) / P["width2"])

    return HydraulicField(meshes.box(g, g, g), E=stiffness, tau=1.0, eps_star=P["eps_star"],
                          K=np.array(P["K"]), k=P["k"], psi_star=P["psi_star"],
                          boundary={"left": ("robin", P["k_out"], P["psi_out"])})


def timing_3d(m, rtol=1e-6, out=OUT):
    """One tau of the 3D field (:data:`PROBLEM_3D`) on ``m^3`` nodes with the stage solver
    the rule picks (``--at3d m``): wall time, steps, CG iterations per solve, the rule's
    estimates; ``field3d_timing_<n>.json``."""
    from cellnet.numerics import integrate

    build_3d(5).simulate((0.0, 1e-2), strain0=PROBLEM_3D["strain0"], t_eval=[1e-2],
                         solver="amg")  # compile
    t = time.perf_counter()
    field = build_3d(m)
    setup = time.perf_counter() - t
    for key in integrate._AMG_STATS:
        integrate._AMG_STATS[key] = 0
    t = time.perf_counter()
    res = field.simulate((0.0, PROBLEM_3D["t_end"]), strain0=PROBLEM_3D["strain0"], rtol=rtol,
                         t_eval=[PROBLEM_3D["t_end"]])
    wall = time.perf_counter() - t
    st = res.stats
    amg = dict(integrate._AMG_STATS)
    meta = dict(_meta(field, setup), n_nodes=field.n_nodes, rtol=rtol, run_seconds=wall,
                setup_seconds=setup, steps=st["steps"], rejected=st["rejected_steps"],
                linear_solver=st["linear_solver"], amg=amg,
                cg_iterations_per_solve=amg["iterations"] / max(amg["solves"], 1),
                us_per_node_step=1e6 * wall / (field.n_nodes * (st["steps"]
                                                               + st["rejected_steps"])),
                water_balance_error=st["water_balance_error"],
                positive_off_diagonals=float(np.mean(field.conductance < 0)),
                load_after=os.getloadavg())
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / f"field3d_timing_{field.n_nodes}.json").write_text(
        json.dumps(meta, indent=2, default=str))
    print(json.dumps({k: meta[k] for k in ("n_nodes", "run_seconds", "steps",
                                            "cg_iterations_per_solve", "linear_solver")},
                     indent=1, default=str), flush=True)
    return meta


def step_split(field, res, wall):
    """Where a Rodas4 (LDL^T) run's wall time went: the once-per-mesh analysis (ordering and
    symbolic factorisation), the numeric factorisations, the stage solves and right-hand
    sides (each timed alone at the end state, times the counts of the run) and the rest
    (step control, the Python loop)."""
    from cellnet.numerics import _kernels as K
    from cellnet.numerics import _ldl

    f = field.free
    n = f.size
    V = res.volume[-1][f].copy()
    G = res.grown_volume[-1][f].copy()
    P = field._parameter_array()
    cond, edges = field.conductance, field.edges
    out = {}
    t = time.perf_counter()
    M = _ldl.StageMatrix(edges, cond, n)
    out["analysis_s"] = time.perf_counter() - t
    jac, coef = np.empty((6, n)), np.empty((4, n))
    K.jacobian_diagonals(V, G, P, False, False, jac)
    K.stage_coefficients(jac, 1.0 / (1e-2 * K.RODAS_GAMMA), coef)

    def best(fn, k=3):
        times = []
        for _ in range(k):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        return min(times)

    out["factor_s"] = best(lambda: M.factor(coef[K.NCF_S]))
    b = np.random.default_rng(0).uniform(size=n)
    out["solve_s"] = best(lambda: M.solve(b))
    fV, fG, psi = np.empty(n), np.empty(n), np.empty(n)
    out["rhs_s"] = best(lambda: K.network_rhs(V, G, edges, cond, P, False, False, fV, fG, psi))
    st = res.stats
    tried = st["steps"] + st["rejected_steps"]
    parts = dict(analysis=out["analysis_s"], factor=tried * out["factor_s"],
                 solves=st["linear_solves"] * out["solve_s"],
                 rhs=st["rhs_evaluations"] * out["rhs_s"])
    parts["rest"] = max(0.0, wall - sum(parts.values()))
    out.update({f"split_{k}_s": v for k, v in parts.items()}, fill_per_node=M.fill)
    return out


def run(field, method, rtol):
    """``method``: ``rodas4`` (the network loop's default stage solver, the compiled LDL^T),
    ``rodas4-superlu`` (the same loop forced onto the former per-step SuperLU path) or
    ``BDF``."""
    solver = "auto"
    if method == "rodas4-superlu":
        solver, method = "superlu", "rodas4"
    return field.simulate((0.0, PROBLEM["t_end"]), strain0=PROBLEM["strain0"], rtol=rtol,
                          t_eval=[PROBLEM["t_end"]], method=method, solver=solver)


def timed(fn, repeat):
    """Best wall-clock seconds of ``repeat`` calls, with the CPU seconds of that call (on a
    loaded machine the process CPU time of these one-thread runs is the steadier number)."""
    best, cpu, out = np.inf, np.inf, None
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        out = fn()
        wall = time.perf_counter() - start
        if wall < best:
            best, cpu = wall, time.process_time() - start_cpu
    timed.cpu = cpu
    return best, out


def at_target(errors, seconds, target=TARGET):
    """Run time at ``target`` error: log-log interpolation between bracketing runs."""
    e, s = np.log(np.asarray(errors)), np.log(np.asarray(seconds))
    order = np.argsort(e)
    e, s = e[order], s[order]
    if not (e[0] <= np.log(target) <= e[-1]):
        return float("nan")
    return float(np.exp(np.interp(np.log(target), e, s)))


def _meta(field, t_setup):
    import numba
    import scipy
    import skfem

    return dict(machine=dict(platform=platform.platform(), cpu_count=os.cpu_count(),
                             processor=platform.processor(),
                             loadavg=os.getloadavg() if hasattr(os, "getloadavg") else None),
                versions=dict(numpy=np.__version__, scipy=scipy.__version__,
                              numba=numba.__version__, skfem=skfem.__version__),
                date=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
                problem=PROBLEM, n_nodes=field.n_nodes, n_free=int(field.free.size),
                h=field.h, setup_seconds=t_setup)


def _write_rows(path, rows):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _bdf_child(n, rtol, queue):
    field = build(n)
    start, cpu = time.perf_counter(), time.process_time()
    res = run(field, "BDF", rtol)
    st = res.stats
    queue.put(dict(seconds=time.perf_counter() - start, cpu_seconds=time.process_time() - cpu,
                   steps=-1, nfev=st["rhs_evaluations"], njev=st["jacobian_evaluations"],
                   nlu=st["linear_solves"], linear_solver=st["linear_solver"],
                   water_balance_error=st["water_balance_error"], pressure=res.pressure[-1]))


def _bdf_with_timeout(field, rtol, timeout):
    """scipy BDF in a child process, given up after ``timeout`` s (None then)."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_bdf_child, args=(field.n_nodes, rtol, queue))
    proc.start()
    try:
        return queue.get(timeout=timeout)
    except Exception:  # queue.Empty: it did not finish in time
        return None
    finally:
        if proc.is_alive():
            proc.terminate()
        proc.join()


def timing_only(field, rtol, repeat, out, t_setup, methods, bdf_timeout=240.0):
    """Each method once at one tolerance (large sizes, where a reference is too costly);
    BDF in a child process with a time limit (recorded as not finished when it runs out)."""
    runs = {}
    for method in methods:
        if method == "BDF":
            r = _bdf_with_timeout(field, rtol, bdf_timeout)
            if r is None:
                runs[method] = dict(finished=False, timeout_seconds=bdf_timeout)
                print(f"BDF     rtol={rtol:.0e} did not finish in {bdf_timeout:.0f} s",
                      flush=True)
            else:
                runs[method] = r
                print(f"BDF     rtol={rtol:.0e} t={r['seconds']:8.2f}s", flush=True)
            continue
        from cellnet.numerics import integrate

        # each timed run pays the once-per-mesh analysis (the warm-up cached it)
        seconds, res = timed(lambda: (integrate._ANALYSED.clear(), run(field, method,
                                                                        rtol))[1], repeat)
        st = res.stats
        runs[method] = dict(seconds=seconds, cpu_seconds=timed.cpu, steps=st["steps"],
                            nfev=st["rhs_evaluations"],
                            njev=st["jacobian_evaluations"], nlu=st["linear_solves"],
                            linear_solver=st["linear_solver"],
                            water_balance_error=st["water_balance_error"],
                            pressure=res.pressure[-1])
        if method == "rodas4" and "LDL" in st["linear_solver"]:
            runs[method]["split"] = step_split(field, res, seconds)
        print(f"{method:7s} rtol={rtol:.0e} t={seconds:8.2f}s cpu={timed.cpu:8.2f}s "
              f"steps={st['steps']} {runs[method].get('split', '')}", flush=True)
    ref = runs["rodas4"]["pressure"]
    diff = {m: float(np.max(np.abs(r.pop("pressure") - ref))) for m, r in runs.items()
            if "pressure" in r}
    meta = _meta(field, t_setup)
    meta.update(rtol=rtol, runs=runs, max_pressure_difference_to_rodas4=diff,
                seconds_over_rodas4={m: r["seconds"] / runs["rodas4"]["seconds"]
                                     for m, r in runs.items() if "seconds" in r})
    path = out / f"field_timing_{field.n_nodes}.json"
    path.write_text(json.dumps(meta, indent=2, default=str))
    print(json.dumps({k: meta[k] for k in ("runs", "max_pressure_difference_to_rodas4",
                                            "seconds_over_rodas4")}, indent=1, default=str))
    return meta


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100_000, help="number of mesh nodes")
    ap.add_argument("--quick", action="store_true", help="1e4 nodes, three tolerances")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--out", default=str(OUT))
    ap.add_argument("--ref-rtol", type=float, default=1e-10, help="reference tolerance")
    ap.add_argument("--rodas4", default="1e-3,1e-4,1e-5,1e-6,1e-7,1e-8", help="rtols")
    ap.add_argument("--bdf", default="1e-3,1e-4,1e-5,1e-6,1e-7", help="rtols")
    ap.add_argument("--superlu", default="1e-4,1e-6", help="rtols of rodas4-superlu")
    ap.add_argument("--at-methods", default="rodas4,rodas4-superlu,BDF",
                    help="methods of an --at run")
    ap.add_argument("--bdf-timeout", type=float, default=240.0,
                    help="an --at run of BDF is given up after this many seconds (recorded)")
    ap.add_argument("--at", type=float, default=None,
                    help="timing only: one run of each method at this rtol, no reference; "
                         "writes field_timing_<n>.json with the two runs' difference")
    ap.add_argument("--at3d", type=int, default=None,
                    help="timing only: one tau of the 3D field on m^3 nodes with the rule's "
                         "stage solver (field3d_timing_<n>.json)")
    args = ap.parse_args(argv)
    if args.at3d is not None:
        return timing_3d(args.at3d, out=args.out)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    n = 10_000 if args.quick else args.n
    build(min(n, 2000))  # import and first-call costs out of the setup timing
    setup = {}
    t_setup = time.perf_counter()
    field = build(n, split=setup)
    t_setup = time.perf_counter() - t_setup
    print(f"setup {t_setup:.2f} s: {setup}", flush=True)
    rtols = {"rodas4": [float(x) for x in args.rodas4.split(",")],
             "rodas4-superlu": [float(x) for x in args.superlu.split(",") if x],
             "BDF": [float(x) for x in args.bdf.split(",")]}
    if args.quick:
        rtols = {"rodas4": [1e-4, 1e-6, 1e-8], "rodas4-superlu": [1e-6], "BDF": [1e-4, 1e-6]}
    run(field, "rodas4", 1e-3)  # warm-up: compile / load the kernels
    if args.at is not None:
        return timing_only(field, args.at, args.repeat, out, dict(setup, total_s=t_setup),
                           args.at_methods.split(","), bdf_timeout=args.bdf_timeout)
    t_ref = time.perf_counter()
    ref = run(field, "rodas4", args.ref_rtol)
    t_ref = time.perf_counter() - t_ref
    rows = []
    for method, tols in rtols.items():
        for rtol in tols:
            seconds, res = timed(lambda: run(field, method, rtol), args.repeat)
            err = float(np.max(np.abs(res.pressure[-1] - ref.pressure[-1])))
            st = res.stats
            rows.append(dict(method=method, n_nodes=field.n_nodes, rtol=rtol, error=err,
                             run_seconds=seconds, cpu_seconds=timed.cpu, steps=st["steps"],
                             rejected=st["rejected_steps"], nfev=st["rhs_evaluations"],
                             njev=st["jacobian_evaluations"], nlu=st["linear_solves"],
                             water_balance_error=st["water_balance_error"],
                             linear_solver=st["linear_solver"]))
            print(f"{method:7s} rtol={rtol:.0e} err={err:.3e} t={seconds:8.2f}s "
                  f"cpu={timed.cpu:8.2f}s "
                  f"steps={st['steps']} balance={st['water_balance_error']:.1e}", flush=True)
            _write_rows(out / "field_workprecision.csv", rows)  # kept if a later run stops
    summary = {}
    for method in rtols:
        sub = [r for r in rows if r["method"] == method]
        if len(sub) < 2:
            continue
        summary[method] = at_target([r["error"] for r in sub], [r["run_seconds"] for r in sub])
        summary[f"{method} (cpu)"] = at_target([r["error"] for r in sub],
                                               [r["cpu_seconds"] for r in sub])
    ratio = summary.get("BDF", np.nan) / summary.get("rodas4", np.nan)
    at_1e6 = {m: next((r for r in rows if r["method"] == m and r["rtol"] == 1e-6), None)
              for m in rtols}
    meta = _meta(field, t_setup)
    meta.update(reference_seconds=t_ref,
                reference_rtol=args.ref_rtol,
                reference_steps=ref.stats["steps"],
                seconds_at_error_1e6=summary, bdf_over_rodas4_at_error_1e6=ratio,
                runs_at_rtol_1e6={m: (r and dict(error=r["error"], seconds=r["run_seconds"]))
                                  for m, r in at_1e6.items()})
    (out / "field_workprecision.json").write_text(json.dumps(meta, indent=2, default=str))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5.5, 4))
        for method, mk in (("rodas4", "o-"), ("rodas4-superlu", "^:"), ("BDF", "s--")):
            sub = [r for r in rows if r["method"] == method]
            ax.loglog([r["run_seconds"] for r in sub], [r["error"] for r in sub], mk,
                      label=method)
        ax.set_xlabel("run time (s)")
        ax.set_ylabel("max |p - p_ref| at t = tau (E0)")
        ax.set_title(f"2D field, {field.n_nodes} nodes, one tau")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "field_workprecision.png", dpi=120)
    except ImportError:
        pass
    print(json.dumps(dict(seconds_at_error_1e6=summary, ratio=ratio), indent=1))
    return meta


if __name__ == "__main__":
    main()
