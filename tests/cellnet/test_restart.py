"""Checkpoints: a run killed mid-way and restarted equals the uninterrupted run bit for bit."""
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import cellnet

SETUP = textwrap.dedent("""
    import numpy as np, cellnet
    def make(division):
        n = 30
        E = np.where(np.arange(n) < 15, 1.0, 0.6)
        return cellnet.Tissue(cellnet.chain(n), E=E, kappa=400.0, k=1.0, psi_star=0.3,
                              division=division)
    ARGS = dict(strain0=0.05, t_eval=np.linspace(0.0, 6.0, 31), rtol=1e-7)
""")


@pytest.mark.parametrize("division", [False, True])
def test_kill_then_restart_reproduces_uninterrupted_run(tmp_path, division):
    ckpt = tmp_path / "run.ckpt.h5"
    script = SETUP + textwrap.dedent(f"""
        import os, signal
        seen = []
        def killer(path):
            seen.append(path)
            if len(seen) == 2:  # die hard, right in the middle of the run
                os.kill(os.getpid(), signal.SIGKILL)
        make({division}).simulate((0.0, 6.0), checkpoint={str(ckpt)!r}, checkpoint_steps=7,
                                  on_checkpoint=killer, **ARGS)
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert proc.returncode == -9, proc.stderr.decode()
    assert ckpt.exists()
    assert [p.name for p in tmp_path.iterdir()] == [ckpt.name]  # no temporary left behind

    namespace = {}
    exec(SETUP, namespace)
    tissue = namespace["make"](division)
    restarted = tissue.simulate((0.0, 6.0), restart=ckpt, **namespace["ARGS"])
    straight = tissue.simulate((0.0, 6.0), **namespace["ARGS"])
    for name in ("volume", "grown_volume", "pressure"):
        a, b = getattr(restarted, name), getattr(straight, name)
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    for key in ("steps", "rejected_steps", "linear_solves", "divisions"):
        assert restarted.stats[key] == straight.stats[key]
    if division:
        assert straight.stats["divisions"] > 0


def test_restart_refuses_a_checkpoint_of_another_run(tmp_path):
    ckpt = tmp_path / "c.h5"
    tissue = cellnet.Tissue(cellnet.chain(10), kappa=10.0, k=1.0, psi_star=0.1)
    tissue.simulate((0.0, 1.0), checkpoint=ckpt, checkpoint_steps=2)
    other = cellnet.Tissue(cellnet.chain(10), kappa=20.0, k=1.0, psi_star=0.1)
    with pytest.raises(ValueError, match="^restart"):
        other.simulate((0.0, 1.0), restart=ckpt)
