"""Curved shared walls in label images (issue 23 S4, deliverable 2): the default estimator
``wall_area="auto"`` measures them within a stated bound, and a wall whose estimate no surface
could have against its pixel boundary is named in a warning.

Measured (tools: the cases below at rising resolution; true length or area in brackets):
disc in a square cell (2 pi R), disc in a C-shaped ring open to the outside (the circle less
the gap), half-disc against the rest of a half-plane (pi R), ball in a cube (4 pi R^2).
Relative error of ``auto`` (``vector`` in brackets):

============  ==========  ==========  ==========  ==========  ==========
R (pixels)    4           8           16          32          64
disc          -1.2 %      +0.1 %      +0.5 %      +0.4 %      +0.6 %   (vector: count +27 %)
C-ring        -1.3 %      +0.2 %      +1.4 %      +1.5 %      +0.5 %   (vector -92 ... -94 %)
half-disc     -0.1 %      +1.6 %      +0.8 %      +0.8 %      +0.6 %   (vector -36 %)
ball          0.0 % (4)   +1.0 % (8)  -0.2 % (12) +0.5 % (16)          (vector +49 ... +55 %)
============  ==========  ==========  ==========  ==========  ==========

The bound tested: 2 % from R = 4 pixels on (the estimator's width is 1.5 pixels; the bias
that remains, about 0.5 %, is the staircase's, and does not shrink with R). On straight walls
(a rasterised 30-cell Voronoi tissue, 64 ... 512 pixels a side) ``auto`` equals ``vector``
(median relative error 3.1 %, 1.4 %, 1.0 %, 0.5 %) but for walls it finds curved.
"""
import warnings

import numpy as np
import pytest

import cellnet
from cellnet.tissues.label_image import (WallAreaWarning, cell_labels, from_label_image,
                                         voronoi_label_image)


def _wall(lab, a, b, **kw):
    net = from_label_image(lab, **kw)
    cells = list(cell_labels(lab))
    i, j = sorted((cells.index(a), cells.index(b)))
    return float(net.wall_area[(net.edges[:, 0] == i) & (net.edges[:, 1] == j)].sum())


def disc(R):
    n = int(4 * R)
    y, x = np.mgrid[:n, :n] + 0.5
    lab = np.full((n, n), 2)
    lab[np.hypot(x - 1.6 * R, y - 1.6 * R) < R] = 1
    return lab, 2 * np.pi * R


def c_ring(R):
    n = int(4 * R)
    c = n / 2
    y, x = np.mgrid[:n, :n] + 0.5
    r = np.hypot(x - c, y - c)
    lab = np.zeros((n, n), int)
    lab[r < 1.8 * R] = 2
    lab[r < R] = 1
    lab[(x > c) & (np.abs(y - c) < 0.2 * R) & (r >= R)] = 0  # the gap, to the outside
    return lab, 2 * np.pi * R - 2 * R * np.arcsin(0.2)


def half_disc(R):
    n = int(4 * R)
    c = n / 2
    y, x = np.mgrid[:n, :n] + 0.5
    lab = np.zeros((n, n), int)
    up = y < c
    lab[up] = 2
    lab[up & (np.hypot(x - c, y - c) < R)] = 1
    return lab, np.pi * R


def ball(R):
    n = int(3.5 * R)
    z, y, x = np.mgrid[:n, :n, :n] + 0.5
    lab = np.full((n, n, n), 2)
    lab[np.sqrt((x - 1.5 * R) ** 2 + (y - 1.5 * R) ** 2 + (z - 1.5 * R) ** 2) < R] = 1
    return lab, 4 * np.pi * R ** 2


@pytest.mark.parametrize("make, radii", [(disc, (4, 8, 16, 32)), (c_ring, (4, 8, 16, 32)),
                                         (half_disc, (4, 8, 16, 32)), (ball, (4, 8))])
def test_curved_walls_within_two_percent(make, radii):
    for R in radii:
        lab, true = make(R)
        assert _wall(lab, 1, 2) == pytest.approx(true, rel=0.02), (make.__name__, R)


def test_the_vector_area_of_a_curved_wall_is_named_in_a_warning():
    lab, true = c_ring(16)
    with pytest.warns(WallAreaWarning, match=r"cells 1 and 2: \S+ against a pixel boundary"):
        assert _wall(lab, 1, 2, wall_area="vector") < 0.1 * true  # the chord of the gap
    lab, true = half_disc(16)
    with pytest.warns(WallAreaWarning, match="cells 1 and 2"):
        assert _wall(lab, 1, 2, wall_area="vector") == pytest.approx(2 / np.pi * true,
                                                                     rel=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the default estimator needs no warning
        _wall(lab, 1, 2)


def test_straight_walls_keep_the_vector_estimate():
    pts = np.random.default_rng(1).uniform(size=(30, 2))
    lab = voronoi_label_image(pts, (1.0, 1.0), (128, 128))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        auto = from_label_image(lab, spacing=1 / 128)
    vec = from_label_image(lab, spacing=1 / 128, wall_area="vector")
    same = np.isclose(auto.wall_area, vec.wall_area, rtol=1e-12)
    assert same.mean() > 0.9  # but for the few walls it finds curved
    exact = cellnet.voronoi_tissue(None, points=pts, periodic=False)
    truth = dict(zip(map(tuple, exact.edges.tolist()), exact.wall_area))
    err = [abs(a / truth[e] - 1) for e, a in zip(map(tuple, auto.edges.tolist()),
                                                  auto.wall_area) if truth.get(e, 0) > 0.05]
    assert np.median(err) < 0.02


def test_wall_area_choices_are_checked():
    lab, _ = disc(4)
    with pytest.raises(ValueError, match="wall_area: must be 'auto', 'vector', 'normal'"):
        from_label_image(lab, wall_area="curved")
    assert _wall(lab, 1, 2, wall_area="normal") == pytest.approx(_wall(lab, 1, 2))
