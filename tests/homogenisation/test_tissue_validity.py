"""The continuum's validity on the user's own tissue (homogenisation.tissue_validity)."""
import numpy as np
import pytest

import cellnet
from homogenisation.compare import disc_network, disc_study
from homogenisation.field_validity import rectangle_tissue
from homogenisation.lattices import rectangular_lattice
from homogenisation.permeability import effective_permeability
from homogenisation.tissue_validity import (DEFAULT_TOLERANCE, bounded_permeability,
                                            run_tissue_validity, tissue_mesh,
                                            tissue_validity_study)

X = 4.0


def soft_patch(x):
    r2 = np.sum((np.asarray(x)[:, :2] - X / 2) ** 2, axis=1)
    return 1.0 - 0.3 * np.exp(-r2 / (2 * 0.6 ** 2))


def lattice_tissue(n):
    net = cellnet.square_lattice(n, n, spacing=X / n)
    return cellnet.Tissue(net, E=soft_patch, tau=1.0, eps_star=0.1, kappa=n / X, k=1.0,
                          psi_star=0.15)


@pytest.mark.parametrize("method", ["interior", "measured"])
def test_bounded_permeability_of_rectangles_is_the_cell_problem(method):
    # 3 x 1/3 cells elongated along x: the affine potential solves the lattice exactly
    a, b = 1.5, 0.5
    net = rectangle_tissue(8, 20, a, b)
    res = bounded_permeability(net, 2.0, method=method)
    K_periodic = effective_permeability(rectangular_lattice(a, b), kappa=2.0)
    assert np.allclose(res["K"], K_periodic, rtol=1e-10, atol=1e-12)
    assert res["asymmetry"] < 1e-10
    assert res["depth"] == 2 and res["n_core"] == (8 - 4) * (20 - 4)


def test_bounded_permeability_of_a_rotated_voronoi_tissue_is_a_full_tensor():
    # stretched along a diagonal: the tensor has off-diagonal terms, and the bounded
    # estimate is close to the periodic cell problem of the same statistics
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    R = np.array([[c, -s], [s, c]])
    A = R @ np.diag([1.6, 1 / 1.6]) @ R.T
    bounded = cellnet.voronoi_tissue(900, box=(30.0, 30.0), seed=3, lloyd_iterations=2,
                                     periodic=False, affine=A)
    # the periodic cell problem of cells stretched along x (a periodic map is diagonal),
    # turned by the same rotation: random generators have no preferred direction
    periodic = cellnet.voronoi_tissue(900, box=(30.0, 30.0), seed=4, lloyd_iterations=2,
                                      periodic=True, affine=np.diag([1.6, 1 / 1.6]))
    K = bounded_permeability(bounded, 1.0)["K"]
    K0 = R @ effective_permeability(periodic, 1.0) @ R.T
    assert K0[0, 1] > 0.2 * K0[0, 0]  # a genuinely full tensor
    # measured 0.2 % (the bath-to-bath estimate on this rhombus: 45 %, its baths are its
    # two corners)
    assert np.linalg.norm(K - K0) / np.linalg.norm(K0) < 0.01


def test_bad_input_is_named():
    t = lattice_tissue(6)
    with pytest.raises(ValueError, match="tissue: expected a cellnet.Tissue"):
        tissue_validity_study(t.network)
    with pytest.raises(ValueError, match="mode"):
        tissue_validity_study(t, mode="fast")
    with pytest.raises(ValueError, match="tolerance"):
        tissue_validity_study(t, tolerance=0)
    with pytest.raises(ValueError, match="fields: unknown 'kappa'"):
        tissue_validity_study(t, fields=dict(kappa=1.0))
    with pytest.raises(ValueError, match="boundary: 'dirichlet'"):
        tissue_validity_study(t, boundary="dirichlet")
    with pytest.raises(ValueError, match="no cell geometry"):
        tissue_validity_study(cellnet.Tissue(rectangle_tissue(6, 6, 1.0, 1.0)))
    with pytest.raises(ValueError, match="cells_per_Lh: expected numbers > 0"):
        tissue_validity_study(t, cells_per_Lh=[2.0, -1.0])
    with pytest.raises(ValueError, match="cells_per_Lh: expected numbers, 'own'"):
        tissue_validity_study(t, cells_per_Lh="all")
    with pytest.raises(ValueError, match="strain0"):
        tissue_validity_study(t, strain0=np.zeros(5))
    with pytest.raises(ValueError, match="method"):
        bounded_permeability(t.network, method="guess")
    periodic = cellnet.square_lattice(4, 4, periodic=True)
    with pytest.raises(ValueError, match="bounded"):
        bounded_permeability(periodic)


def test_label_image_mesh_is_the_image_in_either_axis_order():
    from cellnet.tissues.label_image import voronoi_label_image

    rng = np.random.default_rng(1)
    labels = voronoi_label_image(rng.uniform(0, 1, (12, 2)), np.ones(2), (40, 30),
                                 first_label=5)
    net = cellnet.from_label_image(labels, spacing=(0.025, 1 / 30), background=None)
    geo = tissue_mesh(net, labels=labels, spacing=(0.025, 1 / 30), background=None,
                      block=1)
    assert abs(geo["volume_mismatch"]) < 1e-12
    assert geo["mesh"].nvertices == 41 * 31
    # each cell's elements hold its pixels: the cell areas are the network's
    from continuum.meshes import element_volumes

    area = np.bincount(geo["element_cell"], weights=np.abs(element_volumes(geo["mesh"])))
    assert np.allclose(area, net.volume, rtol=1e-12)
    # an image stored (row, col) = (y, x) is read the other way round
    flipped = cellnet.CellNetwork(net.volume, net.position, net.edges, net.wall_area,
                                  net.distance, net.outer_area)
    geo_t = tissue_mesh(flipped, labels=labels.T, spacing=(1 / 30, 0.025), background=None,
                        block=1)
    assert np.allclose(np.bincount(geo_t["element_cell"], weights=np.abs(element_volumes(
        geo_t["mesh"]))), net.volume, rtol=1e-12)
    with pytest.raises(ValueError, match="labels: the image has"):
        tissue_mesh(net, labels=labels[:20], background=None)


def test_lattice_converges_at_order_two():
    # a fixed L_h = 1 in a 4 x 4 square, lattices of 8 and 16 cells per side: the model
    # error falls as (l/L_h)^2 (measured with 32 too: 1.6e-2, 4.2e-3, 1.1e-3, order 1.9)
    errs, errs_g = [], []
    for n in (8, 16):
        res = tissue_validity_study(lattice_tissue(n), cells_per_Lh="own", strain0=0.15,
                              nodes=1500, rtol=1e-7)
        r = res.rows[0]
        assert r["own"] and r["mesh_p"] < 0.1 * r["err_p_rms"]
        assert r["K_p"] < 1e-9  # lattice: both estimators give kappa l I exactly
        errs.append(r["err_p_rms"])
        errs_g.append(r["err_g_rms"])
    assert np.log2(errs[0] / errs[1]) == pytest.approx(2.0, abs=0.2)
    assert np.log2(errs_g[0] / errs_g[1]) == pytest.approx(2.0, abs=0.25)
    assert res.rows[0]["valid"] and "VALID" in res.verdict
    # the soft patch varies across both axes: no 1D reduction
    assert not res.one_d["applies"]
    assert any("1D reduction" in line and "would not apply" in line for line in res.lines)


@pytest.mark.parametrize("ratio", [1 / 8, 1 / 16])
def test_disc_reproduces_the_disc_study(ratio):
    # the disc of `cellnet compare disc`: hexagonal cells in |x| < 1, walls cut by the rim
    # open to p_a = 0, a uniform sink q = 1 (a bulk exchange k = q/M towards psi* = -M:
    # k (psi* - p) = -q (1 + p/M)); the continuum with psi = p_a on the circle is the
    # parabola p_a - q (a^2 - r^2)/(4 K), so the error is the disc study's
    from continuum import meshes

    geo = disc_network(1.0, ratio, rim="cut")
    M = 1e8
    tissue = cellnet.Tissue(geo["network"], E=1e9, tau=np.inf, kappa=geo["kappa"],
                            kappa_outer=geo["kappa_outer"], psi_outer=0.0, k=1.0 / M,
                            psi_star=-M)
    res = tissue_validity_study(tissue, mode="steady", boundary="dirichlet",
                          mesh=meshes.disc(1.0, refinements=6))
    rows, _ = disc_study((ratio,), radius=1.0, q=1.0, p_a=0.0, rims=("cut",))
    r = res.rows[0]
    assert np.allclose(res.K["used"], np.eye(2) * rows[0]["K_eff"], rtol=1e-10, atol=1e-12)
    assert r["p_range"] == pytest.approx(0.25, rel=1e-3)
    # the polygon of 256 sides inscribed in the circle shifts p by ~1.2e-4 of the drop
    assert r["err_p"] == pytest.approx(rows[0]["err_p"], abs=2.5e-4)
    assert r["err_p_rms"] == pytest.approx(rows[0]["err_rms"], abs=2.5e-4)
    assert np.isnan(r["err_g"]) and r["valid"]


def test_files_and_the_drawing(tmp_path):
    pytest.importorskip("matplotlib")
    out = run_tissue_validity(tmp_path, lattice_tissue(6), cells_per_Lh=[0.75, 1.5],
                              nodes=400, rtol=1e-6, tolerance=0.01)
    names = sorted(p.name for p in out["files"])
    assert names == ["tissue_validity.csv", "tissue_validity.json", "tissue_validity.png",
                     "tissue_validity_cells.csv"]
    res = out["result"]
    assert len(res.rows) == 2 and res.tolerance == 0.01 != DEFAULT_TOLERANCE
    assert all(np.isfinite(r["err_p_rms"]) for r in res.rows)
    fig = res.draw(row=0)
    coll = fig.axes[0].collections[0]  # the cells, coloured by their error
    assert len(coll.get_paths()) == 36
    assert np.allclose(coll.get_array(), res.cell_error_p[0])


@pytest.mark.slow
def test_meristem_step_error_is_the_step_drawn_at_cell_scale():
    # the experiment on the shipped meristem: E steps from 1 to 0.6 at x = 30 um, the
    # image's middle (a pixel edge, so a node line of the pixel mesh), compared at 3.7, 11.6
    # and 23 cells per L_h. Measured (nodes=3000, blocks of 3 pixels): by hand (measured K,
    # the straight step, the unrefined mesh) 3.1 %, 5.4 %, 16 %: no convergence; the straight
    # step against the cells' own step 2.5 %, 4.7 %, 14 % (refined mesh; 3.6 %, 6.6 %, 19 %
    # unrefined); the continuum with the cells' own values 0.79 %, 1.2 %, 2.0 %
    from cellnet.data import meristem_image

    labels, spacing = meristem_image()  # (row, col) = (y, x)
    net = cellnet.from_label_image(labels, spacing=spacing, polygons=True,
                                   outline_tolerance=1.5)
    half = 0.5 * labels.shape[-1] * spacing[-1]

    def step(x):
        return np.where(np.asarray(x)[:, 0] < half, 1.0, 0.6)

    tissue = cellnet.Tissue(net, E=step, tau=1.0, eps_star=0.1, kappa=1.0, k=1.0,
                            psi_star=0.15)
    res = tissue_validity_study(tissue, cells_per_Lh=[3.7, 11.6, 23.0], labels=labels,
                                spacing=spacing, fields=dict(E=step), rtol=1e-6,
                                nodes=3000)
    user = [r["user_p"] for r in res.rows]
    model = [r["err_p_rms"] for r in res.rows]
    for r in res.rows:
        assert r["fields_p"] > 2 * r["err_p_rms"]  # the straight step is another tissue
        assert r["fields_coarse_p"] > r["fields_p"]  # and sampled at nodes, mesh-dependent
        assert r["user_p"] > 2 * r["err_p_rms"]
        assert r["mesh_p"] < 0.5 * r["err_p_rms"]
        # the polygons' outline against the pixels' (measured 0.36 %, 0.68 %, 1.9 %)
        assert 0 < r["outline_p"] < 0.5 * r["fields_p"]
    assert user[2] > 3 * user[0]  # by hand the error grows with L_h/l
    assert max(model) < DEFAULT_TOLERANCE < user[2]
    assert any("stops shrinking" in line for line in res.lines)
    assert not res.one_d["applies"]
    assert any("cross-section varies" in r for r in res.one_d["reasons"])


def test_cellnet_compare_field_tissue_runs_a_network_scene_with_its_own_parameters(
        tmp_path, capsys):
    import json

    from cellnet.app.cli import main

    scene = tmp_path / "hexstep.toml"
    scene.write_text('model = "network"\n[network]\nkind = "hex"\nnx = 6\nny = 6\n'
                     '[parameters]\nE = {type = "step", axis = 0, at = 3.0, left = 1.0, '
                     'right = 0.6}\nkappa = 4.0\nk = 1.0\npsi_star = 0.15\neps_star = 0.1\n'
                     'kappa_outer = 0.5\npsi_outer = 0.1\n[run]\nt_end = 1.0\nstrain0 = 0.1\n')
    out = tmp_path / "study"
    assert main(["compare", "field", "--tissue", str(scene), "--h", "0.5", "--set",
                 "nodes=200", "--set", "tolerance=0.2", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "verdict: VALID" in text and "tolerance 20 %" in text
    assert "stiffness/fields drawn per cell vs smooth" in text  # the scene's step is a field
    report = json.loads((out / "tissue_validity.json").read_text())
    (row,) = report["rows"]
    assert row["cells_per_Lh"] == pytest.approx(2.0) and row["n_cells"] == 36
    assert 0 < row["err_p_rms"] < 0.2 and np.isfinite(row["fields_p"])
    assert (out / "tissue_validity_cells.csv").exists()
    assert main(["compare", "field", "--tissue", str(scene), "--set", "speed=1", "-o",
                 str(out)]) == 2
    assert "--set: the study on a network scene's tissue takes tolerance" in \
        capsys.readouterr().err


def test_3d_voxel_mesh_is_conforming_and_the_cubic_lattice_runs():
    from continuum.meshes import element_volumes
    from cellnet.tissues.label_image import merge_fragments, voronoi_label_image

    rng = np.random.default_rng(0)
    labels = merge_fragments(voronoi_label_image(rng.uniform(0, 1, (10, 3)), np.ones(3),
                                                 (12, 10, 8), first_label=1), background=None)
    net3 = cellnet.from_label_image(labels, spacing=(0.1, 0.1, 0.125), background=None)
    geo = tissue_mesh(net3, labels=labels, spacing=(0.1, 0.1, 0.125), background=None,
                      block=1)
    m = geo["mesh"]
    assert np.allclose(np.bincount(geo["element_cell"], weights=np.abs(element_volumes(m))),
                       net3.volume, rtol=1e-12)
    # 6 tetrahedra per voxel in one pattern: the only boundary faces are the box's, two
    # triangles per exposed voxel face (a non-conforming cut would expose inner faces)
    assert m.boundary_facets().size == 2 * 2 * (12 * 10 + 10 * 8 + 12 * 8)
    # a cubic lattice (3D cell complex) with outer-wall exchange: K exact, the study runs
    pytest.importorskip("matplotlib")
    l = 0.5
    net = cellnet.cubic_lattice(4, 4, 4, spacing=l)

    def E(x):
        return 1.0 - 0.3 * np.exp(-np.sum((np.asarray(x) - 1.0) ** 2, axis=1) / 0.5)

    tissue = cellnet.Tissue(net, E=E, tau=1.0, eps_star=0.1, kappa=1 / l, k=1.0,
                            psi_star=0.15, kappa_outer=0.3, psi_outer=0.1)
    res = tissue_validity_study(tissue, cells_per_Lh="own", nodes=100, rtol=1e-6)
    assert np.allclose(res.K["used"], np.eye(3), atol=1e-12)
    assert res.K["interior"]["depth"] == 1  # 4 cells across: the core is the inner 2^3
    r = res.rows[0]
    assert np.isfinite(r["err_p_rms"]) and r["mesh_p"] < r["err_p_rms"]
    assert not res.one_d["applies"]
    fig = res.draw()
    assert fig.axes[0].name == "3d"
