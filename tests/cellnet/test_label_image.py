"""Networks from label images: exact on axis-aligned blocks, convergent on rasterised Voronoi
tessellations, clear errors on bad images."""
import importlib.util
import pathlib

import numpy as np
import pytest

import cellnet
from cellnet.tissues.label_image import cell_labels, merge_fragments, voronoi_label_image

# the comparison with the exact complex is the benchmark's (one definition of the errors)
_spec = importlib.util.spec_from_file_location(
    "label_image_convergence",
    pathlib.Path(__file__).parents[2] / "benchmarks" / "label_image_convergence.py")
_conv = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_conv)
centroid_network, errors, wall_error = _conv.centroid_network, _conv.errors, _conv.wall_error


def blocks(shape, block):
    """A grid of blocks (labels 0.., x fastest) indexed ``(x, y[, z])``: ``.T`` is its image,
    indexed ``(y, x)`` / ``(z, y, x)`` as ``from_label_image`` reads images."""
    idx = np.indices(shape)
    nb = [s // b for s, b in zip(shape, block)]
    lab = np.zeros(shape, dtype=np.int64)
    stride = 1
    for d in range(len(shape)):
        lab += (idx[d] // block[d]) * stride
        stride *= nb[d]
    return lab


def sorted_walls(net):
    order = np.lexsort(np.column_stack([net.edges, net.offset]).T[::-1])
    return net.edges[order], net.offset[order], net.wall_area[order], net.distance[order]


@pytest.mark.parametrize("periodic", [False, True])
def test_blocks_2d_anisotropic_spacing(periodic):
    # 3 x 3 cells of 4 x 2 voxels, voxels 0.5 x 2: cells are 2 wide and 4 high
    lab = blocks((12, 6), (4, 2)).T * 7 + 100  # labels not contiguous; (y, x) = (6, 12)
    net = cellnet.from_label_image(lab, spacing=(2.0, 0.5), background=None,
                                   periodic=periodic)
    assert net.n_cells == 9 and net.dim == 2
    np.testing.assert_allclose(net.volume, 8.0)
    np.testing.assert_array_equal(cell_labels(lab, None), 100 + 7 * np.arange(9))
    # walls across x have length 4 and distance 2; across y length 2 and distance 4
    bond = net.bond_vectors()
    across_x = np.abs(bond[:, 0]) > 1
    np.testing.assert_allclose(net.wall_area[across_x], 4.0)
    np.testing.assert_allclose(net.wall_area[~across_x], 2.0)
    np.testing.assert_allclose(net.distance[across_x], 2.0)
    np.testing.assert_allclose(net.distance[~across_x], 4.0)
    if periodic:
        assert net.n_walls == 18 and not net.outer_area.any()
        np.testing.assert_allclose(net.lattice_vectors, np.diag([6.0, 12.0]))
    else:
        assert net.n_walls == 12
        assert net.outer_area.sum() == pytest.approx(2 * (6.0 + 12.0))


@pytest.mark.parametrize("periodic", [False, True])
def test_blocks_3d_equal_the_cubic_lattice(periodic):
    lab = blocks((9, 9, 6), (3, 3, 2)).T  # (z, y, x) = (6, 9, 9), spacing (dz, dy, dx)
    net = cellnet.from_label_image(lab, spacing=(0.75, 0.5, 0.5), background=None,
                                   periodic=periodic)
    ref = cellnet.cubic_lattice(3, 3, 3, spacing=1.5, periodic=periodic)
    np.testing.assert_allclose(net.volume, ref.volume)
    np.testing.assert_allclose(net.position, ref.position)
    np.testing.assert_allclose(net.outer_area, ref.outer_area)
    for a, b in zip(sorted_walls(net), sorted_walls(ref)):
        np.testing.assert_allclose(a, b)


def test_background_gives_outer_walls_without_staircase_bias():
    # a disc of radius R cut into four quadrant cells: each cell's outer wall is a quarter
    # circle; counting pixel edges would give 4/pi times too much
    N, R = 200, 70.0
    y, x = np.mgrid[0:N, 0:N] + 0.5 - N / 2
    lab = 1 + (x > 0) + 2 * (y > 0)
    lab[x * x + y * y > R * R] = 0
    net = cellnet.from_label_image(lab)
    assert net.n_cells == 4
    np.testing.assert_allclose(net.outer_area, np.pi * R / 2, rtol=0.01)
    np.testing.assert_allclose(net.volume, np.pi * R * R / 4, rtol=0.01)
    # the straight walls between quadrants: length R
    np.testing.assert_allclose(net.wall_area[net.distance > 10], R, rtol=0.02)


def test_rasterised_voronoi_2d_converges():
    pts = np.random.default_rng(3).uniform(size=(20, 2))
    coarse, fine = errors(pts, (1.0, 1.0), 64), errors(pts, (1.0, 1.0), 256)
    for key in ("volume", "wall_vector"):
        assert fine[key] < coarse[key] / 2.5, key
    for key in ("K", "L_h"):  # K is a sum of many walls' errors of both signs: noisier
        assert fine[key] < coarse[key] / 2, key
    assert fine["wall_vector"] < 0.03 and fine["K"] < 0.01
    # the plain face count keeps its bias
    assert fine["wall_count"] > 0.2 and fine["K_count"] > 0.2


def test_rasterised_voronoi_3d_converges():
    pts = np.random.default_rng(4).uniform(size=(30, 3))
    coarse, fine = errors(pts, (1.0, 1.0, 1.0), 20), errors(pts, (1.0, 1.0, 1.0), 40)
    for key in ("volume", "wall_vector", "K"):
        assert fine[key] < coarse[key] / 1.5, key
    assert fine["wall_vector"] < 0.1 and fine["K"] < 0.05
    assert fine["wall_count"] > 0.4


def test_bounded_rasterised_voronoi_matches_the_complex():
    pts = np.random.default_rng(6).uniform(size=(25, 2)) * (2.0, 1.0)
    ref = centroid_network(pts, (2.0, 1.0), False)
    lab = voronoi_label_image(pts, (2.0, 1.0), (200, 400))  # (rows, cols) = (y, x)
    net = cellnet.from_label_image(lab, spacing=0.005)
    assert wall_error(ref, net) < 0.03
    np.testing.assert_allclose(net.volume, ref.volume, rtol=0.02)
    assert net.outer_area.sum() == pytest.approx(6.0, rel=1e-12)
    np.testing.assert_allclose(net.outer_area, ref.outer_area, atol=0.02)


# ----------------------------------------------------------------------------- bad images

def test_errors_name_the_problem():
    good = blocks((4, 4), (2, 2)) + 1
    with pytest.raises(ValueError, match="^labels: must be an array of integers"):
        cellnet.from_label_image(good.astype(float))
    with pytest.raises(ValueError, match="^labels: must be an array of integers"):
        cellnet.from_label_image(good > 2)
    with pytest.raises(ValueError, match="^labels: must be a 2D or 3D array"):
        cellnet.from_label_image(good.ravel())
    with pytest.raises(ValueError, match="^labels: holds a single cell"):
        cellnet.from_label_image(np.full((4, 4), 5))
    with pytest.raises(ValueError, match="^labels: holds no cell"):
        cellnet.from_label_image(np.zeros((4, 4), dtype=int))
    pieces = good.copy()
    pieces[3, 3] = 1  # label 1 also in the far corner
    with pytest.raises(ValueError, match="^labels: cell 1 is in 2 separate pieces"):
        cellnet.from_label_image(pieces)
    lonely = np.zeros((8, 8), dtype=np.int32)
    lonely[0:2, 0:4] = 1
    lonely[2:4, 0:4] = 2
    lonely[6:8, 6:8] = 9
    with pytest.raises(ValueError, match="^labels: cell 9 touches no other cell"):
        cellnet.from_label_image(lonely)
    with pytest.raises(ValueError, match="^spacing: must be a length > 0"):
        cellnet.from_label_image(good, spacing=(1.0, 0.0))
    with pytest.raises(ValueError, match="^spacing: must be a length > 0"):
        cellnet.from_label_image(good, spacing=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="^background: must be an integer"):
        cellnet.from_label_image(good, background=1.5)
    with pytest.raises(ValueError, match="^wall_area: must be"):
        cellnet.from_label_image(good, wall_area="marching")
    with pytest.raises(ValueError, match="^labels: a periodic image cannot contain"):
        cellnet.from_label_image(good - 1, periodic=True)


def test_two_groups_that_never_touch():
    lab = np.zeros((8, 8), dtype=np.int32)
    lab[0:2, 0:4], lab[2:4, 0:4] = 1, 2
    lab[6:8, 0:4], lab[6:8, 4:8] = 3, 4
    with pytest.raises(ValueError, match=r"^labels: the cells form 2 groups"):
        cellnet.from_label_image(lab)


def test_shipped_meristem_image_is_reproducible_and_loads():
    from cellnet.data import make_meristem, meristem_image

    labels, spacing = meristem_image()
    np.testing.assert_array_equal(make_meristem.make(), labels)
    net = cellnet.from_label_image(labels, spacing=spacing)
    assert net.n_cells == 148 and net.dim == 2
    # the dome's outline: a half ellipse of semi-axes 26 and 30 um on a 52 um base
    a, b = make_meristem.SEMI_AXES
    h = 3 * (a - b) ** 2 / (a + b) ** 2
    half_perimeter = np.pi * (a + b) * (1 + h / (10 + np.sqrt(4 - 3 * h))) / 2
    assert net.outer_area.sum() == pytest.approx(half_perimeter + 2 * a, rel=0.02)
    assert net.volume.sum() == pytest.approx(np.pi * a * b / 2, rel=0.01)


def _blocks():
    lab = np.zeros((40, 30), int)
    lab[2:20, 3:15] = 5
    lab[20:38, 3:15] = 7
    lab[2:38, 15:27] = 9
    return lab


def test_2d_label_images_carry_counter_clockwise_outlines_of_their_cells():
    net = cellnet.from_label_image(_blocks(), spacing=(0.5, 2.0))
    assert len(net.outlines) == net.n_cells
    for q, v, x in zip(net.outlines, net.volume, net.position):
        a = 0.5 * (np.dot(q[:, 0], np.roll(q[:, 1], -1)) - np.dot(q[:, 1], np.roll(q[:, 0], -1)))
        # counter-clockwise, the cell's area less the four half-pixel corner cuts
        assert 0 < v - a <= 4 * 0.5 * 0.5 * 2.0 / 2 + 1e-12
        assert np.all(q.min(0) < x) and np.all(x < q.max(0))  # around its centroid
    # cell 0 (label 5) spans rows 2..19 (y, dy = 0.5) and columns 3..14 (x, dx = 2): its
    # outline spans that box in (x, y)
    assert np.allclose(net.outlines[0].min(0), [6.0, 1.0])
    assert np.allclose(net.outlines[0].max(0), [30.0, 10.0])


def test_outlines_are_drawn_and_stored(tmp_path):
    import h5py
    import matplotlib
    matplotlib.use("Agg")
    from cellnet.io.storage import save_result
    from cellnet.io.drawing import draw_tissue

    net = cellnet.from_label_image(_blocks())
    polys = draw_tissue(net, net.volume, label="volume")
    assert len(polys.get_paths()) == net.n_cells
    res = cellnet.Tissue(net, k=1.0, psi_star=0.05).simulate((0.0, 0.1), strain0=0.01)
    path = save_result(tmp_path / "run.h5", res, network=net)
    with h5py.File(path) as f:
        start = f["network/cell_polygon_start"][()]
        assert start.size == net.n_cells + 1
        assert f["network/cell_polygon_points"].shape == (start[-1], 2)


def test_outlines_are_checked():
    net = cellnet.square_lattice(2, 2)
    args = (net.volume, net.position, net.edges, net.wall_area, net.distance)
    with pytest.raises(ValueError, match="outlines: expected one polygon per cell"):
        cellnet.CellNetwork(*args, outlines=[np.zeros((3, 2))])
    with pytest.raises(ValueError, match="outlines: cell 1"):
        cellnet.CellNetwork(*args, outlines=[np.eye(3, 2)] * 1 + [np.zeros((2, 2))] * 3)
    assert cellnet.from_label_image(np.indices((2, 2, 2))[0] + 1).outlines is None


def test_merge_fragments_gives_stray_pieces_to_their_neighbours():
    """A cell's smaller piece takes its neighbours' label; across the sides of a periodic
    image the two corners touch (one piece, kept); a piece in background becomes background."""
    good = blocks((4, 4), (2, 2)) + 1
    pieces = good.copy()
    pieces[3, 3] = 1  # label 1 also in the far corner, inside the block of label 4
    fixed = merge_fragments(pieces)
    assert fixed.dtype == pieces.dtype and np.array_equal(fixed, good)
    assert cellnet.from_label_image(fixed).n_cells == 4
    assert np.array_equal(merge_fragments(pieces, periodic=True), pieces)  # corners touch
    island = np.zeros((8, 8), dtype=np.int32)
    island[0:4, :4], island[4:8, :4] = 1, 2
    island[6, 6] = 1  # surrounded by background
    expected = island.copy()
    expected[6, 6] = 0
    assert np.array_equal(merge_fragments(island), expected)
    assert np.array_equal(merge_fragments(good), good)
