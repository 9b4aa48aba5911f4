"""The vertex / network / continuum comparison study (quick mode): it runs, its continuum
column is the exact closed form, and the models agree where they must."""
import numpy as np
import pytest

from homogenisation import vertex_comparison as C
from homogenisation.compare import CompetitionScene, instantaneous_continuum


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("vertex_comparison")
    return C.run_study(quick=True, out_dir=str(out))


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

    assert main(["compare", "vertex", "--quick", "-o", str(tmp_path)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "soft patch" in out and "less than the network model" in out
    assert (tmp_path / "vertex_comparison_summary.txt").read_text().count("\n") == 3
