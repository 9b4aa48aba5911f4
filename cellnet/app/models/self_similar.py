"""Adapter of ``model = "self-similar"``: paper Fig. 2, the steady competition across a
stiffness step ``f = 1 | 1 - eta`` (:func:`continuum.self_similar`) beside its first-order
closed form (:func:`continuum.competition_asymptotic`), for each ``k``.

Stored: ``k`` and, per ``k[i]``, ``k<i>/s, p, v, dv`` (collocation nodes) and
``k<i>/p_asymptotic`` at the same ``s``.
"""
from __future__ import annotations

import numpy as np

from cellnet.app.outcome import SOLVE_ERRORS, Outcome, caught
from cellnet.app.schema import (NONNEGATIVE, POSITIVE_LIST, SOLVER_TOL, SceneError, choice, number,
                      numbers)
from ._steady import check_sweep, final_profiles, simulated_time  # noqa: F401

SCHEMA = {
    "self-similar": {"k": (POSITIVE_LIST, [1.0, 3.0, 5.0]),
                     "eta": (number("in [0, 1)", lambda x: 0 <= x < 1), 0.3),
                     "p_star": (number(), 0.15),
                     "eps_star": (number(*NONNEGATIVE), 0.1),
                     "domain": (numbers("a list of 2 finite numbers [s_left, s_right]",
                                        length=2), [-20.0, 20.0]),
                     "tol": (SOLVER_TOL, 1e-8),
                     "kinematics": (choice("linear", "exact"), "linear"),
                     "growth": (choice("linear", "green"), "linear")},
}


def cross_check(given, out):
    """The step inside the domain; ``p* >= eps*`` (the first-order solution needs it)."""
    c = out["self-similar"]
    a, b = c["domain"]
    if not a < 0.0 < b:
        raise SceneError("self-similar.domain", f"expected s_left < 0 < s_right (the step "
                                                f"sits at s = 0), got {[a, b]}")
    if c["p_star"] < c["eps_star"]:
        raise SceneError("self-similar.p_star", f"expected >= self-similar.eps_star "
                                                f"({c['eps_star']}): the asymptotic "
                                                f"solution needs p* >= eps*, got "
                                                f"{c['p_star']}")


def _solve(c, k):
    """The full steady solution at ``k``, its closed form on the same nodes, warnings."""
    from continuum.asymptotics import competition_asymptotic
    from continuum.rod import step_stiffness
    from continuum.steady import self_similar

    par = dict(p_star=c["p_star"], eps_star=c["eps_star"])
    full, warned = caught(lambda: self_similar(
        step_stiffness(c["eta"]), k=k, domain=tuple(c["domain"]), tol=c["tol"],
        kinematics=c["kinematics"], growth=c["growth"], **par))
    p_asym = competition_asymptotic(full.s, eta=c["eta"], k=k, **par)
    return full, np.asarray(p_asym, dtype=float), warned


def compute(scene, prepared, context):
    """Solve for each ``k``: pressure drop, distance to the closed form, residual."""
    c = scene["self-similar"]
    runs, summary, notes = [], {}, []
    for k in c["k"]:
        try:
            full, p_asym, warned = _solve(c, k)
        except SOLVE_ERRORS as exc:
            return Outcome("self-similar", False, f"k = {k:g}: {exc}", summary, runs)
        notes += [f"k = {k:g}: {w}" for w in warned]
        if not full.success:
            notes.append(f"k = {k:g}: {full.message}")
        runs.append((k, full, p_asym))
        inner = np.abs(full.s) <= 6.0
        summary[f"k={k:g}:pressure_drop"] = float(full.p[0] - full.p[-1])
        summary[f"k={k:g}:max_abs_p_minus_asymptotic"] = float(
            np.max(np.abs(full.p[inner] - p_asym[inner])))
        summary[f"k={k:g}:residual"] = float(max(full.residual.values()))
    return Outcome("self-similar", not notes, "; ".join(notes) or "steady solutions found",
                   summary, runs)


def datasets(scene, outcome, stored):
    """``k`` and each solution's nodes, pressure, velocity, expansion rate, closed form;
    ``k`` and each group's ``s`` are the coordinates of the named dimensions ``k`` and ``s``."""
    runs = outcome.result
    out = {"k": (np.array([k for k, _, _ in runs], dtype=float), "1/tau",
                 "bulk exchange rates (one group k<i> each)", False, ("k",))}
    on_s = ("s",)
    for i, (k, full, p_asym) in enumerate(runs):
        g = f"k{i}"
        desc = f" of the full steady solution, k = {k:g} (collocation nodes; breakpoints twice)"
        out[f"{g}/s"] = (full.s, "L_h", "arclength from the step" + desc, False, on_s)
        out[f"{g}/p"] = (full.p, "E0", "pressure" + desc, False, on_s)
        out[f"{g}/v"] = (full.v, "L_h/tau", "velocity (interface frame)" + desc, False, on_s)
        out[f"{g}/dv"] = (full.dv, "1/tau", "expansion rate v'" + desc, False, on_s)
        out[f"{g}/p_asymptotic"] = (p_asym, "E0", f"first-order closed-form pressure "
                                                  f"(competition_asymptotic) at {g}/s", False,
                                    on_s)
    return out, {}


def plot(data, png):
    """Pressure (full solid, first order dashed) and expansion rate near the step."""
    from cellnet.app.plots import save_figure, two_panels

    if "k" not in data:
        return False
    fig, (ax1, ax2) = two_panels()
    for i, k in enumerate(data["k"]):
        s = data[f"k{i}/s"]
        line, = ax1.plot(s, data[f"k{i}/p"], label=f"k = {k:g}")
        ax1.plot(s, data[f"k{i}/p_asymptotic"], "--", color=line.get_color())
        ax2.plot(s, data[f"k{i}/dv"], color=line.get_color())
    for ax in (ax1, ax2):
        ax.set_xlim(-6.0, 6.0)
        ax.set_xlabel("s (L_h)")
    ax1.set(ylabel="p (E0)", title="steady competition: full (solid), first order (dashed)")
    ax2.set(ylabel="v' (1/tau)", title="expansion rate")
    ax1.legend(fontsize=8)
    return save_figure(fig, png)
