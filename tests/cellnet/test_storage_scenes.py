"""The run file of every built-in scene (short spans) and of sweeps opens in xarray with named
dimensions in every group (no ``phony_dim_*``), the values and units as plain h5py reads them;
plain h5py, ``read_run`` and ``load_result`` keep reading them."""
import copy
import json

import h5py
import numpy as np
import pytest

from cellnet.app.builtin import BUILTIN_SCENES
from cellnet.app.plots import read_run
from cellnet.app.runs import compute, save_outcome
from cellnet.io.storage import load_result
from cellnet.app.validate import validate_scene

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")

#: Dimensions of some datasets, per model (the others: no phony dimension, values as stored).
EXPECTED_DIMS = {
    "chain": {"pressure": ("time", "cell"), "t": ("time",), "n_cells": ("time",),
              "network/edges": ("wall", "side"), "network/parameters/E": ("cell",),
              "network/parameters/kappa": ("wall",)},
    "network": {"pressure": ("time", "cell"), "network/position": ("cell", "axis"),
                "network/parameters/kappa": ("wall",)},
    "rod": {"p": ("time", "cell"), "s": ("time", "cell"), "S0": ("cell",),
            "faces0": ("face",), "t": ("time",)},
    "cylinder": {"p": ("node",), "R": ("node",), "map/zeta_dot": ("dtau_values", "A_values"),
                 "map/A_values": ("A_values",)},
    "cylinder-dynamic": {"p": ("time", "node"), "R": ("node",), "zeta_dot": ("time",)},
    "sphere": {"p": ("time", "cell"), "R": ("cell",), "outer_radius": ("time",)},
    "self-similar": {"k": ("k",), "k0/p": ("s",), "k2/s": ("s",)},
    "tip": {"k": ("k",), "Sigma_full": ("k",), "k1/full/p": ("s",),
            "k1/asymptotic/eps": ("s",)},
    "comparison": {"table/n_cells": ("row",), "orders/eta": ("row",)},
    "vertex": {"pressure": ("time", "cell")},
    "field": {"pressure": ("time", "node")},
    "morphoelastic": {"pressure": ("time", "node"), "displacement": ("time", "node", "axis"),
                      "stress": ("time", "element", "tensor_row", "tensor_column"),
                      "elements": ("element", "element_vertex"), "current_volume": ("time",)},
}


def quick(name):
    """A built-in scene with a short time span, few outputs and small maps."""
    sc = copy.deepcopy(BUILTIN_SCENES[name])
    model = sc.get("model", "chain")
    if model in ("chain", "network", "rod", "sphere", "vertex", "field", "morphoelastic"):
        sc.setdefault("run", {}).update(t_end=0.2, n_output=3)
    if model == "chain":
        sc["chain"] = {"n": 40}
    if model == "sphere":
        sc["sphere"]["N"] = 6
    if model == "cylinder" and sc["cylinder"].get("dynamic"):
        sc["cylinder"].update(t_end=0.2, n_output=3)
    if "map" in sc:
        sc["map"].update(A=sc["map"]["A"][:3], dtau=sc["map"]["dtau"][:2])
    return validate_scene(sc)


def groups_of(path):
    """The path of every group of an HDF5 file (the root as ``None``)."""
    found = [None]
    with h5py.File(path, "r") as f:
        f.visititems(lambda k, o: found.append(k) if isinstance(o, h5py.Group) else None)
    return found


def check_opens_with_named_dims(path, expected):
    """Every group opens in xarray without phony dimensions, each variable equal to the h5py
    array with its units; the ``expected`` datasets have those dimensions."""
    seen = {}
    with h5py.File(path, "r") as f:
        for group in groups_of(path):
            with xr.open_dataset(path, engine="h5netcdf", group=group,
                                 phony_dims="sort") as ds:
                phony = [d for d in ds.sizes if str(d).startswith("phony_dim")]
                assert not phony, (group, phony)
                for name, var in ds.variables.items():
                    key = f"{group}/{name}" if group else name
                    if key not in f:  # a dimension of a parent group, shown here too
                        continue
                    stored = f[key][...]
                    np.testing.assert_array_equal(var.values, stored, err_msg=key)
                    assert var.dtype == stored.dtype, key
                    if "units" in f[key].attrs:
                        assert var.attrs["units"] == f[key].attrs["units"], key
                    seen[key] = var.dims
        for key in _datasets(f):  # every stored dataset is a variable of its group
            assert key in seen, key
    for key, dims in expected.items():
        if key in seen:
            assert seen[key] == dims, (key, seen[key])
    return seen


def _datasets(f):
    names = []
    f.visititems(lambda k, o: names.append(k) if isinstance(o, h5py.Dataset) else None)
    return names


@pytest.mark.parametrize("name", sorted(BUILTIN_SCENES))
def test_builtin_scene_files_open_in_xarray_with_named_dimensions(tmp_path, name):
    scene = quick(name)
    outcome = compute(scene, out_dir=str(tmp_path / "study"))
    path = save_outcome(tmp_path / f"{name}.h5", scene, outcome)
    model = scene["model"]
    kind = "cylinder-dynamic" if model == "cylinder" and scene["cylinder"]["dynamic"] \
        else model
    seen = check_opens_with_named_dims(path, EXPECTED_DIMS[kind])
    assert set(EXPECTED_DIMS[kind]) <= set(seen)
    with h5py.File(path, "r") as f:  # plain h5py and read_run read the same arrays
        data = read_run(path)[1]
        for key in _datasets(f):
            np.testing.assert_array_equal(data[key], f[key][...], err_msg=key)
    if model in ("chain", "network"):
        back = load_result(path)
        np.testing.assert_array_equal(back.t, outcome.result.t)
        for a, b in zip(back.pressure, outcome.result.pressure):
            np.testing.assert_array_equal(a, b)


def test_stored_values_are_the_results(tmp_path):
    # independent of xarray: what the rod and the tip adapters stored is what they computed
    scene = quick("rod-competition")
    outcome = compute(scene)
    path = save_outcome(tmp_path / "rod.h5", scene, outcome)
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        np.testing.assert_array_equal(ds["p"].values, outcome.result.p)
        np.testing.assert_array_equal(ds["time"].values, outcome.result.t)
        np.testing.assert_array_equal(ds["S0"].values, outcome.result.S0)
    scene = quick("fig3-tip-growth")
    outcome = compute(scene)
    path = save_outcome(tmp_path / "tip.h5", scene, outcome)
    k, full, _ = outcome.result[1]
    with xr.open_dataset(path, engine="h5netcdf", group="k1/full") as ds:
        np.testing.assert_array_equal(ds["s"].values, full.s)  # the coordinate
        np.testing.assert_array_equal(ds["p"].values, full.p)
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds["Sigma_full"].sel(k=k).item() == float(full.Sigma)


@pytest.mark.parametrize("model, base, grid", [
    ("rod", {"model": "rod", "rod": {"n_cells": 20}, "run": {"t_end": 0.2, "n_output": 3}},
     {"parameters.k": [0.5, 1.0], "parameters.p_star": [0.1, 0.2]}),
    ("self-similar", {"model": "self-similar", "self-similar": {"k": [1.0, 3.0]}},
     {"self-similar.eta": [0.2, 0.3]}),
])
def test_sweep_files_open_in_xarray_with_named_dimensions(tmp_path, model, base, grid):
    from cellnet.app.sweep import run_point, write_sweep
    from cellnet.app.validate import expand_sweep

    scene = validate_scene(dict(base, sweep=grid))
    points = expand_sweep(scene)
    results = [run_point(p) for p in points]
    path = tmp_path / "sweep.h5"
    write_sweep(path, scene, points, results)
    profile = ("point", "cell") if model == "rod" else ("point", "k", "node")
    seen = check_opens_with_named_dims(path, {"ok": ("point",), "pressure": profile})
    assert seen["ok"] == ("point",) and seen["pressure"] == profile
    assert {seen[f"grid/{key}"] for key in grid} == {("point",)}
    with xr.open_dataset(path, engine="h5netcdf", group="summary") as ds:
        assert set(ds.sizes) == {"point"} and ds.sizes["point"] == len(points)
    if model == "self-similar":
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            np.testing.assert_array_equal(ds["k"].values, [1.0, 3.0])  # the coordinate


def test_meristem_run_file_stores_its_length_unit(tmp_path):
    # the shipped image's spacing is in um: the run file says so, for the figure's axes and
    # for the geometry and the conductances; time and pressure stay nondimensional
    scene = quick("meristem")
    path = save_outcome(tmp_path / "m.h5", scene, compute(scene))
    with h5py.File(path, "r") as f:
        assert json.loads(f.attrs["units"]) == {"length": "um", "time": "1", "pressure": "1"}
        assert f["network/position"].attrs["units"] == "um"
        assert f["network/wall_area"].attrs["units"] == "um"  # 2D: wall lengths
        assert f["network/cell_polygon_points"].attrs["units"] == "um"
        assert f["volume"].attrs["units"] == "um2"
        assert f["network/parameters/kappa"].attrs["units"] == "um"  # um s-1 MPa-1 with time, pressure "1"
        assert f["network/parameters/k"].attrs["units"] == "1"
    assert read_run(path)[1].length_unit == "um"
    other = dict(scene, network=dict(scene["network"], spacing=0.5))  # a spacing of one's own
    path = save_outcome(tmp_path / "s.h5", other, compute(validate_scene(other)))
    with h5py.File(path, "r") as f:
        assert json.loads(f.attrs["units"])["length"] == "1"


def test_parameter_units_of_a_dimensional_run(tmp_path):
    import cellnet
    from cellnet.app.models._tissue import tissue_parameters
    from cellnet.io.storage import save_result

    net = cellnet.square_lattice(3, 3)
    tissue = cellnet.Tissue(net, kappa=2.0, k=1.0)
    res = tissue.simulate((0.0, 0.1), t_eval=[0.0, 0.1])
    path = save_result(tmp_path / "d.h5", res, network=net, parameters=tissue_parameters(
        tissue), units={"length": "um", "time": "s", "pressure": "MPa"})
    with h5py.File(path, "r") as f:
        assert f["network/parameters/kappa"].attrs["units"] == "um s-1 MPa-1"
        assert f["network/parameters/k"].attrs["units"] == "s-1 MPa-1"
        assert f["network/parameters/E"].attrs["units"] == "MPa"
        assert f["network/distance"].attrs["units"] == "um"
