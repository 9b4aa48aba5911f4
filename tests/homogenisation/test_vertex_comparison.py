"""The vertex / network / continuum comparison study (quick mode): it runs, its continuum
column is the exact closed form, the models agree where they must, and the continuum with
mechanics starts as the vertex model does and grows a uniform tissue as it does."""
import numpy as np
import pytest

from homogenisation import vertex_comparison as C
from homogenisation.compare import CompetitionScene, instantaneous_continuum


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("vertex_comparison")
    return C.run_study(quick=True, out_dir=str(out), mechanics=False)


def test_study_writes_its_tables_and_figure(study):
    assert len(study["files"]) == 4
    for path in study["files"]:
        with open(path, "rb") as f:
            assert len(f.read()) > 100


def test_continuum_column_is_the_closed_form(study):
    row = study["step"][0]
    lh = row["lh_over_l"]
    scene = CompetitionScene(eta=0.3, k=1.0, p_star=0.1, eps_star=0.02,
                             half_length=0.5 * 16 * C.CENTRE / (lh * C.CENTRE))
    cont = instantaneous_continuum(np.array([0.0]), scene)
    assert row["L_c_continuum"] == pytest.approx(cont["L_c"], rel=1e-12)
    # the width of two exponentials, q = sqrt(k + 1/f) on either side (the quadrature)
    qm, qp = np.sqrt(1.0 + 1.0), np.sqrt(1.0 + 1.0 / 0.7)
    assert row["W_continuum"] == pytest.approx((qp / qm + qm / qp) / (qm + qp), rel=1e-4)
    # the step's pressure drop: the vertex model and the mapped network agree to O(strain)
    assert row["Delta_p_vertex"] == pytest.approx(row["Delta_p_network"], rel=0.1)


def test_isolated_cells_feel_no_neighbour_and_far_tissue_agrees(study):
    fast = study["fast"][0]
    assert abs(fast["inhibition_isolated"]) < 1e-9  # no water passes between isolated cells
    patch = study["patch"][0]
    # far from the patch the tissue is uniform: vertex and mapped network agree to O(strain)
    assert patch["far_gain_vertex"] == pytest.approx(patch["far_gain_network"], rel=0.1)


def test_cellnet_compare_vertex_answers_in_words(tmp_path, capsys):
    from cellnet.app.cli import EXIT_OK, main

    assert main(["compare", "vertex", "--quick", "-o", str(tmp_path),
                 "--set", "mechanics=false"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "soft patch" in out and "less than the network model" in out
    assert (tmp_path / "vertex_comparison_summary.txt").read_text().count("\n") == 3


def test_continuum_moduli_are_the_honeycombs():
    from homogenisation import honeycomb_moduli

    m = C.continuum_moduli()
    h = honeycomb_moduli(1.0, 1.0, C.STRAIN0)
    assert m["bulk"] == pytest.approx(h["bulk"], rel=1e-10)
    assert m["shear"] == pytest.approx(h["shear"], rel=1e-10)
    assert m["pressure"] == pytest.approx(h["pressure"], rel=1e-10)
    assert np.allclose(m["K_per_kappa"], C.CENTRE * np.eye(2), rtol=1e-12)


def test_uniform_tissue_in_the_continuum_with_mechanics_grows_as_the_vertex_model():
    """A uniform 6 x 6 honeycomb over half a tau: the continuum starts with every cell's
    area the geometry's, keeps the water ledger, and its uniform growth is the vertex
    model's to O(strain): the turgor falls by a quarter (the wall strain from 0.05 to 0.037),
    far beyond the small-strain match, and the area gains differ by 5.0 % (the mapped network
    model's by 7.5 %, on the other side; the continuum's cells 0.8 % apart from each other,
    the clamped facet's cell the farthest), the turgor by 1.7 %."""
    import cellnet
    from cellnet.vertex.model import VertexTissue

    net = cellnet.hex_lattice(6, 6, spacing=C.CENTRE)
    t_eval = np.linspace(0.0, 0.5, 3)
    rm = C.morphoelastic_run(net.geometry, 1.0, Y_cell=1.0, tau_cell=1.0,
                             e_star_cell=C.E_STAR, t_eval=t_eval,
                             far_from=net.position.mean(axis=0))
    assert rm["start_error"] < 1e-5
    assert np.allclose(rm["area"][0], net.geometry.cell_volumes(), rtol=2e-5)
    assert abs(rm["stats"]["water_balance_error"]) < 1e-12
    vt = VertexTissue(net, Y=1.0, tau=1.0, e_star=C.E_STAR, kappa=C.kappa_for(1.0),
                      k=C.K_BULK, psi_star=C.PSI_STAR, outer_wall_factor=0.5)
    rv = vt.simulate((0.0, 0.5), strain0=C.STRAIN0, t_eval=t_eval)
    g_v = rv.volume[-1] / rv.volume[0] - 1.0
    g_c = rm["area"][-1] / rm["area"][0] - 1.0
    assert g_v.std() / g_v.mean() < 1e-6            # the free honeycomb stays regular
    assert g_c.mean() == pytest.approx(g_v.mean(), rel=0.06)
    net0 = cellnet.hex_lattice(6, 6, spacing=C.CENTRE / (1.0 + C.STRAIN0))
    rn = cellnet.Tissue(net0, kappa=C.kappa_for(1.0), k=C.K_BULK, psi_star=C.PSI_STAR,
                        E=C.E0, tau=1.0, eps_star=2 * C.E_STAR).simulate(
        (0.0, 0.5), strain0=(1.0 + C.STRAIN0) ** 2 - 1.0, t_eval=t_eval)
    g_n = rn.volume[-1] / rn.volume[0] - 1.0
    assert abs(g_c.mean() - g_v.mean()) < abs(g_n.mean() - g_v.mean())
    assert g_c.std() / g_c.mean() < 0.02
    # the centre turgor of the continuum against the vertex model's pressure
    assert rm["pressure"][-1].mean() == pytest.approx(rv.pressure[-1].mean(), rel=0.03)


def test_agreement_finds_where_a_model_reproduces_the_vertex_model():
    def rows(values):
        out = dict(step=[], patch=[], fast=[])
        for lh, d in values:
            out["step"].append(dict(lh_over_l=lh, W_vertex=1.0, W_network=1.5,
                                    W_morphoelastic=1.0 + d))
            out["patch"].append(dict(lh_over_l=lh, excess_vertex=0.1, excess_network=0.2,
                                     excess_morphoelastic=0.1 * (1 + d)))
            out["fast"].append(dict(lh_over_l=lh, inhibition_vertex=-0.1,
                                    inhibition_network=-0.3,
                                    inhibition_morphoelastic=-0.1 * (1 - d)))
        return out

    a = C.agreement(rows([(0.5, 0.5), (1.0, 0.1), (2.0, 0.05)]))
    assert a["from_lh"] == {"network": None, "morphoelastic": 1.0}
    assert a["distances"]["morphoelastic"]["fast"][0] == (0.5, pytest.approx(0.5))
    # a failure at the largest L_h/l means no "from"
    b = C.agreement(rows([(0.5, 0.0), (1.0, 0.3)]))
    assert b["from_lh"]["morphoelastic"] is None and b["within"]["morphoelastic"] == [0.5]
    words = C.summary_words(dict(rows([(0.5, 0.0), (1.0, 0.3)]),
                                 step=[dict(r, W_network=1.5, W_continuum=1.0,
                                            Delta_p_vertex=1.0, Delta_p_network=1.0,
                                            Delta_p_continuum=1.0, Delta_p_morphoelastic=1.0)
                                       for r in rows([(0.5, 0.0), (1.0, 0.3)])["step"]],
                                 patch=[dict(r, excess_isolated=0.1) for r in
                                        rows([(0.5, 0.0), (1.0, 0.3)])["patch"]],
                                 fast=[dict(r, **{f"inhibition_distance_{m}": 1.0 for m in
                                                  ("vertex", "network", "morphoelastic")})
                                       for r in rows([(0.5, 0.0), (1.0, 0.3)])["fast"]]))
    assert "at L_h/l = 0.5 only" in words[-1] and "30 % at 1" in words[-1]


@pytest.mark.slow
def test_quick_study_with_mechanics(tmp_path, capsys):
    """The quick study with the continuum with mechanics (about a minute): at L_h/l = 0.5
    it reproduces the soft patch's excess growth of the vertex model (measured 1 % apart,
    the network model 16 %) and a fast region's neighbours' deficit closer than the network
    model does; the summary ends with the verdict."""
    from cellnet.app.cli import EXIT_OK, main

    assert main(["compare", "vertex", "--quick", "-o", str(tmp_path)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "verdict: the continuum with mechanics" in out
    text = (tmp_path / "vertex_comparison_summary.txt").read_text()
    assert text.count("\n") == 4
    import csv

    with open(tmp_path / "vertex_comparison_patch.csv") as f:
        patch = next(csv.DictReader(f))
    with open(tmp_path / "vertex_comparison_fast.csv") as f:
        fast = next(csv.DictReader(f))
    ev, em = float(patch["excess_vertex"]), float(patch["excess_morphoelastic"])
    assert em == pytest.approx(ev, rel=0.1)
    iv, im, inet = (float(fast[f"inhibition_{m}"]) for m in ("vertex", "morphoelastic",
                                                             "network"))
    assert abs(im - iv) < abs(inet - iv)
