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


def test_cuboid_tissue_and_its_cell_problem():
    """Bricks a x b x c: the bounded box has the perimeter as outer area and the cell volume
    per cell; the periodic cell problem gives kappa diag(a, b, c) (flux A/d per wall)."""
    sides = FV.brick_sides(1.0, 4.0)
    assert np.prod(sides) == pytest.approx(1.0) and sides[0] == pytest.approx(4 * sides[1])
    net = FV.cuboid_tissue((2, 3, 4), (1.0, 2.0, 0.5))
    assert net.volume.sum() == pytest.approx(2 * 6 * 2)
    assert net.outer_area.sum() == pytest.approx(2 * (2 * 6 + 6 * 2 + 2 * 2))
    K, _ = FV.tissue_permeability("brick", aspect=4.0)
    assert np.allclose(K, np.diag(sides), atol=1e-12)
    assert FV.tissue_network("brick", FV.brick_ratios((2,))[0]).n_cells == 2 * 8 * 8


def test_3d_bricks_need_the_anisotropic_K():
    """3D, bricks 4:1 (K anisotropy 4): with the cell problem's K the error shrinks from
    l/L_h = 0.79 to 0.40, and at 0.40 it is about half the error with K = kappa l I."""
    ratios = FV.brick_ratios((1, 2))
    rows, s = FV.field_validity_study("brick", ratios, n=6, rtol=1e-6)
    iso_rows, _ = FV.field_validity_study("brick", ratios, n=6, rtol=1e-6, isotropic=True)
    e = [r["err_p_rms"] for r in rows]
    assert s["dim"] == 3 and s["anisotropy"] == pytest.approx(4.0)
    assert e[1] < 0.2 * e[0]
    assert iso_rows[1]["err_p_rms"] > 1.5 * e[1]
    assert all(abs(r["water_balance_error"]) < 1e-10 for r in rows)


def test_seed_statistics_and_floor():
    """Student-t half-width and the floor rule on made-up rows (independent of the study)."""
    rows = [dict(l_over_Lh=r, n_cells=10, err_p_rms=v, err_p=v, err_g_rms=v, err_g=v)
            for r, vals in ((0.5, (4.0, 6.0)), (0.25, (1.9, 2.1)), (0.125, (1.8, 2.2)))
            for v in vals]
    table = FV.seed_statistics(rows)
    assert [t["l_over_Lh"] for t in table] == [0.5, 0.25, 0.125]
    # n = 2: t_{0.975, 1} = 12.706, sd = sqrt(2), half-width 12.706 sqrt(2)/sqrt(2)
    assert table[0]["mean_err_p"] == pytest.approx(5.0)
    assert table[0]["ci_err_p"] == pytest.approx(12.7062, rel=1e-4)
    assert FV.randomness_floor(table) == 0.5  # 5 -> 2 is within the wide n = 2 intervals
    tight = [dict(t, ci_err_p_rms=0.01) for t in table]
    assert FV.randomness_floor(tight) == 0.25  # 5 -> 2 shrinks, 2 -> 2 does not


def test_label_image_tissue_is_the_rasterised_voronoi_tissue():
    """The "label_image" tissue is read from an image of the Voronoi kind's cells: one cell
    per generator, the image covering the domain [0, 4]^2 exactly (volumes sum to 16, outer
    walls to the perimeter 16), each cell's area and centroid close to its polygon's."""
    labels, h = FV.stretched_voronoi_label_image(0.5, pixels_per_cell=24)
    assert labels.shape == (192, 192) and h == pytest.approx(4.0 / 192)
    net = FV.tissue_network("label_image", 0.5)
    assert net.n_cells == 64
    assert net.volume.sum() == pytest.approx(16.0, rel=1e-12)
    assert net.outer_area.sum() == pytest.approx(16.0, rel=1e-12)
    assert np.all((net.position > 0) & (net.position < 4.0))
    poly = FV.tissue_network("voronoi", 0.5)  # the same generators (seed 0), labels 1..64
    # measured 2.2 % and 0.011 l (a quarter pixel); unstretched cells would be 110 % off
    assert np.max(np.abs(net.volume / poly.volume - 1.0)) < 0.04
    centroid = poly.geometry.cell_centroids()
    assert np.max(np.linalg.norm(net.position - centroid, axis=1)) < 0.02 * 0.5
    with pytest.raises(ValueError, match="pixels_per_cell"):
        FV.stretched_voronoi_label_image(0.5, pixels_per_cell=0)
    with pytest.raises(ValueError, match="periodic"):
        FV.field_validity_study("label_image", periodic=True)


def test_label_image_study_converges():
    """A segmented image of stretched cells (24 pixels per l, K from periodic images): the
    RMS pressure error shrinks from l/L_h = 1/2 to 1/4 (measured 3.0e-2, 1.37e-2 at n = 16)
    and stays below 2e-2; K as anisotropic as the polygons' (about 9)."""
    rows, s = FV.field_validity_study("label_image", ratios=(1 / 2, 1 / 4), n=16)
    e = [r["err_p_rms"] for r in rows]
    assert [r["n_cells"] for r in rows] == [64, 256]
    assert e[1] < 0.6 * e[0]
    assert e[1] < 2e-2
    assert rows[1]["err_g_rms"] < 7e-3  # measured 4.7e-3
    assert 7.0 < s["anisotropy"] < 12.0
    assert all(abs(r["water_balance_error"]) < 1e-10 for r in rows)
    assert all(r["continuum_err_p"] < 0.5 * r["err_p"] for r in rows)


def test_the_study_on_a_given_tissue_is_the_rectangle_study_on_a_square_lattice():
    """tissue_field_study on an 8 x 8 square lattice of spacing 1/2 (side 4, the scene's) is
    the rectangle study with aspect 1 at l/L_h = 1/2: the same cells, the same scene; only
    the continuum's meshes differ (the tissue's outline refined against the box grid), so the
    errors agree to the references' own error."""
    from cellnet.tissues.sources import build_tissue
    from homogenisation.field_validity import field_validity_study, tissue_field_study

    net = build_tissue({"kind": "square", "nx": 8, "ny": 8, "spacing": 0.5})
    rows, summary = tissue_field_study(net, (1 / 2,), refinements=2)
    ref_rows, _ = field_validity_study("rectangle", (1 / 2,), aspect=1.0, n=32)
    row, ref = rows[0], ref_rows[0]
    assert row["side_over_Lh"] == pytest.approx(4.0) and row["n_cells"] == 64
    # measured 8.91e-3 against 8.66e-3 (RMS), 4.34e-3 against 4.20e-3 (growth); the
    # references' own estimated errors (max norm) are 1.2e-3 and 1.0e-3
    for key in ("err_p_rms", "err_g_rms"):
        assert abs(row[key] - ref[key]) < 0.05 * ref[key]
    assert summary["mean_err_p_rms"] == [row["err_p_rms"]]
    # in the study's units: scaled about the origin, the outline's box centred in [0, X]^2
    from continuum import meshes

    mesh, _ = meshes.from_cell_complex(net)
    moved_net, moved, side = FV._in_study_units(net, mesh, 2.0)
    assert side == pytest.approx(8.0)
    assert np.allclose(moved.p.min(axis=1), 0.0) and np.allclose(moved.p.max(axis=1), 8.0)
    assert np.allclose(moved_net.position, 2.0 * net.position)
    assert np.allclose(moved_net.volume, 4.0 * net.volume)
    assert np.allclose(moved_net.wall_area, 2.0 * net.wall_area)
    with pytest.raises(ValueError, match="no cell complex"):
        tissue_field_study(build_tissue({"kind": "label_image", "path": "builtin:meristem"}))
    with pytest.raises(ValueError, match="bounded 2D or 3D"):
        tissue_field_study(build_tissue({"kind": "hex", "periodic": True}))
