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
