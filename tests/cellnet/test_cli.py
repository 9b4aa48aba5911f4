"""The cellnet command: the default scene end to end, scene validation, exit codes."""
import h5py
import numpy as np
import pytest

from cellnet.app.cli import EXIT_BAD_INPUT, EXIT_OK, main
from cellnet.app.scene import SceneError, load_scene


def test_default_scene_runs_and_writes_h5_and_png(tmp_path, capsys):
    out = tmp_path / "default.h5"
    assert main(["run", "-o", str(out)]) == EXIT_OK
    text = capsys.readouterr().out
    assert "cells per L_h" in text and "pressure drop" in text and "transition" in text
    assert (tmp_path / "default.png").stat().st_size > 10_000
    with h5py.File(out, "r") as f:
        p = f["pressure"][-1]
        assert f["volume"].shape[0] == f["t"].shape[0] == 61
    # the soft side has the lower pressure (paper Sec. 3.2): a drop across the step
    assert p[:100].mean() > p[-100:].mean()


def test_run_list(capsys):
    assert main(["run", "--list"]) == EXIT_OK
    assert "default" in capsys.readouterr().out


@pytest.mark.parametrize("text,key", [
    ("[chain]\nn = 1\n", "chain.n"),
    ("[chain]\nlength = 3\n", "chain.length"),
    ("[parameters]\neta = 1.5\n", "parameters.eta"),
    ("[parameters]\nk = 'a lot'\n", "parameters.k"),
    ("[solver]\nx = 1\n", "solver"),
    ("[run]\nrtol = 0.0\n", "run.rtol"),
])
def test_bad_scene_is_refused_naming_the_key_and_writes_nothing(tmp_path, capsys, text, key):
    scene = tmp_path / "bad.toml"
    scene.write_text(text)
    out = tmp_path / "bad.h5"
    assert main(["run", str(scene), "-o", str(out)]) == EXIT_BAD_INPUT
    assert key in capsys.readouterr().err
    assert not out.exists()
    with pytest.raises(SceneError, match=f"^{key}"):
        load_scene(str(scene))


def test_unknown_scene_name():
    with pytest.raises(SceneError, match="^scene"):
        load_scene("no-such-scene")


def test_scene_file_overrides_defaults(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text("name = 'small'\n[chain]\nn = 40\n[run]\nt_end = 0.5\nn_output = 3\n")
    out = tmp_path / "s.h5"
    assert main(["run", str(scene), "-o", str(out), "--no-plot", "-q"]) == EXIT_OK
    with h5py.File(out, "r") as f:
        assert f["volume"].shape == (3, 40)
        np.testing.assert_allclose(f["t"][...], [0.0, 0.25, 0.5])


def test_plot_a_stored_run(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text("[chain]\nn = 30\n[run]\nt_end = 0.5\nn_output = 5\n")
    out = tmp_path / "s.h5"
    assert main(["run", str(scene), "-o", str(out), "--no-plot", "-q"]) == EXIT_OK
    assert main(["plot", str(out), "-q"]) == EXIT_OK
    assert (tmp_path / "s_plot.png").stat().st_size > 10_000
    assert main(["plot", str(tmp_path / "missing.h5")]) == EXIT_BAD_INPUT


def test_info(capsys):
    assert main(["info"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "numba" in out and "cache" in out


def test_compare_quick_writes_tables_and_figures(tmp_path, capsys):
    assert main(["compare", "--quick", "-o", str(tmp_path)]) == EXIT_OK
    assert "fitted orders" in capsys.readouterr().out
    names = {p.name for p in tmp_path.iterdir()}
    assert {"competition_table.csv", "competition_convergence.png"} <= names
    assert main(["compare", "nonsense", "-o", str(tmp_path)]) == EXIT_BAD_INPUT


PROGRESS_SCENES = {
    "rod": 'model = "rod"\n[rod]\nn_cells = 40\n[run]\nt_end = 1.0\nn_output = 3\n',
    "rod-bdf": 'model = "rod"\n[rod]\nn_cells = 20\n[run]\nt_end = 1.0\nn_output = 3\n'
               'method = "BDF"\n',
    "cylinder": 'model = "cylinder"\n[cylinder]\ndynamic = true\nN = 4\nt_end = 0.5\n',
    "sphere": 'model = "sphere"\n[sphere]\nN = 4\n[run]\nt_end = 2.0\nn_output = 3\n',
}


def _datasets(path):
    with h5py.File(path, "r") as f:
        data = {}
        f.visititems(lambda name, obj: data.__setitem__(name, obj[...])
                     if isinstance(obj, h5py.Dataset) else None)
        return data


@pytest.mark.parametrize("name", sorted(PROGRESS_SCENES))
def test_progress_line_of_continuum_runs_changes_nothing(name, tmp_path, capsys):
    scene = tmp_path / f"{name}.toml"
    scene.write_text(PROGRESS_SCENES[name])
    shown, quiet, plain = (tmp_path / f"{k}.h5" for k in ("shown", "quiet", "plain"))
    assert main(["run", str(scene), "-o", str(shown), "--no-plot", "--progress"]) == EXIT_OK
    err = capsys.readouterr().err
    assert err.count("\r[") >= 2 and err.endswith("(100%)\n"), err
    assert main(["run", str(scene), "-o", str(quiet), "--no-plot", "--progress",
                 "-q"]) == EXIT_OK
    assert main(["run", str(scene), "-o", str(plain), "--no-plot"]) == EXIT_OK
    assert capsys.readouterr().err == ""  # -q, and stderr not a terminal: no line
    a, b, c = _datasets(shown), _datasets(quiet), _datasets(plain)
    assert set(a) == set(b) == set(c) and "p" in a
    for key in a:
        for other in (b, c):
            if a[key].dtype.kind == "f":
                assert np.array_equal(a[key], other[key], equal_nan=True), key
            else:
                assert np.array_equal(a[key], other[key]), key


def test_steady_runs_have_no_progress_line(tmp_path, capsys):
    scene = tmp_path / "steady.toml"
    scene.write_text('model = "cylinder"\n[cylinder]\nn_points = 11\n')
    assert main(["run", str(scene), "-o", str(tmp_path / "s.h5"), "--no-plot",
                 "--progress"]) == EXIT_OK
    assert "\r[" not in capsys.readouterr().err


def test_bench_takes_its_own_options(capsys):
    """``cellnet bench --n N``: options after ``bench`` go to the benchmark, not to cellnet."""
    from cellnet.app import cli

    assert cli.main(["bench", "--help"]) == 0
    assert "--n" in capsys.readouterr().out
    assert cli.main(["bench", "--no-such-option"]) == 2
    assert "--no-such-option" in capsys.readouterr().err
