"""Regions in scenes: per-cell values by a label list, a geometric region (disc/ball, box,
ellipse) or a second label image, checked before any work."""
import numpy as np
import pytest

from cellnet.app.runs import compute
from cellnet.app.scene import SceneError, prepare, validate_scene


def _lattice(E, **extra):
    return validate_scene(dict(model="network", network={"kind": "square", "nx": 6, "ny": 4},
                               parameters=dict(E=E, **extra), run={"t_end": 0.1, "n_output": 2}))


def test_geometric_regions_select_cells_by_their_centres():
    disc = prepare(_lattice({"type": "disc", "centre": [0.5, 0.5], "radius": 1.1,
                             "inside": 0.5, "outside": 1.0}))
    pos = disc.network.position  # cell centres at (i + 1/2, j + 1/2)
    near = np.linalg.norm(pos - 0.5, axis=1) <= 1.1
    assert near.sum() == 3
    np.testing.assert_array_equal(disc.E, np.where(near, 0.5, 1.0))
    box = prepare(_lattice({"type": "box", "low": [2.0, 0.0], "high": [4.0, 2.0],
                            "inside": 0.5, "outside": 1.0}))
    inside = (pos[:, 0] > 2) & (pos[:, 0] < 4) & (pos[:, 1] < 2)
    np.testing.assert_array_equal(box.E, np.where(inside, 0.5, 1.0))
    # an ellipse turned by 90 degrees: its long axis along y
    ell = prepare(_lattice({"type": "ellipse", "centre": [2.5, 2.0], "semi_axes": [2.1, 0.6],
                            "angle": 90.0, "inside": 0.5, "outside": 1.0}))
    soft = ell.E == 0.5
    np.testing.assert_allclose(pos[soft, 0], 2.5)
    assert soft.sum() == 4
    # kappa by a region: walls by their midpoints
    t = prepare(_lattice(1.0, kappa={"type": "box", "low": [0.0, 0.0], "high": [1.0, 4.0],
                                     "inside": 5.0, "outside": 1.0}))
    mid = 0.5 * (pos[t.network.edges[:, 0]] + pos[t.network.edges[:, 1]])
    np.testing.assert_array_equal(t.kappa, np.where(mid[:, 0] <= 1.0, 5.0, 1.0))


def test_label_list_and_bad_labels():
    t = prepare(_lattice({"type": "labels", "labels": [0, 7], "inside": 0.5, "outside": 1.0}))
    assert np.flatnonzero(t.E == 0.5).tolist() == [0, 7]  # generated tissues: cell index
    with pytest.raises(SceneError, match=r"no cell has the label\(s\) \[99\]") as e:
        prepare(_lattice({"type": "labels", "labels": [3, 99], "inside": 0.5,
                          "outside": 1.0}))
    assert e.value.key == "parameters.E.labels"


def test_regions_are_checked_naming_the_key():
    cases = [
        ({"type": "disc", "centre": [1.0, 1.0], "inside": 0.5, "outside": 1.0},
         "parameters.E.radius", "missing"),
        ({"type": "disc", "centre": [1.0, 1.0], "radius": -1.0, "inside": 0.5,
          "outside": 1.0}, "parameters.E.radius", "> 0"),
        ({"type": "box", "low": [2.0, 2.0], "high": [1.0, 3.0], "inside": 0.5,
          "outside": 1.0}, "parameters.E.high", "> low"),
        ({"type": "disc", "centre": [1.0, 1.0], "radius": 1.0, "inside": -0.5,
          "outside": 1.0}, "parameters.E.inside", "> 0"),
        ({"type": "ball", "centre": [1.0, 1.0], "radius": 1.0, "inside": 0.5,
          "outside": 1.0}, "parameters.E.centre", "3 coordinates"),
        ({"type": "labels", "labels": [], "inside": 0.5, "outside": 1.0},
         "parameters.E.labels", "non-empty"),
        ({"type": "disc", "center": [1.0, 1.0], "radius": 1.0, "inside": 0.5,
          "outside": 1.0}, "parameters.E.center", "unknown key"),
    ]
    for spec, key, words in cases:
        with pytest.raises(SceneError, match=words) as e:
            validate_scene(dict(model="network", parameters={"E": spec}))
        assert e.value.key == key, spec
    # a 3D ball on a 2D tissue: refused once the tissue's dimension is known
    with pytest.raises(SceneError, match="expected 2 coordinates") as e:
        prepare(_lattice({"type": "ball", "centre": [1.0, 1.0, 1.0], "radius": 1.0,
                          "inside": 0.5, "outside": 1.0}))
    assert e.value.key == "parameters.E.centre"
    # cell regions need cells; the rod has no regions
    with pytest.raises(SceneError, match="needs a tissue of cells"):
        prepare(validate_scene(dict(model="field", field={"cells": [4, 4]}, parameters={
            "E": {"type": "labels", "labels": [1], "inside": 0.5, "outside": 1.0}})))
    with pytest.raises(SceneError, match="regions are for 2D/3D"):
        validate_scene(dict(model="rod", parameters={"stiffness": {
            "type": "disc", "centre": [0.0, 0.0], "radius": 1.0, "inside": 1.0,
            "outside": 0.7}}))


def _image(tmp_path):
    lab = np.zeros((10, 12), dtype=np.int32)
    lab[1:9, 1:4], lab[1:9, 4:8], lab[1:9, 8:11] = 40, 7, 12
    zones = np.zeros_like(lab)
    zones[:, 6:] = 2  # label 7 straddles: 2 of its 4 columns in zone 2, a tie -> zone 0
    zones[:, 9:] = 3
    np.save(tmp_path / "lab.npy", lab)
    np.save(tmp_path / "zones.npy", zones)
    return lab, zones


def _image_scene(tmp_path, E, **network):
    return validate_scene(dict(model="network", network=dict(
        kind="label_image", path=str(tmp_path / "lab.npy"), spacing=0.5, **network),
        parameters={"E": E}, run={"t_end": 0.1, "n_output": 2}))


def test_label_regions_on_a_segmented_image(tmp_path):
    _image(tmp_path)
    t = prepare(_image_scene(tmp_path, {"type": "labels", "labels": [12, 40], "inside": 0.5,
                                        "outside": 1.0}))
    # cells in label order: 7, 12, 40
    np.testing.assert_array_equal(t.network.cell_label, [7, 12, 40])
    np.testing.assert_array_equal(t.E, [1.0, 0.5, 0.5])
    t = prepare(_image_scene(tmp_path, {"type": "image", "path": str(tmp_path / "zones.npy"),
                                        "values": {"2": 0.6, "3": 0.3}, "outside": 1.0}))
    # label 7: columns 4..7, zone 0 on 4, 5 and zone 2 on 6, 7: np.argmax keeps zone 0
    # label 12: columns 8..10: zone 2 on 8, zone 3 on 9, 10 -> 0.3; label 40: zone 0 -> 1
    np.testing.assert_array_equal(t.E, [1.0, 0.3, 1.0])
    outcome = compute(_image_scene(tmp_path, {"type": "image",
                                              "path": str(tmp_path / "zones.npy"),
                                              "values": {"3": 0.3}, "outside": 1.0}))
    assert outcome.ok
    np.save(tmp_path / "small.npy", np.zeros((3, 3), dtype=np.int32))
    with pytest.raises(SceneError, match=r"shape \(3, 3\)") as e:
        prepare(_image_scene(tmp_path, {"type": "image", "path": str(tmp_path / "small.npy"),
                                        "values": {"1": 0.5}, "outside": 1.0}))
    assert e.value.key == "parameters.E.path"


def test_image_regions_need_a_label_image_tissue(tmp_path):
    _image(tmp_path)
    with pytest.raises(SceneError, match="needs a tissue read from a label image"):
        prepare(_lattice({"type": "image", "path": str(tmp_path / "zones.npy"),
                          "values": {"1": 0.5}, "outside": 1.0}))


def test_vertex_model_takes_regions(tmp_path):
    scene = validate_scene(dict(model="vertex", network={"kind": "hex", "nx": 3, "ny": 3},
                                parameters={"Y": {"type": "labels", "labels": [4],
                                                  "inside": 0.5, "outside": 1.0},
                                            "kappa": {"type": "labels", "labels": [4],
                                                      "inside": 3.0, "outside": 1.0}},
                                run={"t_end": 0.1, "n_output": 2}))
    model = prepare(scene)
    assert compute(scene, prepared=model).ok
