"""Image axes as scikit-image, napari and tifffile: a 2D image is (row, col) = (y, x), a 3D
one (z, y, x), spacing in the same order; positions come out as (x, y[, z]); figures draw y
downwards so that a tissue looks as imshow shows its image."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import skimage.measure  # noqa: E402

import cellnet  # noqa: E402
from cellnet.tissues.label_image import polygon_complex, voronoi_label_image  # noqa: E402


def _wide_image():
    """3 rows of cells, 2 columns: 12 x 20 pixels; label = 1 + 2 * row + col."""
    r, c = np.mgrid[0:12, 0:20]
    return (1 + 2 * (r // 4) + c // 10).astype(np.int32)


def test_2d_positions_are_x_along_columns_and_y_down_the_rows():
    lab = _wide_image()
    dy, dx = 0.5, 2.0
    net = cellnet.from_label_image(lab, spacing=(dy, dx), background=None)
    # scikit-image's centroids are (row, col) of pixel indices: ours are (x, y) of centres
    props = skimage.measure.regionprops(lab)
    rc = np.array([p.centroid for p in props])  # in label order = cell order
    np.testing.assert_allclose(net.position, (rc[:, ::-1] + 0.5) * (dx, dy))
    # label 1 (row 0, col 0) is at the top left, label 2 to its right, label 3 below it
    x, y = net.position.T
    assert x[1] > x[0] and y[1] == pytest.approx(y[0]) and y[2] > y[0]
    assert net.y_down
    # the image covers [0, 20 dx] x [0, 12 dy]
    assert net.volume.sum() == pytest.approx(20 * dx * 12 * dy)


def test_3d_positions_are_x_y_z_of_a_z_y_x_stack():
    z, y, x = np.mgrid[0:4, 0:6, 0:10]
    lab = (1 + (x >= 5) + 2 * (z >= 2)).astype(np.int32)  # split along x and along z
    net = cellnet.from_label_image(lab, spacing=(3.0, 1.0, 0.5), background=None)
    pos = net.position
    np.testing.assert_allclose(pos[:, 0], [1.25, 3.75, 1.25, 3.75])   # x: dx = 0.5
    np.testing.assert_allclose(pos[:, 1], 3.0)                       # y: dy = 1
    np.testing.assert_allclose(pos[:, 2], [3.0, 3.0, 9.0, 9.0])      # z: dz = 3
    # the wall between labels 1 and 2 is normal to x: area 6 dy x 2 dz
    k = np.flatnonzero((net.edges == [0, 1]).all(axis=1))[0]
    assert net.wall_area[k] == pytest.approx(6 * 1.0 * 2 * 3.0)


def test_a_field_along_x_splits_the_image_by_columns():
    lab = _wide_image()
    net = cellnet.from_label_image(lab, spacing=1.0, background=None)
    from cellnet.app.schema import make_field

    E = make_field({"type": "step", "axis": 0, "at": 10.0, "left": 1.0, "right": 0.5})
    values = E(net.position)
    # left column (labels 1, 3, 5: col // 10 == 0) stiff, right column soft
    np.testing.assert_array_equal(values, [1.0, 0.5] * 3)


def test_voronoi_label_image_round_trip_keeps_the_points_coordinates():
    pts = np.array([[0.3, 0.2], [1.6, 0.25], [1.0, 0.8]])
    box = (2.0, 1.0)
    lab = voronoi_label_image(pts, box, (50, 100))  # rows = y, cols = x
    assert lab.shape == (50, 100)
    for k, (px, py) in enumerate(pts):  # the pixel holding each generator has its label
        assert lab[int(py / 0.02), int(px / 0.02)] == k + 1
    net = cellnet.from_label_image(lab, spacing=0.02, background=None)
    assert np.linalg.norm(net.position - pts, axis=1).max() < 0.35


def test_polygons_are_in_x_y_and_counter_clockwise():
    lab = _wide_image()
    cx = polygon_complex(lab, spacing=(0.5, 2.0), background=None)
    np.testing.assert_allclose(cx.vertices.max(axis=0), [40.0, 6.0])
    np.testing.assert_allclose(cx.cell_volumes(), 10 * 2.0 * 4 * 0.5)


def test_a_label_image_tissue_is_drawn_as_imshow_shows_its_image():
    from cellnet.io.drawing import draw_label_image, draw_tissue

    lab = _wide_image()
    net = cellnet.from_label_image(lab, spacing=1.0, background=None)
    fig, (a1, a2) = plt.subplots(1, 2)
    im = draw_label_image(lab, np.arange(6.0), spacing=1.0, background=None, ax=a1)
    draw_tissue(net, np.arange(6.0), ax=a2)
    for ax in (a1, a2):
        assert ax.yaxis_inverted() and not ax.xaxis_inverted()
    # label 1 (top left in imshow) is drawn at the top left of the tissue figure
    top_left = a2.transData.transform(net.position[0])
    below = a2.transData.transform(net.position[2])
    right = a2.transData.transform(net.position[1])
    assert below[1] < top_left[1] and right[0] > top_left[0]  # display y grows upwards
    np.testing.assert_array_equal(np.ma.getdata(im.get_array())[0, :10], 0.0)
    plt.close(fig)


def test_the_shipped_meristem_stands_apex_up():
    from cellnet.data import meristem_image

    lab, spacing = meristem_image()
    rows = np.flatnonzero((lab > 0).any(axis=1))
    width = (lab > 0).sum(axis=1)
    # the dome: narrow at its top rows, widest at its base (the last rows)
    assert width[rows[0]] < width[rows[-1]] / 3 and rows[-1] == lab.shape[0] - 1
    net = cellnet.from_label_image(lab, spacing=spacing)
    summit = np.argmin(net.position[:, 1])
    assert abs(net.position[summit, 0] - lab.shape[1] * spacing[1] / 2) < 3.0
