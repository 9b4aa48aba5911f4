"""Adapter of ``model = "sphere"``: the growing hollow sphere of paper Fig. 8(b)
(:meth:`continuum.Sphere.simulate`)."""
from __future__ import annotations

import numpy as np

from cellnet.app.outcome import SOLVE_ERRORS, Outcome, caught
from cellnet.app.schema import (NONNEGATIVE, POSITIVE, SceneError, choice, integer, model_error,
                      number, output_table, output_times_of, run_table)

SPHERE_FIELDS = ("r", "p", "pi", "psi", "t_r", "t_theta", "T_r", "T_theta", "alpha_r",
                 "alpha_theta", "gamma_r", "gamma_theta")
_DESCRIPTIONS = {"r": ("L_h", "current cell-centre radius"), "p": ("mu", "turgor pressure"),
                 "pi": ("mu", "osmotic pressure"), "psi": ("mu", "water potential"),
                 "t_r": ("mu", "radial partial stress"),
                 "t_theta": ("mu", "hoop partial stress"),
                 "T_r": ("mu", "total radial stress t_r - p"),
                 "T_theta": ("mu", "total hoop stress t_theta - p"),
                 "alpha_r": ("1", "radial elastic stretch"),
                 "alpha_theta": ("1", "hoop elastic stretch"),
                 "gamma_r": ("1", "radial growth stretch"),
                 "gamma_theta": ("1", "hoop growth stretch")}

SCHEMA = {
    "sphere": {"A": (number(*POSITIVE), 0.03),
               "B": (number(*POSITIVE), 0.1),
               "pi_a": (number(*NONNEGATIVE), 0.2),
               "psi_a": (number(), 0.0),
               "k_b": (number(">= 0", lambda x: x >= 0, allow_inf=True), 0.5),
               "psi_ev": (number(), 0.0),
               "alpha_star": (number(*POSITIVE), 1.0),
               "mu": (number(*POSITIVE), 1.0),
               "lam": (number(*NONNEGATIVE), 1.0),
               "D": (number(*POSITIVE), 1.0),
               "tau_r": (number("> 0 (inf: no radial growth)", lambda x: x > 0,
                                allow_inf=True), 1.0),
               "tau_theta": (number("> 0 (inf: no hoop growth)", lambda x: x > 0,
                                    allow_inf=True), 1.0),
               "osmolytes": (choice("quasi-steady", "transient"), "quasi-steady"),
               "N": (integer("an integer >= 4", lambda x: x >= 4), 24),
               "initial": (choice("elastic", "uniform"), "elastic"),
               "method": (choice("rodas4", "nested", "BDF", "Radau", "LSODA"), "rodas4")},
    "run": run_table(t_end=80.0, n_output=81),
    "output": output_table(SPHERE_FIELDS, ["r", "p", "pi", "psi", "T_r", "T_theta"]),
}


def cross_check(given, out):
    """The outer radius exceeds the inner one."""
    s = out["sphere"]
    if not s["B"] > s["A"]:
        raise SceneError("sphere.B", f"expected > sphere.A ({s['A']}): the outer radius "
                                     f"exceeds the inner one, got {s['B']}")


def simulated_time(scene):
    """The end of the simulated time span (``run.t_end``, ``tau``)."""
    return scene["run"]["t_end"]


def build(scene):
    """The :class:`continuum.Sphere` of the scene."""
    from continuum.sphere import Sphere

    c = {k: v for k, v in scene["sphere"].items() if k not in ("N", "initial", "method")}
    try:
        return Sphere(c.pop("A"), c.pop("B"), **c)
    except ValueError as exc:
        raise model_error(exc, "sphere") from exc


def compute(scene, sph, context):
    """Run the shell; a RuntimeWarning of the run (water balance) makes it a failure."""
    from cellnet.numerics.errors import IntegrationError

    c, r = scene["sphere"], scene["run"]
    times = output_times_of(scene)
    stop = None
    try:
        res, warned = caught(lambda: sph.simulate((0.0, r["t_end"]), t_eval=times,
                                                  rtol=r["rtol"], N=c["N"],
                                                  initial=c["initial"], method=c["method"],
                                                  callbacks=context.callbacks))
    except IntegrationError as exc:  # stopped by a tracker: the outputs so far
        res, warned, stop = exc.partial, [], str(exc)
    except SOLVE_ERRORS as exc:
        return Outcome("sphere", False, f"sphere run failed: {exc}", {}, None)
    ok = stop is None and len(res.t) == len(times) and not warned
    message = stop or "; ".join(warned) or ("reached the end of t_span" if ok else
                                            "stopped early")
    summary = {"t_end": float(res.t[-1]), "outer_radius0": float(res.outer_radius[0]),
               "outer_radius": float(res.outer_radius[-1]),
               "inner_radius": float(res.inner_radius[-1]),
               "outer_pressure0": float(res.p[0, -1]), "outer_pressure": float(res.p[-1, -1]),
               "water_balance_error": float(res.water_balance_error()),
               "osmolyte_balance_error": float(res.osmolyte_balance_error())}
    return Outcome("sphere", ok, message, summary, res)


def datasets(scene, outcome, stored):
    """Output times, material radii, the asked profiles (time, cell), radii and water; named
    dimensions ``time`` (its coordinate the output times) and ``cell``."""
    res = outcome.result
    if res is None:
        return {}, {}
    out = {"t": (res.t, "tau", "output time", True, ("time",)),
           "time": (res.t, "tau", "output time", True, ("time",)),
           "R": (res.R, "L_h", "material cell-centre radii, inner to outer", False,
                 ("cell",))}
    for name in scene["output"]["fields"]:
        units, desc = _DESCRIPTIONS[name]
        out[name] = (getattr(res, name), units, desc + " (time, cell)", True,
                     ("time", "cell"))
    for name, units, desc in (("inner_radius", "L_h", "inner radius a(t)"),
                              ("outer_radius", "L_h", "outer radius b(t)"),
                              ("volume", "L_h^3", "shell (water) volume"),
                              ("water_in", "L_h^3", "cumulative water inflow at a"),
                              ("water_out", "L_h^3", "cumulative water outflow at b")):
        out[name] = (getattr(res, name), units, desc, True, ("time",))
    return out, {"scalars": dict(outcome.summary)}


def final_profiles(result):
    """Turgor (mu) and current cell-centre radii ``r`` (L_h), inner to outer, last time."""
    return {"pressure": np.asarray(result.p[-1], dtype=float),
            "volume": np.asarray(result.r[-1], dtype=float)}


def plot(data, png):
    """Turgor profiles at six times and the inner and outer radii over time."""
    from cellnet.app.plots import save_figure, six_times, two_panels

    if "t" not in data or data["t"].size == 0 or "p" not in data:
        return False
    t = data["t"]
    fig, (ax1, ax2) = two_panels()
    x = data["r"] if "r" in data else np.broadcast_to(data["R"], data["p"].shape)
    for i in six_times(t.size):
        ax1.plot(x[i], data["p"][i], "o-", ms=2, label=f"t = {t[i]:.3g}")
    ax1.set(xlabel="r (L_h)" if "r" in data else "R (L_h)", ylabel="turgor p (mu)",
            title="hollow sphere")
    ax1.legend(fontsize=8)
    ax2.plot(t, data["outer_radius"], label="outer radius b")
    ax2.plot(t, data["inner_radius"], label="inner radius a")
    ax2.set(xlabel="time (tau)", ylabel="radius (L_h)")
    ax2.legend(fontsize=8)
    return save_figure(fig, png)
