"""``model = "morphoelastic"`` as every model: the built-in scene runs through ``cellnet run``,
its file opens in h5py and xarray with named dimensions and CF units, ``cellnet plot`` and
``cellnet export`` work (the deformed mesh with stress, strain, growth and turgor), the
scene's conditions and per-axis growth times reach the model, bad input is refused with
exit 2 naming the key and nothing written."""
import json

import h5py
import numpy as np
import pytest

from cellnet.app.cli import EXIT_BAD_INPUT, EXIT_OK, main

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")


@pytest.fixture(scope="module")
def patch_run(tmp_path_factory):
    """The built-in morpho-patch scene run once through the command line."""
    d = tmp_path_factory.mktemp("morpho")
    out = d / "patch.h5"
    assert main(["run", "morpho-patch", "-o", str(out), "-q"]) == EXIT_OK
    return out


def test_morpho_patch_file_has_named_dimensions_units_and_what_the_scene_says(patch_run):
    with h5py.File(patch_run, "r") as f:
        assert f.attrs["model"] == "morphoelastic" and f.attrs["success"]
        n_t, n_nodes = f["pressure"].shape
        n_el = f["elements"].shape[0]
        assert n_el == 288 and f["points"].shape == (n_nodes, 2)
        assert f["displacement"].shape == (n_t, n_nodes, 2)
        for name in ("growth", "stress", "strain"):
            assert f[name].shape == (n_t, n_el, 3, 3)
        assert json.loads(f.attrs["units"]) == {"length": "1", "time": "1", "pressure": "1"}
        x = f["points"][...]
        tri = f["elements"][...]
        JG = np.linalg.det(f["growth"][-1])
        water, vol, exch = f["water"][...], f["current_volume"][...], f["exchanged"][...]
        summary = json.loads(f.attrs["scene"])["summary"]
    with xr.open_dataset(patch_run, engine="h5netcdf") as ds:
        assert ds["displacement"].dims == ("time", "node", "axis")
        assert ds["stress"].dims == ("time", "element", "tensor_row", "tensor_column")
        assert ds["pressure"].dims == ("time", "node")
        assert ds["elements"].dims == ("element", "element_vertex")
        assert ds["current_volume"].dims == ("time",)
        assert ds["pressure"].attrs["units"] == "1" and ds["strain"].attrs["description"]
        np.testing.assert_array_equal(ds["time"].values, np.linspace(0.0, 1.0, 6))
    # the soft patch (mu halved within radius 1.5 of the corner) grows more than the rest
    r = np.linalg.norm(x[tri].mean(axis=1), axis=1)
    assert JG[r < 1.2].mean() > JG[r > 2.0].mean() + 0.004
    assert np.all(np.diff(vol) > 0)  # fed from the bulk: the sheet swells
    # the water is the volume (Newton tolerance) and the exchanged water its change
    np.testing.assert_allclose(water, vol, rtol=1e-10)
    np.testing.assert_allclose(exch, water - water[0], atol=1e-10 * water[0])
    assert abs(summary["water_balance_error"]) < 1e-12
    assert summary["volume_ratio"] == pytest.approx(vol[-1] / vol[0])


def test_morpho_patch_plot_and_export_write_the_deformed_mesh(patch_run, tmp_path, capsys):
    import meshio

    png = tmp_path / "p.png"
    assert main(["plot", str(patch_run), "-o", str(png)]) == EXIT_OK
    assert png.stat().st_size > 5_000
    pvd = tmp_path / "p.pvd"
    assert main(["export", str(patch_run), "-o", str(pvd), "-q"]) == EXIT_OK
    with h5py.File(patch_run, "r") as f:
        x, u, p = f["points"][...], f["displacement"][...], f["pressure"][...]
        tri, G, T = f["elements"][...], f["growth"][...], f["stress"][...]
    frames = sorted(tmp_path.glob("p_*.vtu"))
    assert len(frames) == u.shape[0] and pvd.read_text().count("<DataSet") == len(frames)
    last = meshio.read(frames[-1])
    np.testing.assert_allclose(last.points[:, :2], x + u[-1], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(last.cells_dict["triangle"], tri)
    np.testing.assert_allclose(last.point_data["pressure"], p[-1])
    np.testing.assert_allclose(last.point_data["displacement"][:, :2], u[-1])
    for name in ("stress_xx", "stress_xy", "stress_zz", "strain_yy", "growth_det",
                 "growth_zz", "elastic_volume_ratio"):
        assert name in last.point_data, name
    # nodal values are size-weighted means of the element values around each node
    node = int(np.argmax(np.bincount(tri.ravel())))  # an inner node
    around = np.flatnonzero((tri == node).any(axis=1))
    e = x[tri[around]]
    a, b = e[:, 1] - e[:, 0], e[:, 2] - e[:, 0]
    w = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) / 2
    want = np.sum(w * T[-1, around, 0, 1]) / w.sum()
    assert last.point_data["stress_xy"][node] == pytest.approx(want, rel=1e-12, abs=1e-15)
    dets = np.linalg.det(G[-1, around])
    assert dets.min() - 1e-14 <= last.point_data["growth_det"][node] <= dets.max() + 1e-14
    first = meshio.read(frames[0])  # each frame at its own time's shape
    np.testing.assert_allclose(first.points[:, :2], x + u[0], rtol=0, atol=1e-12)
    assert np.abs(last.points - first.points).max() > 0.05


def _run(tmp_path, text, name="s"):
    scene = tmp_path / f"{name}.toml"
    scene.write_text('model = "morphoelastic"\n' + text)
    out = tmp_path / f"{name}.h5"
    return main(["run", str(scene), "-o", str(out), "--no-plot", "-q"]), out


def test_conditions_and_per_axis_growth_times_reach_the_model(tmp_path):
    # growth only along x (tau = [1, inf, inf]); the right side pulled to u_x = 0.1
    rc, out = _run(tmp_path, '[morphoelastic]\ncells = [3, 2]\nsize = [2.0, 1.0]\n'
                             'mechanics = {left = "symmetry", bottom = "symmetry", '
                             'right = {type = "displacement", value = [0.1, 0.0]}}\n'
                             '[parameters]\ntau = [1.0, inf, inf]\ne_star = 0.0\nk = 0.5\n'
                             '[run]\nt_end = 0.5\nn_output = 3\nrtol = 1e-5\n'
                             '[output]\nfields = ["displacement", "growth"]\n')
    assert rc == EXIT_OK
    with h5py.File(out, "r") as f:
        x, u, G = f["points"][...], f["displacement"][...], f["growth"][...]
        assert "pressure" not in f and "stress" not in f  # [output] fields only
    right = np.isclose(x[:, 0], 2.0)
    np.testing.assert_allclose(u[:, right, 0], 0.1, atol=1e-12)
    np.testing.assert_allclose(u[:, right, 1], 0.0, atol=1e-12)
    assert np.all(G[-1, :, 0, 0] > 1.001)  # stretched along x, growing along x
    np.testing.assert_allclose(G[-1, :, 1, 1], 1.0, atol=1e-12)
    np.testing.assert_allclose(G[-1, :, 2, 2], 1.0, atol=1e-12)


@pytest.mark.parametrize("text, key", [
    ("[parameters]\nlam = 0.0\n", "parameters.lam"),
    ("[parameters]\nmu = -1.0\n", "parameters.mu"),
    ("[parameters]\nlam = [1.0, 2.0]\n", "parameters.lam"),
    ("[parameters]\ntau = [1.0, 0.0, 1.0]\n", "parameters.tau[1]"),
    ('[morphoelastic]\nmechanics = {left = "symmetry"}\n', "morphoelastic.mechanics"),
    ('[morphoelastic]\nmechanics = {left = "symmetry", bottom = "symmetry", '
     'nowhere = "fixed"}\n', "morphoelastic.mechanics.nowhere"),
    ('[morphoelastic]\nmechanics = {left = {type = "roller", axis = 5}, '
     'bottom = "symmetry"}\n', "morphoelastic.mechanics.left.axis"),
    ('[morphoelastic]\nmechanics = {left = "symmetry", bottom = {type = "traction"}}\n',
     "morphoelastic.mechanics.bottom.value"),
    ('[morphoelastic]\nwater = {nowhere = {type = "dirichlet", psi = 0.1}}\n',
     "morphoelastic.water.nowhere"),
    ('[morphoelastic]\ndomain = "disc"\nsize = [1.0]\ncells = [2]\n',
     "morphoelastic.mechanics"),
    ('[morphoelastic]\nsize = [1.0]\n', "morphoelastic.size"),
    # the whole boundary held and no Dirichlet water: nothing sets the uniform turgor
    ('[morphoelastic]\nmechanics = {left = "fixed", right = "fixed", bottom = "symmetry", '
     'top = "symmetry"}\nwater = {left = {type = "robin", coefficient = 1.0, psi = 0.2}}\n',
     "morphoelastic.mechanics"),
    ('[morphoelastic]\nfoo = 1\n', "morphoelastic.foo"),
    ('[morphoelastic]\ndomain = "file"\nmesh = "nowhere.msh"\nmechanics = {left = "fixed"}\n',
     "morphoelastic.mesh"),
    ('[parameters]\nmu = {type = "labels", labels = [1], inside = 0.5, outside = 1.0}\n',
     "parameters.mu.type"),
    ('[parameters]\nK = [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]\n', "parameters.K"),
    ('[morphoelastic]\nmechanics = {left = "symmetry", bottom = "symmetry", top = {type = '
     '"traction", value = [0.0, 0.1, 0.0]}}\n', "morphoelastic.mechanics.top"),
    # the initial equilibrium turns elements inside out: the right side pushed past the left
    ('[morphoelastic]\ncells = [4, 4]\nmechanics = {left = "fixed", right = {type = '
     '"displacement", value = [-6.0, 0.0]}}\n', "morphoelastic.mechanics"),
])
def test_bad_input_is_refused_naming_the_key(tmp_path, capsys, text, key):
    capsys.readouterr()
    rc, out = _run(tmp_path, text)
    err = capsys.readouterr().err
    assert rc == EXIT_BAD_INPUT, err
    assert f"cellnet run: {key} " in err or f"cellnet run: {key}:" in err, err
    assert not out.exists()


def test_inverted_initial_state_says_so(tmp_path, capsys):
    rc, _ = _run(tmp_path, '[morphoelastic]\ncells = [4, 4]\nmechanics = {left = "fixed", '
                           'right = {type = "displacement", value = [-6.0, 0.0]}}\n')
    assert rc == EXIT_BAD_INPUT and "inverted" in capsys.readouterr().err


def test_summary_is_in_words(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text('model = "morphoelastic"\n[morphoelastic]\ncells = [2, 2]\n'
                     '[run]\nt_end = 0.2\nn_output = 2\nrtol = 1e-4\n')
    assert main(["run", str(scene), "-o", str(tmp_path / "s.h5"), "--no-plot"]) == EXIT_OK
    text = capsys.readouterr().out
    for words in ("8 triangles", "tissue area", "times its first", "turgor", "growth det G",
                  "water balance", "displacement     up to"):
        assert words in text, text


def test_a_sweep_stores_nodal_profiles_whose_volumes_sum_to_the_tissue(tmp_path):
    scene = tmp_path / "sw.toml"
    scene.write_text('model = "morphoelastic"\n[morphoelastic]\ncells = [3, 3]\n'
                     '[run]\nt_end = 0.2\nn_output = 2\nrtol = 1e-4\n'
                     '[sweep]\n"parameters.mu" = [0.5, 1.0]\n')
    out = tmp_path / "sw.h5"
    assert main(["sweep", str(scene), "-o", str(out), "-q"]) == EXIT_OK
    with h5py.File(out, "r") as f:
        assert f["ok"][...].all()
        assert f["pressure"].shape == f["volume"].shape == (2, 16)
        total = f["summary/total_volume"][...]
        np.testing.assert_allclose(f["volume"][...].sum(axis=1), total, rtol=1e-6)
        assert total[0] > total[1]  # the softer tissue swells more
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["pressure"].dims == ("point", "node")


def test_axisymmetric_and_3d_runs_store_volumes_draw_and_export(tmp_path, monkeypatch):
    import meshio

    from cellnet.app import plots

    seen = []
    original = plots.save_figure

    def keep(fig, png):
        seen.append([ax.get_xlabel() for ax in fig.axes])
        return original(fig, png)
    monkeypatch.setattr(plots, "save_figure", keep)
    si = '[units]\nlength = "um"\ntime = "s"\npressure = "MPa"\n'
    axi = ('[morphoelastic]\ngeometry = "axisymmetric"\nsize = [1.0, 2.0]\ncells = [3, 4]\n'
           'mechanics = {bottom = "symmetry", top = {type = "plate", axis = 1}}\n'
           'water = {right = {type = "robin", coefficient = 1.0, psi = 0.3}}\n'
           '[parameters]\nk = 0.0\n'
           '[run]\nt_end = 0.3\nn_output = 2\nrtol = 1e-4\n' + si)
    rc, out = _run(tmp_path, axi, "axi")
    assert rc == EXIT_OK
    assert main(["plot", str(out), "-o", str(tmp_path / "axi.png")]) == EXIT_OK
    assert seen[-1][0] == "R [um]"
    with h5py.File(out, "r") as f:
        assert f["current_volume"].attrs["units"] == "um3"  # a body of revolution
        vol = f["current_volume"][...]
    assert vol[0] == pytest.approx(2.0 * np.pi, rel=1e-12)  # pi R^2 H, unstressed at t = 0
    assert vol[-1] > vol[0] * 1.01  # water drawn in through the side
    box = ('[morphoelastic]\ndomain = "box"\nsize = [2.0, 1.0, 1.0]\ncells = [2, 1, 1]\n'
           '[run]\nt_end = 0.3\nn_output = 2\nrtol = 1e-4\n' + si)
    rc, out = _run(tmp_path, box, "box")
    assert rc == EXIT_OK
    with h5py.File(out, "r") as f:
        assert f["current_volume"].attrs["units"] == "um3"
        assert f["displacement"].shape[2] == 3 and f["stress"].shape[2:] == (3, 3)
        x, u = f["points"][...], f["displacement"][...]
    assert main(["plot", str(out), "-o", str(tmp_path / "box.png")]) == EXIT_OK
    assert main(["export", str(out), "-q"]) == EXIT_OK
    last = meshio.read(tmp_path / "box_0001.vtu")
    assert "tetra" in last.cells_dict
    np.testing.assert_allclose(last.points, x + u[-1], atol=1e-12)
    for name in ("stress_yz", "stress_xz", "strain_zz", "growth_det"):
        assert name in last.point_data, name


def test_progress_at_every_output_and_a_raising_tracker_stops_the_run(tmp_path):
    from cellnet.app.runs import compute, save_outcome
    from cellnet.app.validate import validate_scene

    scene = validate_scene({"model": "morphoelastic", "morphoelastic": {"cells": [2, 2]},
                            "run": {"t_end": 0.2, "n_output": 3, "rtol": 1e-4}})
    times, kinds = [], []
    outcome = compute(scene, progress=times.append,
                      callbacks=[lambda t, state: kinds.append(state["kind"])])
    assert outcome.ok and times == pytest.approx([0.0, 0.1, 0.2]) and set(kinds) == {"output"}

    def stop(t, state):
        if t > 0.05:
            raise RuntimeError("enough")
    outcome = compute(scene, callbacks=[stop])
    assert not outcome.ok and "t=0.1" in outcome.message and "enough" in outcome.message
    path = save_outcome(tmp_path / "stopped.h5", scene, outcome)  # the mesh, the reason
    with h5py.File(path, "r") as f:
        assert not f.attrs["success"] and "enough" in f.attrs["message"]
        assert f["elements"].shape == (8, 3)


def test_a_tissue_outline_held_with_a_dirichlet_water_condition_runs(tmp_path):
    # the mesh of a tissue source's outline (hexagons), clamped, the turgor held at 0.2 on
    # it and no bulk supply: from turgor 0 inside, the water drawn in through the outline
    # evens the turgor out to 0.2
    rc, out = _run(tmp_path, '[morphoelastic]\ndomain = "tissue"\n'
                             'tissue = {kind = "hex", nx = 3, ny = 3}\nrefinements = 0\n'
                             'mechanics = {outline = "fixed"}\n'
                             'water = {outline = {type = "dirichlet", psi = 0.2}}\n'
                             '[parameters]\nk = 0.0\n[run]\nt_end = 2.0\nn_output = 3\n'
                             'rtol = 1e-4\n')
    assert rc == EXIT_OK
    with h5py.File(out, "r") as f:
        assert f["elements"].shape[0] == 54  # the 9 hexagons' triangles
        p = f["pressure"][...]
    assert p[0].min() == 0.0 and p[0].max() == pytest.approx(0.2, abs=1e-12)
    np.testing.assert_allclose(p[-1], 0.2, atol=1e-6)
