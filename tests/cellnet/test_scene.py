"""Scenes of every model: built-ins run and read back with plain h5py, bad scenes are refused
naming key and line with nothing written, outputs follow [output], kill + restart."""
import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from cellnet.app import scene as scenes
from cellnet.app.cli import EXIT_BAD_INPUT, EXIT_ERROR, EXIT_NUMERICAL, EXIT_OK, main
from cellnet.app.scene import BUILTIN_SCENES, SceneError, key_lines, line_of, load_scene

EXPECTED_DATASETS = {
    "chain": {"t", "n_cells", "volume", "pressure", "network"},
    "network": {"t", "n_cells", "pressure", "network"},
    "rod": {"t", "S0", "p", "eps", "s", "v"},
    "cylinder": {"R", "r", "p", "t_r", "t_theta", "t_z", "T_z", "scalars", "map"},
    "comparison": {"table", "orders"},
    "self-similar": {"k", "k0", "k1", "k2"},
    "tip": {"k", "Sigma_full", "Sigma_asymptotic", "v_inf_full", "v_inf_asymptotic",
            "v_far_full", "k0", "k1", "k2"},
    "sphere": {"t", "R", "r", "p", "pi", "psi", "T_r", "T_theta", "inner_radius",
               "outer_radius", "volume", "water_in", "water_out", "scalars"},
    "vertex": {"t", "n_cells", "vertices", "volume", "pressure", "wall_strain",
               "cell_vertices", "scalars"},
    "field": {"t", "points", "elements", "node_volume", "pressure", "volume", "grown_volume",
              "water_potential"},
    "morphoelastic": {"t", "time", "points", "elements", "displacement", "pressure",
                      "water_potential", "growth", "stress", "strain", "current_volume",
                      "water", "exchanged"},
}
DYNAMIC_CYLINDER_DATASETS = {"t", "R", "r", "p", "T_z", "a", "zeta_dot", "mean_pressure",
                             "central_pressure", "scalars"}
# measured (2 shared cores, warm numba cache): fig8b-sphere ~2 s in the test, 3.2 s through
# `cellnet run`; every other built-in scene is under ~3 s and stays in the default run
SLOW_SCENES = {"fig8b-sphere"}
FIGURE_SCENES = ("fig2-competition", "fig3-tip-growth", "fig5-cylinder-maps",
                 "fig6-apparent-modulus", "fig7-dynamic-cylinder", "fig8b-sphere")
STUDY_SCENES = {"competition": "compare-competition", "tip": "compare-tip",
                "disc": "compare-disc"}


def _expected_datasets(name):
    sc = BUILTIN_SCENES[name]
    if sc.get("model") == "cylinder" and sc["cylinder"].get("dynamic"):
        return DYNAMIC_CYLINDER_DATASETS
    return EXPECTED_DATASETS[sc.get("model", "chain")]


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow)
                                  if n in SLOW_SCENES else n for n in sorted(BUILTIN_SCENES)])
def test_every_builtin_scene_runs_and_reads_back_with_plain_h5py(tmp_path, name, capsys):
    out = tmp_path / f"{name}.h5"
    assert main(["run", name, "-o", str(out)]) == EXIT_OK
    assert "wrote" in capsys.readouterr().out
    model = BUILTIN_SCENES[name].get("model", "chain")
    with h5py.File(out, "r") as f:
        assert f.attrs["model"] == model
        assert f.attrs["success"]
        assert _expected_datasets(name) <= set(f)
        if model not in ("chain", "network"):  # save_datasets: units and description
            names = []
            f.visititems(lambda key, obj: names.append(key)
                         if isinstance(obj, h5py.Dataset) else None)
            for key in names:
                if not key.startswith("scalars/"):
                    assert "units" in f[key].attrs and f[key].attrs["description"], key
        stored = json.loads(f.attrs["scene"])
        assert stored["name"] == name and "summary" in stored
        assert f.attrs["cellnet_version"]
        for ds in ("pressure", "p"):
            if ds in f and "t" in f:
                assert f[ds].shape[0] == f["t"].shape[0]  # time-first
                assert f[ds].maxshape[0] is None  # resizable along time
                assert f[ds].attrs["units"] is not None and f[ds].attrs["description"]
    assert (tmp_path / f"{name}.png").stat().st_size > 5_000
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_run_list_names_every_builtin_scene(capsys):
    assert main(["run", "--list"]) == EXIT_OK
    text = capsys.readouterr().out
    for name in BUILTIN_SCENES:
        assert name in text
    for model in ("network", "rod", "cylinder", "comparison", "self-similar", "tip",
                  "sphere"):
        assert model in text


def test_builtin_field_patch_soft_half_swells_and_draws_water(tmp_path):
    # the field-patch scene does what its description says: after t_end the soft half
    # (x > 2) holds more water per reference volume at a lower turgor than the stiff half
    out = tmp_path / "f.h5"
    assert main(["run", "field-patch", "-o", str(out)]) == EXIT_OK
    with h5py.File(out, "r") as f:
        x = f["points"][:, 0]
        swelling = f["volume"][-1] / f["node_volume"][...]
        p = f["pressure"][-1]
        assert f["pressure"].shape == (f["t"].shape[0], x.size)
    soft, stiff = x > 2.0 + 1e-9, x < 2.0 - 1e-9
    assert swelling[soft].mean() > swelling[stiff].mean() + 0.05
    assert p[soft].mean() < p[stiff].mean()
    assert main(["plot", str(out)]) == EXIT_OK
    assert (tmp_path / "f_plot.png").stat().st_size > 5_000


def test_builtin_scenes_cover_every_paper_figure_and_validity_study():
    for name in FIGURE_SCENES:
        assert name in BUILTIN_SCENES and "paper Fig." in BUILTIN_SCENES[name]["description"]
    for study, name in STUDY_SCENES.items():
        c = BUILTIN_SCENES[name]["comparison"]
        assert BUILTIN_SCENES[name]["model"] == "comparison"
        assert c["study"] == study and c["quick"] is True
    for name, sc in BUILTIN_SCENES.items():
        scenes.prepare(scenes.validate_scene(sc))  # every built-in validates in full


def test_self_similar_and_tip_scenes_store_what_the_apis_return(tmp_path):
    from continuum import competition_asymptotic, self_similar, tip_growth
    from continuum.rod import step_stiffness

    sc = scenes.validate_scene({"model": "self-similar", "self-similar": {"k": [2.0]}})
    path = tmp_path / "ss.h5"
    scenes.save_outcome(path, sc, scenes.compute(sc))
    ref = self_similar(step_stiffness(0.3), k=2.0, p_star=0.15, eps_star=0.1)
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(f["k"][...], [2.0])
        np.testing.assert_allclose(f["k0/s"][...], ref.s)
        np.testing.assert_allclose(f["k0/p"][...], ref.p)
        np.testing.assert_allclose(f["k0/dv"][...], ref.dv)
        np.testing.assert_allclose(f["k0/p_asymptotic"][...], competition_asymptotic(
            ref.s, eta=0.3, k=2.0, p_star=0.15, eps_star=0.1))
        # a pure number in the paper's scale: CF unit "1", the scale beside it
        assert f["k0/p"].attrs["units"] == "1" and f["k0/p"].attrs["scale"] == "E0"
    sc = scenes.validate_scene({"model": "tip", "tip": {"k": [1.0], "n_points": 21}})
    path = tmp_path / "tip.h5"
    scenes.save_outcome(path, sc, scenes.compute(sc))
    par = dict(eta=0.5, sigma=1.0, eps_star=0.1, p_star=0.095)
    full, asym = tip_growth(k=1.0, method="full", **par), tip_growth(k=1.0, **par)
    with h5py.File(path, "r") as f:
        assert f["Sigma_full"][0] == pytest.approx(full.Sigma, rel=1e-12)
        assert f["v_inf_full"][0] == pytest.approx(full.v_inf, rel=1e-12)
        assert f["Sigma_asymptotic"][0] == pytest.approx(asym.Sigma, rel=1e-12)
        assert f["k0/asymptotic/s"].shape == (21,)
        np.testing.assert_allclose(f["k0/full/p"][...], full.p)


def test_dynamic_cylinder_scene_matches_cylinder_simulate(tmp_path):
    from continuum import Cylinder

    sc = scenes.validate_scene({"model": "cylinder", "cylinder": {
        "dynamic": True, "t_end": 2.0, "N": 8, "tau_r": 10.0, "tau_theta": 10.0},
        "output": {"fields": ["R", "p"]}})
    assert "n_output" not in sc["cylinder"]  # derived from t_end (each sweep point: its own)
    outcome = scenes.compute(sc)
    assert outcome.ok, outcome.message
    assert outcome.result.t.size == 21  # default: output times 0.1 apart
    path = tmp_path / "dyn.h5"
    scenes.save_outcome(path, sc, outcome)
    ref = Cylinder(1.0, 0.5).simulate((0.0, 2.0), N=8, t_eval=np.linspace(0.0, 2.0, 21))
    with h5py.File(path, "r") as f:
        assert {"t", "R", "p", "zeta_dot"} <= set(f) and "T_z" not in f
        np.testing.assert_allclose(f["p"][...], ref.p)
        np.testing.assert_allclose(f["zeta_dot"][...], ref.zeta_dot)
        assert f["p"].maxshape[0] is None


def test_sweeps_that_conflict_with_the_scene_are_refused_up_front():
    for scene, key in (({"model": "tip", "sweep": {"tip.k": [0.1]}}, "sweep.tip.k"),
                       ({"model": "self-similar", "sweep": {"self-similar.k": [[1.0]]}},
                        "sweep.self-similar.k"),
                       ({"model": "cylinder", "sweep": {"cylinder.dynamic": [True]}},
                        "sweep.cylinder.dynamic"),
                       ({"model": "cylinder", "cylinder": {"dynamic": True},
                         "sweep": {"cylinder.dynamic": [False]}}, "sweep.cylinder.dynamic"),
                       ({"model": "cylinder", "sweep": {"cylinder.N": [8]}},
                        "sweep.cylinder.N"),
                       ({"model": "comparison", "sweep": {"comparison.k": [1.0]}}, "sweep")):
        with pytest.raises(SceneError) as info:
            scenes.validate_scene(scene)
        assert info.value.key == key
    for scene in ({"model": "tip", "sweep": {"tip.eta": [0.1, 0.3]}},
                  {"model": "self-similar", "sweep": {"self-similar.eta": [0.1]}},
                  {"model": "sphere", "sweep": {"sphere.N": [8, 12]}},
                  {"model": "cylinder", "cylinder": {"dynamic": True},
                   "sweep": {"cylinder.dtau": [0.0], "cylinder.N": [6]}}):
        assert scenes.validate_scene(scene)["sweep"]


BAD = [  # (toml text, key, line)
    ('model = "torus"\n', "model", 1),
    ('model = "self-similar"\n[self-similar]\nk = [1.0, -3.0]\n', "self-similar.k[1]", 3),
    ('model = "self-similar"\n[self-similar]\n\ndomain = [1.0, 5.0]\n',
     "self-similar.domain", 4),
    ('model = "self-similar"\n[self-similar]\np_star = 0.05\n', "self-similar.p_star", 3),
    ('model = "self-similar"\n[self-similar]\nsigma = 1.0\n', "self-similar.sigma", 3),
    ('model = "tip"\n[tip]\np_star = 0.2\n', "tip.p_star", 3),
    ('model = "tip"\n[tip]\nthreshold = "quadratic"\n', "tip.threshold", 3),
    ('model = "tip"\n[tip]\nn_points = 1\n', "tip.n_points", 3),
    ('model = "tip"\n[run]\nt_end = 1.0\n', "run", 2),
    ('model = "sphere"\n[sphere]\nA = 0.2\nB = 0.1\n', "sphere.B", 4),
    ('model = "sphere"\n[sphere]\nN = 2\n', "sphere.N", 3),
    ('model = "sphere"\n[sphere]\nosmolytes = "frozen"\n', "sphere.osmolytes", 3),
    ('model = "sphere"\n[output]\nfields = ["p", "t_z"]\n', "output.fields[1]", 3),
    ('model = "sphere"\n[run]\nt_end = 1.0\n[output]\ntimes = [0.0, 2.0]\n',
     "output.times", 5),
    ('model = "cylinder"\n[cylinder]\nt_end = 5.0\n', "cylinder.t_end", 3),
    ('model = "cylinder"\n[cylinder]\ndynamic = true\nt_end = 10.0\nn_output = 1\n',
     "cylinder.n_output", 5),
    ('model = "cylinder"\n[cylinder]\ndynamic = true\nN = 3\n', "cylinder.N", 4),
    ('model = "cylinder"\n[cylinder]\ndynamic = true\ntau_r = 0.0\n', "cylinder.tau_r", 4),
    ('model = "cylinder"\n[cylinder]\ndynamic = "yes"\n', "cylinder.dynamic", 3),
    ('model = "cylinder"\n[cylinder]\ndynamic = true\n[map]\nA = [1.0]\ndtau = [0.0]\n',
     "map", 4),
    ('model = "network"\n[network]\nkind = "square"\nnz = 3\n', "network.nz", 4),
    ('model = "network"\n[network]\nkind = "ring"\n', "network.kind", 3),
    ('model = "network"\n[parameters]\nE = {type = "step", at = 1.0, left = 1.0}\n',
     "parameters.E.right", 3),
    ('model = "network"\n[parameters]\n\nE = {type = "ramp"}\n', "parameters.E.type", 4),
    ('model = "network"\n[parameters.E]\ntype = "step"\nat = 1.0\nleft = 1.0\n'
     'right = -1.0\n', "parameters.E.right", 6),
    ('model = "network"\n[parameters]\nE = [1.0, -2.0]\n', "parameters.E[1]", 3),
    ('model = "network"\n[network]\nnx = 3\nny = 3\n[parameters]\nE = [1.0, 2.0]\n',
     "parameters.E", 6),
    ('model = "network"\n[parameters]\nE = {type = "exponential", base = -1.0, '
     'amplitude = 0.5, length = 2.0}\n', "parameters.E", 3),
    ('model = "network"\n[network]\nkind = "voronoi"\nn = 20\n[parameters]\n'
     'k = {type = "step", axis = 2, at = 0.0, left = 1.0, right = 0.0}\n',
     "parameters.k.axis", 6),
    ('model = "network"\n[parameters]\nk = {type = "random", low = 2.0, high = 1.0}\n',
     "parameters.k.high", 3),
    ('model = "network"\n[physics]\ndivision = true\n', "physics.division", 3),
    ('model = "network"\n[physics]\ngrowth = "cubic"\n', "physics.growth", 3),
    ('model = "network"\n[output]\nfields = ["pressure", "stress"]\n', "output.fields[1]",
     3),
    ('model = "network"\n[run]\nt_end = 1.0\n[output]\ntimes = [0.0, 5.0]\n', "output.times",
     5),
    ('model = "network"\n[output]\ntimes = [0.5, 0.2]\n', "output.times", 3),
    ('model = "rod"\n[rod]\nleft = {type = "robin", psi = 0.1}\n', "rod.left.coefficient", 3),
    ('model = "rod"\n[rod]\ndomain = [1.0, -1.0]\n', "rod.domain", 3),
    ('model = "rod"\n[parameters]\nstiffness = 0.0\n', "parameters.stiffness", 3),
    ('model = "rod"\n[chain]\nn = 3\n', "chain", 2),
    ('model = "cylinder"\n[cylinder]\nA = -1\n', "cylinder.A", 3),
    ('model = "cylinder"\n[map]\nA = [1.0]\n', "map.dtau", 2),
    ('model = "comparison"\n[comparison]\nstudy = "sphere"\n', "comparison.study", 3),
    ('model = "comparison"\n[comparison]\np_star = 0.1\neps_star = 0.2\n',
     "comparison.p_star", 3),
    ('[chain]\nn = 1\n', "chain.n", 2),
    ('[run]\n\nrtol = 0.0\n', "run.rtol", 3),
    ('[sweep]\n"parameters.eta" = [0.1, 1.5]\n', "sweep.parameters.eta", 2),
    ('name = "x"\n[chain\nn = 3\n', "scene", 2),
]


@pytest.mark.parametrize("text,key,line", BAD)
def test_bad_scene_is_refused_naming_key_and_line_and_writes_nothing(tmp_path, capsys, text,
                                                                    key, line):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "bad.h5"
    assert main(["run", str(path), "-o", str(out)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert key in err and f"(line {line})" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]  # nothing written
    with pytest.raises(SceneError) as info:
        load_scene(str(path))
    assert info.value.key == key and info.value.line == line
    assert str(info.value).startswith(key)


def test_bad_builtin_dict_scene_names_the_key_without_a_line():
    with pytest.raises(SceneError, match=r"^parameters\.tau: expected") as info:
        scenes.validate_scene({"model": "network", "parameters": {"tau": -1.0}})
    assert info.value.line is None


def test_key_lines_of_tables_inline_tables_and_quoted_keys():
    text = ('model = "rod"\n# comment\n[rod]\nleft = {type = "dirichlet", psi = 0.1}\n'
            '[parameters.stiffness]\ntype = "step"\n[sweep]\n"parameters.k" = [1, 2]\n')
    lines = key_lines(text)
    assert lines["model"] == 1 and lines["rod.left"] == 4 and lines["rod.left.psi"] == 4
    assert lines["parameters.stiffness"] == 5 and lines["parameters.stiffness.type"] == 6
    assert lines["sweep.parameters.k"] == 8
    assert line_of("rod.left.coefficient", lines) == 4
    assert line_of("parameters.stiffness.at", lines) == 5
    assert line_of("rod.domain", lines) == 3


def test_fields_of_position():
    step = scenes.make_field({"type": "step", "axis": 1, "at": 2.0, "left": 1.0,
                              "right": 0.5})
    pos = np.array([[0.0, 1.0], [5.0, 3.0]])
    np.testing.assert_array_equal(step(pos), [1.0, 0.5])
    assert step.interfaces == (2.0,)
    expo = scenes.make_field({"type": "exponential", "axis": 0, "origin": 1.0, "base": 0.2,
                              "amplitude": 0.8, "length": 2.0})
    np.testing.assert_allclose(expo(np.array([1.0, 3.0])), [1.0, 0.2 + 0.8 * np.exp(-1)])
    rnd = scenes.make_field({"type": "random", "low": 1.0, "high": 2.0, "seed": 5})
    a, b = rnd(np.zeros((50, 2))), rnd(np.zeros((50, 2)))
    np.testing.assert_array_equal(a, b)  # reproducible
    assert a.min() >= 1.0 and a.max() < 2.0 and a.std() > 0


def test_storage_follows_output_fields_and_times(tmp_path):
    text = ('model = "network"\n[network]\nkind = "hex"\nnx = 6\nny = 5\n[parameters]\n'
            'k = 1.0\npsi_star = 0.05\n[run]\nt_end = 1.0\n[output]\n'
            'fields = ["pressure"]\ntimes = [0.0, 0.25, 1.0]\n')
    scene_file = tmp_path / "few.toml"
    scene_file.write_text(text)
    few, full = tmp_path / "few.h5", tmp_path / "full.h5"
    assert main(["run", str(scene_file), "-o", str(few), "-q", "--no-plot"]) == EXIT_OK
    scene_file.write_text(text.replace('fields = ["pressure"]\n', "").replace(
        "times = [0.0, 0.25, 1.0]\n", "times = 41\n"))
    assert main(["run", str(scene_file), "-o", str(full), "-q", "--no-plot"]) == EXIT_OK
    with h5py.File(few, "r") as f, h5py.File(full, "r") as g:
        # (time and cell: the netCDF dimension scales every network run carries)
        assert set(f) == {"t", "n_cells", "pressure", "network", "time", "cell"}
        np.testing.assert_array_equal(f["t"][...], [0.0, 0.25, 1.0])
        assert set(scenes.TISSUE_FIELDS) <= set(g) and g["t"].shape == (41,)
        np.testing.assert_allclose(f["pressure"][-1], g["pressure"][-1], rtol=1e-5)
        assert json.loads(f.attrs["fields"]) == ["pressure"]
    assert few.stat().st_size < full.stat().st_size
    back = scenes.load_scene(str(scene_file))
    assert back["output"]["times"] == 41
    from cellnet.io.storage import load_result

    res = load_result(few)
    assert res.volume is None and res.pressure.shape == (3, 30)


def test_rod_output_fields_and_times(tmp_path):
    scene = {"model": "rod", "name": "r", "rod": {"n_cells": 40, "domain": [-4.0, 4.0]},
             "parameters": {"stiffness": {"type": "step", "at": 0.0, "left": 1.0,
                                          "right": 0.8}},
             "run": {"t_end": 0.5}, "output": {"fields": ["p"], "times": [0.0, 0.5]}}
    sc = scenes.validate_scene(scene)
    outcome = scenes.compute(sc)
    assert outcome.ok
    path = tmp_path / "r.h5"
    scenes.save_outcome(path, sc, outcome)
    with h5py.File(path, "r") as f:
        # the asked field and the dimensions (netCDF-4 scales time, cell, face)
        assert set(f) == {"t", "S0", "faces0", "p", "time", "cell", "face"}
        assert f["p"].shape == (2, 40)
    # the step sits on a cell face (the rod puts a face at the field's interface)
    assert np.any(np.isclose(outcome.result.faces0, 0.0))


def test_chain_scene_runs_without_the_continuum_layers(tmp_path):
    code = ("import sys; from cellnet.app.cli import main; "
            f"rc = main(['run', '-q', '--no-plot', '-o', {str(tmp_path / 'd.h5')!r}]); "
            "assert rc == 0, rc; "
            "bad = [m for m in ('continuum', 'homogenisation', 'dask') if m in sys.modules]; "
            "assert not bad, bad")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_numerical_failure_writes_the_partial_result_and_exits_3(tmp_path, capsys):
    path = tmp_path / "dry.toml"
    path.write_text("[chain]\nn = 20\n[parameters]\npsi_star = -5.0\n[run]\nt_end = 2.0\n")
    out = tmp_path / "dry.h5"
    assert main(["run", str(path), "-o", str(out), "--no-plot"]) == EXIT_NUMERICAL
    assert "zero volume" in capsys.readouterr().err
    with h5py.File(out, "r") as f:
        assert not f.attrs["success"]
        assert f["t"].shape[0] >= 1


def test_unexpected_error_exits_1(monkeypatch, tmp_path, capsys):
    def boom(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(scenes, "compute", boom)
    assert main(["run", "-o", str(tmp_path / "x.h5")]) == EXIT_ERROR
    assert "disk on fire" in capsys.readouterr().err
    assert not (tmp_path / "x.h5").exists()


def test_bench_subcommand_without_the_module(monkeypatch, capsys):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "cellnet.app.bench" else real(name, *a))
    assert main(["bench"]) == EXIT_ERROR
    assert "cellnet/bench.py" in capsys.readouterr().err


def test_progress_line_and_checkpoint_cleanup(tmp_path, capsys):
    path = tmp_path / "p.toml"
    path.write_text("[chain]\nn = 60\n[run]\nt_end = 3.0\nrtol = 1e-9\n")
    out = tmp_path / "p.h5"
    assert main(["run", str(path), "-o", str(out), "--no-plot", "--progress",
                 "--checkpoint-every", "5"]) == EXIT_OK
    err = capsys.readouterr().err
    assert "t = " in err and "%" in err and "[" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.h5", "p.toml"]  # ckpt removed


KILL_SCENE = """
name = "kill"
model = "network"
[network]
kind = "chain"
n = 300
[parameters]
E = {type = "step", at = 150.0, left = 1.0, right = 0.6}
kappa = 400.0
k = 1.0
psi_star = 0.3
[run]
t_end = 12.0
n_output = 25
rtol = 1e-10
strain0 = 0.05
"""


def test_kill_during_cellnet_run_then_restart_equals_uninterrupted_run(tmp_path):
    scene_file = tmp_path / "kill.toml"
    scene_file.write_text(KILL_SCENE)
    out = tmp_path / "kill.h5"
    ckpt = tmp_path / "kill.ckpt.h5"
    proc = subprocess.Popen([sys.executable, "-m", "cellnet.app.cli", "run", str(scene_file),
                             "-o", str(out), "-q", "--no-plot", "--checkpoint-every", "5"],
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not ckpt.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()
    assert not out.exists()  # no result file, truncated or otherwise
    with h5py.File(ckpt, "r") as f:  # the last checkpoint is readable
        t_killed = json.loads(f.attrs["checkpoint"])["t"]
    assert 0 < t_killed < 12.0

    rc = subprocess.run([sys.executable, "-m", "cellnet.app.cli", "run", "--restart", str(ckpt),
                         "-q", "--no-plot"], capture_output=True, text=True)
    assert rc.returncode == 0, rc.stderr
    assert not ckpt.exists()  # spent once the result is written
    straight = tmp_path / "straight.h5"
    assert main(["run", str(scene_file), "-o", str(straight), "-q", "--no-plot"]) == EXIT_OK
    with h5py.File(out, "r") as a, h5py.File(straight, "r") as b:
        for name in ("t", "volume", "grown_volume", "pressure", "water_potential"):
            np.testing.assert_array_equal(a[name][...], b[name][...])
        sa, sb = json.loads(a.attrs["stats"]), json.loads(b.attrs["stats"])
        for key in ("steps", "rejected_steps", "linear_solves"):
            assert sa[key] == sb[key]


def test_restart_with_another_scene_is_refused(tmp_path, capsys):
    path = tmp_path / "a.toml"
    path.write_text("[chain]\nn = 30\n[run]\nt_end = 1.0\n")
    ckpt = tmp_path / "a.ckpt.h5"
    import cellnet

    tissue = scenes.build_tissue(scenes.load_scene(str(path)))
    tissue.simulate((0.0, 1.0), checkpoint=ckpt, checkpoint_steps=2, strain0=0.3,
                    t_eval=np.linspace(0, 1, 3))
    assert isinstance(tissue, cellnet.Tissue)
    assert main(["run", str(path), "--restart", str(ckpt), "-o",
                 str(tmp_path / "a.h5")]) == EXIT_BAD_INPUT
    assert "restart" in capsys.readouterr().err
    assert not (tmp_path / "a.h5").exists()


def test_sweep_points_of_other_models_run_one_by_one():
    from cellnet.app.sweep import run_point

    base = {"model": "network", "network": {"kind": "square", "nx": 5, "ny": 4},
            "parameters": {"k": 1.0, "psi_star": 0.05}, "run": {"t_end": 0.5},
            "sweep": {"parameters.kappa": [1.0, 10.0]}}
    points = scenes.expand_sweep(scenes.validate_scene(base))
    results = [run_point(p) for p in points]
    assert all(r["ok"] for r in results) and results[0]["profiles"]["pressure"].shape == (20,)
    cyl = scenes.validate_scene({"model": "cylinder", "cylinder": {"n_points": 11},
                                 "sweep": {"cylinder.dtau": [0.0, 1.0]}})
    r = [run_point(p) for p in scenes.expand_sweep(cyl)]
    assert r[0]["ok"] and r[0]["summary"]["zeta_dot"] != r[1]["summary"]["zeta_dot"]
    with pytest.raises(SceneError, match="^sweep"):
        scenes.validate_scene({"model": "comparison", "sweep": {"comparison.k": [1.0]}})
