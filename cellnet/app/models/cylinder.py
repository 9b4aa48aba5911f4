"""Adapter of ``model = "cylinder"``: the stem of paper Sec. 4, steady
(:meth:`continuum.Cylinder.steady`, optionally with :func:`continuum.steady_map` over an
``(A, dtau)`` grid) or growing (``dynamic = true``, :meth:`continuum.Cylinder.simulate`).

Output times of a dynamic cylinder: by default the fewest at most
:data:`CYLINDER_MAX_OUTPUT_STEP` apart (``n_output`` sets them). ``Cylinder.simulate`` steps
to every output time and keeps its water ledger in the loop, so coarser ones are as exact.
"""
from __future__ import annotations

import math

import numpy as np

from cellnet.app.outcome import SOLVE_ERRORS, Outcome, caught
from cellnet.app.schema import (AT_LEAST_2, NONNEGATIVE, POSITIVE, POSITIVE_LIST, RTOL, SceneError,
                      boolean, field_names, integer, model_error, number, numbers, optional)

CYLINDER_FIELDS = ("R", "r", "p", "t_r", "t_theta", "t_z", "T_z")
CYLINDER_MAX_OUTPUT_STEP = 0.1
DYNAMIC_KEYS = ("t_end", "n_output", "N", "tau_r", "tau_theta", "rtol")
_DYNAMIC_DEFAULTS = (("t_end", 30.0), ("N", 12), ("tau_r", 10.0), ("tau_theta", 10.0),
                     ("rtol", 1e-6))
_TOL = number("in [1e-14, 1e-2]", lambda x: 1e-14 <= x <= 1e-2)
_DESCRIPTIONS = {"R": ("L_h", "material radius, axis to surface"),
                 "r": ("L_h", "current radius"), "p": ("mu", "turgor pressure"),
                 "t_r": ("mu", "radial partial stress"),
                 "t_theta": ("mu", "hoop partial stress"),
                 "t_z": ("mu", "axial partial stress"),
                 "T_z": ("mu", "total axial stress t_z - p")}

SCHEMA = {
    "cylinder": {"A": (number(*POSITIVE), 1.0),
                 "dtau": (number("> -1", lambda x: x > -1), 0.5),
                 "p_a": (number(), 0.3),
                 "mu": (number(*POSITIVE), 1.0),
                 "lam": (number(*NONNEGATIVE), 1.0),
                 "alpha_star": (number(*POSITIVE), 1.0),
                 "xi_f": (number(), 0.0),
                 "n_points": (AT_LEAST_2, 101),
                 "tol": (_TOL, 1e-10),
                 "dynamic": (boolean(), False),
                 "t_end": (optional(number(*POSITIVE)), None),
                 "n_output": (optional(AT_LEAST_2), None),
                 "N": (optional(integer("an integer >= 4", lambda x: x >= 4)), None),
                 "tau_r": (optional(number("> 0 (inf: no radial growth)", lambda x: x > 0,
                                           allow_inf=True)), None),
                 "tau_theta": (optional(number("> 0 (inf: no hoop growth)", lambda x: x > 0,
                                               allow_inf=True)), None),
                 "rtol": (optional(RTOL), None)},
    "map": {"A": (POSITIVE_LIST, None),
            "dtau": (numbers("a non-empty list of numbers > -1", lambda x: x > -1), None),
            "processes": (integer("an integer >= 1", lambda x: x >= 1), 1),
            "tol": (_TOL, 1e-8)},
    "output": {"fields": (field_names(CYLINDER_FIELDS), list(CYLINDER_FIELDS))},
}
OPTIONAL_TABLES = ("map",)


def output_count(c):
    """The number of uniform output times on ``[0, t_end]`` of a dynamic ``[cylinder]``
    table: its ``n_output``, else the fewest at most ``CYLINDER_MAX_OUTPUT_STEP`` apart.

    The default is derived here, not stored in the completed scene, so that each point of a
    sweep over ``cylinder.t_end`` gets its own.
    """
    if c.get("n_output") is not None:
        return c["n_output"]
    return int(math.ceil(c["t_end"] / CYLINDER_MAX_OUTPUT_STEP - 1e-9)) + 1


def _check_dynamic(out):
    """A dynamic stem: no map, the dynamic defaults."""
    c = out["cylinder"]
    if "map" in out:
        raise SceneError("map", "expected no [map] with cylinder.dynamic = true (the map is "
                                "of steady solutions)")
    for sub, default in _DYNAMIC_DEFAULTS:
        c.setdefault(sub, default)


def cross_check(given, out):
    """Dynamic keys only with ``dynamic = true`` (then their defaults, no map); a map needs
    both lists."""
    c = out["cylinder"]
    if not c["dynamic"]:
        for sub in DYNAMIC_KEYS:
            if sub in c:
                raise SceneError(f"cylinder.{sub}", "used only with cylinder.dynamic = true "
                                                    "(the steady stem has no time)")
    else:
        _check_dynamic(out)
    if "map" in out:
        for sub in ("A", "dtau"):
            if sub not in out["map"]:
                raise SceneError(f"map.{sub}", "missing (a [map] needs the lists A and dtau)")


def check_sweep(name, scene):
    """The points of a sweep are all steady or all dynamic."""
    sub = name.partition(".")[2]
    if sub == "dynamic":
        raise SceneError(f"sweep.{name}", "not available: the points of a sweep are all "
                                          "steady or all dynamic (set cylinder.dynamic in "
                                          "the scene)")
    if sub in DYNAMIC_KEYS and not scene["cylinder"]["dynamic"]:
        raise SceneError(f"sweep.{name}", "used only with cylinder.dynamic = true (the "
                                          "steady stem has no time)")


def simulated_time(scene):
    """``cylinder.t_end`` of a dynamic stem (``tau0``); None for the steady one."""
    c = scene["cylinder"]
    return c["t_end"] if c["dynamic"] else None


def build(scene):
    """The :class:`continuum.Cylinder` of the scene."""
    from continuum.cylinder import Cylinder

    c = scene["cylinder"]
    growth = {k: c[k] for k in ("tau_r", "tau_theta") if k in c}
    try:
        return Cylinder(c["A"], c["dtau"], p_a=c["p_a"], mu=c["mu"], lam=c["lam"],
                        alpha_star=c["alpha_star"], xi_f=c["xi_f"], **growth)
    except ValueError as exc:
        raise model_error(exc, "cylinder") from exc


def _steady_map(scene):
    """The :func:`continuum.steady_map` of the scene's ``[map]`` grid."""
    from continuum.cylinder import steady_map

    c, m = scene["cylinder"], scene["map"]
    return steady_map(m["A"], m["dtau"], processes=m["processes"], tol=m["tol"],
                      p_a=c["p_a"], mu=c["mu"], lam=c["lam"], alpha_star=c["alpha_star"],
                      xi_f=c["xi_f"])


def _compute_steady(scene, cyl):
    """The steady solution, its scalars and (with ``[map]``) the map."""
    c = scene["cylinder"]
    try:
        st = cyl.steady(tol=c["tol"], n_points=c["n_points"])
    except SOLVE_ERRORS as exc:
        return Outcome("cylinder", False, f"steady solve failed: {exc}", {}, None)
    summary = {name: float(getattr(st, name)) for name in
               ("zeta_dot", "a", "mean_pressure", "central_pressure", "M_z", "M_z0")}
    summary["delta_T_z"] = float(st.delta_T_z)
    extra = {}
    if "map" in scene:
        extra["map"] = cmap = _steady_map(scene)
        summary["map_failed_points"] = len(cmap.messages)
    return Outcome("cylinder", True, "steady solution found", summary, st, extra=extra)


def _compute_dynamic(scene, cyl, callbacks):
    """The growing stem; a RuntimeWarning of the run makes it a failure."""
    from cellnet.numerics.errors import IntegrationError

    c = scene["cylinder"]
    times = np.linspace(0.0, c["t_end"], output_count(c))
    stop = None
    try:
        res, warned = caught(lambda: cyl.simulate((0.0, c["t_end"]), N=c["N"], t_eval=times,
                                                  rtol=c["rtol"], callbacks=callbacks))
    except IntegrationError as exc:  # stopped by a tracker: the rows so far
        res, warned, stop = exc.partial, [], str(exc)
    except SOLVE_ERRORS as exc:
        return Outcome("cylinder", False, f"dynamic run failed: {exc}", {}, None)
    ok = stop is None and len(res.t) == len(times) and not warned
    message = stop or "; ".join(warned) or ("reached the end of t_span" if ok else
                                            str(res.stats.get("message", "stopped early")))
    summary = {"t_end": float(res.t[-1]), "a0": float(res.a[0]), "a": float(res.a[-1]),
               "zeta_dot": float(res.zeta_dot[-1]), "zeta": float(res.zeta[-1]),
               "mean_pressure": float(res.mean_pressure[-1]),
               "central_pressure": float(res.central_pressure[-1]),
               "water_balance_error": float(res.stats.get("water_balance_error", np.nan))}
    return Outcome("cylinder", ok, message, summary, res, extra={"dynamic": True})


def compute(scene, cyl, context):
    """The steady solution (and map), or the dynamic run; a failed solve gives a failed
    outcome with the reason."""
    if scene["cylinder"]["dynamic"]:
        return _compute_dynamic(scene, cyl, context.callbacks)
    return _compute_steady(scene, cyl)


def _dynamic_datasets(res, fields):
    """Datasets of a dynamic stem: profiles (time, node) and scalars over time (named
    dimensions ``time``, its coordinate the output times, and ``node``)."""
    out = {"t": (res.t, "tau0", "output time", True, ("time",)),
           "time": (res.t, "tau0", "output time", True, ("time",))}
    for name in fields:
        units, desc = _DESCRIPTIONS[name]
        if name == "R":
            out["R"] = (res.R, units, desc + " (collocation nodes)", False, ("node",))
        else:
            out[name] = (getattr(res, name), units, desc + " (time, node)", True,
                         ("time", "node"))
    for name, units, desc in (("a", "L_h", "surface radius"),
                              ("zeta", "1", "ln(l/L), the axial stretch"),
                              ("zeta_dot", "1/tau0", "relative elongation rate"),
                              ("mean_pressure", "mu", "cross-section mean turgor"),
                              ("central_pressure", "mu", "turgor on the axis"),
                              ("water", "L_h^2", "water volume per unit reference length"),
                              ("influx", "L_h^2/tau0", "surface water inflow rate per unit "
                                                       "reference length")):
        out[name] = (getattr(res, name), units, desc, True, ("time",))
    return out


def _map_datasets(cmap):
    """Datasets of a steady map over ``(dtau, A)``: the grid values are the coordinates of
    the named dimensions ``dtau_values`` and ``A_values``."""
    out = {"map/A_values": (cmap.A_values, "L_h", "reference radii", False, ("A_values",)),
           "map/dtau_values": (cmap.dtau_values, "tau0", "axial growth-time increments",
                               False, ("dtau_values",))}
    scales = {"delta_T_z": "mu", "zeta_dot": "1/tau0", "mean_pressure": "mu",
              "central_pressure": "mu", "M_z_ratio": "1", "a": "L_h", "inequality": "L_h^2"}
    for name, scale in scales.items():
        out[f"map/{name}"] = (getattr(cmap, name), scale, f"{name} over (dtau, A)", False,
                              ("dtau_values", "A_values"))
    return out


def datasets(scene, outcome, stored):
    """Profiles (steady: over the radius, named dimension ``node``; dynamic: time, node), the
    scalars, the map."""
    res, fields = outcome.result, scene["output"]["fields"]
    out, groups = {}, {}
    if outcome.extra.get("dynamic"):
        if res is not None:
            out = _dynamic_datasets(res, fields)
            groups["scalars"] = dict(outcome.summary)
        return out, groups
    if res is not None:
        for name in fields:
            out[name] = (getattr(res, name), *_DESCRIPTIONS[name], False, ("node",))
        groups["scalars"] = {k: v for k, v in outcome.summary.items()
                             if k != "map_failed_points"}
    if outcome.extra.get("map") is not None:
        out.update(_map_datasets(outcome.extra["map"]))
    return out, groups


def final_profiles(result):
    """Turgor (mu) and current radii ``r`` (L_h) on the nodes, axis to surface (a dynamic
    stem: its last output time)."""
    if np.ndim(result.p) == 2:
        pressure, volume = result.p[-1], result.r[-1]
    else:
        pressure, volume = result.p, result.r
    return {"pressure": np.asarray(pressure, dtype=float),
            "volume": np.asarray(volume, dtype=float)}


def _plot_dynamic(data, png):
    """Turgor and ``T_z`` profiles at six times, and the elongation rate."""
    from cellnet.app.plots import save_figure, six_times, two_panels

    t = data["t"]
    if t.size == 0 or "p" not in data:
        return False
    fig, (ax1, ax2) = two_panels()
    x = data["r"] if "r" in data else np.broadcast_to(data["R"], data["p"].shape)
    for i in six_times(t.size):
        line, = ax1.plot(x[i], data["p"][i], label=f"t = {t[i]:.3g}")
        if "T_z" in data:
            ax1.plot(x[i], data["T_z"][i], "--", color=line.get_color())
    ax1.set(xlabel="r (L_h)" if "r" in data else "R (L_h)",
            ylabel="p (solid), T_z (dashed) (mu)", title="growing stem")
    ax1.legend(fontsize=8)
    ax2.plot(t, data["zeta_dot"])
    ax2.set(xlabel="time (tau0)", ylabel="zeta_dot (1/tau0)", title="relative elongation rate")
    return save_figure(fig, png)


def _plot_steady(data, png):
    """Stress profiles of the steady stem (and its two maps)."""
    from cellnet.app.plots import pyplot, save_figure

    n_panels = 3 if "map/zeta_dot" in data else 1
    fig, axes = pyplot().subplots(1, n_panels, figsize=(5.5 * n_panels, 4.2),
                                  constrained_layout=True, squeeze=False)
    ax = axes[0, 0]
    R = data.get("R")
    for name in ("p", "t_r", "t_theta", "t_z", "T_z"):
        if name in data and R is not None:
            ax.plot(R, data[name], label=name)
    ax.set(xlabel="R (L_h)", ylabel="stress, pressure (mu)", title="steady stem")
    ax.legend(fontsize=8)
    if n_panels == 3:
        A, dtau = data["map/A_values"], data["map/dtau_values"]
        for ax, name, title in ((axes[0, 1], "delta_T_z", "T_z(A) - T_z(0)"),
                                (axes[0, 2], "M_z_ratio", "M_z / M_z^0")):
            mesh = ax.pcolormesh(A, dtau, data[f"map/{name}"], shading="auto")
            ax.set(xlabel="A (L_h)", ylabel="dtau (tau0)", title=title)
            fig.colorbar(mesh, ax=ax, label=title + (" (mu)" if name == "delta_T_z" else ""))
    return save_figure(fig, png)


def plot(data, png):
    """Steady: the stress profiles (and the maps); dynamic: turgor and ``T_z`` profiles at
    six times and the elongation rate."""
    if "t" in data:
        return _plot_dynamic(data, png)
    return _plot_steady(data, png)
