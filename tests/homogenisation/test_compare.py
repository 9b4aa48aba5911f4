"""Discrete (cellnet chain) vs continuum validity study of the competition scene."""
import math

import numpy as np
import pytest

from continuum import asymptotics as asy
from homogenisation.compare import (CompetitionScene, competition_chain, competition_study,
                                    discrete_decay_rate, elastic_decay,
                                    instantaneous_continuum, run_validity_study)

HS = (0.25, 0.125, 0.0625, 0.03125)


@pytest.fixture(scope="module")
def study():
    return competition_study(etas=(0.05, 0.3), hs=HS, centre=True)


def test_continuum_solution_solves_the_problem():
    sc = CompetitionScene(0.3, k=2.0, p_star=0.2, eps_star=0.1, half_length=5.0)
    s = np.linspace(-5, 5, 20001)
    p = instantaneous_continuum(s, sc)["p"]
    ds = s[1] - s[0]
    f = np.where(s > 0, 0.7, 1.0)
    res = (p[2:] - 2 * p[1:-1] + p[:-2]) / ds ** 2 - (sc.k + 1 / f[1:-1]) * p[1:-1] \
        + sc.k * sc.p_star + sc.eps_star
    away = np.abs(s[1:-1]) > 2 * ds
    assert np.max(np.abs(res[away])) < 1e-5
    assert abs(p[1] - p[0]) / ds < 1e-3 and abs(p[-1] - p[-2]) / ds < 1e-3  # no flux


def test_first_order_agrees_with_asymptotics():
    # a = 0 (p* = eps*): the instantaneous problem's O(eta) expansion is the asymptotic formula
    errs = []
    for eta in (0.02, 0.01):
        sc = CompetitionScene(eta, k=1.0, p_star=0.1, eps_star=0.1)
        s = np.linspace(-6, 6, 601)
        c = instantaneous_continuum(s, sc)
        pa = asy.competition_asymptotic(s, eta=eta, k=1.0, p_star=0.1, eps_star=0.1)
        errs.append(np.max(np.abs(c["p"] - pa)) / c["Delta_p"])
        dp = asy.pressure_drop(eta=eta, k=1.0, p_star=0.1, eps_star=0.1)
        assert abs(c["Delta_p"] / dp - 1) < 2 * eta
        assert abs(c["L_c"] / asy.transition_length(k=1.0, p_star=0.1, eps_star=0.1) - 1) < eta
        assert abs(c["amplification"] / asy.jump_amplification(1.0) - 1) < eta
    assert errs[1] < 0.6 * errs[0]  # relative error O(eta)


def test_pressure_converges_at_second_order(study):
    rows, orders = study
    for o in orders:
        assert 1.8 <= o["order_err_max"] <= 2.2, o
        assert 1.8 <= o["order_err_rms"] <= 2.2, o
        # the step on a cell centre loses one order
        assert 0.8 <= o["order_err_max_centre"] <= 1.2, o
        for key in ("q_plus_vs_continuum", "q_minus_vs_continuum", "q_elastic_vs_continuum",
                    "L_c", "jump"):
            assert 1.8 <= o[f"order_{key}"] <= 2.2, (key, o)
    fine = [r for r in rows if r["h"] == HS[-1]]
    for r in fine:
        assert r["err_max"] < 2e-4
        assert abs(r["L_c"] / r["L_c_cont"] - 1) < 1e-3
        assert abs(r["amplification"] / r["amplification_cont"] - 1) < 1e-4


def test_decay_rates_match_exact_discrete_formula(study):
    rows, _ = study
    for r in rows:
        assert abs(r["q_plus"] - r["q_plus_exact"]) < 1e-8 * r["q_plus_exact"]
        assert abs(r["q_minus"] - r["q_minus_exact"]) < 1e-8 * r["q_minus_exact"]
        assert abs(r["q_el_linear"] - r["q_el_exact"]) < 1e-8 * r["q_el_exact"]
        # the nonlinear Tissue.steady_state differs by O(delta) = O(1e-6)
        assert abs(r["q_el_tissue"] - r["q_el_exact"]) < 1e-5 * r["q_el_exact"]
        # q_h = sqrt(m) (1 - m h^2 / 24 + O(h^4))
        m = r["q_plus_cont"] ** 2
        pred = math.sqrt(m) * (1 - m * r["h"] ** 2 / 24)
        assert abs(r["q_plus"] - pred) < 0.05 * m * r["h"] ** 2 / 24 * math.sqrt(m) + 1e-12
        assert r["step_uniformity"] < 1e-12


def test_discrete_formula_itself():
    for m in (0.5, 2.0):
        for h in (0.1, 1.0, 3.0):
            q = discrete_decay_rate(m, h)
            r = math.exp(-q * h)
            assert abs(r + 1 / r - (2 + m * h * h)) < 1e-12 * (2 + m * h * h)


def test_amplification_tends_to_one_plus_one_over_k():
    for k in (0.5, 2.0):
        vals = []
        for eta in (0.04, 0.02):
            sc = CompetitionScene(eta, k=k, p_star=0.1, eps_star=0.1)
            res = competition_chain(sc, 0.0625)
            vals.append(instantaneous_continuum(res["x"], sc)["amplification"])
        e = [abs(v - (1 + 1 / k)) for v in vals]
        assert e[1] < 0.6 * e[0] and e[1] < 0.05 * (1 + 1 / k)


def test_run_validity_study_writes_files(tmp_path):
    out = run_validity_study("competition", out_dir=str(tmp_path), quick=True)
    assert len(out["rows"]) == 3 and out["orders"]
    for f in out["files"]:
        assert (tmp_path / f.split("/")[-1]).exists()
    text = (tmp_path / "competition_table.csv").read_text().splitlines()
    assert text[0].startswith("scene,") and len(text) == 4
    with pytest.raises(ValueError):
        run_validity_study("nope", out_dir=str(tmp_path))
    with pytest.raises(ValueError):
        run_validity_study(out_dir=str(tmp_path), bogus=1)
