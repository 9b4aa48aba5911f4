"""Make the synthetic 2D meristem-like label image shipped as ``meristem_2d.npz``.

A longitudinal section through a shoot apical meristem, schematically: a dome (a half
ellipse on a flat base) of cells with an outer layer (L1) of cells flattened along the
surface and a Lloyd-relaxed irregular corpus inside, outside the dome the background
(label 0). The labels are the cells' indices plus 1, shuffled (segmentations do not number
cells in order), so the image exercises non-contiguous handling only through the shuffle.

The image is stored as scikit-image, napari and tifffile index images, ``(row, col) = (y,
x)``, apex up: ``imshow(labels)`` shows the dome standing on its base, and
:func:`cellnet.from_label_image` puts its cells at ``(x, y)`` with ``y`` growing downwards
(the dome's base at ``y = 40`` um, its summit near ``y = 10`` um). It is built in a frame with
``y`` up from the base and turned into that image at the end.

Deterministic: ``python -m cellnet.data.make_meristem`` rewrites the same file (seed 7).
Spacing: 0.25 um per pixel (stored in the file as ``spacing``).
"""
import pathlib

import numpy as np

from cellnet.tissues.label_image import voronoi_label_image

OUT = pathlib.Path(__file__).with_name("meristem_2d.npz")
SHAPE = (240, 160)          # pixels along x, y of the frame it is built in (image: 160 x 240)
SPACING = 0.25              # um per pixel
SEMI_AXES = (26.0, 30.0)    # dome half-width and height, um
L1_DEPTH = 3.0              # thickness of the outer layer, um


def make(seed=7):
    rng = np.random.default_rng(seed)
    Lx, Ly = SHAPE[0] * SPACING, SHAPE[1] * SPACING
    cx = Lx / 2
    a, b = SEMI_AXES

    def inside(p, shrink=0.0):
        return ((p[:, 0] - cx) / (a - shrink)) ** 2 + (p[:, 1] / (b - shrink)) ** 2 < 1.0

    # outer layer: generators along the dome at half the L1 depth, about 4 um apart
    t = np.linspace(0.0, np.pi, 40)
    l1 = np.stack([cx + (a - L1_DEPTH / 2) * np.cos(t), (b - L1_DEPTH / 2) * np.sin(t)], 1)
    l1 = l1[l1[:, 1] > 0.5]
    # corpus: random generators, relaxed by Lloyd steps on the pixel grid
    pts = rng.uniform([cx - a, 0.0], [cx + a, b], size=(400, 2))
    pts = pts[inside(pts, L1_DEPTH * 1.2)][:110]
    box = (Lx, Ly)
    for _ in range(8):
        lab = np.ascontiguousarray(voronoi_label_image(  # indexed (x, y)
            np.concatenate([l1, pts]), box, SHAPE[::-1], first_label=0).T)
        xs = (np.indices(SHAPE).reshape(2, -1).T + 0.5) * SPACING
        own = lab.ravel()
        keep = inside(xs, L1_DEPTH) & (own >= len(l1))
        k = own[keep] - len(l1)
        cnt = np.bincount(k, minlength=len(pts))
        moved = np.stack([np.bincount(k, weights=xs[keep, d], minlength=len(pts))
                          for d in range(2)], 1)
        ok = cnt > 0
        pts[ok] = moved[ok] / cnt[ok, None]
    gen = np.concatenate([l1, pts])
    lab = np.ascontiguousarray(voronoi_label_image(gen, box, SHAPE[::-1], first_label=1).T)
    xs = (np.indices(SHAPE).reshape(2, -1).T + 0.5) * SPACING
    lab.ravel()[~inside(xs)] = 0
    # shuffle the labels, as a segmentation numbers cells in no particular order
    perm = np.concatenate([[0], rng.permutation(len(gen)) + 1])
    # the image: rows are y from the top (the summit) down to the base, columns x
    return np.ascontiguousarray(perm[lab].astype(np.int32).T[::-1])


def main():
    labels = make()
    np.savez_compressed(OUT, labels=labels, spacing=np.array([SPACING, SPACING]))
    return OUT


if __name__ == "__main__":
    print(main())
