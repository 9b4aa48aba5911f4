"""HDF5 storage: round trip, plain-h5py layout, atomic writes."""
import json

import h5py
import numpy as np
import pytest

import cellnet
from cellnet.io.storage import load_result, save_result


@pytest.fixture(scope="module")
def run():
    net = cellnet.chain(12)
    tissue = cellnet.Tissue(net, E=np.linspace(1.0, 0.6, 12), kappa=20.0, k=1.0, psi_star=0.05)
    return net, tissue.simulate((0.0, 1.0), strain0=0.02, t_eval=np.linspace(0, 1, 11))


def test_round_trip_and_plain_h5py_layout(tmp_path, run):
    net, res = run
    path = tmp_path / "run.h5"
    save_result(path, res, network=net, scene={"name": "test", "n": 12})
    back = load_result(path)
    for name in ("t", "volume", "grown_volume", "pressure", "water_potential"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))
    assert back.stats["steps"] == res.stats["steps"]
    with h5py.File(path, "r") as f:
        assert f["volume"].shape == (11, 12)
        assert f["volume"].maxshape == (None, 12)  # resizable along time
        assert f["pressure"].attrs["units"] and f["pressure"].attrs["description"]
        assert json.loads(f.attrs["scene"])["name"] == "test"
        assert f.attrs["cellnet_version"] == cellnet.__version__
        np.testing.assert_array_equal(f["network/edges"][...], net.edges)


def test_ragged_runs_with_division_round_trip(tmp_path):
    tissue = cellnet.Tissue(cellnet.chain(4), kappa=5.0, k=1.0, psi_star=0.4, division=True)
    res = tissue.simulate((0.0, 4.0), strain0=0.1, t_eval=np.linspace(0, 4, 9))
    assert res.n_cells[-1] > res.n_cells[0]
    path = tmp_path / "div.h5"
    save_result(path, res)
    back = load_result(path)
    np.testing.assert_array_equal(back.n_cells, res.n_cells)
    for a, b in zip(back.volume, res.volume):
        np.testing.assert_array_equal(a, b)


def test_failed_write_leaves_previous_file_and_no_temporary(tmp_path, run):
    net, res = run
    path = tmp_path / "run.h5"
    save_result(path, res)
    before = path.read_bytes()

    class Broken:
        t = res.t
        n_cells = res.n_cells
        stats = res.stats
        success, message = True, ""
        volume = grown_volume = pressure = water_potential = res.volume

        @property
        def osmotic_pressure(self):
            raise KeyboardInterrupt  # an interruption in the middle of the write

    with pytest.raises(KeyboardInterrupt):
        save_result(path, Broken())
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"]
