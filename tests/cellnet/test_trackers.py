"""Trackers (cellnet.numerics.trackers): callbacks at output times and pauses change no result bit,
a callback that raises stops the run with the partial result, checkpoints are a tracker,
and one progress line serves every model (chains and networks included)."""
import io

import numpy as np
import pytest

import cellnet
from cellnet.numerics import trackers
from cellnet.app.cli import EXIT_OK, main

T_EVAL = np.linspace(0.0, 3.0, 7)


class Recorder:
    """A tracker that asks for a pause every ``steps`` accepted steps and keeps every call."""

    def __init__(self, steps=3, fail_at=None, kind="output"):
        self.steps, self.fail_at, self.kind, self.calls = steps, fail_at, kind, []

    def __call__(self, t, state):
        self.calls.append((state["kind"], t, {k: np.copy(v) for k, v in state.items()
                                              if isinstance(v, np.ndarray)}))
        if self.fail_at is not None and state["kind"] == self.kind and t >= self.fail_at:
            raise KeyError("enough")


def _chain(division=False):
    n = 30
    E = np.where(np.arange(n) < 15, 1.0, 0.6)
    return cellnet.Tissue(cellnet.chain(n), E=E, kappa=100.0, k=1.0, psi_star=0.3,
                          division=division)


def _network():
    return cellnet.Tissue(cellnet.square_lattice(6, 5), kappa=5.0, k=1.0, psi_star=0.1)


RUNS = {"chain": lambda: (_chain(), dict(strain0=0.05, t_eval=T_EVAL, rtol=1e-8)),
        "dividing chain": lambda: (_chain(True), dict(strain0=0.05, t_eval=T_EVAL,
                                                       rtol=1e-7)),
        "network": lambda: (_network(), dict(strain0=0.03, t_eval=T_EVAL, rtol=1e-7))}


@pytest.mark.parametrize("name", sorted(RUNS))
def test_callbacks_at_every_output_and_pause_change_no_bit(name):
    tissue, args = RUNS[name]()
    plain = tissue.simulate((0.0, 3.0), **args)
    rec = Recorder(steps=3)
    tracked = tissue.simulate((0.0, 3.0), callbacks=[rec], **args)
    for field in ("volume", "grown_volume", "pressure"):
        for x, y in zip(getattr(plain, field), getattr(tracked, field)):
            np.testing.assert_array_equal(x, y)
    for key in ("steps", "rejected_steps", "linear_solves", "divisions"):
        assert plain.stats[key] == tracked.stats[key]
    outputs = [(t, s) for kind, t, s in rec.calls if kind == "output"]
    assert [t for t, _ in outputs] == list(T_EVAL)
    for (t, s), V in zip(outputs, plain.volume):
        np.testing.assert_array_equal(s["volume"], V)
    pauses = [c for c in rec.calls if c[0] == "pause"]
    assert len(pauses) >= plain.stats["steps"] // 3 - 1
    assert all(0 < t < 3.0 for _, t, _ in pauses)


@pytest.mark.parametrize("kind", ["output", "pause"])
@pytest.mark.parametrize("name", ["chain", "network"])
def test_a_callback_that_raises_stops_the_run_with_the_partial_result(name, kind):
    tissue, args = RUNS[name]()
    plain = tissue.simulate((0.0, 3.0), **args)
    rec = Recorder(steps=2, fail_at=1.2, kind=kind)
    with pytest.raises(cellnet.IntegrationError, match="callback raised KeyError") as info:
        tissue.simulate((0.0, 3.0), callbacks=[rec], **args)
    assert isinstance(info.value.__cause__, KeyError)
    partial = info.value.partial
    assert not partial.success and "KeyError" in partial.message
    n = len(partial.t)
    assert 0 < n < T_EVAL.size
    np.testing.assert_array_equal(partial.t, T_EVAL[:n])
    np.testing.assert_array_equal(partial.volume, plain.volume[:n])
    last_call = rec.calls[-1][1]
    if kind == "output":
        assert partial.t[-1] == last_call  # up to the output it failed at
    else:
        assert partial.t[-1] <= last_call < T_EVAL[n]  # outputs before the pause


def test_checkpoint_tracker_restarts_bit_for_bit(tmp_path):
    tissue, args = RUNS["chain"]()
    path = tmp_path / "run.ckpt.h5"
    writes = []
    saver = trackers.CheckpointTracker(path, steps=10, on_write=writes.append)

    class StopAfterTwoCheckpoints:
        def __call__(self, t, state):
            if len(writes) == 2:
                raise RuntimeError("killed")

    with pytest.raises(cellnet.IntegrationError):
        tissue.simulate((0.0, 3.0), callbacks=[saver, StopAfterTwoCheckpoints()], **args)
    assert saver.writes == 2 and writes == [path, path]
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary left
    restarted = tissue.simulate((0.0, 3.0), restart=path, **args)
    straight = tissue.simulate((0.0, 3.0), **args)
    np.testing.assert_array_equal(restarted.volume, straight.volume)
    assert restarted.stats["steps"] == straight.stats["steps"]


def test_callbacks_are_checked_before_any_work():
    tissue, args = RUNS["chain"]()
    with pytest.raises(ValueError, match=r"^callbacks\[1\]"):
        tissue.simulate((0.0, 3.0), callbacks=[print, 3], **args)
    with pytest.raises(ValueError, match="^callbacks"):
        tissue.simulate((0.0, 3.0), callbacks=3, **args)
    with pytest.raises(ValueError, match="^steps"):
        trackers.CheckpointTracker("x.h5", steps=0)


def test_progress_tracker_draws_once_per_percent_and_adapts_its_pauses():
    out = io.StringIO()
    bar = trackers.ProgressTracker(2.0, stream=out, interval=1e-6)
    for t in np.linspace(0.0, 2.0, 1001):
        bar(t)
    bar.close()
    text = out.getvalue()
    assert text.count("\r[") == 101 and text.endswith("(100%)\n")
    bar({"t": 0}.get("t"), {"steps": 0})
    bar(0.0, {"steps": 1000})
    assert bar.steps >= 1
    quiet = trackers.ProgressTracker(2.0, stream=io.StringIO(), delay=60.0)
    quiet(1.0)
    quiet(2.0)
    assert not quiet.shown  # within its delay nothing is drawn, not even the end


def test_progress_tracker_shows_network_and_long_chain_runs(tmp_path, capsys):
    """Issue 17.3: the progress line was silent for networks and stopped at 1 % on a chain
    run of a few hundred steps."""
    net = tmp_path / "net.toml"
    net.write_text('model = "network"\n[network]\nkind = "square"\nnx = 12\nny = 12\n'
                   '[parameters]\nkappa = 5.0\nk = 1.0\npsi_star = 0.1\n[run]\nt_end = 2.0\n')
    chain = tmp_path / "chain.toml"
    chain.write_text("[chain]\nn = 200\n[run]\nt_end = 3.0\nrtol = 1e-10\n")
    for scene in (net, chain):
        out = tmp_path / (scene.stem + ".h5")
        assert main(["run", str(scene), "-o", str(out), "--no-plot", "--progress",
                     "-q"]) == EXIT_OK  # -q silences it
        assert capsys.readouterr().err == ""
        assert main(["run", str(scene), "-o", str(out), "--no-plot", "--progress"]) == EXIT_OK
        err = capsys.readouterr().err
        percents = [int(p.split("(")[-1].rstrip("%)\n ")) for p in err.split("\r[")[1:]]
        assert len(percents) >= 5 and percents == sorted(percents), err
        assert err.endswith("(100%)\n"), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chain.h5", "chain.toml",
                                                          "net.h5", "net.toml"]


def test_cylinder_and_sphere_take_callbacks_and_stop_with_the_partial_result():
    import continuum

    cyl = continuum.Cylinder(1.0, 1.0, tau_r=10.0, tau_theta=10.0)
    t_eval = np.linspace(0.0, 0.5, 6)
    plain = cyl.simulate((0.0, 0.5), N=4, t_eval=t_eval)
    rec = Recorder(fail_at=0.25)
    with pytest.raises(cellnet.IntegrationError) as info:
        cyl.simulate((0.0, 0.5), N=4, t_eval=t_eval, callbacks=[rec])
    part = info.value.partial
    assert part.t.size == 4 and np.array_equal(part.p, plain.p[:4])  # up to t = 0.3
    assert [c[1] for c in rec.calls] == list(t_eval[:4])

    sph = continuum.Sphere(0.03, 0.1, pi_a=0.2, k_b=0.5)
    t_eval = np.linspace(0.0, 2.0, 5)
    plain = sph.simulate((0.0, 2.0), N=4, t_eval=t_eval)
    rec = Recorder(fail_at=None)
    tracked = sph.simulate((0.0, 2.0), N=4, t_eval=t_eval, callbacks=[rec])
    np.testing.assert_array_equal(plain.p, tracked.p)
    assert [c[1] for c in rec.calls if c[0] == "output"] == list(t_eval)
    assert sum(c[0] == "pause" for c in rec.calls) >= 3
    stop = Recorder(fail_at=0.7, kind="pause")
    with pytest.raises(cellnet.IntegrationError) as info:
        sph.simulate((0.0, 2.0), N=4, t_eval=t_eval, callbacks=[stop])
    part = info.value.partial
    assert 1 <= part.t.size < t_eval.size
    np.testing.assert_array_equal(part.p, plain.p[:part.t.size])
