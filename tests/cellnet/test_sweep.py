"""Sweeps on a real local Dask cluster: equal to the same points run one by one."""
import h5py
import numpy as np
import pytest

pytest.importorskip("dask.distributed")

from cellnet.app.cli import EXIT_BAD_INPUT, EXIT_NUMERICAL, main  # noqa: E402
from cellnet.app.scene import SceneError, expand_sweep, load_scene  # noqa: E402
from cellnet.app.sweep import run_point  # noqa: E402

SWEEP = """
name = "grid"
[chain]
n = 40
[run]
t_end = 2.0
n_output = 3
[sweep]
"parameters.k" = [0.5, 2.0]
"parameters.psi_star" = [0.05, -5.0]
"""


def test_sweep_on_local_cluster_equals_points_run_one_by_one(tmp_path):
    scene_file = tmp_path / "grid.toml"
    scene_file.write_text(SWEEP)
    out = tmp_path / "grid.h5"
    # psi_star = -5 drives cells to zero volume: those points fail, the sweep goes on
    assert main(["sweep", str(scene_file), "-o", str(out), "-q"]) == EXIT_NUMERICAL
    points = expand_sweep(load_scene(str(scene_file)))
    with h5py.File(out, "r") as f:
        ok = f["ok"][...]
        np.testing.assert_array_equal(f["grid/parameters.k"][...], [0.5, 0.5, 2.0, 2.0])
        np.testing.assert_array_equal(ok, [True, False, True, False])
        assert b"zero volume" in f["error"][1]
        for i, point in enumerate(points):
            alone = run_point(point)
            assert alone["ok"] == ok[i]
            if ok[i]:
                np.testing.assert_array_equal(f["pressure"][i], alone["profiles"]["pressure"])
                assert f["summary/pressure_drop"][i] == alone["summary"]["pressure_drop"]
            else:
                assert np.all(np.isnan(f["pressure"][i]))


def test_bad_sweep_is_refused_before_any_work(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[sweep]\n"parameters.eta" = [0.1, 1.5]\n')
    assert main(["sweep", str(bad), "-o", str(tmp_path / "x.h5")]) == EXIT_BAD_INPUT
    assert not (tmp_path / "x.h5").exists()
    with pytest.raises(SceneError, match="parameters.eta"):
        expand_sweep(load_scene(str(bad)))
    unknown = tmp_path / "unknown.toml"
    unknown.write_text('[sweep]\n"parameters.zeta" = [1]\n')
    with pytest.raises(SceneError, match="^sweep.parameters.zeta"):
        load_scene(str(unknown))


@pytest.fixture(scope="module")
def cluster_address():
    """One real local Dask cluster for the sweeps of the continuum models."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        yield cluster.scheduler_address


# small scenes of each newly sweepable model; the self-similar grid has a failing point
# (k = 0.01 with eta = 0.3 ends in the other regime on [-8, 8]: measured)
NEW_SWEEPS = {
    "sphere": ({"model": "sphere", "sphere": {"N": 4}, "run": {"t_end": 2.0, "n_output": 3}},
               {"sphere.k_b": [0.5, 1.0], "sphere.N": [4, 5]}, ["pressure", "volume"]),
    "self-similar": ({"model": "self-similar", "self-similar": {
        "k": [0.01, 1.0], "domain": [-8.0, 8.0], "tol": 1e-6}},
        {"self-similar.eta": [0.1, 0.3]}, ["pressure", "s"]),
    "tip": ({"model": "tip", "tip": {"k": [0.5, 1.0], "n_points": 21, "tol": 1e-6}},
            {"tip.eta": [0.3, 0.5]}, ["pressure", "s"]),
    "cylinder": ({"model": "cylinder", "cylinder": {"dynamic": True, "N": 4}},
                 {"cylinder.dtau": [0.0, 1.0], "cylinder.t_end": [0.3, 0.5]},
                 ["pressure", "volume"]),
}


@pytest.mark.parametrize("model", sorted(NEW_SWEEPS))
def test_sweeps_of_continuum_models_equal_points_run_one_by_one(model, cluster_address,
                                                                 tmp_path):
    from cellnet.app.scene import validate_scene
    from cellnet.app.sweep import run_sweep

    base, grid, profiles = NEW_SWEEPS[model]
    scene = validate_scene(dict(base, sweep=grid))
    out = tmp_path / "sweep.h5"
    results = run_sweep(scene, out, address=cluster_address)
    points = expand_sweep(scene)
    assert len(results) == len(points) == int(np.prod([len(v) for v in grid.values()]))
    with h5py.File(out, "r") as f:
        assert f.attrs["model"] == model
        ok = f["ok"][...]
        for key, values in grid.items():
            assert f[f"grid/{key}"].shape == (len(points),)
        if model in ("self-similar", "tip"):
            np.testing.assert_array_equal(f["k"][...], base[model]["k"])
        for i, point in enumerate(points):
            alone = run_point(point)
            assert alone["ok"] == ok[i], alone["error"]
            if not ok[i]:
                assert f["error"][i].decode() == alone["error"] != ""
                assert all(np.all(np.isnan(f[name][i])) for name in profiles)
                continue
            assert set(alone["profiles"]) == set(profiles)
            for name in profiles:
                mine = alone["profiles"][name]
                stored = f[name][i]
                np.testing.assert_array_equal(stored[tuple(slice(0, n) for n in mine.shape)],
                                              mine)
                assert np.isnan(stored).sum() == (stored.size - mine.size  # padding only
                                                  + np.isnan(mine).sum())
            for name, value in alone["summary"].items():
                assert f[f"summary/{name}"][i] == value, name
    if model == "self-similar":
        np.testing.assert_array_equal(ok, [True, False])
        assert "k = 0.01" in results[1]["error"]
    else:
        assert ok.all()
    if model == "cylinder":  # each t_end its own default output times (0.1 apart)
        assert [r["summary"]["t_end"] for r in results] == [0.3, 0.5, 0.3, 0.5]


def test_sweep_of_the_models_own_list_of_k_is_refused(tmp_path):
    scene = tmp_path / "tip.toml"
    scene.write_text('model = "tip"\n[tip]\nk = [0.1, 1.0]\n[sweep]\n"tip.k" = [0.5, 2.0]\n')
    with pytest.raises(SceneError, match="^sweep.tip.k .*own list of k") as info:
        load_scene(str(scene))
    assert info.value.line == 5
    assert main(["sweep", str(scene), "-o", str(tmp_path / "x.h5"), "-q"]) == EXIT_BAD_INPUT
    assert not (tmp_path / "x.h5").exists()
