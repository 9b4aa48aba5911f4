"""Adapter of ``model = "chain"``: the competition problem of paper Sec. 3.2 on a chain of
cells (:class:`cellnet.Tissue` on :func:`cellnet.chain`), with a stiffness step.

``kappa`` follows from ``L_h = sqrt(K E tau)`` with the chain permeability ``K = kappa l``
(``l`` the cell length): ``kappa = (lh_over_l l)^2 / (l E tau)``.
"""
from __future__ import annotations

import numpy as np

from cellnet.app.builtin import DEFAULT_SCENE
from cellnet.app.outcome import Outcome
from cellnet.app.schema import (AT_LEAST_2, NONNEGATIVE, POSITIVE, SceneError, boolean, choice,
                      number, output_table, run_table)
from ._tissue import (CHECKPOINTS, TISSUE_FIELDS, UNITS, check_memory, final_profiles, plot,
                      run, save, simulated_time, summarise_network)

__all__ = ["SCHEMA", "DEFAULTS", "CHECKPOINTS", "build", "compute", "save", "plot",
           "plot_run", "final_profiles", "simulated_time", "summary_lines", "summarise"]

SCHEMA = {
    "chain": {"n": (AT_LEAST_2, 400), "cell_length": (number(*POSITIVE), 1.0)},
    "parameters": {"E": (number(*POSITIVE), 1.0),
                   "eta": (number("in [0, 1)", lambda x: 0 <= x < 1), 0.3),
                   "step_position": (number("in (0, 1)", lambda x: 0 < x < 1), 0.5),
                   "tau": (number(*POSITIVE), 1.0),
                   "eps_star": (number(*NONNEGATIVE), 0.0),
                   "lh_over_l": (number(*POSITIVE), 10.0),
                   "k": (number(*NONNEGATIVE), 1.0),
                   "psi_star": (number(), 0.05),
                   "pi": (number(*NONNEGATIVE), 0.0),
                   "growth": (choice("linear", "green"), "linear")},
    "physics": {"osmolytes": (choice("fixed", "conserved"), "fixed"),
                "division": (boolean(), False)},
    "run": run_table(t_end=3.0, n_output=61, strain0=0.025),
    "output": output_table(TISSUE_FIELDS),
}
DEFAULTS = DEFAULT_SCENE  # the default scene's values are the chain's defaults


def cross_check(given, out):
    """Conserved osmolytes need a positive osmotic pressure; the run must fit in memory; a
    scene without a description gets one of its own."""
    if out["physics"]["osmolytes"] == "conserved" and out["parameters"]["pi"] <= 0:
        raise SceneError("parameters.pi", "expected > 0 with physics.osmolytes = "
                                          "'conserved'")
    check_memory(out, out["chain"]["n"], 1, "chain.n")
    if "description" not in given:
        out["description"] = describe(out)


def describe(scene):
    """A description of a chain scene from its own values."""
    c, p = scene["chain"], scene["parameters"]
    return (f"chain of {c['n']} cells with a stiffness step (eta = {p['eta']:g}) at "
            f"{p['step_position']:g} of its length, L_h = {p['lh_over_l']:g} cells (with the "
            f"left modulus E = {p['E']:g}), bulk water supply k = {p['k']:g}")


def build_network(scene, polygons=False):
    """The :func:`cellnet.chain` of the scene (the ``chain`` tissue source; ``polygons`` as
    the other adapters take it: a chain has no cell polygons)."""
    from cellnet.tissues.sources import build_tissue

    c = scene["chain"]
    return build_tissue({"kind": "chain", "n": c["n"], "spacing": c["cell_length"]})


def build(scene):
    """The :class:`cellnet.Tissue`: the step in ``E`` at ``step_position``, ``kappa`` from
    ``lh_over_l``."""
    from cellnet.tissue import Tissue

    net = build_network(scene)
    p, c, phys = scene["parameters"], scene["chain"], scene.get("physics", {})
    l = c["cell_length"]
    x = net.position[:, 0]
    x_step = p["step_position"] * c["n"] * l
    E = np.where(x < x_step, p["E"], p["E"] * (1.0 - p["eta"]))
    kappa = (p["lh_over_l"] * l) ** 2 / (l * p["E"] * p["tau"])
    return Tissue(net, E=E, tau=p["tau"], eps_star=p["eps_star"], kappa=kappa, k=p["k"],
                  psi_star=p["psi_star"], pi=p["pi"], growth=p["growth"],
                  osmolytes=phys.get("osmolytes", "fixed"),
                  division=phys.get("division", False))


def summarise(scene: dict, tissue, result) -> dict:
    """Cells per ``L_h``, pressure drop across the step and transition length of a chain run.

    Definitions (see :doc:`/theory/errata`): ``Delta p`` is the difference of the plateau
    pressures far left and far right of the step (means over the outer quarters of each
    side); the transition length is
    ``L_c = -Delta p / (2 p'(0))`` with ``p'(0)`` the pressure gradient across the step
    (cell-centre difference of the two cells beside it), a length. ``L_h`` uses the left
    (stiff) modulus ``E`` and ``K = mean(kappa) l`` with ``l`` the current mean cell length,
    so ``cells_per_L_h = sqrt(kappa E tau / l)`` falls below the scene's ``lh_over_l`` as the
    cells grow (``9.478`` after the default scene's 3 tau: ``l`` grew from 1 to 1.113);
    ``cells_per_L_h_initial`` (the scene's value) and ``cells_per_L_h_soft`` (with the soft
    side's ``E (1 - eta)``) are reported beside it.
    """
    p = scene["parameters"]
    pressure = np.asarray(result.pressure[-1])
    V = np.asarray(result.volume[-1])
    n = pressure.size
    centres = np.cumsum(V) - 0.5 * V  # current cell centres (unit cross-section)
    i_step = int(np.argmax(tissue.E < p["E"]))  # first softened cell
    left = pressure[: max(i_step // 4, 1)]
    right = pressure[n - max((n - i_step) // 4, 1):]
    delta_p = float(left.mean() - right.mean())
    slope = (pressure[i_step] - pressure[i_step - 1]) / (centres[i_step] - centres[i_step - 1])
    l_now = float(V.mean())
    K = float(tissue.kappa.mean()) * l_now
    L_h = float(np.sqrt(K * p["E"] * p["tau"]))
    L_c = float(-delta_p / (2.0 * slope)) if slope != 0 else float("inf")
    l0 = float(np.mean(tissue.network.volume))
    return {"cells_per_L_h": L_h / l_now, "L_h": L_h, "pressure_drop": delta_p,
            "transition_length": L_c, "transition_length_cells": L_c / l_now,
            "transition_length_over_L_h": L_c / L_h, "t_end": float(result.t[-1]),
            "n_cells": int(n), "cell_length_now": l_now, "cell_length_initial": l0,
            "cells_per_L_h_initial": float(np.sqrt(float(tissue.kappa.mean()) * l0 * p["E"]
                                                   * p["tau"]) / l0),
            "cells_per_L_h_soft": float(L_h * np.sqrt(1.0 - p["eta"]) / l_now)}


def compute(scene, tissue, context):
    """Run the chain: the competition summary (:func:`summarise`), or the network one with
    division or without any output."""
    result, ok, message = run(scene, tissue, context)
    if not tissue.division and len(result.t):
        summary = summarise(scene, tissue, result)
    else:
        summary = summarise_network(tissue, result)
    return Outcome("chain", ok, message, summary, result, tissue)


def summary_lines(scene, outcome):
    """The classic chain report: cells per ``L_h``, pressure drop, transition length."""
    from cellnet.app.outcome import generic_summary_lines

    s = outcome.summary
    if "cells_per_L_h" not in s:
        return generic_summary_lines(outcome)
    st = outcome.result.stats
    why = (f"cells per L_h    {s['cells_per_L_h']:.4g} at t = {s['t_end']:.3g}: L_h = "
           f"sqrt(K E tau) with the stiff (left) E = {scene['parameters']['E']:g} and K = "
           f"kappa l at the current mean cell length l = {s['cell_length_now']:.4g}")
    extra = (f"                 ({s['cells_per_L_h_initial']:.4g} at t = 0 with l = "
             f"{s['cell_length_initial']:.4g}, as set by lh_over_l; "
             f"{s['cells_per_L_h_soft']:.4g} with the soft side's E (1 - eta))")
    return [why, extra,
            f"pressure drop    {s['pressure_drop']:.6g} across the stiffness step",
            f"transition len.  {s['transition_length']:.4g} "
            f"({s['transition_length_cells']:.3g} cells, "
            f"{s['transition_length_over_L_h']:.3g} L_h), L_c = -dp / (2 p'(0))",
            f"integration      {st['steps']} steps ({st['rejected_steps']} rejected), "
            f"{st['run_seconds']:.3g} s run, {st['compile_seconds']:.3g} s "
            f"compile/cache load, water balance {st['water_balance_error']:.1e}"]


def plot_run(png, scene, outcome):
    """Pressure and growth-rate profiles at six times (position in ``L_h``); None (the
    stored-file figure instead) without the competition summary."""
    from cellnet.app.plots import labelled, pyplot, save_figure, six_times
    from cellnet.io.drawing import number_text, time_title
    from cellnet.io.units import unit

    from ._tissue import run_units

    summary, result, tissue = outcome.summary, outcome.result, outcome.tissue
    if "cells_per_L_h" not in summary:
        return None
    units = run_units(scene, tissue)
    fig, (ax1, ax2) = pyplot().subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for i in six_times(len(result.t)):
        V = np.asarray(result.volume[i])
        x = (np.cumsum(V) - 0.5 * V) / (summary["L_h"] if summary["L_h"] else 1.0)
        ax1.plot(x, result.pressure[i], label=time_title(result.t[i], units["time"]))
        strain = np.asarray(result.volume[i]) / np.asarray(result.grown_volume[i]) - 1.0
        growth = np.maximum(strain - tissue.eps_star, 0.0) / tissue.tau
        ax2.plot(x, growth, label=time_title(result.t[i], units["time"]))
    ax1.set_xlabel("position / L_h")
    ax1.set_ylabel(labelled("turgor pressure p", unit(units, "pressure")))
    ax1.set_title(f"{scene['name']}: {number_text(summary['cells_per_L_h'], 3)} cells per L_h")
    ax2.set_xlabel("position / L_h")
    ax2.set_ylabel(labelled("growth rate (eps - eps*)_+ / tau", unit(units, "rate")))
    ax1.legend(fontsize=8)
    return save_figure(fig, png)
