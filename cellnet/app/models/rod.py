"""Adapter of ``model = "rod"``: the continuum rod :class:`continuum.Rod` (paper Sec. 3),
nondimensional (lengths in ``L_h``, time in ``tau``, pressure in ``E0``)."""
from __future__ import annotations

import inspect

import numpy as np

from cellnet.app.outcome import Outcome
from cellnet.app.schema import (AT_LEAST_2, NONNEGATIVE, POSITIVE, SceneError, boundary, choice,
                      field_value, model_error, numbers, output_table, output_times_of,
                      run_table)

ROD_FIELDS = ("p", "eps", "s", "v")
_DESCRIPTIONS = {"p": ("E0", "pressure p"), "eps": ("1", "elastic strain l/g - 1"),
                 "s": ("L_h", "current cell-centre positions"),
                 "v": ("L_h/tau", "velocity of the cell centres")}

SCHEMA = {
    "rod": {"domain": (numbers("a list of 2 finite numbers [S0_min, S0_max]", length=2),
                       [-10.0, 10.0]),
            "n_cells": (AT_LEAST_2, 200),
            "growth": (choice("linear", "green"), "linear"),
            "hydraulics": (choice("eulerian", "cellular"), "eulerian"),
            "left": (boundary(), "no-flux"),
            "right": (boundary(), "no-flux")},
    "parameters": {"stiffness": (field_value(*POSITIVE, one_dimensional=True), 1.0),
                   "permeability": (field_value(*POSITIVE, one_dimensional=True), 1.0),
                   "k": (field_value(*NONNEGATIVE, one_dimensional=True), 1.0),
                   "p_star": (field_value(one_dimensional=True), 0.1),
                   "eps_star": (field_value(*NONNEGATIVE, one_dimensional=True), 0.1)},
    "run": dict(run_table(t_end=3.0, n_output=11, strain0=0.1),
                method=(choice("rodas4", "BDF", "Radau", "LSODA"), "rodas4")),
    "output": output_table(ROD_FIELDS),
}


def cross_check(given, out):
    """The domain is an increasing pair."""
    a, b = out["rod"]["domain"]
    if not b > a:
        raise SceneError("rod.domain", f"expected S0_min < S0_max, got {[a, b]}")


def simulated_time(scene):
    """The end of the simulated time span (``run.t_end``, ``tau``)."""
    return scene["run"]["t_end"]


def _boundary(spec):
    """A validated boundary table as :class:`continuum.Rod` takes it."""
    if spec == "no-flux":
        return "no-flux"
    if spec["type"] == "dirichlet":
        return ("dirichlet", spec["psi"])
    return ("robin", spec["coefficient"], spec["psi"])


def build(scene):
    """The :class:`continuum.Rod` of the scene (fields of ``S0``)."""
    from continuum.rod import Rod

    from cellnet.app.schema import make_field

    r, p = scene["rod"], scene["parameters"]
    try:
        return Rod(domain=tuple(r["domain"]), n_cells=r["n_cells"],
                   stiffness=make_field(p["stiffness"]),
                   permeability=make_field(p["permeability"]), k=make_field(p["k"]),
                   p_star=make_field(p["p_star"]), eps_star=make_field(p["eps_star"]),
                   growth=r["growth"], hydraulics=r["hydraulics"],
                   left=_boundary(r["left"]), right=_boundary(r["right"]))
    except ValueError as exc:
        name = str(exc).partition(":")[0]
        table = "rod" if name in ("domain", "n_cells", "left", "right", "faces",
                                  "reference") else "parameters"
        raise model_error(exc, table) from exc


def _summary(res):
    """Scalars of a rod run at its last output time (NaN without one)."""
    summary = {"t_end": float(res.t[-1]) if res is not None and len(res.t) else float("nan")}
    if res is not None and len(res.t):
        p = res.p[-1]
        summary.update(length=float(res.length[-1]), length0=float(res.length[0]),
                       min_pressure=float(p.min()), max_pressure=float(p.max()),
                       pressure_left=float(p[0]), pressure_right=float(p[-1]),
                       water_balance_error=float(res.stats.get("water_balance_error", 0)))
    return summary


def compute(scene, rod, context):
    """Run the rod; a numerical failure keeps the partial result. The trackers go to
    ``Rod.simulate(callbacks=...)`` where it takes them, else the progress line to its
    ``progress`` argument."""
    from continuum.rod import RodIntegrationError

    r = scene["run"]
    ok, message = True, "reached the end of t_span"
    if "callbacks" in inspect.signature(rod.simulate).parameters:
        follow = {"callbacks": context.callbacks}  # the progress tracker is among them
    else:
        follow = {"progress": context.progress}
    try:
        res = rod.simulate((0.0, r["t_end"]), strain0=r["strain0"], rtol=r["rtol"],
                           t_eval=output_times_of(scene), method=r["method"], **follow)
    except RodIntegrationError as exc:
        res, ok, message = exc.partial, False, str(exc)
    return Outcome("rod", ok, message, _summary(res), res)


def datasets(scene, outcome, stored):
    """Output times, material centres and faces, and the asked fields (time, cell); named
    dimensions ``time`` (its coordinate the output times), ``cell`` and ``face``."""
    res, out = outcome.result, {}
    if res is not None:
        out["t"] = (res.t, "tau", "output time", True, ("time",))
        out["time"] = (res.t, "tau", "output time", True, ("time",))
        out["S0"] = (res.S0, "L_h", "material cell centres", False, ("cell",))
        out["faces0"] = (res.faces0, "L_h", "material cell faces", False, ("face",))
        for name in scene["output"]["fields"]:
            out[name] = (getattr(res, name), *_DESCRIPTIONS[name], True, ("time", "cell"))
    return out, {}


def final_profiles(result):
    """The last pressure ``p`` (E0) and current cell lengths (L_h) per material cell."""
    return {"pressure": np.asarray(result.p[-1], dtype=float),
            "volume": np.asarray(result.cell_length[-1], dtype=float)}


def plot(data, png):
    """Profiles at six times and the space-time map of ``p`` (or ``eps``, ``v``)."""
    from cellnet.app.plots import save_figure, six_times, two_panels

    if "t" not in data or data["t"].size == 0:
        return False
    t = data["t"]
    yname = next((n for n in ("p", "eps", "v") if n in data), None)
    if yname is None:
        return False
    y = data[yname]
    fig, (ax1, ax2) = two_panels(4)
    x = data["s"] if "s" in data else np.broadcast_to(data["S0"], y.shape)
    from cellnet.io.drawing import add_colorbar, colour_range, time_title

    scale = {"p": " (E0)", "s": " (L_h)", "v": " (L_h/tau)"}.get(yname, "")
    for i in six_times(t.size):
        ax1.plot(x[i], y[i], label=time_title(t[i]) + " tau")
    ax1.set(xlabel="s (L_h)" if "s" in data else "S0 (L_h)", ylabel=yname + scale)
    ax1.legend(fontsize=8)
    lo, hi, uniform = colour_range(y)
    mesh = ax2.pcolormesh(data["S0"], t, y, shading="auto", vmin=lo, vmax=hi)
    ax2.set(xlabel="S0 (L_h)", ylabel="time (tau)", title=yname)
    add_colorbar(mesh, ax2, yname + scale, uniform=uniform)
    return save_figure(fig, png)
