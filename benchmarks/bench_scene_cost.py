"""A scene's cost follows what it uses: run time and file size of one scene, varied.

The scene is a network chain of 2000 cells with a stiffness step (E = 1 | 0.6), L_h ~ 20
cells, fed from the bulk (k = 1, psi* = 0.3), run to t = 4 at rtol = 1e-7. Variants:

* ``all outputs``: the five cell fields at 201 times;
* ``few outputs``: the pressure at 3 times (same integration, less stored);
* ``no exchange``: k = 0 (no bulk term; the water only redistributes);
* ``division``: cells divide on reaching twice their birth size (all outputs, and few).

Each variant: one warm-up run, then the best of 3 timings of the integration
(:func:`cellnet.app.scene.compute`) and of the write (:func:`cellnet.app.scene.save_outcome`), and the
size of the HDF5 file. Writes ``benchmarks/results/scene_cost.csv`` (machine and versions in
its first, commented, line).

A second table, ``benchmarks/results/scene_terms.csv``, is the cost of the model's terms in
the compiled chain loop: a 10^5-cell chain advanced by 20 fixed steps (so that every variant
does the same steps), in ns per cell per step, best of 7 timed round-robin after a warm-up, variants in turn
adding a stiffness step (a parameter row that varies between cells), bulk exchange, outer
walls, conserved osmolytes and per-cell values of every parameter. The loop skips the
exchange terms when no cell exchanges and reads a uniform parameter row at one index
(``cellnet.numerics._kernels.has_exchange``, ``parameter_steps``).

Not a test: nothing here checks speed.
"""
import copy
import csv
import os
import platform
import sys
import tempfile
import time

import h5py
import numba
import numpy as np

import cellnet
from cellnet import __version__
from cellnet.app import scene as scenes

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")

BASE = {
    "name": "cost", "model": "network",
    "network": {"kind": "chain", "n": 2000},
    "parameters": {"E": {"type": "step", "axis": 0, "at": 1000.0, "left": 1.0, "right": 0.6},
                   "kappa": 400.0, "k": 1.0, "psi_star": 0.3},
    "physics": {"division": False},
    "run": {"t_end": 4.0, "rtol": 1e-7, "strain0": 0.05},
    "output": {"fields": list(scenes.TISSUE_FIELDS), "times": 201},
}
FEW = {"fields": ["pressure"], "times": [0.0, 2.0, 4.0]}


def variant(exchange=True, division=False, few=False):
    sc = copy.deepcopy(BASE)
    if not exchange:
        sc["parameters"]["k"] = 0.0
    sc["physics"]["division"] = division
    if few:
        sc["output"] = dict(FEW)
    return scenes.validate_scene(sc)


def measure(scene, repeats=3):
    tissue = scenes.prepare(scene)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "run.h5")
        scenes.save_outcome(path, scene, scenes.compute(scene, prepared=tissue))  # warm-up
        runs, writes = [], []
        for _ in range(repeats):
            t = time.perf_counter()
            outcome = scenes.compute(scene, prepared=tissue)
            runs.append(time.perf_counter() - t)
            t = time.perf_counter()
            scenes.save_outcome(path, scene, outcome)
            writes.append(time.perf_counter() - t)
        size = os.path.getsize(path)
        with h5py.File(path, "r") as f:
            stored = sorted(k for k in f if k not in ("t", "n_cells", "network"))
    res = outcome.result
    return dict(run_seconds=min(runs), write_seconds=min(writes), file_bytes=size,
                steps=res.stats["steps"], divisions=res.stats["divisions"],
                n_cells_end=int(res.n_cells[-1]), stored=" ".join(stored),
                n_times=len(res.t))


TERMS_N = 100_000
TERMS = [  # (label, Tissue keyword arguments); E steps at the middle unless uniform
    ("flow between cells and growth, uniform parameters", dict(step=False)),
    ("+ stiffness step (E varies)", dict()),
    ("+ bulk exchange (k = 1)", dict(k=1.0, psi_star=0.1)),
    ("+ outer walls", dict(k=1.0, psi_star=0.1, kappa_outer=1.0, psi_outer=0.1)),
    ("+ conserved osmolytes", dict(k=1.0, psi_star=0.1, kappa_outer=1.0, psi_outer=0.1,
                                   pi=0.2, osmolytes="conserved")),
    ("+ every parameter per cell", dict(k=1.0, psi_star=0.1, kappa_outer=1.0, psi_outer=0.1,
                                        pi=0.2, osmolytes="conserved", per_cell=True)),
]


def terms_tissue(step=True, per_cell=False, **kw):
    n = TERMS_N
    x = np.arange(n)
    E = np.where(x < n // 2, 1.0, 0.7) if step else 1.0
    if per_cell:  # tiny per-cell variations: every parameter row is streamed
        ramp = 1.0 + 1e-3 * x / n
        kw = dict(kw, tau=ramp, eps_star=0.01 * ramp, k=kw["k"] * ramp,
                  psi_star=kw["psi_star"] * ramp, pi=kw["pi"] * ramp,
                  psi_outer=kw["psi_outer"] * ramp)
    return cellnet.Tissue(cellnet.chain(n), E=E, kappa=100.0**2, **kw)


def measure_terms(repeats=7):
    """ns per cell per step of each ``TERMS`` variant, timed round-robin (best of ``repeats``).

    Round-robin, so that a burst of load on this shared machine hits every variant alike.
    """
    run = dict(strain0=0.03, fixed_step=0.01, t_eval=[0.2], check_conservation=False)
    tissues = [terms_tissue(**kw) for _, kw in TERMS]
    for tissue in tissues:
        tissue.simulate((0.0, 0.2), **run)  # warm-up (compiles once per process)
    times = [[] for _ in TERMS]
    steps = [0] * len(TERMS)
    for _ in range(repeats):
        for k, tissue in enumerate(tissues):
            res = tissue.simulate((0.0, 0.2), **run)
            times[k].append(res.stats["run_seconds"])
            steps[k] = res.stats["steps"]
    rows = []
    for (label, _), t, nsteps in zip(TERMS, times, steps):
        best = min(t)
        rows.append(dict(variant=label, n_cells=TERMS_N, steps=nsteps, run_seconds=best,
                         ns_per_cell_step=best / (TERMS_N * nsteps) * 1e9,
                         all_seconds=";".join(f"{x:.5f}" for x in t)))
        print(f"{label:48s} {rows[-1]['ns_per_cell_step']:7.1f} ns/cell/step", flush=True)
    return rows


def write_csv(path, rows, note):
    with open(path, "w", newline="") as fh:
        fh.write(f"# {platform.node()} {platform.machine()} {platform.processor()}, "
                 f"{os.cpu_count()} cpus, load average {os.getloadavg()[0]:.2f}; python "
                 f"{sys.version.split()[0]}, numpy {np.__version__}, numba "
                 f"{numba.__version__}, h5py {h5py.__version__}, cellnet {__version__}; "
                 f"{note}\n")
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {path}")


def main():
    os.makedirs(OUT, exist_ok=True)
    cases = [("all outputs", dict()), ("few outputs", dict(few=True)),
             ("no exchange, all outputs", dict(exchange=False)),
             ("no exchange, few outputs", dict(exchange=False, few=True)),
             ("division, all outputs", dict(division=True)),
             ("division, few outputs", dict(division=True, few=True))]
    rows = []
    for label, kw in cases:
        m = measure(variant(**kw))
        row = dict(variant=label, exchange=kw.get("exchange", True),
                   division=kw.get("division", False), **m)
        rows.append(row)
        print(f"{label:28s} run {m['run_seconds']:.4f} s  write {m['write_seconds']:.4f} s  "
              f"file {m['file_bytes'] / 1024:.1f} KiB  steps {m['steps']}  "
              f"cells {m['n_cells_end']}  [{m['stored']}]", flush=True)
    write_csv(os.path.join(OUT, "scene_cost.csv"), rows, "best of 3 after a warm-up")
    write_csv(os.path.join(OUT, "scene_terms.csv"), measure_terms(),
              "best of 7 round-robin after a warm-up, 20 fixed steps")


if __name__ == "__main__":
    main()
