"""Tissue of cells against the 2D continuum with the homogenised K (soft-patch scene)."""
import numpy as np
import pytest

from homogenisation import field_validity as FV


def test_rectangle_tissue_is_the_rectangular_lattice():
    """The bounded patch of a x b cells has the walls of the periodic lattice (whose K is
    kappa diag(a, b)): same areas and distances per direction, outer area the perimeter."""
    net = FV.rectangle_tissue(4, 3, 2.0, 0.5)
    assert net.volume.sum() == pytest.approx(8.0 * 1.5)
    assert net.outer_area.sum() == pytest.approx(2 * (8.0 + 1.5))
    K, _ = FV.tissue_permeability("rectangle", aspect=4.0)
    assert np.allclose(K, np.diag([2.0, 0.5]), atol=1e-12)


def test_elongated_cells_need_the_anisotropic_K():
    """With the cell problem's K the tissue error shrinks with l/L_h; with K = kappa l I it
    stays put (cells 4:1, anisotropy 4), several times larger already at l/L_h = 1/4."""
    rows, s = FV.field_validity_study("rectangle", ratios=(1 / 2, 1 / 4), n=24)
    iso_rows, iso = FV.field_validity_study("rectangle", ratios=(1 / 2, 1 / 4), n=24,
                                            isotropic=True)
    e = [r["err_p_rms"] for r in rows]
    e_iso = [r["err_p_rms"] for r in iso_rows]
    assert e[1] < 0.6 * e[0]
    assert e_iso[1] > 0.9 * e_iso[0]  # no convergence to the wrong continuum
    assert e_iso[1] > 5 * e[1]
    assert s["anisotropy"] == pytest.approx(4.0)
    assert all(abs(r["water_balance_error"]) < 1e-10 for r in rows)
    assert all(r["continuum_err_p"] < 0.5 * r["err_p"] for r in rows)  # reference finer


@pytest.mark.slow
def test_rectangle_lattice_second_order():
    rows, s = FV.field_validity_study("rectangle", ratios=(1 / 2, 1 / 4, 1 / 8, 1 / 16), n=64)
    assert s["order_err_p_rms"] > 1.8
    assert s["order_err_g"] > 1.7


@pytest.mark.slow
def test_hex_tissue_on_its_own_outline_converges():
    rows, s = FV.field_validity_study("hex", ratios=(1 / 2, 1 / 4, 1 / 8), n=32)
    e = [r["err_p_rms"] for r in rows]
    assert e[2] < e[1] < e[0]


def test_unknown_kind_and_scene_keys_are_refused():
    with pytest.raises(ValueError, match="kind"):
        FV.field_validity_study("triangle")
    with pytest.raises(ValueError, match="scene: unknown"):
        FV.field_validity_study("rectangle", scene=dict(colour=1))
