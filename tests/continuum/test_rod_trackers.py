"""The rod's callbacks (cellnet.numerics.trackers interface): outputs, pauses, a raising tracker, no
files written, and the split modules keep every continuum.rod name."""
import os

import numpy as np
import pytest

import cellnet
from continuum import rod as R


def small_rod(hydraulics="eulerian"):
    return R.Rod(domain=(-3.0, 3.0), n_cells=30, stiffness=lambda S: 1 + 0.3 * np.sin(S),
                 hydraulics=hydraulics, left=("dirichlet", 0.1))


@pytest.mark.parametrize("hydraulics", ["eulerian", "cellular"])
def test_callbacks_see_every_output_and_pauses_change_nothing(hydraulics, tmp_path,
                                                              monkeypatch):
    monkeypatch.chdir(tmp_path)
    rod = small_rod(hydraulics)
    t_eval = np.linspace(0.0, 1.0, 11)
    plain = rod.simulate((0.0, 1.0), strain0=0.03, t_eval=t_eval)
    seen = []

    def tracker(t, state):
        seen.append((state["kind"], t, state["grown_volume"].copy()))

    tracker.steps = 3  # pause often
    tracked = rod.simulate((0.0, 1.0), strain0=0.03, t_eval=t_eval, callbacks=[tracker])
    outputs = [(t, g) for kind, t, g in seen if kind == "output"]
    assert [t for t, _ in outputs] == list(t_eval)
    for (t, g), row in zip(outputs, tracked.grown_length):
        np.testing.assert_array_equal(g, row)
    assert any(kind == "pause" for kind, _, _ in seen)
    np.testing.assert_array_equal(tracked.cell_length, plain.cell_length)
    assert os.listdir(tmp_path) == []  # no file written


def test_a_raising_callback_stops_the_run_with_the_partial_result():
    rod = small_rod()
    t_eval = np.linspace(0.0, 1.0, 11)

    def stop_late(t, state):
        if t > 0.45:
            raise RuntimeError("enough")

    with pytest.raises(cellnet.IntegrationError, match="callback raised RuntimeError") as info:
        rod.simulate((0.0, 1.0), strain0=0.03, t_eval=t_eval, callbacks=[stop_late])
    assert isinstance(info.value.__cause__, RuntimeError)
    partial = info.value.partial
    assert isinstance(partial, R.RodResult) and not partial.success
    kept = np.all(np.isfinite(partial.cell_length), axis=1)
    assert kept[:5].all() and not kept[5:].any()
    assert R.RodIntegrationError is cellnet.IntegrationError


def test_bad_callbacks_are_refused_by_name():
    with pytest.raises(ValueError, match="callbacks"):
        small_rod().simulate((0.0, 0.1), callbacks=[3])


def test_split_modules_keep_the_names_and_the_circle_is_gone():
    import ast
    import inspect

    from continuum import _btcs

    for name in ("rod_integrate", "rod_rhs", "rhs_numpy", "jacobian_numpy", "step_stiffness",
                 "robin", "uniform_faces", "Progress", "RodResult", "R_K", "N_JAC", "GR_G"):
        assert hasattr(R, name), name
    imported = {node.module for node in ast.walk(ast.parse(inspect.getsource(_btcs)))
                if isinstance(node, ast.ImportFrom)}
    imported |= {a.name for node in ast.walk(ast.parse(inspect.getsource(_btcs)))
                 if isinstance(node, ast.ImportFrom) for a in node.names}
    assert "rod" not in imported
    # one parameter-row layout: the rod's shared rows are cellnet's
    from cellnet.numerics import _kernels as K
    assert (R.R_E, R.R_INVTAU, R.R_EPSSTAR, R.R_KB, R.R_PSTAR) == (
        K.P_E, K.P_INV_TAU, K.P_EPS_STAR, K.P_K, K.P_PSI_STAR)
