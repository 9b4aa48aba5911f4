"""Adapter of ``model = "comparison"``: a discrete-vs-continuum validity study
(:func:`homogenisation.compare.run_validity_study`); its tables and figures go to the run's
``*_study`` folder, its table and fitted orders into the run file."""
from __future__ import annotations

import os

import numpy as np

from cellnet.app.outcome import Outcome
from cellnet.app.schema import (NONNEGATIVE, POSITIVE, SceneError, boolean, choice, field_names,
                      integer, number, numbers, optional)

NO_SWEEP = "not available for model 'comparison' (a validity study is its own sweep)"

def _field_studies():
    """The names of the 2D and 3D field studies (``study = "field"``, knob ``studies``)."""
    from homogenisation.field_validity import STUDIES, STUDIES_3D

    return list(STUDIES) + list(STUDIES_3D)


def _text(key, v):
    if not isinstance(v, str) or not v:
        raise SceneError(key, f"expected a built-in scene name or a TOML file, got {v!r}")
    return v


_text.optional = True

def _studies():
    from homogenisation.studies import STUDIES

    return STUDIES


_POSITIVE_LIST = numbers("a non-empty list of numbers > 0", lambda x: x > 0)

#: The checker of each knob a scene may set (the table of studies,
#: :data:`homogenisation.studies.STUDIES`, says which study takes which knob; knobs that
#: take Python objects, a cylinder or a stiffness function, are set from Python only)
KNOB_CHECKS = {
    "etas": optional(numbers("a non-empty list of numbers in [0, 1)", lambda x: 0 <= x < 1)),
    "hs": optional(_POSITIVE_LIST),
    "k": optional(number(*POSITIVE)),
    "p_star": optional(number(*NONNEGATIVE)),
    "eps_star": optional(number(*NONNEGATIVE)),
    "half_length": optional(number(*POSITIVE)),
    "eta": optional(number("in [0, 1)", lambda x: 0 <= x < 1)),
    "sigma": optional(number(*POSITIVE)),
    "s_max": optional(number(*POSITIVE)),
    "ratios": optional(_POSITIVE_LIST),
    "radius": optional(number(*POSITIVE)),
    "q": optional(number(*POSITIVE)),
    "p_a": optional(number()),
    "rims": optional(field_names(("cut", "wall"))),
    # study = "tissue": the user's own chain or network scene (its network and stiffness
    # field) against the 1D continuum along ``axis``
    "tissue": _text,
    "axis": optional(integer("an integer >= 0", lambda x: x >= 0)),
    "K": optional(number(*POSITIVE)),
    "n_continuum": optional(integer("an integer >= 100", lambda x: x >= 100)),
    "lh_values": optional(_POSITIVE_LIST),
    "studies": optional(lambda key, v: field_names(_field_studies())(key, v)),
    "seeds": optional(integer("an integer >= 1", lambda x: x >= 1)),
    "n": optional(integer("an integer >= 2", lambda x: x >= 2)),
    "dim": optional(choice(2, 3)),
}

def _study(key, v):
    """A study of the table of studies (read when a scene names one: importing this adapter
    loads no homogenisation)."""
    return choice(*_studies())(key, v)


SCHEMA = {
    "comparison": dict({"study": (_study, "competition"), "quick": (boolean(), True)},
                       **{knob: (check, None) for knob, check in KNOB_CHECKS.items()}),
}


def study_knobs(study):
    """The knobs ``study`` takes from the ``[comparison]`` table: its knobs in the table of
    studies that a scene can set (:data:`KNOB_CHECKS`)."""
    return tuple(k for k in _studies()[study].knobs if k in KNOB_CHECKS)


def cross_check(given, out):
    """``p* >= eps*`` when both are given; only the study's own knobs; a tissue for the
    ``tissue`` study; a description of its own when none is given."""
    c = out["comparison"]
    if c.get("p_star") is not None and c.get("eps_star") is not None \
            and c["p_star"] < c["eps_star"]:
        raise SceneError("comparison.p_star", f"expected >= comparison.eps_star "
                                              f"({c['eps_star']}), got {c['p_star']}")
    study = c["study"]
    knobs = study_knobs(study)
    for key in (given.get("comparison") or {}):
        if key not in ("study", "quick") + knobs:
            raise SceneError(f"comparison.{key}", f"not used by study {study!r} (its keys: "
                                                  f"{', '.join(knobs)})")
    if study == "tissue" and not c.get("tissue"):
        raise SceneError("comparison.tissue", "the 'tissue' study needs a chain or network "
                                              "scene (a built-in name or a TOML file)")
    if "description" not in given:
        out["description"] = f"validity study '{study}': " + _studies()[study].help


def _tissue_of(scene):
    """The :class:`cellnet.Tissue` of the chain or network scene a tissue study names."""
    from cellnet.app.validate import load_scene

    name = scene["comparison"]["tissue"]
    base = os.path.dirname(scene["source"]) if scene.get("source") else "."
    path = name if os.path.isabs(name) or not os.path.exists(os.path.join(base, name)) \
        else os.path.join(base, name)
    try:
        sub, tissue = load_scene(path, prepared=True)  # built once
    except SceneError as exc:
        raise SceneError(f"comparison.tissue: {exc.key}", exc.message) from exc
    if sub["model"] not in ("chain", "network"):
        raise SceneError("comparison.tissue", f"expected a chain or network scene, got "
                                              f"model {sub['model']!r}")
    return tissue


def simulated_time(scene):
    """None: a study has no single simulated time."""
    return None


def compute(scene, prepared, context):
    """Run the study into ``context.out_dir``; the summary holds its fitted orders."""
    from homogenisation.compare import run_validity_study

    c = dict(scene["comparison"])
    study, quick = c.pop("study"), c.pop("quick")
    params = {k: v for k, v in c.items() if v is not None and k in study_knobs(study)}
    if study == "tissue":
        params["tissue"] = _tissue_of(scene)
        quick = False
    try:
        report = run_validity_study(study, out_dir=context.out_dir, quick=quick, **params)
    except ValueError as exc:  # a tissue the study cannot compare, said by the study
        raise SceneError("comparison", str(exc)) from exc
    summary = {}
    for row in report.get("orders") or report.get("summaries", []):
        label = ",".join(f"{key}={row[key]}" for key in ("eta", "rim")
                         if row.get(key) is not None)
        for k, v in row.items():
            if k.startswith("order_") and isinstance(v, (int, float)):
                summary[f"{label}:{k}" if label else k] = float(v)
    return Outcome("comparison", True, "study finished", summary, report)


def datasets(scene, outcome, stored):
    """The study's table and orders, one dataset per column (named dimension ``row`` in each
    group); the files it wrote."""
    report, out = outcome.result, {}
    orders = report.get("orders") or report.get("summaries", [])  # field: a summary a study
    for group, rows in (("table", report["rows"]), ("orders", orders)):
        columns = list(dict.fromkeys(col for row in rows for col in row))
        for col in columns:
            values = [row.get(col) for row in rows]
            if all(isinstance(v, (int, float, np.number)) or v is None for v in values):
                data = np.array([np.nan if v is None else v for v in values], dtype=float)
            else:
                data = np.array([str(v) for v in values], dtype="S")
            meaning = report.get("columns", {}).get(col, f"{group} column {col}")
            out[f"{group}/{col}"] = (data, "", meaning, False, ("row",))
    stored["files"] = [os.fspath(f) for f in report["files"]]
    stored["summary_lines"] = list(report.get("summary", []) + report.get("answers", []))
    return out, {}


def summary_lines(scene, outcome):
    """The study's answer in words: the error per cell size, then the fitted orders."""
    lines = list(outcome.result.get("summary", []) + outcome.result.get("answers", []))
    if outcome.result.get("files"):
        folder = os.path.dirname(os.path.abspath(os.fspath(outcome.result["files"][0])))
        lines.append(f"tables, figures  {folder} (column meanings in *_columns.csv)")
    return lines


def convergence_figure(data):
    """The figure of a stored study: each error against the cell size on log-log axes, one
    line per series (``eta`` of the competition, ``rim`` of the disc), labelled with the
    series and the fitted slope over the three finest sizes. None if nothing to draw."""
    from homogenisation.compare import fitted_order

    from cellnet.app.plots import pyplot

    xname = "h" if "table/h" in data else "l_over_a"  # disc study: l over the radius
    if f"table/{xname}" not in data:
        return None
    h = np.asarray(data[f"table/{xname}"], dtype=float)
    series_key = next((k for k in ("eta", "rim") if f"table/{k}" in data), None)
    series = data[f"table/{series_key}"] if series_key else np.zeros(h.size)
    labels = [v.decode() if isinstance(v, bytes) else v for v in series]
    errors = [n for n, v in data.items() if n.startswith("table/") and
              n[len("table/"):].startswith("err") and v.dtype.kind == "f"]
    if not errors:
        return None
    fig, ax = pyplot().subplots(figsize=(6.4, 4.8), constrained_layout=True)
    for name in errors:
        col = name[len("table/"):]
        values = np.asarray(data[name], dtype=float)
        for value in dict.fromkeys(labels):  # one line per series, in order of appearance
            sel = np.array([lab == value for lab in labels])
            sel &= np.isfinite(values) & (values > 0)
            if sel.sum() < 1:
                continue
            order = np.argsort(h[sel])
            slope = fitted_order(h[sel], values[sel])
            series_text = f"{series_key} = {value:g}, " if series_key == "eta" else (
                f"{series_key} = {value}, " if series_key else "")
            ax.loglog(h[sel][order], values[sel][order], "o-",
                      label=f"{col}: {series_text}slope {slope:.2f}")
    study = "disc" if xname == "l_over_a" else ("tip" if "table/err_p" in data else
                                                "competition")
    ylabel = {"competition": "error / pressure drop across the step",
              "disc": "error / pressure drop q a^2 / 4K",
              "tip": "relative error (pressure: / max |p - p*|)"}[study]
    ax.set(xlabel="cell size l / L_h" if xname == "h" else "cell size l / a", ylabel=ylabel,
           title="discrete vs continuum (slope: fitted order, three finest sizes)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def plot(data, png):
    """The convergence figure (:func:`convergence_figure`) into ``png``."""
    from cellnet.app.plots import save_figure

    fig = convergence_figure(data)
    return False if fig is None else save_figure(fig, png)
