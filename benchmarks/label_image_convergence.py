"""Label images of Voronoi tessellations at rising resolution against the exact complex.

For each dimension, ``n_seeds`` periodic Voronoi tissues of ``n_cells`` random generators in
the unit square / cube are rasterised (each voxel takes the label of its nearest generator,
:func:`cellnet.tissues.label_image.voronoi_label_image`) at ``N`` voxels per side, read back with
:func:`cellnet.from_label_image` and compared with the exact network of the same tessellation
(:func:`cellnet.voronoi_tissue` with the same points) whose positions are the cells'
centroids, as the image's are. Errors (means over the seeds):

* ``volume``: ``sum |V_img - V| / sum V``;
* ``wall_vector`` / ``wall_count``: ``sum |A_img - A| / sum A`` over the union of the walls
  (a wall missing on one side counts with its whole area), for the oriented-sum estimator
  (default) and the plain face count;
* ``K``: ``max |K_img - K| / max |K|`` of the cell-problem tensors (uniform kappa);
* ``L_h``: largest relative error of the principal hydromechanical lengths
  ``sqrt(lambda_i(K) E tau)`` (the ``E tau`` cancels).

The order is the least-squares slope of ``log(error)`` against ``log(h)``, ``h = 1/N`` (in
units of the box; the mean cell size is ``n_cells^(-1/dim)``).

Run: ``python benchmarks/label_image_convergence.py [--quick]``; writes
``benchmarks/results/label_image_convergence.csv`` and ``label_image_orders.csv``.
"""
import csv
import pathlib
import platform
import sys

import numpy as np

import cellnet
from cellnet.tissues.label_image import voronoi_label_image
from cellnet.tissues.network import _canonical
from homogenisation import effective_permeability

RESULTS = pathlib.Path(__file__).parent / "results"


def centroid_network(pts, box, periodic):
    """The exact Voronoi network with the cells' centroids (wrapped into the box) as positions."""
    net = cellnet.voronoi_tissue(None, box=box, points=pts, periodic=periodic)
    cen = net.geometry.cell_centroids()
    box = np.asarray(box, dtype=float)
    pos = np.mod(cen, box) if periodic else cen
    shift = np.rint((cen - pos) / box).astype(np.int64)
    e = net.edges
    off = net.offset + shift[e[:, 1]] - shift[e[:, 0]]
    e, off = _canonical(e, off)
    bond = pos[e[:, 1]] - pos[e[:, 0]] + (off * box if periodic else 0.0)
    return cellnet.CellNetwork(net.volume, pos, e, net.wall_area, np.linalg.norm(bond, axis=1),
                               outer_area=net.outer_area, periodic=periodic,
                               lattice_vectors=np.diag(box) if periodic else None, offset=off)


def wall_error(ref, img):
    key = lambda nt: {(int(a), int(b)) + tuple(int(x) for x in o): w  # noqa: E731
                      for (a, b), o, w in zip(nt.edges, nt.offset, nt.wall_area)}
    kr, ki = key(ref), key(img)
    union = set(kr) | set(ki)
    return sum(abs(kr.get(k, 0.0) - ki.get(k, 0.0)) for k in union) / sum(kr.values())


def errors(pts, box, N, periodic=True):
    dim = len(box)
    ref = centroid_network(pts, box, periodic)
    image = voronoi_label_image(pts, box, (N,) * dim, periodic=periodic)
    spacing = (np.asarray(box) / N)[::-1]  # per image axis: (dy, dx) / (dz, dy, dx)
    out = {}
    for est in ("vector", "count"):
        net = cellnet.from_label_image(image, spacing=spacing, periodic=periodic,
                                       wall_area=est)
        out[f"wall_{est}"] = wall_error(ref, net)
        if est == "vector":
            out["volume"] = np.abs(net.volume - ref.volume).sum() / ref.volume.sum()
            K0, K1 = effective_permeability(ref), effective_permeability(net)
            out["K"] = np.abs(K1 - K0).max() / np.abs(K0).max()
            l0, l1 = np.sqrt(np.linalg.eigvalsh(K0)), np.sqrt(np.linalg.eigvalsh(K1))
            out["L_h"] = np.abs(l1 / l0 - 1.0).max()
        else:
            K1 = effective_permeability(net)
            out["K_count"] = np.abs(K1 - K0).max() / np.abs(K0).max()
    return out


def study(dim, n_cells, resolutions, n_seeds):
    box = (1.0,) * dim
    rows = []
    for N in resolutions:
        acc = []
        for s in range(n_seeds):
            pts = np.random.default_rng(100 + s).uniform(size=(n_cells, dim))
            acc.append(errors(pts, box, N))
        row = dict(dim=dim, n_cells=n_cells, N=N, h=1.0 / N,
                   voxels_per_cell=N * n_cells ** (-1.0 / dim), n_seeds=n_seeds)
        for k in acc[0]:
            row[k] = float(np.mean([a[k] for a in acc]))
        rows.append(row)
        print({k: (f"{v:.3g}" if isinstance(v, float) else v) for k, v in row.items()},
              flush=True)
    return rows


def orders(rows):
    out = []
    for dim in sorted({r["dim"] for r in rows}):
        rr = [r for r in rows if r["dim"] == dim]
        h = np.log([r["h"] for r in rr])
        row = dict(dim=dim, N_min=rr[0]["N"], N_max=rr[-1]["N"])
        for k in ("volume", "wall_vector", "wall_count", "K", "K_count", "L_h"):
            row[k] = float(np.polyfit(h, np.log([r[k] for r in rr]), 1)[0])
        out.append(row)
    return out


def write(path, rows, comment):
    with open(path, "w", newline="") as fh:
        fh.write(f"# {comment}; {platform.platform()}, numpy {np.__version__}\n")
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    quick = "--quick" in argv
    if quick:
        rows = study(2, 20, [32, 64, 128], 2) + study(3, 30, [16, 24, 32], 2)
    else:
        rows = (study(2, 40, [32, 64, 128, 256, 512, 1024], 4)
                + study(3, 40, [16, 24, 32, 48, 64, 96], 4))
    o = orders(rows)
    for r in o:
        print("orders", r)
    RESULTS.mkdir(exist_ok=True)
    write(RESULTS / "label_image_convergence.csv", rows,
          "label images of periodic Voronoi tissues vs the exact complex, mean over seeds")
    write(RESULTS / "label_image_orders.csv", o,
          "least-squares slopes of log(error) against log(h)")
    return rows, o


if __name__ == "__main__":
    main()
