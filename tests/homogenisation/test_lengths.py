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


# -- tensors, one anisotropy, one cell size (issue 17.5) ----------------------------------------

def test_tensor_principal_lengths_and_directions():
    from homogenisation import PrincipalLengths

    theta = 0.3
    rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    K = rot @ np.diag([4.0, 1.0]) @ rot.T
    res = hydromechanical_length(K, 20.0, 100.0)
    assert isinstance(res, PrincipalLengths)
    np.testing.assert_allclose(res.lengths, np.sqrt([4.0 * 2000.0, 2000.0]), rtol=1e-13)
    np.testing.assert_allclose(res.permeabilities, [4.0, 1.0], rtol=1e-13)
    # each direction is an eigenvector: K d = K_k d
    for k in range(2):
        d = res.directions[:, k]
        np.testing.assert_allclose(K @ d, res.permeabilities[k] * d, atol=1e-13)
    np.testing.assert_allclose(res.directions[:, 0], rot[:, 0], atol=1e-13)
    assert res.anisotropy == pytest.approx(4.0, rel=1e-13)
    assert "K_max / K_min" in res.definition


def test_diagonal_tensor_from_the_issue():
    # a 2x2 diagonal K: principal lengths sqrt(K_i E tau) along the coordinate axes
    res = hydromechanical_length(np.diag([2.0, 0.5]), 20, 100)
    np.testing.assert_allclose(res.lengths, [np.sqrt(4000.0), np.sqrt(1000.0)], rtol=1e-14)
    np.testing.assert_allclose(np.abs(res.directions), np.eye(2), atol=0)


def test_tensor_of_a_brick_lattice_and_3d():
    from homogenisation import bcc_lattice, brick_lattice

    K = effective_permeability(brick_lattice(2.0, 1.0))
    res = hydromechanical_length(K, 1.0, 1.0)
    assert res.anisotropy == pytest.approx(K[0, 0] / K[1, 1], rel=1e-12)
    assert res.lengths[0] / res.lengths[1] == pytest.approx(np.sqrt(res.anisotropy), rel=1e-13)
    K3 = effective_permeability(bcc_lattice(1.0))
    assert hydromechanical_length(K3, 2.0, 3.0).anisotropy == pytest.approx(1.0, abs=1e-12)


def test_tensor_errors_and_elementwise_override():
    with pytest.raises(ValueError, match="^K: .*symmetric"):
        hydromechanical_length([[1.0, 0.5], [0.0, 1.0]], 1.0, 1.0)
    with pytest.raises(ValueError, match="^K: .*positive definite"):
        hydromechanical_length([[1.0, 2.0], [2.0, 1.0]], 1.0, 1.0)
    with pytest.raises(ValueError, match="^K: tensor=True"):
        hydromechanical_length([1.0, 2.0], 1.0, 1.0, tensor=True)
    grid = np.array([[1.0, 4.0], [9.0, 16.0]])
    np.testing.assert_allclose(hydromechanical_length(grid, 1.0, 1.0, tensor=False),
                               np.sqrt(grid))


def test_one_anisotropy_definition():
    from homogenisation import anisotropy, rectangular_lattice

    for a, b in [(1.0, 2.0), (3.0, 0.5)]:
        K = effective_permeability(rectangular_lattice(a, b))
        assert anisotropy(K) == pytest.approx(max(a, b) / min(a, b), rel=1e-12)
    assert anisotropy(np.eye(3)) == 1.0


def test_voronoi_rows_use_the_same_definitions():
    from homogenisation import anisotropy, voronoi_finite_size

    row = voronoi_finite_size([16], 2, with_bounds=False)[0]
    nets = [cellnet.voronoi_tissue(16, box=(1.0, 1.0), seed=s, periodic=True) for s in (0, 1)]
    expected = np.mean([anisotropy(effective_permeability(n)) for n in nets])
    assert row["anisotropy"] == pytest.approx(expected, rel=1e-12)
    assert row["anisotropy"] >= 1.0
    assert "K_max / K_min" in row["definitions"]["anisotropy"]
    assert "mean cell" in row["definitions"]["l"]


@pytest.mark.parametrize("name, params, builder", [
    ("rectangular", dict(a=1.0, b=2.0), "rectangular_lattice"),
    ("triangular_cells", dict(side=1.3), "triangular_cell_lattice"),
    ("brick", dict(length=2.0, height=0.7), "brick_lattice"),
    ("bcc", dict(a=1.1), "bcc_lattice")])
def test_prefactor_per_cell_size_matches_the_cell_problem(name, params, builder):
    import homogenisation
    from homogenisation import cell_size, prefactor_per_cell_size

    net = getattr(homogenisation, builder)(*params.values())
    K = effective_permeability(net, 0.7)
    np.testing.assert_allclose(K / (0.7 * cell_size(net)),
                               prefactor_per_cell_size(name, **params), atol=1e-12)


def test_cell_size_of_a_chain_and_a_square_lattice():
    from homogenisation import cell_size

    assert cell_size(cellnet.chain(5, 2.5)) == pytest.approx(2.5, rel=1e-15)
    assert cell_size(cellnet.square_lattice(3, 4, spacing=0.5)) == pytest.approx(0.5, rel=1e-15)
