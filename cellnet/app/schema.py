"""The vocabulary of scene schemas: value checkers, fields, and the scene error.

A model's adapter describes its scene as ``table -> key -> (checker, default)``. A checker
takes ``(key, value)`` and returns the normalised value or raises :class:`SceneError` naming
the key (``table.key``) and what was expected; a default ``None`` means "absent unless
given". The checkers here are the ones every adapter shares; :func:`make_field` turns a
validated field table into the callable a model takes.
"""
from __future__ import annotations

import math

import numpy as np


from .checkers import (SceneError, bad, boolean, choice, integer, is_number,  # noqa: F401
                       number, numbers)
from .regions import (CELL_REGIONS, REGION_KEYS, check_region, per_wall, region_callable,
                      region_cell_values)


#: field tables: their keys and defaults (``None``: required)
FIELD_KEYS = {
    "step": {"axis": 0, "at": None, "left": None, "right": None},
    "exponential": {"axis": 0, "origin": 0.0, "base": None, "amplitude": None,
                    "length": None},
    "random": {"low": None, "high": None, "seed": 0},
}


def _field_table(key, v, expected, ok, one_dimensional):
    """The validated field table ``v`` (``{type = ...}``) of the parameter ``key``: a field
    of :data:`FIELD_KEYS` or a region (:mod:`cellnet.app.regions`)."""
    kind = v.get("type")
    if kind in REGION_KEYS:
        if one_dimensional:
            raise SceneError(f"{key}.type", f"expected one of {sorted(FIELD_KEYS)} (regions "
                                            f"are for 2D/3D tissues), got {kind!r}")
        return check_region(key, v, expected, ok)
    if kind not in FIELD_KEYS:
        raise SceneError(f"{key}.type", f"expected one of {sorted(FIELD_KEYS)} or a region "
                                        f"{sorted(REGION_KEYS)}, got {kind!r}")
    spec = FIELD_KEYS[kind]
    out = {"type": kind}
    for sub, x in v.items():
        if sub == "type":
            continue
        if sub not in spec:
            raise SceneError(f"{key}.{sub}", f"unknown key of a {kind!r} field "
                                             f"(expected {sorted(spec)})")
        if sub in ("axis", "seed"):
            out[sub] = integer("an integer >= 0", lambda a: a >= 0)(f"{key}.{sub}", x)
        else:
            out[sub] = number()(f"{key}.{sub}", x)
    for sub, default in spec.items():
        if sub not in out:
            if default is None:
                raise SceneError(f"{key}.{sub}", f"missing (a {kind!r} field needs "
                                                 f"{sorted(spec)})")
            out[sub] = default
    if one_dimensional and out.get("axis", 0) != 0:
        raise SceneError(f"{key}.axis", f"expected 0 (a rod has one axis), got {out['axis']}")
    if kind == "exponential" and out["length"] == 0:
        raise SceneError(f"{key}.length", "expected a nonzero number, got 0")
    if kind == "random" and not out["low"] <= out["high"]:
        raise SceneError(f"{key}.high", f"expected >= low ({out['low']}), got {out['high']}")
    for sub in ("left", "right", "low", "high"):  # exponentials: checked on use
        if sub in out and not ok(out[sub]):
            raise SceneError(f"{key}.{sub}", f"expected a number {expected}, got "
                                             f"{out[sub]!r}")
    return out


def _per_cell_list(key, v, what, expected, ok, allow_inf):
    """The validated per-cell list ``v`` of the parameter ``key``."""
    if not v:
        bad(key, what, v)
    out = []
    for i, x in enumerate(v):
        if not is_number(x) or math.isnan(x) or (math.isinf(x) and not allow_inf) \
                or not ok(float(x)):
            bad(f"{key}[{i}]", f"a number {expected}".strip(), x)
        out.append(float(x))
    return out


def field_value(expected="", ok=lambda x: True, allow_inf=False, one_dimensional=False):
    """A checker of a number, a list of numbers (per cell) or a field table ``{type = ...}``."""
    what = f"a number{' ' + expected if expected else ''}, a per-cell list or a field table " \
           "{type = 'step' | 'exponential' | 'random' | 'labels' | 'disc' | 'ball' | 'box' " \
           "| 'ellipse' | 'image', ...}"
    scalar = number(expected or "a finite number", ok, allow_inf)

    def check(key, v):
        if is_number(v):
            try:
                return scalar(key, v)
            except SceneError:
                bad(key, what, v)
        if isinstance(v, list):
            return _per_cell_list(key, v, what, expected, ok, allow_inf)
        if isinstance(v, dict):
            return _field_table(key, v, expected, ok, one_dimensional)
        bad(key, what, v)
    check.expected = what
    return check


def boundary():
    """A checker of a rod boundary condition: ``"no-flux"`` or a Dirichlet/Robin table."""
    def check(key, v):
        if v in ("no-flux",):
            return v
        if not isinstance(v, dict):
            bad(key, "'no-flux', {type = 'dirichlet', psi = ...} or {type = 'robin', "
                     "coefficient = ..., psi = ...}", v)
        kind = v.get("type")
        need = {"dirichlet": ("psi",), "robin": ("coefficient", "psi")}.get(kind)
        if need is None:
            raise SceneError(f"{key}.type", f"expected 'dirichlet' or 'robin', got {kind!r}")
        out = {"type": kind}
        for sub, x in v.items():
            if sub == "type":
                continue
            if sub not in need:
                raise SceneError(f"{key}.{sub}", f"unknown key of a {kind!r} boundary "
                                                 f"condition (expected {list(need)})")
            if sub == "coefficient":
                out[sub] = number(">= 0", lambda c: c >= 0, allow_inf=True)(f"{key}.{sub}", x)
            else:
                out[sub] = number()(f"{key}.{sub}", x)
        for sub in need:
            if sub not in out:
                raise SceneError(f"{key}.{sub}", f"missing (a {kind!r} condition needs "
                                                 f"{list(need)})")
        return out
    check.expected = ("'no-flux', {type = 'dirichlet', psi = ...} or {type = 'robin', "
                      "coefficient = ..., psi = ...}")
    return check


def field_names(options):
    """A checker of a non-empty list of distinct names from ``options``."""
    def check(key, v):
        if not isinstance(v, list) or not v or len(set(v)) != len(v):
            bad(key, f"a non-empty list of distinct names from {list(options)}", v)
        for i, name in enumerate(v):
            if name not in options:
                bad(f"{key}[{i}]", f"one of {list(options)}", name)
        return list(v)
    check.expected = f"a list of distinct names from {list(options)}"
    return check


def output_times():
    """A checker of ``[output] times``: a count >= 2 or a sorted list of times >= 0."""
    def check(key, v):
        if is_number(v) and isinstance(v, int):
            if v < 2:
                bad(key, "a count >= 2 or a non-empty sorted list of times", v)
            return int(v)
        out = numbers("a count >= 2 or a non-empty sorted list of times", lambda x: x >= 0)(
            key, v)
        if any(b < a for a, b in zip(out, out[1:])):
            bad(key, "times sorted in increasing order", v)
        return out
    check.expected = "a count >= 2 or a sorted list of times >= 0"
    return check


def optional(check):
    """``check`` marked optional (its key stays absent unless given)."""
    def opt(key, v):
        return check(key, v)
    opt.optional = True
    opt.expected = getattr(check, "expected", "")
    return opt


POSITIVE = ("> 0", lambda x: x > 0)
NONNEGATIVE = (">= 0", lambda x: x >= 0)
RTOL = number("in [1e-14, 1)", lambda x: 1e-14 <= x < 1)
STRAIN = number("> -1", lambda x: x > -1)
AT_LEAST_2 = integer("an integer >= 2", lambda x: x >= 2)
POSITIVE_LIST = numbers("a non-empty list of numbers > 0", lambda x: x > 0)
SOLVER_TOL = number("in [1e-14, 1e-2)", lambda x: 1e-14 <= x < 1e-2)


def run_table(t_end, n_output, strain0=None):
    """The ``[run]`` table of a time-dependent model: its keys with these defaults."""
    table = {"t_end": (number(*POSITIVE), t_end), "n_output": (AT_LEAST_2, n_output),
             "rtol": (RTOL, 1e-6)}
    if strain0 is not None:
        table["strain0"] = (STRAIN, strain0)
    return table


def output_table(names, default=None):
    """The ``[output]`` table: the stored ``fields`` (of ``names``) and ``times``."""
    return {"fields": (field_names(names), list(default or names)),
            "times": (optional(output_times()), None)}


def output_times_of(scene: dict) -> np.ndarray:
    """The output times of a scene: ``[output] times`` (a count or a list), else
    ``run.n_output`` uniform times on ``[0, run.t_end]``."""
    r = scene["run"]
    times = (scene.get("output") or {}).get("times")
    if times is None:
        times = r["n_output"]
    if isinstance(times, int):
        return np.linspace(0.0, r["t_end"], times)
    return np.asarray(times, dtype=float)


def _coordinate(positions, axis):
    pos = np.asarray(positions, dtype=float)
    return pos if pos.ndim == 1 else pos[:, axis]


def make_field(spec, network=None, key="parameters", walls=None):
    """A callable of positions ``(n, dim)`` (or material coordinates ``(n,)``) from a field
    table; a number or a list passes through as an array.

    Fields: ``step`` (``left`` where ``x[axis] < at``, else ``right``; ``f.interfaces`` holds
    ``(at,)``), ``exponential`` (``base + amplitude exp(-(x[axis] - origin)/length)``) and
    ``random`` (uniform on ``[low, high)``, reproducible through ``seed``); the geometric
    regions ``disc``, ``ball``, ``box``, ``ellipse`` (:mod:`cellnet.app.regions`). The
    regions of cells, ``labels`` and ``image``, need the tissue ``network`` and give the
    per-cell values (per wall, the mean of a wall's two cells, when ``walls``, the wall's
    cells ``(m, 2)``, are given); ``key`` names the parameter in errors.
    """
    if not isinstance(spec, dict):
        return np.asarray(spec, dtype=float) if isinstance(spec, list) else spec
    kind = spec["type"]
    if kind in CELL_REGIONS:
        if network is None:
            raise SceneError(f"{key}.type", f"a {kind!r} region needs a tissue of cells "
                                            "(the network and vertex models)")
        values = region_cell_values(spec, network, key)
        return values if walls is None else per_wall(values, walls)
    if kind in REGION_KEYS:
        coords = spec.get("centre", spec.get("low"))
        dim = getattr(network, "dim", None)
        if dim is not None and len(coords) != dim:
            raise SceneError(f"{key}.{'centre' if 'centre' in spec else 'low'}",
                             f"expected {dim} coordinates (the tissue is {dim}-D), got "
                             f"{coords}")
        return region_callable(spec)
    if kind == "step":
        def f(pos):
            return np.where(_coordinate(pos, spec["axis"]) < spec["at"], spec["left"],
                            spec["right"])
        f.interfaces = (spec["at"],)
    elif kind == "exponential":
        def f(pos):
            x = _coordinate(pos, spec["axis"])
            return spec["base"] + spec["amplitude"] * np.exp(-(x - spec["origin"])
                                                             / spec["length"])
    else:
        def f(pos):
            n = np.asarray(pos).shape[0]
            return np.random.default_rng(spec["seed"]).uniform(spec["low"], spec["high"], n)
    f.spec = spec
    return f


_PHYSICS_KEYS = {"growth", "osmolytes", "division"}


def model_error(exc, table="parameters"):
    """A model constructor's ``ValueError("name: ...")`` as a SceneError on ``table.name``."""
    name, _, message = str(exc).partition(": ")
    if name in _PHYSICS_KEYS:
        table = "physics"
    if name in ("strain0", "rtol"):
        table = "run"
    if name == "t_eval":
        return SceneError("output.times", message)
    return SceneError(f"{table}.{name}" if message else table, message or str(exc))


# ------------------------------------------------------------------------------------------
# tissue tables: the checkers of the library's tissue sources (cellnet.tissues.sources)
# ------------------------------------------------------------------------------------------

def source_checker(key):
    """The scene checker of one option of a tissue source (a
    :class:`cellnet.tissues.sources.Key`): its own check, the error a :class:`SceneError`
    naming the scene key."""
    def check(name, v):
        try:
            return key.check(v)
        except ValueError as exc:
            raise SceneError(name, str(exc)) from None
    check.expected = key.expected
    return check


def source_schema(kinds, default_kind):
    """A scene table ``{kind = ..., options}`` of the tissue sources ``kinds``: ``kind``
    and every option of those kinds (a value any of them takes, the default of the first
    kind that has it); :func:`complete_source` then checks the given options against the
    kind's own keys and keeps only those."""
    from cellnet.tissues.sources import SOURCES

    table, keys = {"kind": (choice(*kinds), default_kind)}, {}
    for kind in kinds:
        for key in SOURCES[kind].keys:
            keys.setdefault(key.name, []).append(key)
    for name, same in keys.items():
        distinct = [k for i, k in enumerate(same) if k not in same[:i]]
        checks = [source_checker(k) for k in distinct]

        def check(key, v, checks=checks):  # what any kind takes; its own kind's next
            for c in checks[1:]:
                try:
                    return c(key, v)
                except SceneError:
                    pass
            return checks[0](key, v)
        check.expected = " or ".join(dict.fromkeys(k.expected for k in distinct)) + \
            f" (kind {' or '.join(dict.fromkeys(k for k in kinds if name in SOURCES[k].names))})"
        table[name] = (check, same[0].default)
    return table


def complete_source(table, given, completed):
    """The options of a tissue table as its kind has them (``given``: the table as written,
    ``completed`` with the defaults of every kind): a given option of another kind, a bad
    value for this kind or a missing required option raise :class:`SceneError` on
    ``table.option``. Returns ``{kind, options}`` with the kind's own defaults."""
    from cellnet.tissues.sources import complete_options

    spec = dict(given or {}, kind=completed["kind"])
    try:
        return complete_options(spec)
    except ValueError as exc:
        raise model_error(exc, table) from exc


def build_source(table, spec, *, geometry=False, image=None):
    """The :class:`cellnet.CellNetwork` of a completed tissue table (``table`` names it in
    errors): a reader's or builder's ``ValueError("option: ...")`` becomes a
    :class:`SceneError` on ``table.option`` (a label image's other errors on
    ``table.path``, with the file named); ``image``: a label image read already."""
    from cellnet.tissues.sources import SOURCES, build_tissue

    try:
        return build_tissue(spec, geometry=geometry, image=image)
    except ValueError as exc:
        name, _, message = str(exc).partition(": ")
        if spec["kind"] == "label_image" and name != "path":
            raise SceneError(f"{table}.path", f"{spec['path']}: {exc}") from exc
        if message and name in SOURCES[spec["kind"]].names:
            raise SceneError(f"{table}.{name}", message) from exc
        raise SceneError(table, str(exc)) from exc
