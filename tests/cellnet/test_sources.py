"""The table of tissue sources (cellnet.tissues.sources) and its readers: every kind builds
what its library function builds, options are checked by name, label images are read from
their files (with the pixel size), and every model's scene takes every kind it can run on."""
import numpy as np
import pytest

import cellnet
from cellnet.tissues.sources import (KINDS, SOURCES, build_tissue, complete_options,
                                     read_label_image, tissue_dimension)


def _polygon_area(g):
    """The total area of a 2D complex's cell polygons (shoelace)."""
    total = 0.0
    for c in range(g.n_cells):
        x, y = np.asarray(g.cell_polygon(c)).T
        total += 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    return total


def _same(a, b):
    for name in ("volume", "position", "edges", "wall_area", "distance", "outer_area"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize("spec, direct", [
    ({"kind": "square", "nx": 4, "ny": 3, "spacing": 0.5},
     lambda: cellnet.square_lattice(4, 3, 0.5)),
    ({"kind": "hex", "periodic": True}, lambda: cellnet.hex_lattice(10, 10, 1.0, periodic=True)),
    ({"kind": "cubic", "nx": 2}, lambda: cellnet.cubic_lattice(2, 10, 4, 1.0)),
    ({"kind": "voronoi", "n": 30, "box": [3.0, 2.0, 2.0], "seed": 4, "lloyd_iterations": 1},
     lambda: cellnet.voronoi_tissue(30, box=(3.0, 2.0, 2.0), seed=4, lloyd_iterations=1,
                                    periodic=False)),
    ({"kind": "chain", "n": 7, "spacing": 2.0}, lambda: cellnet.chain(7, 2.0)),
])
def test_each_kind_builds_what_its_library_function_builds(spec, direct):
    net = build_tissue(spec)
    _same(net, direct())
    assert tissue_dimension(complete_options(spec)) == net.dim


def test_every_kind_has_keys_with_checkable_defaults():
    assert KINDS == ("square", "hex", "cubic", "voronoi", "chain", "label_image")
    for source in SOURCES.values():
        for key in source.keys:
            if key.default is not None:
                assert key.check(key.default) == key.default, (source.kind, key.name)
            assert key.help and key.expected


@pytest.mark.parametrize("spec, message", [
    ({"kind": "square", "path": "x.npy"}, "path: not used by kind 'square'"),
    ({"kind": "square", "nx": 0}, "nx: expected an integer >= 1, got 0"),
    ({"kind": "square", "nx": True}, "nx: expected an integer >= 1"),
    ({"kind": "hex", "spacing": [1.0, 2.0]}, "spacing: expected a number > 0"),
    ({"kind": "voronoi", "box": [1.0, 1.0, 1.0, 1.0]}, "box: expected a list of 2 or 3"),
    ({"kind": "label_image"}, "path: required for kind 'label_image'"),
    ({"kind": "label_image", "path": "builtin:meristem", "outline_tolerance": 0},
     "outline_tolerance: expected a number > 0"),
    ({"kind": "blob"}, "kind: expected one of"),
])
def test_bad_options_are_refused_naming_the_option(spec, message):
    with pytest.raises(ValueError, match=message):
        build_tissue(spec)


def test_read_label_image_reads_npy_npz_and_the_shipped_image(tmp_path):
    lab = np.zeros((6, 4), dtype=np.int32)
    lab[3:] = 2
    np.save(tmp_path / "a.npy", lab)
    np.savez(tmp_path / "b.npz", labels=lab, spacing=np.array([0.5, 2.0]))
    labels, spacing = read_label_image(tmp_path / "a.npy")
    assert np.array_equal(labels, lab) and spacing is None
    labels, spacing = read_label_image(str(tmp_path / "b.npz"))
    assert np.array_equal(labels, lab) and np.array_equal(spacing, [0.5, 2.0])
    labels, spacing = cellnet.read_label_image("builtin:meristem")
    from cellnet.data import meristem_image

    ref, ref_spacing = meristem_image()
    assert np.array_equal(labels, ref) and np.array_equal(spacing, ref_spacing)
    np.savez(tmp_path / "c.npz", image=lab)
    for path, message in ((tmp_path / "none.npy", "path: no such file"),
                          (tmp_path / "c.npz", "expected an array 'labels'"),
                          ("builtin:nothing", "unknown built-in image"),
                          (tmp_path / "c.npz.txt", "no such file")):
        with pytest.raises(ValueError, match=message):
            read_label_image(path)
    (tmp_path / "d.png").write_bytes(b"")
    with pytest.raises(ValueError, match="expected a .npy, .npz or .tif"):
        read_label_image(tmp_path / "d.png")


def test_read_label_image_takes_the_pixel_size_from_tiff_tags(tmp_path):
    tifffile = pytest.importorskip("tifffile")
    lab = np.zeros((6, 4), dtype=np.uint16)
    lab[3:] = 2
    # x, y pixels per unit; no unit (1): micrometres (tifffile's default, inch, is refused)
    tifffile.imwrite(tmp_path / "a.tif", lab, resolution=(1 / 0.25, 1 / 0.5), resolutionunit=1)
    labels, spacing = read_label_image(tmp_path / "a.tif")
    assert np.array_equal(labels, lab)
    assert np.allclose(spacing, [0.5, 0.25])  # (y, x)
    stack = np.stack([lab, lab, lab])
    tifffile.imwrite(tmp_path / "b.tif", stack, imagej=True, resolution=(2.0, 2.0),
                     metadata={"spacing": 1.5, "unit": "um"})
    labels, spacing = read_label_image(tmp_path / "b.tif")
    assert labels.shape == stack.shape and np.allclose(spacing, [1.5, 0.5, 0.5])


def test_label_images_give_polygons_when_asked_or_shaped():
    spec = {"kind": "label_image", "path": "builtin:meristem"}
    plain = build_tissue(spec)
    assert plain.geometry is None and plain.n_cells == 148
    with_polygons = build_tissue(spec, geometry=True)
    _same(plain, with_polygons)  # the network's own measures stay the pixels'
    assert with_polygons.geometry.n_cells == 148
    shaped = build_tissue(dict(spec, outline_tolerance=1.5))
    assert shaped.geometry is not None
    # curved outer walls keep more of the pixels' area than one chord per wall
    assert abs(_polygon_area(shaped.geometry) - plain.volume.sum()) < \
        abs(_polygon_area(with_polygons.geometry) - plain.volume.sum())


def test_a_3d_image_has_no_polygons(tmp_path):
    lab = np.ones((4, 4, 4), dtype=np.int32)
    lab[2:] = 2
    np.save(tmp_path / "s.npy", lab)
    assert build_tissue({"kind": "label_image", "path": str(tmp_path / "s.npy")}).dim == 3
    with pytest.raises(ValueError, match="3D image has no cell polygons"):
        build_tissue({"kind": "label_image", "path": str(tmp_path / "s.npy")}, geometry=True)


def test_every_model_takes_the_kinds_of_the_table():
    from cellnet.app.models import field, vertex
    from cellnet.app.schema import SceneError
    from cellnet.app.validate import prepare, validate_scene

    image = {"kind": "label_image", "path": "builtin:meristem", "outline_tolerance": 1.5}
    sc = validate_scene({"model": "vertex", "network": image})
    assert sc["network"]["outline_tolerance"] == 1.5
    assert vertex.build_network(sc, polygons=True).geometry.n_cells == 148
    with pytest.raises(SceneError, match="network.outline_tolerance"):
        validate_scene({"model": "vertex", "network": dict(image, outline_tolerance=-1)})
    with pytest.raises(SceneError, match="network.path"):
        validate_scene({"model": "network", "network": {"kind": "hex", "path": "x"}})
    sc = validate_scene({"model": "field", "field": {"domain": "tissue", "tissue": image}})
    f = prepare(sc)
    net = field.build_network(sc)
    assert f.node_volume.sum() == pytest.approx(_polygon_area(net.geometry), rel=1e-12)
    with pytest.raises(SceneError, match="field.tissue.periodic"):
        validate_scene({"model": "field", "field": {"domain": "tissue",
                                                    "tissue": {"kind": "hex",
                                                               "periodic": True}}})
    with pytest.raises(SceneError, match="field.tissue.nx"):
        validate_scene({"model": "field", "field": {"domain": "tissue",
                                                    "tissue": {"kind": "hex", "nx": 0}}})


def test_a_network_run_on_a_label_image_is_exported_and_drawn_as_its_polygons():
    from cellnet.app.models import network
    from cellnet.app.plots import RunData
    from cellnet.app.validate import validate_scene

    sc = validate_scene({"model": "network",
                         "network": {"kind": "label_image", "path": "builtin:meristem"}})
    data = RunData(t=np.array([0.0, 1.0]), pressure=np.ones((2, 148)))
    data.scene = sc
    net, t, fields, points = network.vtk_frames(sc, data)
    assert net.geometry.n_cells == 148 and list(fields) == ["pressure"] and points is None
    cells, drawable = network.cell_fields(data)
    assert cells.n_cells == 148 and list(drawable) == ["pressure"]
    data.scene = {}
    from cellnet.app.plots import FieldPlotError

    with pytest.raises(FieldPlotError, match="no cell polygons"):
        network.cell_fields(data)


def test_cellnet_compare_field_runs_on_a_scenes_tissue(tmp_path, capsys):
    import json

    from cellnet.app.cli import main

    scene = tmp_path / "hex.toml"  # a vertex scene: the soft-patch study on its tissue
    scene.write_text('model = "vertex"\n[network]\nkind = "hex"\nnx = 6\nny = 6\n')
    out = tmp_path / "study"
    assert main(["compare", "field", "--tissue", str(scene), "--h", "0.5", "-o",
                 str(out)]) == 0
    text = capsys.readouterr().out
    assert "tissue (36 cells, 2D)" in text and "field_validity_tissue.csv" in text
    report = json.loads((out / "field_validity_tissue.json").read_text())
    assert report["rows"][0]["n_cells"] == 36 and 0 < report["rows"][0]["err_p_rms"] < 0.05
    assert main(["compare", "field", "--tissue", "fig2-competition", "-o", str(out)]) == 2
    assert "has no tissue" in capsys.readouterr().err
    assert main(["compare", "field", "--tissue", "default", "-o", str(out)]) == 2
    assert "bounded 2D or 3D" in capsys.readouterr().err
