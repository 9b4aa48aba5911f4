"""Units: a scene's [units] table reaches every stored variable of every dimensional model as
a CF-style ``units`` attribute; nondimensional models refuse it; label images take the file's
pixel size or warn that lengths are in pixels."""
import json
import warnings

import h5py
import numpy as np
import pytest

from cellnet.app.runs import compute, save_outcome
from cellnet.app.scene import SceneError, validate_scene
from cellnet.io.units import check_units, compose, summary_unit, unit

SI = {"length": "um", "time": "s", "pressure": "MPa"}


def test_cf_unit_strings():
    assert unit(SI, "conductance") == "um s-1 MPa-1"
    assert unit(SI, "exchange") == "s-1 MPa-1"
    assert unit(SI, "permeability") == "um2 s-1 MPa-1"
    assert unit(SI, "volume", dim=3) == "um3"
    assert unit(SI, "wall_area", dim=2) == "um"
    assert unit(SI, "wall_area", dim=1) == "1"
    assert unit(SI, "tension") == "um MPa"
    assert unit({"length": "um"}, "conductance") == "um"  # time, pressure nondimensional
    assert unit(None, "conductance") == "1"
    assert compose(SI, (0, 0, 0)) == "1"
    assert summary_unit(SI, "mean_pressure") == "MPa" and summary_unit(SI, "steps") == "1"
    with pytest.raises(ValueError, match="dim"):
        unit(SI, "volume")
    with pytest.raises(ValueError, match="units.length"):
        check_units({"length": "um^2"})
    with pytest.raises(ValueError, match="units.mass"):
        check_units({"mass": "kg"})


def _all_units(path):
    seen = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            seen[name] = obj.attrs.get("units")
    with h5py.File(path, "r") as f:
        f.visititems(visit)
        file_units = json.loads(f.attrs["units"])
    return seen, file_units


SCENES = {
    "chain": dict(model="chain", chain={"n": 20}, run={"t_end": 0.3, "n_output": 3}),
    "network": dict(model="network", network={"kind": "hex", "nx": 4, "ny": 4},
                    run={"t_end": 0.3, "n_output": 3}),
    "network3d": dict(model="network", network={"kind": "cubic", "nx": 3, "ny": 3, "nz": 3},
                      run={"t_end": 0.3, "n_output": 3}),
    "vertex": dict(model="vertex", network={"kind": "hex", "nx": 3, "ny": 3},
                   run={"t_end": 0.2, "n_output": 3}),
    "field": dict(model="field", field={"cells": [4, 4]}, run={"t_end": 0.2, "n_output": 3}),
    "morphoelastic": dict(model="morphoelastic", morphoelastic={"cells": [3, 3]},
                          run={"t_end": 0.2, "n_output": 3, "rtol": 1e-4}),
}
EXPECTED = {  # dataset -> unit, per model, in SI
    "chain": {"pressure": "MPa", "volume": "um", "t": "s", "network/position": "um",
              "network/parameters/kappa": "um s-1 MPa-1", "network/parameters/k": "s-1 MPa-1",
              "network/parameters/tau": "s", "network/parameters/eps_star": "1"},
    "network": {"volume": "um2", "network/wall_area": "um", "network/volume": "um2",
                "network/cell_polygon_points": "um", "network/outer_area": "um",
                "water_potential": "MPa"},
    "network3d": {"volume": "um3", "network/wall_area": "um2", "network/outer_area": "um2"},
    "vertex": {"vertices": "um", "volume": "um2", "pressure": "MPa", "time": "s",
               "wall_strain": "1", "scalars/mean_pressure": "MPa", "scalars/t_end": "s"},
    "field": {"points": "um", "node_volume": "um2", "pressure": "MPa", "time": "s",
              "volume": "um2", "elements": "1"},
    "morphoelastic": {"points": "um", "displacement": "um", "pressure": "MPa", "time": "s",
                      "stress": "MPa", "growth": "1", "strain": "1", "current_volume": "um2",
                      "exchanged": "um2", "elements": "1"},
}


@pytest.mark.parametrize("model", list(SCENES))
def test_units_table_reaches_every_stored_variable(tmp_path, model):
    scene = validate_scene(dict(SCENES[model], units=SI))
    path = save_outcome(tmp_path / "r.h5", scene, compute(scene))
    seen, file_units = _all_units(path)
    assert file_units == SI
    missing = [k for k, v in seen.items() if v is None]
    assert not missing, f"datasets without units: {missing}"
    for name, u in EXPECTED[model].items():
        assert seen[name] == u, name
    # without [units]: every unit is "1" (nondimensional), not a quantity's name
    scene = validate_scene(SCENES[model])
    path = save_outcome(tmp_path / "n.h5", scene, compute(scene))
    seen, file_units = _all_units(path)
    assert file_units == {"length": "1", "time": "1", "pressure": "1"}
    assert set(seen.values()) == {"1"}


def test_units_table_is_checked_and_refused_by_nondimensional_models():
    with pytest.raises(SceneError, match="units.length") as e:
        validate_scene({"model": "network", "units": {"length": "um/s"}})
    assert e.value.key == "units.length"
    with pytest.raises(SceneError, match="units.mass"):
        validate_scene({"model": "network", "units": {"mass": "kg"}})
    with pytest.raises(SceneError, match="nondimensional") as e:
        validate_scene({"model": "rod", "units": SI})
    assert e.value.key == "units"
    with pytest.raises(SceneError, match="expected a table"):
        validate_scene({"model": "network", "units": "um"})


def _image_scene(path, **network):
    return dict(model="network", network=dict(kind="label_image", path=str(path), **network),
                run={"t_end": 0.1, "n_output": 2})


def _two_cells():
    lab = np.zeros((6, 8), dtype=np.int32)
    lab[1:5, 1:4], lab[1:5, 4:7] = 3, 5
    return lab


def test_label_image_without_pixel_size_warns_that_lengths_are_in_pixels(tmp_path):
    from cellnet.app.models.network import LengthUnitWarning

    np.save(tmp_path / "lab.npy", _two_cells())
    scene = validate_scene(_image_scene(tmp_path / "lab.npy"))
    with pytest.warns(LengthUnitWarning, match="in pixels"):
        outcome = compute(scene)
    path = save_outcome(tmp_path / "r.h5", scene, outcome)
    assert _all_units(path)[1]["length"] == "1"
    # a spacing of the scene's own: no warning, lengths in the scene's unit
    scene = validate_scene(dict(_image_scene(tmp_path / "lab.npy", spacing=0.5),
                                units={"length": "um"}))
    with warnings.catch_warnings():
        warnings.simplefilter("error", LengthUnitWarning)
        outcome = compute(scene)
    path = save_outcome(tmp_path / "s.h5", scene, outcome)
    seen, units = _all_units(path)
    assert units["length"] == "um" and seen["network/position"] == "um"


def test_file_pixel_size_gives_the_length_unit_and_converts(tmp_path):
    np.savez(tmp_path / "lab.npz", labels=_two_cells(), spacing=np.array([0.25, 0.25]))
    scene = validate_scene(_image_scene(tmp_path / "lab.npz"))
    outcome = compute(scene)
    path = save_outcome(tmp_path / "r.h5", scene, outcome)
    assert _all_units(path)[1]["length"] == "um"
    um_volume = outcome.tissue.network.volume.sum()
    assert um_volume == pytest.approx(24 * 0.25 ** 2)
    scene = validate_scene(dict(_image_scene(tmp_path / "lab.npz"), units={"length": "nm"}))
    outcome = compute(scene)
    assert outcome.tissue.network.volume.sum() == pytest.approx(um_volume * 1e6)
    path = save_outcome(tmp_path / "n.h5", scene, outcome)
    assert _all_units(path)[1]["length"] == "nm"
    scene = validate_scene(dict(_image_scene(tmp_path / "lab.npz"), units={"length": "px"}))
    with pytest.raises(SceneError, match="cannot be converted") as e:
        compute(scene)
    assert e.value.key == "units.length"


def test_a_background_label_that_is_not_in_the_image_is_an_error(tmp_path):
    np.save(tmp_path / "lab.npy", _two_cells())
    scene = validate_scene(_image_scene(tmp_path / "lab.npy", background=1, spacing=0.5))
    with pytest.raises(SceneError, match="label 1 does not occur") as e:
        compute(scene)
    assert e.value.key == "network.background"


_CF = __import__("re").compile(r"^(1|[A-Za-zµ_]+(-?\d+)?( [A-Za-zµ_]+(-?\d+)?)*)$")


@pytest.mark.parametrize("name", ["rod-competition", "cylinder-steady", "fig2-competition",
                                  "fig3-tip-growth", "meristem", "vertex-step", "field-patch",
                                  "morpho-patch"])
def test_every_stored_unit_is_cf_spelled(tmp_path, name):
    """Built-in scenes of every kind of model: each dataset's units attribute is a CF unit
    string; the nondimensional models' quantities are "1" with the paper's scale beside."""
    from cellnet.app.validate import load_scene

    scene = load_scene(name)
    path = save_outcome(tmp_path / "r.h5", scene, compute(scene, out_dir=str(tmp_path)))
    scales = {}

    def visit(key, obj):
        if isinstance(obj, h5py.Dataset):
            u = obj.attrs.get("units")
            assert u is not None and _CF.match(str(u)), (key, u)
            if "scale" in obj.attrs:
                scales[key] = str(obj.attrs["scale"])
    with h5py.File(path, "r") as f:
        f.visititems(visit)
    if scene["model"] in ("rod", "cylinder", "self-similar", "tip"):
        assert scales and set(scales.values()) <= {"L_h", "E0", "mu", "tau", "tau0", "1/tau",
                                                   "1/tau0", "L_h/tau", "L_h^2", "L_h^3"}


def test_a_field_on_a_label_image_tissue_takes_its_length_unit(tmp_path):
    given = dict(model="field", field={"domain": "tissue", "tissue": {
        "kind": "label_image", "path": "builtin:meristem"}}, run={"t_end": 0.1, "n_output": 2})
    scene = validate_scene(given)
    path = save_outcome(tmp_path / "f.h5", scene, compute(scene))
    seen, units = _all_units(path)
    assert units["length"] == "um" and seen["points"] == "um" and seen["node_volume"] == "um2"
    scene = validate_scene(dict(given, units={"length": "mm"}))
    outcome = compute(scene)
    assert outcome.tissue.x.max(axis=0) == pytest.approx([0.05575, 0.04])  # um -> mm
