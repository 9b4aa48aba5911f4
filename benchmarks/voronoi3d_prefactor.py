"""The permeability prefactor ``K/(kappa l)`` of periodic 3D Voronoi tissues over seeds.

``l = (mean cell volume)^(1/3) = (1/n_cells)^(1/3)`` (unit cube); ``K`` is the isotropic part
``trace(K)/3`` of the cell-problem tensor of each periodic tissue with uniform wall
permeability ``kappa``; the interval is the 95% Student-t interval of the mean over
``n_seeds`` tissues (seeds 0..n_seeds-1). Poisson-Voronoi (no Lloyd step) and Lloyd-relaxed
(5 steps, up to 200 cells in 3D) tissues; the 2D values at the same sizes are written
beside them.

Run: ``python benchmarks/voronoi3d_prefactor.py [--quick]``; writes
``benchmarks/results/voronoi_prefactor.csv``.
"""
import csv
import pathlib
import platform
import sys
import time

import numpy as np

from homogenisation.random_tissues import voronoi_finite_size

OUT = pathlib.Path(__file__).parent / "results" / "voronoi_prefactor.csv"


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    quick = "--quick" in argv
    sizes = [50, 200] if quick else [50, 100, 200, 400, 800]
    n_seeds = 4 if quick else 8
    rows = []
    for dim in (3, 2):
        for lloyd in (0, 5):
            t0 = time.perf_counter()
            # Lloyd steps cost one tessellation each: the relaxed 3D tissues stop at 200 cells
            use = [s for s in sizes if s <= 200] if (lloyd and dim == 3) else sizes
            for r in voronoi_finite_size(use, n_seeds, dim=dim, lloyd_iterations=lloyd):
                rows.append(dict(dim=dim, lloyd_iterations=lloyd, n_cells=r["n_cells"],
                                 l=r["l"], n_seeds=r["n_seeds"], mean=r["mean"], ci95=r["ci"],
                                 std=r["std"], anisotropy=r["anisotropy"], voigt=r["voigt"]))
                print(f"dim {dim} lloyd {lloyd} n {r['n_cells']:4d}: K/(kappa l) = "
                      f"{r['mean']:.4f} +- {r['ci']:.4f} (95%), Voigt {r['voigt']:.4f}, "
                      f"K_max/K_min {r['anisotropy']:.3f}", flush=True)
            print(f"  ({time.perf_counter() - t0:.1f} s)")
    OUT.parent.mkdir(exist_ok=True)
    with open(OUT, "w", newline="") as fh:
        fh.write(f"# K/(kappa l) of periodic Voronoi tissues, l = (mean cell volume)^(1/dim); "
                 f"ci95 = Student-t half-width over n_seeds; {platform.platform()}, "
                 f"numpy {np.__version__}\n")
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return rows


if __name__ == "__main__":
    main()
