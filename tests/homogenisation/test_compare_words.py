"""Validity studies answer in plain words and units, every stored column is explained, and a
user's own tissue and stiffness field can be compared with the continuum (issue 17.1)."""
import csv
import os

import numpy as np
import pytest

import cellnet
from homogenisation.compare import (SCENES, STUDY_HELP, CompetitionScene, _measure,
                                    column_meanings, competition_chain, run_validity_study,
                                    summary_lines, tissue_study)


@pytest.fixture(scope="module")
def quick_competition(tmp_path_factory):
    return run_validity_study("competition", out_dir=str(tmp_path_factory.mktemp("c")),
                              quick=True)


def test_summary_says_the_error_in_words(quick_competition):
    rep = quick_competition
    lines = rep["summary"]
    r = rep["rows"][-1]
    expected = (f"eta = 0.3, L_h/l = 4 (128 cells): max error {100 * r['err_max']:.2g} % of "
                "the pressure drop")
    assert any(line.startswith(expected) for line in lines), lines
    assert len([ln for ln in lines if "max error " in ln and " of the " in ln]) == len(rep["rows"])
    assert any("falls like (l/L_h)^" in ln for ln in lines)
    with open(next(f for f in rep["files"] if f.endswith("_summary.txt"))) as fh:
        assert fh.read().splitlines() == lines


def test_every_stored_column_is_explained(quick_competition):
    rep = quick_competition
    path = next(f for f in rep["files"] if f.endswith("_columns.csv"))
    with open(path) as fh:
        meaning = {row["column"]: row["meaning"] for row in csv.DictReader(fh)}
    for table in ("_table.csv", "_orders.csv"):
        with open(next(f for f in rep["files"] if f.endswith(table))) as fh:
            header = next(csv.reader(fh))
        for col in header:
            assert col in meaning and "see help" not in meaning[col], col
    assert "relative to the pressure drop" in meaning["err_max"]
    assert meaning["order_err_max"].startswith("fitted order of err_max")


@pytest.mark.parametrize("name", ["tip", "disc"])
def test_other_studies_explain_their_columns(name):
    rows = {"tip": ["err_p", "err_Sigma", "v_inf", "Sigma_cont", "newton_iterations"],
            "disc": ["err_p", "l_over_a", "K_eff", "flux_balance"]}[name]
    for col, text in column_meanings(name, rows).items():
        assert "see help" not in text, col


def test_every_study_has_a_help_line():
    assert set(STUDY_HELP) == set(SCENES)
    assert "knobs" in STUDY_HELP["competition"] and "etas" in STUDY_HELP["competition"]


# -- the user's own tissue -----------------------------------------------------------------

def test_tissue_study_of_the_competition_chain_matches_the_exact_continuum():
    scene = CompetitionScene(0.3, 1.0, 0.1, 0.1, 16.0)
    h = 0.25
    exact = _measure(scene, h, "face")["err_max"]  # against the closed form
    res = tissue_study(competition_chain(scene, h)["tissue"])
    assert res["K"] == pytest.approx(1.0, rel=1e-10)  # measured K of the chain: kappa l
    assert res["continuum_resolution_error"] < 1e-4
    assert res["err_max"] == pytest.approx(exact, rel=1e-3)
    # L_h with the mean E of the cells (half at 1, half at 0.7), K = 1, tau = 1
    assert res["L_h"] == pytest.approx(np.sqrt(0.85), rel=1e-9)
    assert res["cells_per_L_h"] == pytest.approx(np.sqrt(0.85) / h, rel=1e-9)


def test_a_square_lattice_with_a_step_is_the_chain():
    h = 0.25
    scene = CompetitionScene(0.3, 1.0, 0.1, 0.1, 16.0)
    chain = tissue_study(competition_chain(scene, h)["tissue"])
    net = cellnet.square_lattice(128, 3, spacing=h)
    E = np.where(net.position[:, 0] > 16.0, 0.7, 1.0)
    tissue = cellnet.Tissue(net, E=E, tau=1.0, eps_star=0.1, kappa=1.0 / h, k=1.0,
                            psi_star=0.1)
    res = tissue_study(tissue)
    assert res["err_max"] == pytest.approx(chain["err_max"], rel=1e-8)


def test_voronoi_tissue_with_a_stiffness_field(tmp_path):
    net = cellnet.voronoi_tissue(400, box=(20.0, 5.0), seed=1, periodic=False,
                                 lloyd_iterations=3)
    tissue = cellnet.Tissue(net, E=lambda x: np.where(x[:, 0] > 10.0, 0.7, 1.0), tau=1.0,
                            eps_star=0.1, kappa=1.0, k=1.0, psi_star=0.1)
    rep = run_validity_study("tissue", out_dir=str(tmp_path), tissue=tissue)
    row = rep["rows"][0]
    assert 0.0 < row["err_max"] < 0.3  # irregular cells at L_h ~ 1.4 cells: ~12 %
    assert row["continuum_resolution_error"] < 0.1 * row["err_max"]
    assert "max error" in rep["summary"][0] and "mean E" in rep["summary"][0]
    assert os.path.exists(tmp_path / "tissue_profile.csv")


@pytest.mark.parametrize("kwargs, match", [
    (dict(pi=0.1), "pi must be 0"), (dict(k=0.0), "k must be > 0"),
    (dict(tau=np.inf), "tau must be finite"), (dict(kappa_outer=1.0), "kappa_outer"),
    (dict(k=np.linspace(1, 2, 8)), "k must be uniform")])
def test_tissue_study_refuses_what_it_cannot_compare(kwargs, match):
    base = dict(E=np.r_[np.ones(4), 0.5 * np.ones(4)], tau=1.0, k=1.0, psi_star=0.1)
    base.update(kwargs)
    with pytest.raises(ValueError, match=match):
        tissue_study(cellnet.Tissue(cellnet.chain(8), **base))


def test_tissue_study_needs_a_tissue():
    with pytest.raises(ValueError, match="needs tissue="):
        run_validity_study("tissue", out_dir=".")
    with pytest.raises(ValueError, match="^tissue: expected a cellnet.Tissue"):
        tissue_study(cellnet.chain(3))


def test_one_table_of_studies_feeds_the_command_the_scenes_and_the_help():
    """Every reader of the studies reads homogenisation.studies.STUDIES: the names, the help
    lines, the comparison scene's choices and knobs, cellnet compare --help."""
    import contextlib
    import io

    from cellnet.app.cli import main
    from cellnet.app.models import comparison
    from homogenisation.studies import STUDIES, study

    assert tuple(STUDIES) == SCENES and set(STUDY_HELP) == set(STUDIES)
    for name, s in STUDIES.items():
        assert set(comparison.study_knobs(name)) <= set(s.knobs)
        assert set(s.flags.values()) <= set(s.knobs) and set(s.quick) <= set(s.knobs)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        main(["compare", "--help"])
    for name, s in STUDIES.items():
        assert f"  {name:12s} {s.line}" in out.getvalue().replace("\n  ", "\n  ")
    competition = study("competition")
    assert competition.knob_values(True, {"k": 2.0})["hs"] == (1.0, 0.5, 0.25)
    assert competition.knob_values(False, {"k": 2.0})["k"] == 2.0
    with pytest.raises(ValueError, match="params: unknown"):
        competition.knob_values(False, {"kk": 1})
    with pytest.raises(ValueError, match="available: competition, tip"):
        study("nope")
