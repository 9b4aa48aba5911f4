"""Tests of the hydromechanical length and the paper's Sec. 3 estimate."""
import numpy as np
import pytest

import cellnet
from homogenisation import (cells_per_hydromechanical_length, effective_permeability,
                            hydromechanical_length)
from homogenisation.lengths import chain_permeability, paper_parameter_estimate


def test_hydromechanical_length():
    assert hydromechanical_length(2.0, 3.0, 6.0) == pytest.approx(6.0, rel=1e-15)
    out = hydromechanical_length(np.array([1.0, 4.0]), 1.0, np.array([[1.0], [9.0]]))
    np.testing.assert_allclose(out, [[1.0, 2.0], [3.0, 6.0]])


def test_chain_consistency():
    # chain_permeability agrees with the cell problem on a periodic chain
    kappa, l = 0.3, 2.0
    K = effective_permeability(cellnet.chain(4, l, periodic=True), kappa)[0, 0]
    assert chain_permeability(kappa, l) == pytest.approx(K, rel=1e-12)
    r = cells_per_hydromechanical_length(kappa, l, 5.0, 7.0)
    assert r == pytest.approx(np.sqrt(kappa * 5.0 * 7.0 / l), rel=1e-14)


def test_paper_estimate():
    est = paper_parameter_estimate()
    assert est["E"] == pytest.approx(20.0)
    # actual computed range: sqrt(0.2) .. sqrt(200), i.e. 0.45 .. 14.1 cells; the paper says
    # "1 to 10 cells", which holds only as an order of magnitude
    assert est["cells_min"] == pytest.approx(np.sqrt(0.2), rel=1e-12)
    assert est["cells_max"] == pytest.approx(np.sqrt(200.0), rel=1e-12)
    assert 0.1 < est["cells_min"] < 1.0 < 10.0 < est["cells_max"] < 100.0
    assert est["L_h"][0] == pytest.approx(np.sqrt(0.2) * 1e-5, rel=1e-12)
    assert est["L_h"][1] == pytest.approx(np.sqrt(200.0) * 1e-5, rel=1e-12)


@pytest.mark.parametrize("args, name", [((-1.0, 1.0, 1.0), "K"), ((1.0, 0.0, 1.0), "E"),
                                        ((1.0, 1.0, np.nan), "tau"),
                                        ((1.0, np.inf, 1.0), "E")])
def test_length_errors(args, name):
    with pytest.raises(ValueError, match=f"^{name}"):
        hydromechanical_length(*args)


def test_cells_errors():
    with pytest.raises(ValueError, match="^kappa"):
        cells_per_hydromechanical_length(-1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="^cell_length"):
        cells_per_hydromechanical_length(1.0, 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="^tau"):
        cells_per_hydromechanical_length(1.0, 1.0, 1.0, -2.0)
    with pytest.raises(TypeError, match="^K"):
        hydromechanical_length("x", 1.0, 1.0)
