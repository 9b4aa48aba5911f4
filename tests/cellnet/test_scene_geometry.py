"""Scenes on 3D Voronoi tissues and label images (network kinds 'voronoi' with a 3-length box
and 'label_image')."""
import numpy as np
import pytest

from cellnet.app.models.network import build_network
from cellnet.app.schema import SceneError
from cellnet.app.validate import validate_scene


def scene(network):
    return {"model": "network", "network": network}


def test_voronoi_3d_scene():
    net = build_network(validate_scene(scene({"kind": "voronoi", "n": 30,
                                              "box": [3.0, 3.0, 3.0]})))
    assert net.dim == 3 and net.n_cells == 30
    with pytest.raises(SceneError, match="network.box"):
        validate_scene(scene({"kind": "voronoi", "box": [1.0, 1.0, 1.0, 1.0]}))
    with pytest.raises(SceneError, match="parameters.E.axis"):
        validate_scene({"model": "network", "network": {"kind": "voronoi"},
                        "parameters": {"E": {"type": "step", "axis": 2, "at": 1.0,
                                             "left": 1.0, "right": 2.0}}})


@pytest.mark.parametrize("suffix", [".npy", ".npz", ".tif"])
def test_label_image_scene_reads_files(tmp_path, suffix):
    lab = np.zeros((12, 8), dtype=np.int32)
    lab[:6] = 3
    lab[6:] = 9
    path = tmp_path / f"img{suffix}"
    if suffix == ".npy":
        np.save(path, lab)
    elif suffix == ".npz":
        np.savez(path, labels=lab, spacing=np.array([0.5, 2.0]))
    else:
        import tifffile

        tifffile.imwrite(path, lab)
    sc = validate_scene(scene({"kind": "label_image", "path": str(path)}))
    net = build_network(sc)
    assert net.n_cells == 2
    # the .npz's spacing is used when the scene leaves spacing at its default
    length = 8 * 2.0 if suffix == ".npz" else 8.0
    assert net.wall_area[0] == pytest.approx(length)
    sc = validate_scene(scene({"kind": "label_image", "path": str(path), "spacing": [1.0, 3.0]}))
    assert build_network(sc).wall_area[0] == pytest.approx(24.0)


def test_label_image_scene_errors(tmp_path):
    with pytest.raises(SceneError, match="network.path"):
        validate_scene(scene({"kind": "label_image"}))
    with pytest.raises(SceneError, match="no such file"):
        build_network(validate_scene(scene({"kind": "label_image",
                                            "path": str(tmp_path / "none.npy")})))
    np.save(tmp_path / "one.npy", np.ones((4, 4), dtype=np.int32))
    with pytest.raises(SceneError, match="holds a single cell"):
        build_network(validate_scene(scene({"kind": "label_image",
                                            "path": str(tmp_path / "one.npy")})))
    with pytest.raises(SceneError, match="network.spacing"):
        validate_scene(scene({"kind": "square", "spacing": [1.0, 2.0]}))


def test_builtin_meristem_scene():
    sc = validate_scene(scene({"kind": "label_image", "path": "builtin:meristem"}))
    net = build_network(sc)
    assert net.n_cells == 148 and net.outer_area.sum() > 100


def test_cellnet_export_writes_the_run_for_paraview(tmp_path):
    import h5py
    import meshio

    from cellnet.app.cli import main

    scene_file = tmp_path / "v3.toml"
    scene_file.write_text('model = "network"\n[network]\nkind = "voronoi"\nn = 12\n'
                          'box = [2.0, 2.0, 2.0]\n[parameters]\nk = 1.0\npsi_star = 0.05\n'
                          '[run]\nt_end = 0.5\nn_output = 3\n')
    run = tmp_path / "v3.h5"
    assert main(["run", str(scene_file), "-o", str(run), "-q", "--no-plot"]) == 0
    assert main(["export", str(run), "--vtk", "-q"]) == 0
    pvd = tmp_path / "v3.pvd"
    assert pvd.read_text().count("<DataSet") == 3
    with h5py.File(run, "r") as f:
        p = f["pressure"][-1]
    last = meshio.read(tmp_path / "v3_0002.vtu")
    assert all(c.type.startswith("polyhedron") for c in last.cells)
    assert sorted(np.concatenate(last.cell_data["pressure"])) == pytest.approx(sorted(p))
    # a chain has no cells to draw
    chain = tmp_path / "c.h5"
    assert main(["run", "default", "-o", str(chain), "-q", "--no-plot"]) == 0
    assert main(["export", str(chain), "-q"]) != 0
