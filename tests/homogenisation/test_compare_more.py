"""Validity studies "tip" (apical growth chain) and "disc" (stem cross-section of cells)."""
import math

import numpy as np
import pytest

from homogenisation.compare import (SCENES, disc_cells, disc_network, disc_study,
                                    run_validity_study, tip_chain, tip_study)

TIP_HS = (0.5, 0.25, 0.125, 0.0625)


@pytest.fixture(scope="module")
def tip():
    return tip_study(TIP_HS)


def test_scenes_registered():
    assert SCENES[0] == "competition" and {"tip", "disc"} <= set(SCENES)


def test_tip_converges_at_second_order(tip):
    rows, (o,) = tip
    # measured (k = 1, eta = 0.3, sigma = 1, eps* = 0.105, p* = 0.1; Sigma = 1.353 L_h):
    # orders 1.8-2.1 for h = 1 .. 1/32. The ramp kink at Sigma sits inside one cell, where the
    # midpoint rule's O(h^2) constant depends on where Sigma falls in it, so a fitted order
    # within 2 +- 0.3 is asked, with every error decreasing.
    for key in ("err_p", "err_p_rms", "err_Sigma", "err_v_inf", "err_v_far"):
        e = [r[key] for r in rows]
        assert all(b < a for a, b in zip(e, e[1:])), (key, e)
        assert 1.7 <= o[f"order_{key}"] <= 2.3, (key, o)
        assert 1.7 <= o[f"order_all_{key}"] <= 2.3, (key, o)
    fine = rows[-1]
    assert fine["err_p"] < 1e-3 and fine["err_Sigma"] < 2e-3 and fine["err_v_inf"] < 2e-3
    assert all(r["residual"] < 1e-10 for r in rows)
    assert abs(fine["Sigma_cont"] - 1.353) < 1e-3


def test_tip_chain_balances_and_guess_free_start():
    d = tip_chain(0.25, s_max=40.0)
    # the grown-material flux starts at the apex and is constant beyond Sigma
    s, u = d["s"], d["u"]
    beyond = d["faces"] > d["Sigma"] + 0.25
    assert np.ptp(u[beyond]) < 1e-14 * u[-1]
    # total water balance: v at the base = exchange integral (no flux at both ends)
    inflow = 0.25 * 1.0 * np.sum(0.1 - d["p"])
    assert abs(d["v"][-1] - inflow) < 1e-12
    assert d["eps"][0] > 0.105 > d["eps"][-1]
    assert 1.2 < d["Sigma"] < 1.5 and d["v_inf"] > 0
    with pytest.raises(ValueError, match="h:"):
        tip_chain(0.3, s_max=40.0)


@pytest.fixture(scope="module")
def disc():
    return disc_study((1 / 4, 1 / 8, 1 / 16, 1 / 32))


def test_disc_orders(disc):
    rows, orders = disc
    cut = next(o for o in orders if o["rim"] == "cut")
    wall = next(o for o in orders if o["rim"] == "wall")
    # cut-arm rim: O((l/a)^2) (derived in DISC_DOC; measured 1.92-2.03 for l/a = 1/4 .. 1/128)
    for key in ("err_p", "err_rms", "err_centre"):
        e = [r[key] for r in rows if r["rim"] == "cut"]
        assert all(b < a for a, b in zip(e, e[1:])), (key, e)
        assert 1.7 <= cut[f"order_{key}"] <= 2.3, (key, cut)
    # ambient on the missing walls: the jagged boundary gives first order (fluctuating)
    assert 0.5 <= wall["order_err_p"] <= 1.5, wall
    assert 0.5 <= wall["order_all_err_p"] <= 1.5, wall
    finest = [r for r in rows if r["l_over_a"] == 1 / 32]
    rc = next(r for r in finest if r["rim"] == "cut")
    rw = next(r for r in finest if r["rim"] == "wall")
    assert rc["err_p"] < 5e-4 < rw["err_p"]
    for r in rows:
        assert abs(r["flux_balance"] - 1) < 1e-10
        assert abs(r["K_eff"] - 1) < 1e-12  # hexagonal lattice, kappa = 1/l: K = kappa l
        assert r["stem_parabola_err"] < 1e-10


def test_disc_geometry_and_exact_interior():
    geo = disc_network(1.0, 0.1, rim="cut")
    net = geo["network"]
    deg = np.bincount(net.edges.ravel(), minlength=net.n_cells)
    side = 0.1 / math.sqrt(3)
    assert np.allclose(net.outer_area, (6 - deg) * side)
    assert np.all(np.hypot(*net.position.T) < 1.0)
    assert np.all((geo["theta"] > 0) & (geo["theta"] <= 1))
    # the interior stencil is exact on the parabola: residual only on rim cells
    res = disc_cells(1.0, 0.1, q=2.0, p_a=0.3)
    assert res["n_cells"] == net.n_cells
    r = res["r"]
    exact = 0.3 - 2.0 * (1.0 - r ** 2) / 4.0
    L = net.laplacian(res["tissue"].conductance)
    resid = L @ exact - 2.0 * net.volume
    interior = net.outer_area == 0
    assert np.max(np.abs(resid[interior])) < 1e-12
    with pytest.raises(ValueError, match="rim"):
        disc_network(1.0, 0.1, rim="none")


def test_run_validity_study_writes_files(tmp_path):
    for name in ("tip", "disc"):
        rep = run_validity_study(name, out_dir=tmp_path, quick=True)
        assert rep["name"] == name and rep["rows"] and rep["orders"]
        for f in rep["files"]:
            assert (tmp_path / f.split("/")[-1]).exists()
        assert all("eta" in o for o in rep["orders"])  # the CLI prints it
    with pytest.raises(ValueError, match="params"):
        run_validity_study("tip", out_dir=tmp_path, quick=True, etas=(0.1,))
