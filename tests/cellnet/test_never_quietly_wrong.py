"""Overflow fails loudly, the water balance is judged by the water that moved, and the grown
volume never decreases in the output (issue 12, items 1, 2 and the growth remark of 10)."""
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import cellnet
from cellnet.numerics import integrate


def growing_chain():
    return cellnet.Tissue(cellnet.chain(50), kappa=100.0, k=1.0, psi_star=0.05)


def test_a_run_whose_state_overflows_fails_with_the_reason_and_the_time():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning either
        with pytest.raises(cellnet.IntegrationError, match="finite floats") as info:
            growing_chain().simulate((0.0, 1e5), strain0=0.02)
    partial = info.value.partial
    assert not partial.success
    assert "stopped at t=" in str(info.value)
    # the last good state is kept: every stored row finite, the run stopped before 1e5
    assert partial.t.size >= 2 and partial.t[-1] < 1e5
    assert np.all(np.isfinite(partial.volume)) and np.all(np.isfinite(partial.grown_volume))
    assert np.isfinite(partial.volume.sum(axis=1)).all()


def test_the_network_path_fails_the_same_way():
    net = cellnet.square_lattice(4, 4)
    tissue = cellnet.Tissue(net, kappa=100.0, k=1.0, psi_star=0.05)
    with pytest.raises(cellnet.IntegrationError, match="finite floats"):
        tissue.simulate((0.0, 1e5), strain0=0.02)


def test_the_command_exits_3_on_overflow(tmp_path):
    scene = tmp_path / "te.toml"
    scene.write_text("[chain]\nn = 50\n[run]\nt_end = 100000.0\n")
    out = subprocess.run([sys.executable, "-m", "cellnet.app.cli", "run", str(scene), "-o",
                          str(tmp_path / "te.h5")], capture_output=True, text=True,
                         cwd=tmp_path, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert out.returncode == 3, out.stderr
    assert "finite" in out.stderr + out.stdout


def test_long_growth_balance_is_relative_to_the_water_that_moved():
    """Volume x 7e10 over 1e3 tau: the ledger closes to round-off of what passed through."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", cellnet.ConservationWarning)
        res = growing_chain().simulate((0.0, 1e3), strain0=0.02)
    st = res.stats
    assert res.volume[-1].sum() / res.volume[0].sum() > 1e10
    total0 = res.volume[0].sum()
    assert st["water_balance_scale"] == pytest.approx(total0 + abs(st["exchanged_volume"]))
    assert abs(st["water_balance_error"]) < 1e-12
    assert "initial total volume + |exchanged volume|" in st["water_balance_definition"]


def test_water_balance_definition():
    assert integrate.water_balance(2.0, 5.0, 3.0) == (0.0, 5.0)
    err, scale = integrate.water_balance(2.0, 4.0, -1.0)
    assert scale == 3.0 and err == pytest.approx(3.0 / 3.0)
    assert np.isnan(integrate.water_balance(1.0, np.inf, 1.0)[0])


@pytest.mark.parametrize("make", [lambda: cellnet.chain(60),
                                  lambda: cellnet.square_lattice(8, 6)],
                         ids=["chain", "lattice"])
def test_grown_volume_never_decreases_across_the_threshold(make):
    """Cells pulled below and pushed above the growth threshold: G(t) is non-decreasing."""
    net = make()
    x = net.position[:, 0]
    tissue = cellnet.Tissue(net, E=1.0 + 0.5 * np.sin(x), kappa=2.0, eps_star=0.04,
                            k=0.5, psi_star=0.045 + 0.02 * np.cos(0.7 * x), tau=0.5)
    res = tissue.simulate((0.0, 4.0), strain0=0.04 + 0.01 * np.sin(1.3 * x), rtol=1e-6,
                          t_eval=np.linspace(0.0, 4.0, 401))
    G = res.grown_volume
    assert np.all(np.diff(G, axis=0) >= 0.0)
    # some cells sit below the threshold for part of the run, some grow
    strain = res.volume / G - 1.0
    assert (strain < 0.04).any() and (G[-1] > G[0] * (1 + 1e-3)).any()


# --- issue 23 S5: outputs never leave the physics ----------------------------------------

def _shrinking(kind):
    """Runs whose fixed step of 1.0 is far longer than the relaxation (the cubic between the
    step ends once overshot to volumes of -0.12 in the chain and -0.0065 in the field)."""
    if kind == "field":
        from continuum.field import HydraulicField
        from continuum.meshes import rectangle

        return HydraulicField(rectangle(np.linspace(0, 1, 6), np.linspace(0, 1, 6)),
                              k=10.0, psi_star=-0.5)
    net = cellnet.chain(10) if kind == "chain" else cellnet.square_lattice(4, 4)
    return cellnet.Tissue(net, k=10.0, psi_star=-0.5)


@pytest.mark.parametrize("kind", ["chain", "network", "field"])
def test_fixed_step_outputs_stay_between_the_step_ends(kind):
    model = _shrinking(kind)
    ends = model.simulate((0.0, 10.0), fixed_step=1.0, t_eval=np.arange(11.0))
    fine = model.simulate((0.0, 10.0), fixed_step=1.0, t_eval=np.linspace(0.0, 10.0, 101))
    assert ends.success and fine.success
    V_end, V = np.asarray(ends.volume), np.asarray(fine.volume)
    assert np.all(V > 0) and np.all(np.isfinite(V))
    # the outputs do not change the steps: the outputs at shared times agree to round-off
    np.testing.assert_allclose(V[::10], V_end, rtol=1e-12)
    # a step of 1.0 undershoots (the true volumes fall monotonically from 1 to 0.5); the
    # outputs inside the steps stay within their ends' range: none below the end of the
    # first step (t = 1), where the cubic once went below zero
    assert V.min() >= V_end[1].min() - 1e-15


def test_an_unphysical_output_is_named_by_quantity_cell_and_time():
    V = np.ones((3, 4))
    assert integrate.unphysical_output([0.0, 1.0, 2.0], volume=V) is None
    V[2, 3] = -0.2
    G = [np.ones(4), np.array([1.0, np.nan, 1.0, 1.0]), np.ones(5)]  # ragged rows too
    msg = integrate.unphysical_output([0.0, 1.0, 2.0], volume=V, grown_volume=G)
    assert msg == "grown_volume = nan in cell 1 at t = 1"
    msg = integrate.unphysical_output([0.0, 1.0, 2.0], where="node", volume=V)
    assert msg == "volume = -0.2 in node 3 at t = 2"


def test_a_vertex_output_that_leaves_the_physics_fails_the_run(monkeypatch):
    from cellnet.vertex import VertexTissue

    vt = VertexTissue(cellnet.hex_lattice(2, 2), k=1.0, psi_star=0.05)
    ok = vt.simulate((0.0, 0.5), fixed_step=0.1)
    assert ok.success and np.all(np.asarray(ok.volume) > 0)

    from cellnet.vertex import recorder

    original = recorder._Recorder.result

    def broken(self, *args, **kwargs):  # an output as the unguarded cubic once gave
        res = original(self, *args, **kwargs)
        res.volume[1][0] = -1.0
        return res

    monkeypatch.setattr(recorder._Recorder, "result", broken)
    with pytest.raises(cellnet.IntegrationError, match=r"volume = -1 in cell 0 at t = 0.25"):
        vt.simulate((0.0, 0.5), fixed_step=0.1, t_eval=[0.0, 0.25, 0.5])
