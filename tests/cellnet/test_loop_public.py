"""The public faces of cellnet.numerics: the loop's parameter rows by name
(cellnet.numerics.loop) and the one atomic write (cellnet.numerics.files)."""
import json
import os

import numpy as np
import pytest

from cellnet.numerics import _kernels, files, loop


def test_cell_parameters_fill_the_loops_rows_by_name():
    E, k = np.array([1.0, 2.0, 3.0]), 0.5
    P = loop.cell_parameters(3, E=E, inv_tau=2.0, k=k, osmotic=[0.1, 0.2, 0.3], extra_rows=1)
    assert P.shape == (_kernels.N_PARAMS + 1, 3)
    assert np.array_equal(P[_kernels.P_E], E) and np.all(P[_kernels.P_INV_TAU] == 2.0)
    assert np.all(P[_kernels.P_K] == k) and np.array_equal(P[_kernels.P_OSM], [0.1, 0.2, 0.3])
    untouched = [_kernels.P_EPS_STAR, _kernels.P_PSI_STAR, _kernels.P_CE, _kernels.P_PSI_E,
                 _kernels.N_PARAMS]
    assert np.all(P[untouched] == 0.0)
    assert sorted(loop.PARAMETER_ROWS.values()) == list(range(_kernels.N_PARAMS))
    with pytest.raises(ValueError, match="unknown \\['tau'\\]"):
        loop.cell_parameters(3, tau=1.0)


def test_the_loop_is_the_private_one_under_public_names():
    for name in loop.__all__:
        if hasattr(_kernels, name):
            assert getattr(loop, name) is getattr(_kernels, name), name


def test_warm_up_runs_once_per_name():
    calls = []
    assert loop.warm_up("test-once", lambda: calls.append(1)) >= 0.0
    assert loop.warm_up("test-once", lambda: calls.append(1)) == 0.0
    assert calls == [1]


def test_write_json_is_atomic(tmp_path):
    path = tmp_path / "a.json"
    files.write_json(path, {"x": np.float64(1.5), "v": np.arange(3)})
    assert json.loads(path.read_text()) == {"x": 1.5, "v": [0, 1, 2]}

    class Boom:
        def __repr__(self):
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        files.write_json(path, {"x": Boom()})
    assert json.loads(path.read_text())["x"] == 1.5  # the old file stays whole
    assert sorted(os.listdir(tmp_path)) == ["a.json"]  # no temporary left
