"""Sweeps on a real local Dask cluster: equal to the same points run one by one."""
import h5py
import numpy as np
import pytest

pytest.importorskip("dask.distributed")

from cellnet.cli import EXIT_BAD_INPUT, EXIT_NUMERICAL, main  # noqa: E402
from cellnet.scene import SceneError, expand_sweep, load_scene  # noqa: E402
from cellnet.sweep import run_point  # noqa: E402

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
                np.testing.assert_array_equal(f["pressure"][i], alone["pressure"])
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
