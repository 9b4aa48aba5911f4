"""Load time of a 3D label image: ~300 cells at 128^3 voxels.

The image is the periodic-free Voronoi tessellation of 300 random generators in the unit cube
rasterised at 128^3 (:func:`cellnet.tissues.label_image.voronoi_label_image`), with a slab of
background (10 voxel layers) so the outer-wall normals are exercised. Timed: one warm-up,
then the best of ``repeats`` calls of :func:`cellnet.from_label_image` with the oriented-sum
wall areas (default) and with the plain face count, side by side in the same run. The
machine is shared, so the ratio is more telling than the seconds.

Run: ``python benchmarks/bench_label_image.py``; writes
``benchmarks/results/label_image_load.csv``.
"""
import csv
import os
import pathlib
import platform
import time

import numpy as np

import cellnet
from cellnet.tissues.label_image import voronoi_label_image

OUT = pathlib.Path(__file__).parent / "results" / "label_image_load.csv"


def main(n_cells=300, N=128, repeats=3):
    pts = np.random.default_rng(0).uniform(size=(n_cells, 3))
    t0 = time.perf_counter()
    img = voronoi_label_image(pts, (1.0, 1.0, 1.0), (N, N, N))
    t_raster = time.perf_counter() - t0
    img[:, :, :10] = 0
    rows = []
    for est in ("vector", "count"):
        cellnet.from_label_image(img, spacing=1.0 / N, wall_area=est)  # warm-up (imports)
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            net = cellnet.from_label_image(img, spacing=1.0 / N, wall_area=est)
            times.append(time.perf_counter() - t0)
        rows.append(dict(estimator=est, n_cells=net.n_cells, n_walls=net.n_walls, voxels=N ** 3,
                         best_s=min(times), median_s=float(np.median(times))))
        print(rows[-1], flush=True)
    print(f"rasterising took {t_raster:.2f} s")
    OUT.parent.mkdir(exist_ok=True)
    with open(OUT, "w", newline="") as fh:
        fh.write(f"# from_label_image load time, {platform.platform()}, {os.cpu_count()} cpus "
                 f"(shared, loaded), numpy {np.__version__}\n")
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return rows


if __name__ == "__main__":
    main()
