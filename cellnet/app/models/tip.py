"""Adapter of ``model = "tip"``: paper Fig. 3, tip-like steady growth
(:func:`continuum.tip_growth`), full and first order, for each ``k``.

Stored: ``k``, ``Sigma_full``, ``Sigma_asymptotic``, ``v_inf_full``, ``v_inf_asymptotic``,
``v_far_full`` (per ``k``) and ``k<i>/full/{s,p,eps,v}``, ``k<i>/asymptotic/{s,p,eps,v}``.
"""
from __future__ import annotations

import numpy as np

from cellnet.app.outcome import SOLVE_ERRORS, Outcome, caught
from cellnet.app.schema import (AT_LEAST_2, NONNEGATIVE, POSITIVE, POSITIVE_LIST, SOLVER_TOL,
                      SceneError, choice, number)
from ._steady import check_sweep, final_profiles, simulated_time  # noqa: F401

SCHEMA = {
    "tip": {"k": (POSITIVE_LIST, [0.1, 1.0, 10.0]),
            "eta": (number("in [0, 1)", lambda x: 0 <= x < 1), 0.5),
            "sigma": (number(*POSITIVE), 1.0),
            "eps_star": (number(*NONNEGATIVE), 0.1),
            "p_star": (number(), 0.095),
            "threshold": (choice("exact", "linear"), "exact"),
            "s_max": (number(*POSITIVE), 8.0),
            "n_points": (AT_LEAST_2, 401),
            "tol": (SOLVER_TOL, 1e-8)},
}


def cross_check(given, out):
    """``p* < eps*``: otherwise there is no finite growth zone."""
    c = out["tip"]
    if not c["p_star"] < c["eps_star"]:
        raise SceneError("tip.p_star", f"expected < tip.eps_star ({c['eps_star']}): with "
                                       f"p* >= eps* there is no finite growth zone "
                                       f"(Sec. 3.3), got {c['p_star']}")


def compute(scene, prepared, context):
    """Full and first-order solutions for each ``k``: ``Sigma`` and ``v_inf`` of both."""
    from continuum.steady import tip_growth

    c = scene["tip"]
    par = dict(eta=c["eta"], sigma=c["sigma"], eps_star=c["eps_star"], p_star=c["p_star"],
               threshold=c["threshold"])
    s = np.linspace(0.0, c["s_max"], c["n_points"])
    runs, summary, notes = [], {}, []
    for k in c["k"]:
        try:
            asym = tip_growth(k=k, s=s, **par)
            full, warned = caught(lambda: tip_growth(k=k, method="full", tol=c["tol"],
                                                     **par))
        except SOLVE_ERRORS as exc:
            return Outcome("tip", False, f"k = {k:g}: {exc}", summary, runs)
        notes += [f"k = {k:g}: {w}" for w in warned]
        if not full.success:
            notes.append(f"k = {k:g}: {full.message}")
        runs.append((k, full, asym))
        for name, sol in (("full", full), ("asymptotic", asym)):
            summary[f"k={k:g}:Sigma_{name}"] = float(sol.Sigma)
            summary[f"k={k:g}:v_inf_{name}"] = float(sol.v_inf)
    return Outcome("tip", not notes, "; ".join(notes) or "tip solutions found", summary, runs)


def datasets(scene, outcome, stored):
    """``k``, ``Sigma`` and ``v_inf`` of both solutions per ``k``, and every profile; ``k``
    and each profile's ``s`` are the coordinates of the named dimensions ``k`` and ``s``."""
    runs = outcome.result
    out = {"k": (np.array([k for k, _, _ in runs], dtype=float), "1/tau",
                 "exchange rates (one group k<i> each)", False, ("k",))}
    for name, units, desc in (("Sigma", "L_h", "end of the growth zone"),
                              ("v_inf", "L_h/tau", "tip velocity v(Sigma)")):
        for kind, idx in (("full", 1), ("asymptotic", 2)):
            out[f"{name}_{kind}"] = (np.array([float(getattr(r[idx], name)) for r in runs]),
                                     units, f"{desc}, {kind} solution, per k", False, ("k",))
    out["v_far_full"] = (np.array([float(r[1].v_far) for r in runs]), "L_h/tau",
                         "velocity far from the tip, full solution, per k", False, ("k",))
    for i, (k, full, asym) in enumerate(runs):
        for kind, sol in (("full", full), ("asymptotic", asym)):
            g = f"k{i}/{kind}"
            where = f"{kind} solution, k = {k:g}"
            out[f"{g}/s"] = (sol.s, "L_h", f"arclength from the apex, {where}", False, ("s",))
            out[f"{g}/p"] = (sol.p, "E0", f"pressure, {where}", False, ("s",))
            out[f"{g}/eps"] = (sol.eps, "1", f"elastic strain, {where}", False, ("s",))
            out[f"{g}/v"] = (sol.v, "L_h/tau", f"velocity (apex frame), {where}", False,
                             ("s",))
    return out, {}


def plot(data, png):
    """Pressure and strain from the apex, full (solid) and first order (dashed)."""
    from cellnet.app.plots import save_figure, two_panels

    if "k" not in data:
        return False
    fig, (ax1, ax2) = two_panels()
    for i, k in enumerate(data["k"]):
        line, = ax1.plot(data[f"k{i}/full/s"], data[f"k{i}/full/p"], label=f"k = {k:g}")
        ax1.plot(data[f"k{i}/asymptotic/s"], data[f"k{i}/asymptotic/p"], "--",
                 color=line.get_color())
        ax2.plot(data[f"k{i}/full/s"], data[f"k{i}/full/eps"], color=line.get_color())
        ax2.plot(data[f"k{i}/asymptotic/s"], data[f"k{i}/asymptotic/eps"], "--",
                 color=line.get_color())
        ax2.axvline(data["Sigma_full"][i], color=line.get_color(), lw=0.6, ls=":")
    s_end = max(data[f"k{i}/asymptotic/s"][-1] for i in range(data["k"].size))
    for ax in (ax1, ax2):
        ax.set_xlim(0.0, s_end)
        ax.set_xlabel("s from the apex (L_h)")
    ax1.set(ylabel="p (E0)", title="tip growth: full (solid), first order (dashed)")
    ax2.set(ylabel="eps", title="strain (dotted: Sigma, full)")
    ax1.legend(fontsize=8)
    return save_figure(fig, png)
