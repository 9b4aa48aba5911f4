"""The command's files and exit codes when things go wrong (issue 12 items 3, 4, 5, 9, 10;
issue 17 items 1, 2, 4, 8): nothing written by a refused run, writability checked before
any work, stale temporaries removed, permissions of the umask, clear words for foreign
files, memory estimated up front, the comparison answered in words and drawn per series."""
import json
import os

import h5py
import numpy as np
import pytest

from cellnet.app.cli import EXIT_BAD_INPUT, EXIT_NUMERICAL, EXIT_OK, main

FAILING = ('model = "chain"\n[chain]\nn = 20\n[parameters]\npsi_star = -5.0\nk = 1.0\n'
           '[run]\nt_end = 3.0\nn_output = 7\n')  # cells collapse: exit 3, checkpoints kept
SMALL = 'model = "chain"\n[chain]\nn = 20\n[run]\nt_end = 0.5\nn_output = 3\n'


@pytest.fixture
def failed_run(tmp_path, capsys):
    """A run that stopped numerically after writing checkpoints (they are kept)."""
    scene = tmp_path / "a.toml"
    scene.write_text(FAILING)
    out = tmp_path / "a.h5"
    rc = main(["run", str(scene), "-o", str(out), "--checkpoint-every", "2", "-q",
               "--no-plot"])
    capsys.readouterr()
    assert rc == EXIT_NUMERICAL
    ckpt, side = tmp_path / "a.ckpt.h5", tmp_path / "a.ckpt.json"
    assert ckpt.exists() and side.exists()
    return scene, out, ckpt, side


def test_refused_restart_overwrites_nothing(failed_run, tmp_path, capsys):
    scene, out, ckpt, side = failed_run
    before = side.read_bytes(), ckpt.read_bytes()
    edited = tmp_path / "edited.toml"
    edited.write_text(FAILING.replace("k = 1.0", "k = 2.0"))
    assert main(["run", str(edited), "--restart", str(ckpt), "-q"]) == EXIT_BAD_INPUT
    assert "restart" in capsys.readouterr().err
    assert (side.read_bytes(), ckpt.read_bytes()) == before  # exit 2: nothing written
    # the original scene can still be continued from the checkpoint alone
    assert main(["run", "--restart", str(ckpt), "-q", "--no-plot"]) == EXIT_NUMERICAL
    assert "other parameters" not in capsys.readouterr().err


def test_plain_restart_warns_when_the_scene_file_changed(failed_run, capsys):
    scene, out, ckpt, side = failed_run
    assert json.loads(side.read_text())["source"] == str(scene)
    scene.write_text(FAILING + "# edited later\n")
    main(["run", "--restart", str(ckpt), "--no-plot"])
    err = capsys.readouterr().err
    assert "warning" in err and "has changed since the checkpoint" in err


def test_output_into_an_existing_folder_is_refused_before_any_work(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL)
    assert main(["run", str(scene), "-o", str(tmp_path)]) == EXIT_BAD_INPUT
    assert "is an existing folder" in capsys.readouterr().err


def test_unwritable_output_folder_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    import tempfile

    from cellnet.app import runs

    scene = tmp_path / "s.toml"
    scene.write_text(SMALL)
    computed = []
    monkeypatch.setattr(runs, "compute", lambda *a, **k: computed.append(1))

    def refuse(*args, **kwargs):  # a read-only folder, also for a root user
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    assert main(["run", str(scene), "-o", str(tmp_path / "x.h5")]) == EXIT_BAD_INPUT
    assert "cannot write in the output folder" in capsys.readouterr().err
    assert computed == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert main(["run", str(scene), "-o", str(ro / "x.h5")]) == EXIT_BAD_INPUT
    finally:
        ro.chmod(0o700)


def test_stale_temporaries_of_the_output_are_removed(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL)
    out = tmp_path / "s.h5"
    stale = tmp_path / ".s.h5.tmp-999999999-abc123.h5"   # its writer was killed
    live = tmp_path / f".s.h5.tmp-{os.getpid()}-def456.h5"  # a writer still running
    other = tmp_path / ".t.h5.tmp-999999999-abc123.h5"   # another output's
    for p in (stale, live, other):
        p.write_bytes(b"truncated")
    assert main(["run", str(scene), "-o", str(out), "--no-plot"]) == EXIT_OK
    assert "removed" in capsys.readouterr().err
    assert not stale.exists() and live.exists() and other.exists()


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_files_honour_the_umask(tmp_path, umask, mode):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL)
    old = os.umask(umask)
    try:
        assert main(["run", str(scene), "-o", str(tmp_path / "s.h5"), "-q"]) == EXIT_OK
    finally:
        os.umask(old)
    assert (tmp_path / "s.h5").stat().st_mode & 0o777 == mode
    assert (tmp_path / "s.png").stat().st_mode & 0o777 == mode


def test_a_user_chain_scene_gets_its_own_description(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL.replace("n = 20", "n = 500"))
    assert main(["run", str(scene), "-o", str(tmp_path / "s.h5"), "--no-plot"]) == EXIT_OK
    text = capsys.readouterr().out
    assert "chain of 500 cells" in text and "400" not in text.splitlines()[0]
    with h5py.File(tmp_path / "s.h5") as f:
        assert "chain of 500 cells" in json.loads(f.attrs["scene"])["description"]


@pytest.mark.parametrize("text, key", [
    ('model = "chain"\n[chain]\nn = 1000000000\n', "chain.n"),
    ('model = "network"\n[network]\nkind = "square"\nnx = 100000\nny = 100000\n',
     "network.nx")])
def test_a_scene_that_cannot_fit_in_memory_is_refused_with_the_estimate(tmp_path, capsys,
                                                                        text, key):
    scene = tmp_path / "big.toml"
    scene.write_text(text)
    assert main(["run", str(scene), "-o", str(tmp_path / "big.h5")]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert key in err and "GB of memory" in err and "available" in err
    assert not (tmp_path / "big.h5").exists()


def test_restart_from_a_file_that_is_not_a_checkpoint(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL)
    plain = tmp_path / "s.h5"
    assert main(["run", str(scene), "-o", str(plain), "-q", "--no-plot"]) == EXIT_OK
    assert main(["run", "--restart", str(plain)]) == EXIT_BAD_INPUT
    assert "is a cellnet result file (model 'chain'), not a checkpoint" in \
        capsys.readouterr().err
    garbage = tmp_path / "g.h5"
    garbage.write_bytes(os.urandom(2048))
    assert main(["run", "--restart", str(garbage)]) == EXIT_BAD_INPUT
    assert "is not an HDF5 file, so not a cellnet checkpoint" in capsys.readouterr().err


def test_per_cell_parameters_are_stored_as_arrays(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SMALL)
    assert main(["run", str(scene), "-o", str(tmp_path / "s.h5"), "-q", "--no-plot"]) == 0
    with h5py.File(tmp_path / "s.h5") as f:
        E = f["network/parameters/E"][...]
        assert E.shape == (20,) and np.all(E[:10] == 1.0) and np.allclose(E[10:], 0.7)
        assert f["network/parameters/kappa"].shape == (19,)
        assert "modulus" in f["network/parameters/E"].attrs["description"]


def test_chain_summary_says_which_E_and_K_enter_L_h(capsys, tmp_path):
    assert main(["run", "default", "-o", str(tmp_path / "d.h5"), "--no-plot"]) == EXIT_OK
    text = capsys.readouterr().out
    assert "stiff (left) E = 1" in text and "current mean cell length l = 1.113" in text
    assert "10 at t = 0 with l = 1, as set by lh_over_l" in text


def test_too_long_a_time_span_is_named():
    import cellnet

    tissue = cellnet.Tissue(cellnet.chain(50), kappa=100.0, k=1.0, psi_star=0.05)
    with pytest.raises(cellnet.IntegrationError, match="too long to integrate") as info:
        tissue.simulate((0.0, 1e300), strain0=0.02, max_steps=2000)
    assert "stiff transient" not in str(info.value)


# -- the comparison: words, stored meanings, one line per eta --------------------------------

def test_compare_help_lists_the_studies_and_knobs(capsys):
    assert main(["compare", "--help"]) == EXIT_OK
    text = capsys.readouterr().out
    for study in ("competition", "tip", "disc", "tissue", "vertex", "field"):
        assert f"  {study}" in text
    assert "--h H" in text and "--eta ETA" in text and "--set KEY=VALUE" in text


def test_compare_takes_the_knobs_and_answers_in_words(tmp_path, capsys):
    assert main(["compare", "competition", "-o", str(tmp_path), "--h", "1", "0.5",
                 "--eta", "0.1", "0.3", "--set", "k=2"]) == EXIT_OK
    text = capsys.readouterr().out
    assert "eta = 0.1, L_h/l = 2 (64 cells): max error" in text
    assert "% of the pressure drop" in text
    import csv

    rows = list(csv.DictReader(open(tmp_path / "competition_table.csv")))
    assert {float(r["k"]) for r in rows} == {2.0} and len(rows) == 4


def test_compare_refuses_unknown_knobs_and_a_missing_tissue(tmp_path, capsys):
    assert main(["compare", "competition", "-o", str(tmp_path), "--set", "hx=1"]) == 2
    assert "unknown" in capsys.readouterr().err
    assert main(["compare", "tissue", "-o", str(tmp_path)]) == EXIT_BAD_INPUT
    assert "--tissue" in capsys.readouterr().err


def test_comparison_file_explains_its_columns_and_the_figure_has_one_line_per_eta(tmp_path):
    from cellnet.app.models.comparison import convergence_figure
    from cellnet.app.plots import read_run

    scene = tmp_path / "c.toml"
    scene.write_text('model = "comparison"\n[comparison]\nstudy = "competition"\n'
                     'quick = true\netas = [0.1, 0.3]\nhs = [1.0, 0.5, 0.25]\n')
    assert main(["run", str(scene), "-o", str(tmp_path / "c.h5"), "-q"]) == EXIT_OK
    with h5py.File(tmp_path / "c.h5") as f:
        assert "relative to the pressure drop" in f["table/err_max"].attrs["description"]
        assert "fitted order" in f["orders/order_err_max"].attrs["description"]
    assert (tmp_path / "c_study" / "competition_columns.csv").exists()
    _, data = read_run(tmp_path / "c.h5")
    fig = convergence_figure(data)
    ax = fig.axes[0]
    lines = ax.get_lines()
    labels = [ln.get_label() for ln in lines]
    n_err = sum(1 for k in data if k.startswith("table/err"))
    assert len(lines) == 2 * n_err  # one line per eta for every error column
    assert sum("eta = 0.1" in lab for lab in labels) == n_err
    assert all("slope" in lab for lab in labels)
    for ln in lines:  # each line runs over the three cell sizes once, in order (no zig-zag)
        x = ln.get_xdata()
        assert len(x) == 3 and np.all(np.diff(x) > 0)
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert ax.get_ylabel() != "error" and "pressure drop" in ax.get_ylabel()


def test_a_comparison_scene_naming_a_tissue(tmp_path, capsys):
    net = tmp_path / "tissue.toml"
    net.write_text('model = "network"\n[network]\nkind = "square"\nnx = 32\nny = 2\n'
                   'spacing = 0.5\n[parameters]\n'
                   'E = {type = "step", axis = 0, at = 8.0, left = 1.0, right = 0.7}\n'
                   'k = 1.0\npsi_star = 0.1\neps_star = 0.1\nkappa = 2.0\n')
    scene = tmp_path / "c.toml"
    scene.write_text('model = "comparison"\n[comparison]\nstudy = "tissue"\n'
                     'tissue = "tissue.toml"\n')
    assert main(["run", str(scene), "-o", str(tmp_path / "c.h5"), "--no-plot"]) == EXIT_OK
    text = capsys.readouterr().out
    assert "validity study 'tissue'" in text and "% of the pressure drop" in text
