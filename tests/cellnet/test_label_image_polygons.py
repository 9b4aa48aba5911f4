"""Polygonal complexes of 2D label images (``polygon_complex``): exact on blocks, close to the
tessellation a rasterised Voronoi image was made from, valid for the vertex model, clear
errors on images that are not a polygonal tissue."""
import numpy as np
import pytest
import scipy.spatial

import cellnet
from cellnet.tissues.label_image import merge_fragments, polygon_complex, voronoi_label_image
from cellnet.vertex import VertexTissue


def inner_pairs(cx):
    wc = cx.wall_cells
    return set(map(tuple, np.sort(wc[wc[:, 1] >= 0], axis=1).tolist()))


def rasterised_voronoi(seed, N, lloyd_iterations=0):
    net = cellnet.voronoi_tissue(30, box=(1.0, 1.0), periodic=False, seed=seed,
                                 lloyd_iterations=lloyd_iterations)
    lab = voronoi_label_image(net.position, (1.0, 1.0), (N, N))  # label k + 1: cell k
    # a few pixels of thin cells join theirs only through a corner: give them away
    return net.geometry, merge_fragments(lab, background=None, connectivity=1)


def test_blocks_with_a_background_hole_are_exact():
    # 3 x 3 blocks of 4 x 2 pixels (spacing 0.5 x 2: 2 x 4 cells); the middle one is a hole
    idx = np.indices((12, 6))
    lab = (idx[0] // 4) * 3 + idx[1] // 2 + 10
    lab[4:8, 2:4] = 0
    lab = lab.T  # the image, indexed (y, x): (6, 12) pixels of (dy, dx) = (2, 0.5)
    cx = polygon_complex(lab, spacing=(2.0, 0.5), background=0)
    assert cx.n_cells == 8 and cx.dim == 2 and not cx.periodic
    np.testing.assert_allclose(cx.cell_volumes(), 8.0)
    # junctions: the 16 corners of the block grid minus none (the hole's corners are where
    # two cells meet the hole), every wall a block side of length 2 or 4
    assert cx.vertices.shape == (16, 2)
    np.testing.assert_allclose(np.sort(np.unique(cx.vertices[:, 0])), [0, 2, 4, 6])
    np.testing.assert_allclose(np.sort(np.unique(cx.vertices[:, 1])), [0, 4, 8, 12])
    outer = cx.wall_cells[:, 1] < 0
    assert outer.sum() == 12 + 4  # 12 on the image border, 4 around the hole
    assert cx.wall_areas()[outer].sum() == pytest.approx(2 * (6 + 12) + 2 * (2 + 4))
    assert len(inner_pairs(cx)) == 12 - 4


def test_rasterised_voronoi_gives_back_its_tessellation():
    # measured (seed 3, 512^2 pixels): same 30 cells, 70 neighbour pairs and 62 vertices;
    # vertices within 1.17 px, areas within 1.24 % (256^2: 1.07 px, 2.6 %)
    N = 512
    cx0, lab = rasterised_voronoi(3, N)
    cx = polygon_complex(lab, spacing=1.0 / N, background=None)
    assert cx.n_cells == cx0.n_cells == 30
    assert inner_pairs(cx) == inner_pairs(cx0)
    assert np.count_nonzero(cx.wall_cells[:, 1] < 0) == np.count_nonzero(cx0.wall_cells[:, 1] < 0)
    assert cx.vertices.shape == cx0.vertices.shape
    d0, _ = scipy.spatial.cKDTree(cx.vertices).query(cx0.vertices)
    d1, _ = scipy.spatial.cKDTree(cx0.vertices).query(cx.vertices)
    assert max(d0.max(), d1.max()) * N < 2.0
    np.testing.assert_allclose(cx.cell_volumes(), cx0.cell_volumes(), rtol=0.03)
    np.testing.assert_allclose(cx.box, [1.0, 1.0])  # no background: the image is the box


def test_the_complex_runs_in_the_vertex_model():
    cx0, lab = rasterised_voronoi(3, 256, lloyd_iterations=3)
    cx = polygon_complex(lab, spacing=1.0 / 256, background=None)
    m = VertexTissue(cx, Y=1.0, tau=1.0, e_star=0.01, kappa=0.5, pi=0.3, osmolytes="conserved")
    res = m.simulate((0.0, 1.0), strain0=0.05, rtol=1e-6)
    assert res.success
    assert abs(res.stats["water_balance_error"]) < 1e-13
    assert res.stats["equilibrium_residual"] < 1e-8
    np.testing.assert_allclose(res.volume[0], cx.cell_volumes(), rtol=1e-12)


def test_shipped_meristem_image_runs_in_the_vertex_model():
    from cellnet.data import meristem_image

    lab, spacing = meristem_image()
    cx = polygon_complex(lab, spacing=spacing)
    net = cellnet.from_label_image(lab, spacing=spacing)
    assert cx.n_cells == net.n_cells == 148 and cx.box is None  # a dome in background
    assert inner_pairs(cx) == set(map(tuple, net.edges.tolist()))
    # straight chords cut the dome's curved outline: the outer cells lose area
    ratio = cx.cell_volumes() / net.volume
    outer = np.unique(cx.wall_cells[cx.wall_cells[:, 1] < 0, 0])
    inner = np.setdiff1d(np.arange(cx.n_cells), outer)
    assert np.abs(ratio[inner] - 1).max() < 0.12
    assert 0.97 < cx.cell_volumes().sum() / net.volume.sum() < 1.0
    m = VertexTissue(cx, Y=1.0, tau=1.0, e_star=0.01, kappa=0.5, pi=0.3, osmolytes="conserved")
    res = m.simulate((0.0, 1.0), strain0=0.05, rtol=1e-6)
    assert res.success and abs(res.stats["water_balance_error"]) < 1e-13


def test_errors_name_the_parameter_or_label():
    with pytest.raises(ValueError, match="labels: must be a 2D array"):
        polygon_complex(np.ones((3, 3, 3), dtype=int))
    with pytest.raises(ValueError, match="spacing"):
        polygon_complex(np.ones((3, 3), dtype=int), spacing=-1.0)
    lab = np.array([[1, 1, 2, 2],
                    [3, 3, 3, 3],
                    [1, 1, 2, 2]])
    with pytest.raises(ValueError, match="cell 1 is in 2 separate pieces"):
        polygon_complex(lab, background=None)
    # 5 joins its piece only through a corner
    lab = np.array([[1, 1, 2, 2],
                    [1, 5, 2, 2],
                    [3, 3, 5, 4],
                    [3, 3, 4, 4]])
    lab[1, 1], lab[2, 2] = 5, 5
    with pytest.raises(ValueError, match="cell 5 touches itself across the pixel corner"):
        polygon_complex(lab, background=None)
    # a cell enclosed by another one: its boundary has no junction
    lab = np.full((6, 6), 1)
    lab[:, 3:] = 2
    lab[2:4, 1] = 7
    with pytest.raises(ValueError, match="cell 1 with cell 7 is a closed loop"):
        polygon_complex(lab, background=None)
    # a cell with two junctions only (a lens between two cells)
    lab = np.array([[1, 1, 1, 1],
                    [1, 2, 2, 1],
                    [3, 3, 3, 3]])
    with pytest.raises(ValueError, match="cell 2 has 2 junctions"):
        polygon_complex(lab, background=None)


def test_from_label_image_attaches_the_polygons_as_geometry():
    from cellnet.data import meristem_image

    lab, spacing = meristem_image()
    net = cellnet.from_label_image(lab, spacing=spacing, polygons=True)
    cx = polygon_complex(lab, spacing=spacing)
    np.testing.assert_array_equal(net.geometry.wall_cells, cx.wall_cells)
    np.testing.assert_array_equal(net.geometry.vertices, cx.vertices)
    assert VertexTissue(net).complex.n_cells == 148
    assert cellnet.from_label_image(lab, spacing=spacing).geometry is None
    with pytest.raises(ValueError, match="polygons: needs a 2D image"):
        cellnet.from_label_image(np.arange(8).reshape(2, 2, 2), background=None,
                                 polygons=True)
    # cells 1 and 2 meet along two separate walls (3 and 5 lie between them)
    lab = np.array([[1, 1, 1, 1, 1, 1],
                    [2, 2, 3, 5, 2, 2],
                    [2, 2, 2, 2, 2, 2]])
    lab = np.pad(lab, 1, constant_values=4)
    assert polygon_complex(lab, background=4).n_cells == 4  # a valid complex
    with pytest.raises(ValueError, match="cells 1 and 2 meet along 2 separate walls"):
        cellnet.from_label_image(lab, background=4, polygons=True)


def test_outline_tolerance_follows_a_curved_outline_with_outer_polylines():
    """The dome's outer walls as polylines within 1.5 pixels: the outer cells keep their
    pixel area far better than with one chord per wall (measured min ratio 0.86 against
    0.51), inner walls and cells unchanged, and the vertex model runs on it."""
    from cellnet.data import meristem_image

    lab, spacing = meristem_image()
    net = cellnet.from_label_image(lab, spacing=spacing)
    chord = polygon_complex(lab, spacing=spacing)
    poly = polygon_complex(lab, spacing=spacing, outline_tolerance=1.5)
    outer = np.unique(chord.wall_cells[chord.wall_cells[:, 1] < 0, 0])
    inner = np.setdiff1d(np.arange(chord.n_cells), outer)
    r_chord, r_poly = chord.cell_volumes() / net.volume, poly.cell_volumes() / net.volume
    assert r_chord[outer].min() < 0.6 and r_poly[outer].min() > 0.8
    np.testing.assert_allclose(r_poly[inner], r_chord[inner], rtol=1e-12)
    assert inner_pairs(poly) == inner_pairs(chord)
    assert len(poly.vertices) > len(chord.vertices)  # the polylines' corners
    assert abs(poly.cell_volumes().sum() / net.volume.sum() - 1) < 0.01
    # every polyline corner lies on the pixel boundary within the tolerance: on a corner
    # of the grid (integer multiples of the spacing)
    np.testing.assert_allclose(poly.vertices / spacing, np.rint(poly.vertices / spacing),
                               atol=1e-9)
    via = cellnet.from_label_image(lab, spacing=spacing, polygons=True, outline_tolerance=1.5)
    np.testing.assert_array_equal(via.geometry.vertices, poly.vertices)
    m = VertexTissue(poly, Y=1.0, tau=1.0, e_star=0.01, kappa=0.5, pi=0.3,
                     osmolytes="conserved")
    res = m.simulate((0.0, 0.5), strain0=0.05, rtol=1e-6)
    assert res.success and abs(res.stats["water_balance_error"]) < 1e-13
    with pytest.raises(ValueError, match="outline_tolerance: must be None or a number"):
        polygon_complex(lab, outline_tolerance=0.0)
    with pytest.raises(ValueError, match="outline_tolerance: only with polygons=True"):
        cellnet.from_label_image(lab, outline_tolerance=1.0)
