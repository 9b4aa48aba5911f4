"""No command destroys what it reads (issue 23 deliverable 1, S1-S3): an output that is one
of the command's inputs (scene, checkpoint, run file, image) or an existing file of another
kind is refused with exit 2 before any work, for run, sweep, plot and export; plot and
export check their output folders as run does."""
import os

import h5py
import numpy as np
import pytest

from cellnet.app.cli import EXIT_BAD_INPUT, EXIT_NUMERICAL, EXIT_OK, main

FAILING = ('model = "chain"\n[chain]\nn = 20\n[parameters]\npsi_star = -5.0\nk = 1.0\n'
           '[run]\nt_end = 3.0\nn_output = 7\n')  # stops numerically: checkpoints kept
NETWORK = ('model = "network"\n[network]\nkind = "square"\nnx = 3\nny = 3\n'
           '[parameters]\nk = 1.0\npsi_star = 0.05\n[run]\nt_end = 0.2\nn_output = 3\n')


def _refused(args, capsys, word, *untouched):
    before = [p.read_bytes() for p in untouched]
    assert main(args) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert word in err, err
    assert [p.read_bytes() for p in untouched] == before  # nothing written
    return err


@pytest.fixture
def network_run(tmp_path, capsys):
    scene = tmp_path / "net.toml"
    scene.write_text(NETWORK)
    run = tmp_path / "net.h5"
    assert main(["run", str(scene), "-o", str(run), "-q", "--no-plot"]) == EXIT_OK
    capsys.readouterr()
    return scene, run


def test_run_restart_onto_its_own_checkpoint_is_refused(tmp_path, capsys):  # S1
    scene = tmp_path / "c.toml"
    scene.write_text(FAILING)
    out = tmp_path / "c.h5"
    assert main(["run", str(scene), "-o", str(out), "--checkpoint-every", "2", "-q",
                 "--no-plot"]) == EXIT_NUMERICAL
    ckpt = tmp_path / "c.ckpt.h5"
    err = _refused(["run", "--restart", str(ckpt), "-o", str(ckpt), "-q"], capsys,
                   "is the checkpoint this command reads", ckpt)
    assert "nothing was written" in err
    # the checkpoint's own scene file cannot be an output either
    _refused(["run", "--restart", str(ckpt), "-o", str(tmp_path / "c.ckpt.json"), "-q"],
             capsys, "c.ckpt.json", tmp_path / "c.ckpt.json")
    assert ckpt.exists()


def test_run_onto_its_scene_or_a_file_of_another_kind_is_refused(tmp_path, capsys):  # S3
    scene = tmp_path / "s.toml"
    scene.write_text(NETWORK)
    _refused(["run", str(scene), "-o", str(scene)], capsys, "is the scene this command reads",
             scene)
    text = tmp_path / "notes.h5"
    text.write_text("my notes")
    _refused(["run", str(scene), "-o", str(text)], capsys, "exists and is a text", text)
    # the figure beside the output is an output too: an existing NumPy file there is kept
    image = tmp_path / "r.png"
    np.save(tmp_path / "tmp.npy", np.zeros(3))
    os.replace(tmp_path / "tmp.npy", image)
    _refused(["run", str(scene), "-o", str(tmp_path / "r.h5")], capsys, "NumPy array", image)
    assert main(["run", str(scene), "-o", str(tmp_path / "r.h5"), "--no-plot", "-q"]) == 0
    # a result may replace an earlier result, never a checkpoint
    assert main(["run", str(scene), "-o", str(tmp_path / "r.h5"), "--no-plot", "-q"]) == 0
    ckpt = tmp_path / "k.h5"
    with h5py.File(ckpt, "w") as f:
        f.attrs["checkpoint"] = 1
    _refused(["run", str(scene), "-o", str(ckpt), "--no-plot"], capsys,
             "is a cellnet checkpoint", ckpt)


def test_run_onto_the_label_image_it_reads_is_refused(tmp_path, capsys):
    lab = np.zeros((12, 8), dtype=np.int32)
    lab[:6] = 3
    lab[6:] = 5
    image = tmp_path / "cells.npy"
    np.save(image, lab)
    scene = tmp_path / "img.toml"
    scene.write_text(f'model = "network"\n[network]\nkind = "label_image"\npath = "{image}"\n'
                     '[parameters]\nk = 1.0\n[run]\nt_end = 0.1\nn_output = 2\n')
    _refused(["run", str(scene), "-o", str(image)], capsys, "file named in the scene", image)


def test_sweep_onto_its_scene_is_refused(tmp_path, capsys):
    scene = tmp_path / "sw.toml"
    scene.write_text('model = "chain"\n[chain]\nn = 4\n[sweep]\n"parameters.E" = [1.0, 2.0]\n')
    _refused(["sweep", str(scene), "-o", str(scene)], capsys, "is the scene", scene)


def test_plot_checks_its_output(network_run, tmp_path, capsys):
    scene, run = network_run
    _refused(["plot", str(run), "-o", str(run)], capsys, "a figure is written as", run)
    _refused(["plot", str(run), "-o", str(tmp_path / "x.h5")], capsys, "not '.h5'")
    _refused(["plot", str(run), "-o", str(tmp_path / "no" / "x.png")], capsys,
             "does not exist")
    png = tmp_path / "net.png"
    assert main(["plot", str(run), "-o", str(png), "-q"]) == EXIT_OK
    assert main(["plot", str(run), "-o", str(png), "-q"]) == EXIT_OK  # a figure replaced
    disguised = tmp_path / "data.png"
    disguised.write_bytes(run.read_bytes())
    _refused(["plot", str(run), "-o", str(disguised)], capsys, "cellnet result file",
             disguised)


def test_plot_into_an_unwritable_folder(network_run, tmp_path, capsys, monkeypatch):
    import tempfile

    scene, run = network_run

    def refuse(*args, **kwargs):  # a read-only folder, also for a root user
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    _refused(["plot", str(run), "-o", str(tmp_path / "x.png")], capsys,
             "cannot write in the output folder")
    _refused(["export", str(run), "--vtk", "-o", str(tmp_path / "x.pvd")], capsys,
             "cannot write in the output folder")
    assert not list(tmp_path.glob("x*"))


def test_export_checks_its_output(network_run, tmp_path, capsys):  # S2
    scene, run = network_run
    _refused(["export", str(run), "--vtk", "-o", str(run)], capsys, "expected a .pvd", run)
    _refused(["export", str(run), "--vtk", "-o", str(tmp_path / "no" / "n.pvd")], capsys,
             "does not exist")
    other = tmp_path / "other.pvd"
    other.write_text("[chain]\n")
    _refused(["export", str(run), "--vtk", "-o", str(other)], capsys, "exists and is a text",
             other)
    assert main(["export", str(run), "--vtk", "-q"]) == EXIT_OK
    assert main(["export", str(run), "--vtk", "-q"]) == EXIT_OK  # its own .pvd is replaced
    assert run.read_bytes()[:4] == b"\x89HDF"


def test_export_of_a_stored_scene_that_is_not_json(network_run, capsys):
    scene, run = network_run
    with h5py.File(run, "r+") as f:
        f.attrs["scene"] = "{not json"
    err = _refused(["export", str(run), "--vtk", "-q"], capsys, "attribute 'scene'")
    assert str(run) in err


def test_compare_into_an_existing_file_is_refused(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(NETWORK)
    _refused(["compare", "competition", "--quick", "-o", str(scene)], capsys,
             "exists and is not a folder", scene)
