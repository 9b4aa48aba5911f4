"""Adapter of ``model = "comparison"``: a discrete-vs-continuum validity study
(:func:`homogenisation.compare.run_validity_study`); its tables and figures go to the run's
``*_study`` folder, its table and fitted orders into the run file."""
from __future__ import annotations

import os

import numpy as np

from ..outcome import Outcome
from ..schema import (NONNEGATIVE, POSITIVE, SceneError, boolean, choice, number, numbers,
                      optional)

NO_SWEEP = "not available for model 'comparison' (a validity study is its own sweep)"

SCHEMA = {
    "comparison": {"study": (choice("competition", "tip", "disc"), "competition"),
                   "quick": (boolean(), True),
                   "etas": (optional(numbers("a non-empty list of numbers in [0, 1)",
                                             lambda x: 0 <= x < 1)), None),
                   "hs": (optional(numbers("a non-empty list of numbers > 0",
                                           lambda x: x > 0)), None),
                   "k": (optional(number(*POSITIVE)), None),
                   "p_star": (optional(number(*NONNEGATIVE)), None),
                   "eps_star": (optional(number(*NONNEGATIVE)), None),
                   "half_length": (optional(number(*POSITIVE)), None)},
}


def cross_check(given, out):
    """``p* >= eps*`` when both are given."""
    c = out["comparison"]
    if c.get("p_star") is not None and c.get("eps_star") is not None \
            and c["p_star"] < c["eps_star"]:
        raise SceneError("comparison.p_star", f"expected >= comparison.eps_star "
                                              f"({c['eps_star']}), got {c['p_star']}")


def simulated_time(scene):
    """None: a study has no single simulated time."""
    return None


def compute(scene, prepared, context):
    """Run the study into ``context.out_dir``; the summary holds its fitted orders."""
    from homogenisation.compare import run_validity_study

    c = dict(scene["comparison"])
    study, quick = c.pop("study"), c.pop("quick")
    params = {k: v for k, v in c.items() if v is not None}
    report = run_validity_study(study, out_dir=context.out_dir, quick=quick, **params)
    summary = {}
    for row in report["orders"]:
        label = ",".join(f"{key}={row[key]}" for key in ("eta", "rim")
                         if row.get(key) is not None)
        for k, v in row.items():
            if k.startswith("order_") and isinstance(v, (int, float)):
                summary[f"{label}:{k}" if label else k] = float(v)
    return Outcome("comparison", True, "study finished", summary, report)


def datasets(scene, outcome, stored):
    """The study's table and orders, one dataset per column; the files it wrote."""
    report, out = outcome.result, {}
    for group, rows in (("table", report["rows"]), ("orders", report["orders"])):
        for col in rows[0] if rows else []:
            values = [row.get(col) for row in rows]
            if all(isinstance(v, (int, float, np.number)) or v is None for v in values):
                data = np.array([np.nan if v is None else v for v in values], dtype=float)
            else:
                data = np.array([str(v) for v in values], dtype="S")
            out[f"{group}/{col}"] = (data, "", f"{group} column {col}", False)
    stored["files"] = [os.fspath(f) for f in report["files"]]
    return out, {}


def plot(data, png):
    """Every error column against the cell size, log-log."""
    from ..plots import pyplot, save_figure

    xname = "h" if "table/h" in data else "l_over_a"  # disc study: l over the radius
    if f"table/{xname}" not in data:
        return False
    fig, ax = pyplot().subplots(figsize=(6, 4.5), constrained_layout=True)
    h = data[f"table/{xname}"]
    for name, values in data.items():
        if name.startswith("table/") and "err" in name and values.dtype.kind == "f":
            ok = np.isfinite(values) & (values > 0)
            if ok.any():
                ax.loglog(h[ok], values[ok], "o-", label=name[len("table/"):])
    ax.set(xlabel="l / L_h" if xname == "h" else "l / a", ylabel="error",
           title="discrete vs continuum")
    ax.legend(fontsize=7)
    return save_figure(fig, png)
