"""3D pictures and exports from what a run file keeps: sections of polyhedra and label
slices, three orthogonal sections, ``cellnet plot --field`` of 3D runs, and exports (VTK
polyhedra, a 3D label image as VTK image data with each voxel's label) that never read the
tissue's source again."""
import base64
import json
import re

import h5py
import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import cellnet  # noqa: E402
from cellnet.app.cli import main  # noqa: E402
from cellnet.app.plots import field_figure, plot_file, pyplot  # noqa: E402
from cellnet.app.runs import compute, save_outcome  # noqa: E402
from cellnet.app.validate import validate_scene  # noqa: E402
from cellnet.io.sections import CellMesh, LabelVolume, label_slice, plane_section  # noqa: E402
from cellnet.tissues.label_image import voronoi_label_image  # noqa: E402


def _area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_plane_sections_of_polyhedra():
    cubes = CellMesh.of(cellnet.cubic_lattice(4, 3, 2, spacing=0.5))
    cells, polys = plane_section(cubes, 2, 0.3)  # through the first layer
    assert cells.size == 12 and np.allclose([_area(p) for p in polys], 0.25)
    np.testing.assert_allclose(cubes.points.max(axis=0), [2.0, 1.5, 1.0])
    # bounded 3D Voronoi: the sections of its convex cells tile the box's cross-section
    net = cellnet.voronoi_tissue(40, box=(2.0, 1.0, 1.5), seed=3, periodic=False)
    mesh = CellMesh.of(net)
    for axis, value, area in ((2, 0.71, 2.0), (1, 0.4, 3.0), (0, 1.3, 1.5)):
        cells, polys = plane_section(mesh, axis, value)
        assert sum(_area(p) for p in polys) == pytest.approx(area, rel=1e-9)
    again = CellMesh.from_arrays(**mesh.arrays())
    assert all(len(a) == len(b) for a, b in zip(again.cells, mesh.cells))


def test_label_slices_are_shown_as_imshow_shows_the_stack():
    lab = np.zeros((4, 6, 10), dtype=np.int32)  # (z, y, x)
    lab[:, :, :5], lab[:, :, 5:] = 3, 8
    lab[2:] += 10  # labels 13, 18 in the upper half of z
    vol = LabelVolume(lab, (2.0, 1.0, 0.5), [3, 8, 13, 18])
    idx, extent = label_slice(vol, 2, 5.0)  # z = 5: slice 2
    assert idx.shape == (6, 10) and set(idx.ravel()) == {2, 3} and extent == (0, 5, 6, 0)
    idx, extent = label_slice(vol, 0, 4.0)  # x = 4: column 8, rows z, columns y
    assert idx.shape == (4, 6) and extent == (0, 6, 8, 0)
    np.testing.assert_array_equal(idx[:, 0], [1, 1, 3, 3])


def _run(tmp_path, scene, name="r"):
    scene = validate_scene(scene)
    return save_outcome(tmp_path / f"{name}.h5", scene, compute(scene))


def test_3d_runs_are_drawn_as_three_sections_and_exported_from_the_file(tmp_path, capsys):
    path = _run(tmp_path, dict(model="network", network={"kind": "cubic", "nx": 4, "ny": 3,
                                                         "nz": 3},
                               parameters={"k": 1.0, "psi_star": 0.05},
                               units={"length": "um", "time": "s", "pressure": "MPa"},
                               run={"t_end": 1.0, "n_output": 3}))
    with h5py.File(path, "r") as f:
        assert f["network/mesh/points"].attrs["units"] == "um"
        np.testing.assert_array_equal(f["network/cell_label"][...], np.arange(36))
    assert plot_file(path, tmp_path / "r.png")
    fig = field_figure(path, "pressure", [0.0, 1.0])
    panels = [ax for ax in fig.axes if ax.get_xlabel()]
    assert len(panels) == 6  # two times x three sections
    assert {ax.get_xlabel() for ax in panels} == {"x [um]", "y [um]"}
    assert panels[0].get_title().startswith("t = 0 s, z = 1.5 um")
    pyplot().close(fig)
    # the export reads the stored cells: a stored scene that builds another tissue changes
    # nothing
    with h5py.File(path, "r+") as f:
        sc = json.loads(f.attrs["scene"])
        sc["network"]["nx"] = 9
        f.attrs["scene"] = json.dumps(sc)
    assert main(["export", str(path), "-q", "-o", str(tmp_path / "e.pvd")]) == 0
    import meshio

    m = meshio.read(tmp_path / "e_0002.vtu")
    assert sum(len(b.data) for b in m.cells) == 36
    labels = np.concatenate(m.cell_data["cell_label"])
    assert sorted(labels) == list(range(36))


def _vti_arrays(path):
    text = path.read_text()
    out = {}
    for name, blob in re.findall(r'Name="([^"]+)" format="binary">([^<]+)<', text):
        raw = base64.b64decode(blob)
        n = np.frombuffer(raw[:4], dtype=np.uint32)[0]
        dtype = np.int32 if name == "cell_label" else np.float32
        out[name] = np.frombuffer(raw[4:4 + n], dtype=dtype)
    extent = [int(v) for v in re.search(r'WholeExtent="([^"]+)"', text).group(1).split()]
    spacing = [float(v) for v in re.search(r'Spacing="([^"]+)"', text).group(1).split()]
    return out, extent, spacing


def test_3d_label_image_runs_export_as_the_label_volume(tmp_path):
    pts = np.random.default_rng(1).uniform(size=(12, 3)) * (4.0, 3.0, 2.0)
    lab = voronoi_label_image(pts, (4.0, 3.0, 2.0), (10, 15, 20)) * 3 + 5
    lab[:, :2, :] = 0  # background
    source = tmp_path / "stack.npy"
    np.save(source, lab.astype(np.int32))
    path = _run(tmp_path, dict(model="network", network={
        "kind": "label_image", "path": str(source), "spacing": [0.2, 0.2, 0.2]},
        parameters={"kappa_outer": 1.0, "psi_outer": 0.05, "E": {
            "type": "labels", "labels": [8], "inside": 0.5, "outside": 1.0}},
        units={"length": "um"}, run={"t_end": 1.0, "n_output": 3}))
    source.unlink()  # nothing below reads it again
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(f["network/label_image"][...], lab)
        np.testing.assert_allclose(f["network/image_spacing"][...], 0.2)
        cell_label = f["network/cell_label"][...]
        p = f["pressure"][...]
    np.testing.assert_array_equal(cell_label, np.unique(lab[lab > 0]))
    assert plot_file(path, tmp_path / "r.png")
    fig = field_figure(path, "pressure", [1.0])
    assert len([ax for ax in fig.axes if ax.get_xlabel()]) == 3
    pyplot().close(fig)
    assert main(["export", str(path), "-q", "-o", str(tmp_path / "v.pvd")]) == 0
    assert (tmp_path / "v.pvd").read_text().count("<DataSet") == 3
    arrays, extent, spacing = _vti_arrays(tmp_path / "v_0002.vti")
    assert extent == [0, 20, 0, 15, 0, 10] and spacing == pytest.approx([0.2] * 3)
    np.testing.assert_array_equal(arrays["cell_label"], lab.ravel())  # x fastest
    voxel_p = arrays["pressure"].reshape(lab.shape)
    assert np.all(np.isnan(voxel_p[lab == 0]))
    for k, label in enumerate(cell_label):
        np.testing.assert_array_equal(voxel_p[lab == label], np.float32(p[2, k]))
    pytest.importorskip("tifffile")
    import tifffile

    assert main(["export", str(path), "-q", "-o", str(tmp_path / "w.pvd"),
                 "--tif", "pressure"]) == 0
    stack = tifffile.imread(tmp_path / "w_pressure.tif")
    assert stack.shape == (3,) + lab.shape
    np.testing.assert_array_equal(stack[2][lab > 0], voxel_p[lab > 0])
    assert main(["export", str(path), "-q", "-o", str(tmp_path / "x.pvd"),
                 "--tif", "nope"]) == 2
    assert not list(tmp_path.glob("x*"))


def test_a_field_on_the_label_image_as_a_tiff_stack_for_napari(tmp_path):
    tifffile = pytest.importorskip("tifffile")
    from cellnet.io.export import write_label_tiff

    lab = np.zeros((4, 6, 10), dtype=np.int32)
    lab[:, 1:, :5], lab[:, 1:, 5:] = 3, 8
    vol = LabelVolume(lab, (2.0, 0.5, 0.5), [3, 8])
    path = write_label_tiff(tmp_path / "p.tif", vol, [[1.0, 2.0], [3.0, 4.0]],
                            times=[0.0, 0.5])
    data = tifffile.imread(path)
    assert data.shape == (2, 4, 6, 10) and data.dtype == np.float32
    assert np.all(np.isnan(data[:, :, 0])) and np.all(data[1][lab == 8] == 4.0)
    # the pixel size in the ImageJ tags (z spacing, pixels per unit in x and y)
    with tifffile.TiffFile(path) as tif:
        assert tif.imagej_metadata["spacing"] == 2.0
        assert tif.pages[0].tags["XResolution"].value == (2, 1)
