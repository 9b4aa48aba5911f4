"""Build time and memory of :func:`cellnet.voronoi_tissue`, the compiled builder against the
per-face Python one it replaced (:mod:`cellnet.tissues._voronoi_reference`), side by side.

For 2D and 3D, bounded and periodic tissues of ``n`` uniform random generators in the unit
box, each build runs in a fresh Python process (so that its peak resident set size is its
own): the process imports cellnet, builds a 50-cell tissue (numba's cached kernels loaded),
records its resident set size, builds the tissue once, timed, and reports the wall time and
the growth of its peak resident set size over the baseline, per cell. The same generator
points go to both builders. The old builder runs at a size only while its time extrapolated
linearly from the previous size stays under ``old_limit_s`` (60 s).

Run::

    python benchmarks/bench_voronoi.py            # n = 1e3 ... 1e5 (2D up to 1e6)
    python benchmarks/bench_voronoi.py --quick    # n = 1e3, 1e4, 1e5: <= 5 min on an idle machine

Writes ``benchmarks/results/voronoi_build.csv`` (``voronoi_build_quick.csv`` with ``--quick``).
"""
import argparse
import json
import os
import pathlib
import platform
import subprocess
import sys

RESULTS = pathlib.Path(__file__).parent / "results"

CHILD = r"""
import json, resource, sys, time
import numpy as np
import cellnet
from cellnet.tissues import _voronoi_reference as reference
n, dim, periodic, builder = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "1", sys.argv[4]
box = np.ones(dim)
pts = np.random.default_rng(0).uniform(size=(n, dim))
cellnet.voronoi_tissue(50, box=box, periodic=periodic)  # imports, compiled kernels
reference.voronoi_network(pts[:50] if n >= 50 else pts, box, periodic)
def rss_kb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
base = rss_kb()
t0 = time.perf_counter()
if builder == "new":
    net = cellnet.voronoi_tissue(None, box=box, points=pts, periodic=periodic)
else:
    net, _ = reference.voronoi_network(pts, box, periodic)
t = time.perf_counter() - t0
print(json.dumps(dict(build_s=t, peak_rss_mb=rss_kb() / 1024.0,
                      rss_growth_kb_per_cell=(rss_kb() - base) / n, n_walls=int(net.n_walls))))
"""


def run_one(n, dim, periodic, builder, timeout):
    out = subprocess.run([sys.executable, "-c", CHILD, str(n), str(dim), str(int(periodic)),
                          builder], capture_output=True, text=True, timeout=timeout)
    if out.returncode:
        raise RuntimeError(out.stderr[-2000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(quick=False, old_limit_s=60.0):
    sizes2 = [1000, 10000, 100000] if quick else [1000, 3000, 10000, 30000, 100000, 300000,
                                                  1000000]
    sizes3 = [1000, 10000, 100000] if quick else [1000, 3000, 10000, 30000, 100000]
    rows = []
    for dim, sizes in ((2, sizes2), (3, sizes3)):
        for periodic in (True, False):
            last_old = None  # (n, seconds)
            for n in sizes:
                builders = ["new"]
                if last_old is None or last_old[1] * n / last_old[0] <= old_limit_s:
                    builders.append("old")
                for builder in builders:
                    r = run_one(n, dim, periodic, builder, timeout=3600)
                    row = dict(dim=dim, periodic=periodic, n_cells=n, builder=builder,
                               build_s=round(r["build_s"], 3),
                               peak_rss_mb=round(r["peak_rss_mb"], 1),
                               rss_growth_kb_per_cell=round(r["rss_growth_kb_per_cell"], 2),
                               n_walls=r["n_walls"])
                    rows.append(row)
                    print(row, flush=True)
                    if builder == "old":
                        last_old = (n, r["build_s"])
                if len(builders) == 1:
                    last_old = (n, float("inf"))
    RESULTS.mkdir(exist_ok=True)
    out = RESULTS / ("voronoi_build_quick.csv" if quick else "voronoi_build.csv")
    lines = [f"# voronoi_tissue build, new (compiled) vs old (per-face Python), "
             f"{platform.platform()}, {os.cpu_count()} cpus", ",".join(rows[0])]
    lines += [",".join(str(v) for v in r.values()) for r in rows]
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out}")
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="n = 1e3, 1e4, 1e5 (<= 5 min idle)")
    ap.add_argument("--old-limit", type=float, default=60.0,
                    help="run the old builder while its extrapolated time is below this [s]")
    args = ap.parse_args()
    main(quick=args.quick, old_limit_s=args.old_limit)
