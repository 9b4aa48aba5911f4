"""The pixel size of segmented TIFF stacks from their metadata (OME-TIFF, ImageJ, resolution
tags per centimetre), in micrometres; files without one leave lengths in pixels, with a
warning when a scene reads them."""
import numpy as np
import pytest

tifffile = pytest.importorskip("tifffile")

from cellnet.tissues.label_image import read_label_image  # noqa: E402


def _stack():
    lab = np.zeros((3, 8, 10), dtype=np.uint16)
    lab[:, :, :5], lab[:, :, 5:] = 1, 2
    return lab


def test_ome_tiff_physical_sizes(tmp_path):
    path = tmp_path / "s.ome.tif"
    tifffile.imwrite(path, _stack(), metadata={"axes": "ZYX", "PhysicalSizeX": 0.25,
                                               "PhysicalSizeY": 0.25, "PhysicalSizeZ": 0.5,
                                               "PhysicalSizeXUnit": "µm"})
    labels, spacing = read_label_image(path)
    assert labels.shape == (3, 8, 10)
    np.testing.assert_allclose(spacing, [0.5, 0.25, 0.25])
    path = tmp_path / "nm.ome.tif"
    tifffile.imwrite(path, _stack()[0], metadata={"axes": "YX", "PhysicalSizeX": 250.0,
                                                  "PhysicalSizeXUnit": "nm",
                                                  "PhysicalSizeY": 250.0,
                                                  "PhysicalSizeYUnit": "nm"})
    np.testing.assert_allclose(read_label_image(path)[1], [0.25, 0.25])


def test_imagej_tiff_resolution_and_z_spacing(tmp_path):
    path = tmp_path / "ij.tif"
    tifffile.imwrite(path, _stack(), imagej=True, resolution=(4.0, 4.0),
                     metadata={"spacing": 0.5, "unit": "um", "axes": "ZYX"})
    np.testing.assert_allclose(read_label_image(path)[1], [0.5, 0.25, 0.25])
    path = tmp_path / "mm.tif"
    tifffile.imwrite(path, _stack()[0], imagej=True, resolution=(2000.0, 2000.0),
                     metadata={"unit": "mm"})
    np.testing.assert_allclose(read_label_image(path)[1], [0.5, 0.5])  # um


def test_resolution_per_centimetre_and_files_without_a_physical_size(tmp_path):
    path = tmp_path / "cm.tif"
    tifffile.imwrite(path, _stack()[0], resolution=(40000.0, 40000.0), resolutionunit=3)
    np.testing.assert_allclose(read_label_image(path)[1], [0.25, 0.25])
    path = tmp_path / "dpi.tif"  # 72 dots per inch: a display resolution, not a pixel size
    tifffile.imwrite(path, _stack()[0], resolution=(72.0, 72.0), resolutionunit=2)
    assert read_label_image(path)[1] is None
    path = tmp_path / "none.tif"  # no unit: pixels per micrometre
    tifffile.imwrite(path, _stack()[0], resolution=(4.0, 2.0), resolutionunit=1)
    np.testing.assert_allclose(read_label_image(path)[1], [0.5, 0.25])
    path = tmp_path / "plain.tif"
    tifffile.imwrite(path, _stack()[0])
    assert read_label_image(path)[1] is None


def test_a_scene_takes_the_tiff_pixel_size_in_um(tmp_path):
    from cellnet.app.runs import compute
    from cellnet.app.validate import validate_scene

    path = tmp_path / "ij.tif"
    tifffile.imwrite(path, _stack()[0], imagej=True, resolution=(4.0, 4.0),
                     metadata={"unit": "micron"})
    scene = validate_scene(dict(model="network", network={"kind": "label_image",
                                                          "path": str(path)},
                                run={"t_end": 0.1, "n_output": 2}))
    outcome = compute(scene)
    assert outcome.tissue.network.length_unit == "um"
    assert outcome.tissue.network.volume.sum() == pytest.approx(80 * 0.25 ** 2)
