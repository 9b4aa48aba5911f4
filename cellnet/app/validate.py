"""Scene validation: every key and value checked, defaults filled in, before any work.

The schema of each model comes from its adapter (:mod:`cellnet.app.registry`); this module
holds what all models share: the top-level keys, the ``[sweep]`` grid, reading TOML files
with the line of every key, and :func:`prepare` (building the model object, the last part of
validation).
"""
from __future__ import annotations

import copy
import itertools
import os
import re

from .builtin import BUILTIN_SCENES
from .registry import MODELS, adapter
from .schema import SceneError, bad

_TOP_LEVEL_TEXT = ("name", "description", "source")


def _model_of(scene):
    """The scene's model name (default ``chain``), checked against the registry."""
    model = scene.get("model", "chain")
    if model not in MODELS:
        raise SceneError("model", f"expected one of {', '.join(map(repr, MODELS))}, got "
                                  f"{model!r}")
    return model


def _completed_tables(model, ad, scene):
    """The completed scene before the given values: top-level keys and every table's
    defaults (the adapter's ``DEFAULTS`` over the schema's)."""
    defaults = ad.defaults
    out = {"name": defaults.get("name", model), "model": model,
           "description": defaults.get("description", "")}
    optional = ad.optional_tables
    for table, keys in ad.SCHEMA.items():
        if table in optional and table not in scene:
            continue
        out[table] = {k: copy.deepcopy(d) for k, (_, d) in keys.items() if d is not None}
        out[table].update(copy.deepcopy(defaults.get(table, {})))
    return out


def _fill_given(schema, scene, out):
    """Check the given tables and keys of ``scene`` into ``out``."""
    for key, value in scene.items():
        if key in _TOP_LEVEL_TEXT:
            if not isinstance(value, str):
                bad(key, "a string", value)
            out[key] = value
            continue
        if key in ("model", "sweep"):
            continue
        if key == "units":
            out["units"] = _units_table(out["model"], value)
            continue
        if key not in schema:
            extra = ["sweep"] + (["units"] if adapter(out["model"]).units else [])
            raise SceneError(key, f"unknown table for model {out['model']!r} (expected one "
                                  f"of {sorted(schema) + extra})")
        if not isinstance(value, dict):
            raise SceneError(key, f"expected a table, got {value!r}")
        for sub, v in value.items():
            spec = schema[key].get(sub)
            if spec is None:
                raise SceneError(f"{key}.{sub}", f"unknown key (expected one of "
                                                 f"{sorted(schema[key])})")
            out[key][sub] = spec[0](f"{key}.{sub}", v)


def _units_table(model, value):
    """The ``[units]`` table (``length``, ``time``, ``pressure``: CF unit symbols, missing
    ones ``"1"``) of a model computed in the units of its scene (its adapter's ``UNITS``);
    the nondimensional models refuse it."""
    from cellnet.io.units import check_units

    if not adapter(model).units:
        raise SceneError("units", f"model {model!r} is nondimensional (the paper's scales: "
                                  "lengths in L_h, times in tau, pressures in E0) and takes "
                                  "no [units] table")
    try:
        check_units(value)
    except ValueError as exc:
        raise SceneError(str(exc)) from exc
    return dict(value)  # the given names only: a missing length may come from an image


def _output_times_within_run(out):
    """Listed output times end within ``run.t_end``."""
    run = out.get("run")
    times = (out.get("output") or {}).get("times")
    if isinstance(times, list) and run and times[-1] > run["t_end"]:
        raise SceneError("output.times", f"expected times in [0, run.t_end = "
                                         f"{run['t_end']}], got {times[-1]}")


def validate_scene(scene: dict, *, sweep_points=True) -> dict:
    """Check every key and value of ``scene``; return a completed copy (defaults filled in).

    Parameters
    ----------
    scene : dict
    sweep_points : bool
        Also validate every point of a ``[sweep]`` grid.

    Raises
    ------
    SceneError
        Naming the offending key (``table.key``) and what was expected.
    """
    if not isinstance(scene, dict):
        raise SceneError("scene", f"expected a table, got {type(scene).__name__}")
    model = _model_of(scene)
    ad = adapter(model)
    out = _completed_tables(model, ad, scene)
    _fill_given(ad.SCHEMA, scene, out)
    _output_times_within_run(out)
    ad.cross_check(scene, out)
    if "sweep" in scene:
        out["sweep"] = _validate_sweep(scene["sweep"], out)
        if sweep_points:
            expand_sweep(out)
    return out


def _validate_sweep(sweep, scene) -> dict:
    """``[sweep]`` maps ``"table.key"`` to a non-empty list of values (a Cartesian grid).

    A model's adapter may refuse it as a whole (``NO_SWEEP``: a validity study is its own
    sweep) or refuse single keys (``check_sweep``), each naming the swept key.

    Parameters
    ----------
    sweep : dict
        The ``[sweep]`` table as given.
    scene : dict
        The completed scene (without its sweep) whose keys are swept.
    """
    ad = adapter(scene["model"])
    if ad.no_sweep:
        raise SceneError("sweep", ad.no_sweep)
    schema = ad.SCHEMA
    if not isinstance(sweep, dict) or not sweep:
        raise SceneError("sweep", "expected a table of 'table.key' = [values, ...]")
    out = {}
    for name, values in sweep.items():
        table, _, sub = name.partition(".")
        if table not in schema or sub not in schema[table]:
            raise SceneError(f"sweep.{name}", f"unknown scene key (expected 'table.key' with "
                                              f"table in {sorted(schema)})")
        if not isinstance(values, list) or not values:
            raise SceneError(f"sweep.{name}", "expected a non-empty list of values")
        ad.check_sweep(name, scene)
        out[name] = list(values)
    return out


def expand_sweep(scene: dict) -> list:
    """The validated point scenes of a sweep, in row-major order of the ``[sweep]`` keys.

    Every point is validated before any runs, so a bad value is refused up front (with the
    key named); the returned scenes carry no ``sweep`` table.
    """
    grid = scene.get("sweep") or {}
    base = {k: v for k, v in scene.items() if k != "sweep"}
    points = []
    for combo in itertools.product(*grid.values()):
        point = copy.deepcopy(base)
        for name, value in zip(grid, combo):
            table, _, sub = name.partition(".")
            point.setdefault(table, {})[sub] = value
        try:
            points.append(validate_scene(point))
        except SceneError as exc:
            raise SceneError(f"sweep.{exc.key}", f"point {dict(zip(grid, combo))}: "
                                                 f"{exc.message}") from exc
    return points


def prepare(scene: dict):
    """Build the model object of a validated scene (Tissue, Rod, Cylinder, Sphere or None).

    This is the last part of validation: per-cell list lengths and field values are checked
    here, and the constructors' own checks become :class:`SceneError` on the scene key.
    """
    return adapter(scene["model"]).build(scene)


# ------------------------------------------------------------------------------------------
# reading scenes, with the line of every key
# ------------------------------------------------------------------------------------------

_BARE = r'(?:"[^"]*"|\'[^\']*\'|[A-Za-z0-9_\-]+)'
_DOTTED = rf"{_BARE}(?:\s*\.\s*{_BARE})*"


def _split_dotted(text):
    return [p.strip().strip("\"'") for p in re.findall(_BARE, text)]


def key_lines(text: str) -> dict:
    """Map every ``table.key`` of a TOML text (and of its inline tables) to its line number."""
    lines, table = {}, []
    for no, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        m = re.match(rf"^\[\[?\s*({_DOTTED})\s*\]\]?", s)
        if m:
            table = _split_dotted(m.group(1))
            lines.setdefault(".".join(table), no)
            continue
        m = re.match(rf"^({_DOTTED})\s*=", s)
        if m:
            full = ".".join(table + _split_dotted(m.group(1)))
            lines.setdefault(full, no)
            rest = s[m.end():]
            if rest.lstrip().startswith("{"):
                for sub in re.findall(r"([A-Za-z0-9_\-]+)\s*=", rest):
                    lines.setdefault(f"{full}.{sub}", no)
    return lines


def line_of(key: str, lines: dict):
    """The line of ``key`` (or of its closest enclosing key or table) in ``lines``."""
    key = re.sub(r"\[\d+\]$", "", key)
    if key.startswith("sweep.") and key not in lines:  # a bad point: the swept key's line
        parts = key[len("sweep."):]
        for candidate in (f"sweep.{parts}", parts):
            if candidate in lines:
                return lines[candidate]
    while key:
        if key in lines:
            return lines[key]
        key = key.rpartition(".")[0]
    return None


def _read_toml(source):
    """The parsed TOML file ``source`` and its text."""
    import tomllib

    with open(source, "rb") as fh:
        text = fh.read().decode("utf-8", errors="replace")
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        raise SceneError("scene", f"{source} is not valid TOML ({exc})",
                         int(m.group(1)) if m else None) from exc


def load_scene(source, *, prepared=False, build=True):
    """A validated scene from a dict, a built-in name or a TOML file path.

    Errors of a file name the key's line (``SceneError.line``). A file's scene is also built
    (:func:`prepare`: per-cell values and model constructors, everything before any work),
    once: with ``prepared`` the built model object comes back with the scene, so that a run
    does not build it again.

    Parameters
    ----------
    source : dict, str or path
    prepared : bool
        Return ``(scene, model object)``: the model built once, for every kind of source.
    build : bool
        False: validate only (a caller that builds a part of the scene itself, e.g. its
        tissue).
    """
    text = None
    if isinstance(source, dict):
        data = source
    else:
        source = os.fspath(source)
        if source in BUILTIN_SCENES:
            data = BUILTIN_SCENES[source]
        elif not os.path.exists(source):
            raise SceneError("scene", f"{source!r} is neither a built-in scene "
                                      f"({', '.join(BUILTIN_SCENES)}) nor an existing file")
        else:
            data, text = _read_toml(source)
    model = None
    try:
        scene = validate_scene(data)
        if build and (prepared or text is not None):
            model = prepare(scene)
    except SceneError as exc:
        if text is None:
            raise
        raise SceneError(exc.key, exc.message, line_of(exc.key, key_lines(text))) from exc
    if text is not None:
        scene["source"] = os.path.abspath(source)
    return (scene, model) if prepared else scene
