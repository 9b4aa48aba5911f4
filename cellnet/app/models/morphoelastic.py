"""Adapter of ``model = "morphoelastic"``: the poromorphoelastic field on a 2D (plane strain
or axisymmetric) or 3D mesh (:class:`continuum.MorphoelasticField`): finite-strain
neo-Hookean mechanics with the turgor, Darcy flow of water and strain-based growth, in any
consistent units.

Scene::

    model = "morphoelastic"
    [morphoelastic]
    domain = "rectangle"          # "rectangle" | "box" | "disc" | "file" | "tissue" (the
    size = [4.0, 4.0]             # field model's meshes: see model = "field")
    cells = [12, 12]
    geometry = "plane_strain"     # triangles: "plane_strain" | "axisymmetric" (x = R)
    water = {right = {type = "robin", coefficient = 1.0, psi = 0.2}}   # parts by name
    mechanics = {left = "symmetry", bottom = "symmetry", top = {type = "traction",
                 value = [0.0, 0.1]}}
    [parameters]                  # numbers, per-element lists or field tables
    mu = 1.0, lam = 1.0           # Lame moduli (pressure), > 0
    tau = 1.0                     # growth time, or [tau_x, tau_y, tau_z] along the axes
    e_star = 0.01                 # strain threshold, or [x, y, z]
    K = 1.0                       # permeability: a number or [[Kxx, Kxy], [Kxy, Kyy]]
    k = 1.0, psi_star = 0.15, pi = 0.0
    [run]
    t_end, n_output, rtol, p0 (the initial turgor)

Water conditions per boundary part: ``"no-flux"`` (default), ``{type = "dirichlet", psi}``,
``{type = "robin", coefficient, psi}``. Mechanics per part: ``"free"`` (default),
``"symmetry"`` (rollers on a plane part), ``"fixed"``, ``{type = "traction", value = [...]}``
(a dead load per reference area), ``{type = "displacement", value = [...]}``, ``{type =
"roller", axis = 0}``, ``{type = "plate", axis = 1, force = 0.0}`` (one shared normal
displacement carrying that total force). The conditions must fix every rigid motion; the
rectangle's default fixes them by symmetry on ``left`` and ``bottom`` (the box's also on
``front``).

Stored: the reference mesh (``points``, ``elements``), the asked fields: nodal
``displacement`` (time, node, axis), ``pressure`` and ``water_potential`` (time, node), the
element means of the growth tensor ``growth``, the total Cauchy stress ``stress`` and the
elastic Green strain ``strain`` (time, element, tensor_row, tensor_column; 3 x 3, plane
strain's out-of-plane components included), and the domain's ``current_volume``, ``water``
and ``exchanged`` water (time). ``cellnet export`` writes the deformed mesh per output time
with these fields for ParaView.
"""
from __future__ import annotations

import numpy as np

from cellnet.app.outcome import Outcome
from cellnet.app.schema import (NONNEGATIVE, POSITIVE, SceneError, bad, choice, field_value,
                                is_number, make_field, model_error, number, output_table,
                                output_times_of, run_table)
from . import field as _field

__all__ = ["SCHEMA", "build", "compute", "datasets", "plot", "final_profiles",
           "simulated_time", "cross_check", "summary_lines", "vtk_frames"]

FIELDS = ("displacement", "pressure", "water_potential", "growth", "stress", "strain")
#: the fields with one tensor per element (the others are per node)
TENSOR_FIELDS = ("growth", "stress", "strain")
#: quantity (:data:`cellnet.io.units.QUANTITIES`) and description of each stored field
_UNITS = {"displacement": ("length", "displacement of the mesh nodes (time, node, axis)"),
          "pressure": ("pressure", "turgor p at the nodes"),
          "water_potential": ("pressure", "water potential psi = p - pi at the nodes"),
          "growth": ("1", "growth tensor G, mean over each element's quadrature points"),
          "stress": ("pressure", "total Cauchy stress T = T_s - p 1, element mean"),
          "strain": ("1", "elastic Green strain E = (A^T A - 1)/2, A = F G^-1, element mean")}
UNITS = True  # computed in the units of the scene's [units] table
MECHANICS_WORDS = ("free", "symmetry", "fixed")
MECHANICS_TYPES = {"traction": ("value",), "displacement": ("value",), "roller": ("axis",),
                   "plate": ("axis", "force")}


def _mechanics_condition(key, v):
    """One part's mechanical condition: a word or a table ``{type = ..., ...}``."""
    if isinstance(v, str):
        if v not in MECHANICS_WORDS:
            bad(key, f"one of {list(MECHANICS_WORDS)} or a table {{type = "
                     f"{' | '.join(repr(t) for t in MECHANICS_TYPES)}, ...}}", v)
        return v
    if not isinstance(v, dict):
        bad(key, f"one of {list(MECHANICS_WORDS)} or a table {{type = ..., ...}}", v)
    kind = v.get("type")
    if kind not in MECHANICS_TYPES:
        raise SceneError(f"{key}.type", f"expected one of {list(MECHANICS_TYPES)}, got "
                                        f"{kind!r}")
    out = {"type": kind}
    keys = MECHANICS_TYPES[kind]
    for sub, x in v.items():
        if sub == "type":
            continue
        if sub not in keys:
            raise SceneError(f"{key}.{sub}", f"unknown key of a {kind!r} condition "
                                             f"(expected {list(keys)})")
        if sub == "value":
            if not isinstance(x, list) or len(x) not in (2, 3) or not all(
                    is_number(c) and np.isfinite(c) for c in x):
                bad(f"{key}.{sub}", "a list of 2 (2D) or 3 (3D) finite numbers", x)
            out[sub] = [float(c) for c in x]
        elif sub == "axis":
            if isinstance(x, bool) or not isinstance(x, int) or not 0 <= x <= 2:
                bad(f"{key}.{sub}", "an axis 0, 1 or 2", x)
            out[sub] = int(x)
        else:
            out[sub] = number()(f"{key}.{sub}", x)
    if "value" in keys and "value" not in out:
        raise SceneError(f"{key}.value", f"missing (a {kind!r} condition needs value = "
                                         "[...])")
    if "axis" in keys and "axis" not in out:
        raise SceneError(f"{key}.axis", f"missing (a {kind!r} condition needs its axis)")
    if kind == "plate":
        out.setdefault("force", 0.0)
    return out


def _mechanics(key, v):
    """``{part = condition}`` of the mechanics."""
    if not isinstance(v, dict):
        bad(key, "a table {part = condition}", v)
    return {part: _mechanics_condition(f"{key}.{part}", spec) for part, spec in v.items()}


_mechanics.expected = ("a table {part = 'free' | 'symmetry' | 'fixed' | {type = 'traction' | "
                       "'displacement', value = [...]} | {type = 'roller', axis} | "
                       "{type = 'plate', axis, force}}")


def _mesh_file(key, v):
    """A mesh file's path, or ``""`` (none: the domain is generated)."""
    if not isinstance(v, str):
        bad(key, "a string (a mesh file; domain = 'file')", v)
    return v


_mesh_file.expected = "a mesh file meshio reads (domain = 'file')"


def _principal(expected="", ok=lambda x: True, allow_inf=False):
    """A number or field table (isotropic), or a list of three numbers (along x, y, z)."""
    one = field_value(expected, ok, allow_inf)
    scalar = number(expected or "a finite number", ok, allow_inf)
    what = (f"a number{' ' + expected if expected else ''}, a field table or a list of "
            "three numbers (along x, y, z; 2D: z out of plane)")

    def check(key, v):
        if isinstance(v, list):
            if len(v) != 3:
                bad(key, what, v)
            return [scalar(f"{key}[{i}]", x) for i, x in enumerate(v)]
        return one(key, v)
    check.expected = what
    return check


SCHEMA = {
    "morphoelastic": {
        "domain": (choice(*_field.DOMAINS), "rectangle"),
        "size": _field.SCHEMA["field"]["size"],
        "cells": (_field.SCHEMA["field"]["cells"][0], [12, 12]),
        "mesh": (_mesh_file, ""),
        "tissue": _field.SCHEMA["field"]["tissue"],
        "refinements": _field.SCHEMA["field"]["refinements"],
        "geometry": (choice("plane_strain", "axisymmetric"), "plane_strain"),
        "water": (_field._boundaries, {}),
        "mechanics": (_mechanics, {"left": "symmetry", "bottom": "symmetry"})},
    "parameters": {"mu": (field_value(*POSITIVE), 1.0),
                   "lam": (field_value(*POSITIVE), 1.0),
                   "tau": (_principal("> 0 (inf: no growth)", lambda x: x > 0,
                                      allow_inf=True), 1.0),
                   "e_star": (_principal(), 0.01),
                   "K": (_field._tensor, 1.0),
                   "k": (field_value(*NONNEGATIVE), 1.0),
                   "psi_star": (field_value(), 0.15),
                   "pi": (field_value(), 0.0)},
    "run": dict(run_table(t_end=1.0, n_output=11),
                p0=(number(), 0.0)),
    "output": output_table(FIELDS),
}


def _rekeyed(exc):
    """A SceneError of the field adapter's mesh building on this model's table."""
    key = exc.key.replace("field.", "morphoelastic.", 1) if exc.key else exc.key
    return SceneError(key, str(exc).partition(": ")[2] or str(exc))


def _as_field_scene(scene):
    """The scene as the field adapter's mesh builder reads it (its ``[field]`` table)."""
    return {"field": scene["morphoelastic"], "units": scene.get("units")}


def cross_check(given, out):
    """Sizes and cell counts match the domain (as the field model checks them); scenes of
    other domains than the generated boxes give their own mechanics (the default's parts are
    the rectangle's); the box's default adds symmetry on ``front``."""
    m = out["morphoelastic"]
    try:
        _field.cross_check(given, _as_field_scene(out))
    except SceneError as exc:
        raise _rekeyed(exc) from exc
    if "mechanics" not in (given.get("morphoelastic") or {}):
        if m["domain"] == "box":
            m["mechanics"] = dict(m["mechanics"], front="symmetry")
        elif m["domain"] != "rectangle":
            raise SceneError("morphoelastic.mechanics",
                             f"missing: a {m['domain']!r} domain needs conditions that fix "
                             "its rigid motions (e.g. {part = 'fixed'})")
    if m["geometry"] == "axisymmetric" and m["domain"] in ("box",):
        raise SceneError("morphoelastic.geometry", "expected 'plane_strain': the "
                                                   "axisymmetric mode needs a 2D mesh (R, Z)")


def simulated_time(scene):
    """The end of the simulated time span (``run.t_end``)."""
    return scene["run"]["t_end"]


def build_network(scene, polygons=True):
    """The tissue whose outline a ``domain = "tissue"`` scene meshes."""
    try:
        return _field.build_network(_as_field_scene(scene), polygons)
    except SceneError as exc:
        raise _rekeyed(exc) from exc


def _water(spec):
    out = {}
    for part, c in spec.items():
        if c == "no-flux":
            out[part] = "no-flux"
        elif c["type"] == "dirichlet":
            out[part] = ("dirichlet", c["psi"])
        else:
            out[part] = ("robin", c["coefficient"], c["psi"])
    return out


def _mechanics_of(spec):
    out = {}
    for part, c in spec.items():
        if isinstance(c, str):
            out[part] = c
        elif c["type"] in ("traction", "displacement"):
            out[part] = (c["type"], np.array(c["value"]))
        elif c["type"] == "roller":
            out[part] = ("roller", c["axis"])
        else:
            out[part] = ("plate", c["axis"], c["force"])
    return out


def _principal_value(v, name):
    """A list of three (per axis) stays a list of three values; else a field."""
    if isinstance(v, list) and len(v) == 3 and all(is_number(x) for x in v):
        return [float(x) for x in v]
    return make_field(v, key=f"parameters.{name}")


#: the tables of the constructor's parameter names (ValueError "name: ..." -> table.key)
_TABLE_OF = {"mesh": "morphoelastic.mesh", "geometry": "morphoelastic.geometry",
             "mechanics": "morphoelastic.mechanics", "water": "morphoelastic.water",
             "frame": "parameters.tau"}


def _scene_error(exc):
    """A constructor's ValueError as a SceneError on the key it names."""
    import re

    text = str(exc)
    head, _, message = text.partition(": ")
    name = head.split("[")[0].split(" ")[0]
    if name in ("mechanics", "water", "boundary"):  # "boundary": the water's parser
        part = re.match(r"^\w+\['([^']*)'\]", head) or re.match(r"^unknown part '([^']*)'",
                                                                  message)
        table = "mechanics" if name == "mechanics" else "water"
        key = f"morphoelastic.{table}" + (f".{part.group(1)}" if part else "")
        return SceneError(key, message or text)
    if name in _TABLE_OF:
        return SceneError(_TABLE_OF[name], message or text)
    if name in SCHEMA["parameters"] or name.startswith(("tau", "e_star")):
        return SceneError(f"parameters.{name.split('[')[0]}", message or text)
    return model_error(exc)


def build(scene):
    """The :class:`continuum.MorphoelasticField` of the scene."""
    from continuum.meshes import as_mesh
    from continuum.morphoelastic import MorphoelasticField

    m, p = scene["morphoelastic"], scene["parameters"]
    try:
        mesh = _field._mesh(_as_field_scene(scene))
        unit = getattr(mesh, "length_unit", None)
        if isinstance(mesh, str):  # a mesh file: read once, here
            mesh = as_mesh(mesh, name="mesh")
        mesh.length_unit = unit
    except SceneError as exc:
        raise _rekeyed(exc) from exc
    except (ValueError, OSError) as exc:  # a missing file, or one that is no simplex mesh
        text = str(exc)
        raise SceneError("morphoelastic.mesh", text[6:] if text.startswith("mesh: ")
                         else text) from exc
    sizes = {"mu": mesh.nelements, "lam": mesh.nelements, "k": mesh.nelements,
             "psi_star": mesh.nelements, "pi": mesh.p.shape[1]}
    for name, n in sizes.items():
        v = p[name]
        if isinstance(v, list) and len(v) != n:
            where = "node" if name == "pi" else "element"
            raise SceneError(f"parameters.{name}", f"expected one value per mesh {where} "
                                                   f"({n}), got {len(v)}")

    def field(name):
        return make_field(p[name], key=f"parameters.{name}")
    try:
        K = p["K"] if is_number(p["K"]) else np.array(p["K"])
        model = MorphoelasticField(
            mesh, mu=field("mu"), lam=field("lam"), tau=_principal_value(p["tau"], "tau"),
            e_star=_principal_value(p["e_star"], "e_star"), K=K, k=field("k"),
            psi_star=field("psi_star"), pi=field("pi"),
            water=_water(m["water"]) or None, mechanics=_mechanics_of(m["mechanics"]),
            geometry=m["geometry"])
    except SceneError:
        raise
    except ValueError as exc:
        raise _scene_error(exc) from exc
    _check_enclosed(model, m)
    model.length_unit = getattr(mesh, "length_unit", None)  # a label image's
    return model


def _check_enclosed(model, table):
    """Refuse a body whose whole boundary is held in the normal direction (fixed, given
    displacements, rollers; the axis of the axisymmetric mode) with no Dirichlet water
    condition: its volume, hence its water, cannot change, and the turgor's uniform part
    does no work on the mechanics (the saddle point is singular in it: the walls balance
    any uniform turgor). Only the hidden condition that the net water exchange vanish would
    set it, which the index-1 integration does not impose: such a run was measured to give
    an arbitrary turgor (4.24 where the exchange balances at 0.15-0.2), so it is refused."""
    if any(c != "no-flux" and c["type"] == "dirichlet" for c in table["water"].values()):
        return
    mesh = model.mesh
    held = np.zeros(mesh.facets.shape[1], dtype=bool)
    for part, c in table["mechanics"].items():
        kind = c if isinstance(c, str) else c["type"]
        if kind in ("fixed", "symmetry", "displacement", "roller"):
            held[np.asarray(mesh.boundaries[part])] = True
    if model.mode == "axisymmetric":  # u_R = 0 on the axis
        held |= np.all(np.abs(mesh.p[0, mesh.facets]) <= 1e-12 * np.ptp(mesh.p[0]), axis=0)
    if np.all(held[mesh.boundary_facets()]):
        raise SceneError("morphoelastic.mechanics",
                         "the whole boundary is held in its normal direction (fixed, "
                         "displacement, symmetry or roller conditions), so the tissue's "
                         "volume and water cannot change and nothing sets its uniform turgor "
                         "(the saddle point is singular); leave a part free (traction) or "
                         "on a plate, or give a Dirichlet water condition")


class _StrainRecorder:
    """A callback keeping the element mean of the elastic Green strain at each output."""

    def __init__(self, n_elements):
        self.n_el, self.rows = n_elements, []

    def __call__(self, t, f):
        A = f["F"] @ np.linalg.inv(f["G"])
        E = 0.5 * (np.swapaxes(A, 1, 2) @ A - np.eye(3))
        self.rows.append(E.reshape(self.n_el, -1, 3, 3).mean(axis=1))


def _summary(model, res):
    summary = {"n_nodes": int(model.mesh.nvertices), "n_elements": int(model.mesh.nelements),
               "dim": int(model.dim), "unknowns": int(model.n_y)}
    if res is not None and len(res.t):
        p = res.pressure[-1]
        JG = np.linalg.det(res.growth[-1])
        u = np.linalg.norm(res.displacement[-1], axis=1)
        summary.update(
            t_end=float(res.t[-1]), min_pressure=float(p.min()), max_pressure=float(p.max()),
            total_volume=float(res.volume[-1]),
            volume_ratio=float(res.volume[-1] / res.volume[0]),
            max_displacement=float(u.max()), min_growth=float(JG.min()),
            max_growth=float(JG.max()), exchanged_volume=float(res.exchanged[-1]),
            min_J=float(res.stats.get("min_J", np.nan)), steps=int(res.stats.get("steps", 0)),
            water_balance_error=float(res.stats.get("water_balance_error", 0.0)))
    return summary


class _CallbackStop(Exception):
    """A tracker raised at an output: the run stops (the model's result is lost with it)."""

    def __init__(self, t, exc):
        super().__init__(f"integration stopped at t={t:.6g}: a callback raised "
                         f"{type(exc).__name__}: {exc}")


def _trackers(callbacks):
    """The trackers as the field calls them (``cb(t, fields)`` at each output), given the
    state of :mod:`cellnet.numerics.trackers` (``kind = "output"``, the point fields), a
    tracker's exception turned into a stop of the run."""
    def wrap(cb):
        def call(t, fields):
            try:
                cb(t, dict(fields, kind="output"))
            except Exception as exc:  # noqa: BLE001 - any tracker failure stops the run
                raise _CallbackStop(t, exc) from exc
        return call
    return [wrap(cb) for cb in callbacks]


def compute(scene, model, context):
    """Run the field from its consistent state at the turgor ``run.p0``, with the trackers
    as callbacks (called at every output); a numerical failure keeps the partial result, an
    element inverted already by the initial state is an error of the scene."""
    from cellnet.numerics.errors import IntegrationError
    from continuum.morphoelastic import InvertedElementError

    r = scene["run"]
    strains = _StrainRecorder(model.mesh.nelements)
    ok, message = True, "reached the end of t_span"
    try:
        res = model.simulate((0.0, r["t_end"]), t_eval=output_times_of(scene), rtol=r["rtol"],
                             p0=r["p0"],
                             callbacks=[strains] + _trackers(context.callbacks))
    except InvertedElementError as exc:
        if str(exc).startswith("initial state"):
            key = "run.p0" if r["p0"] != 0 else "morphoelastic.mechanics"
            raise SceneError(key, f"{exc} (the initial equilibrium at this turgor and these "
                                  "loads turns the element inside out)") from exc
        res, ok, message = None, False, str(exc)
    except IntegrationError as exc:
        res, ok, message = exc.partial, False, str(exc)
    except _CallbackStop as exc:
        res, ok, message = None, False, str(exc)
    if res is not None:
        res.strain = np.array(strains.rows[:len(res.t)])
    return Outcome("morphoelastic", ok, message, _summary(model, res), res, tissue=model)


def summary_lines(scene, outcome):
    """The run's summary in words."""
    s, units = outcome.summary, _units(scene, outcome.tissue)
    dim = s["dim"]
    L, P, T = (units["length"], units["pressure"], units["time"])

    def u(x):
        return "" if x == "1" else f" {x}"
    from cellnet.io.units import unit
    V = unit(units, "volume", _volume_dim(outcome.tissue))
    lines = [f"mesh             {s['n_elements']} {'tetrahedra' if dim == 3 else 'triangles'}"
             f", {s['n_nodes']} nodes, {s['unknowns']} unknowns"]
    if "t_end" not in s:
        return lines + [f"no output: {outcome.message}"]
    size = ("area (per unit thickness)" if outcome.tissue.mode == "plane_strain"
            else "volume")
    lines += [
        f"reached t        {s['t_end']:.6g}{u(T)} in {s['steps']} steps",
        f"tissue {size} {s['volume_ratio']:.6g} times its first (now "
        f"{s['total_volume']:.6g}{u(V)}; water taken up {s['exchanged_volume']:.6g}{u(V)})",
        f"turgor           {s['min_pressure']:.6g} to {s['max_pressure']:.6g}{u(P)}",
        f"growth det G     {s['min_growth']:.6g} to {s['max_growth']:.6g} (grown volume "
        "per reference volume)",
        f"displacement     up to {s['max_displacement']:.6g}{u(L)}; the smallest volume "
        f"ratio J {s['min_J']:.6g}",
        f"water balance    {s['water_balance_error']:.2g} (relative, the ledger against "
        "the water)"]
    if not outcome.ok:
        lines.append(f"stopped early: {outcome.message}")
    return lines


def _volume_dim(model):
    """The dimension of the stored volumes: 3 in 3D and in the axisymmetric mode (volumes of
    revolution), 2 in plane strain (per unit thickness)."""
    return 2 if model.mode == "plane_strain" else 3


def _units(scene, model):
    from ._tissue import run_units

    return run_units(scene, model)


def datasets(scene, outcome, stored):
    """Output times, the reference mesh and the asked fields, each with its netCDF
    dimensions (``time``, ``node``, ``axis``, ``element``, ``element_vertex``,
    ``tensor_row``, ``tensor_column``) and its CF unit."""
    from cellnet.io.units import unit

    res, model, out = outcome.result, outcome.tissue, {}
    units = _units(scene, model)
    dim = model.dim
    out["points"] = (np.ascontiguousarray(model.mesh.p.T), unit(units, "length"),
                     "reference (material) coordinates of the mesh nodes (node, axis)",
                     False, ("node", "axis"))
    out["elements"] = (np.ascontiguousarray(model.mesh.t.T), "1",
                       "node indices of each triangle/tetrahedron (element, dim + 1)", False,
                       ("element", "element_vertex"))
    if res is None:
        return out, {}
    seconds = unit(units, "time")
    out["time"] = (res.t, seconds, "output time (the coordinate of the time dimension)",
                   True, ("time",))
    out["t"] = (res.t, seconds, "output time", True, ("time",))
    V = unit(units, "volume", _volume_dim(model))
    out["current_volume"] = (res.volume, V, "current volume of the domain int J dX (plane "
                                            "strain: per unit thickness; axisymmetric: of "
                                            "the body of revolution)", True, ("time",))
    out["water"] = (res.water, V, "water content of the domain", True, ("time",))
    out["exchanged"] = (res.exchanged, V, "water taken up from outside since the start",
                        True, ("time",))
    pi = np.asarray(model.par["pi"])[:model.mesh.nvertices]
    values = {"displacement": res.displacement, "pressure": res.pressure,
              "water_potential": res.pressure - pi, "growth": res.growth,
              "stress": res.stress, "strain": res.strain}
    dims = {"displacement": ("time", "node", "axis"), "pressure": ("time", "node"),
            "water_potential": ("time", "node")}
    for name in scene["output"]["fields"]:
        quantity, description = _UNITS[name]
        out[name] = (np.ascontiguousarray(values[name]), unit(units, quantity, dim),
                     description, True,
                     dims.get(name, ("time", "element", "tensor_row", "tensor_column")))
    return out, {}


def final_profiles(result):
    """The last nodal turgor and the lumped current volume per node: each element's
    current volume (its vertices displaced; axisymmetric: revolved about the axis) shared
    equally among its vertices (the P2 displacement's edge nodes left out)."""
    mesh = result.mesh
    x0 = mesh.p.T
    tri = mesh.t.T
    x = x0 + np.asarray(result.displacement[-1], dtype=float)
    size = _element_sizes(x, tri)
    if result.mode == "axisymmetric":  # Pappus: area times the path of its centroid
        size = size * 2.0 * np.pi * x[tri, 0].mean(axis=1)
    volume = np.zeros(x.shape[0])
    for k in range(tri.shape[1]):
        np.add.at(volume, tri[:, k], size / tri.shape[1])
    return {"pressure": np.asarray(result.pressure[-1], dtype=float), "volume": volume}


# ------------------------------------------------------------------------------------------
# figure and export
# ------------------------------------------------------------------------------------------

def _current_points(data, i):
    x = np.asarray(data["points"], dtype=float)
    if "displacement" in data and np.shape(data["displacement"])[0] > i:
        x = x + np.asarray(data["displacement"][i])
    return x


def _panels(data):
    """``(title, values, per_element, unit name)`` of the figure's panels at the last
    output, from what the file stores."""
    i = np.asarray(data["t"]).size - 1
    out = []
    if "pressure" in data:
        out.append(("turgor p", np.asarray(data["pressure"][i]), False, "pressure"))
    if "growth" in data:
        out.append(("growth det G", np.linalg.det(np.asarray(data["growth"][i])), True,
                    "growth"))
    if "stress" in data:
        T = np.asarray(data["stress"][i])
        dim = np.asarray(data["points"]).shape[1]
        mean = np.trace(T[:, :dim, :dim], axis1=1, axis2=2) / dim
        # a stress-free body's round-off (1e-16 of the turgor it balances) is no pattern
        scale = max(float(np.abs(T).max()),
                    float(np.abs(data["pressure"][i]).max()) if "pressure" in data else 0.0)
        mean = np.where(np.abs(mean) <= 1e-9 * scale, 0.0, mean)
        out.append(("mean in-plane stress" if dim == 2 else "mean stress", mean, True,
                    "stress"))
    return out


def plot(data, png):
    """The deformed mesh at the last output coloured by the turgor, the growth ``det G``
    and the mean stress (those the file stores), the reference outline in grey; a 3D mesh
    by the nodes or element centres near its mid-plane ``z``."""
    from cellnet.app.plots import labelled, pyplot, save_figure
    from cellnet.io.drawing import add_colorbar, colour_range, time_title

    if "t" not in data or np.size(data["t"]) == 0 or "points" not in data:
        return False
    panels = _panels(data)
    if not panels:
        return False
    units = getattr(data, "units", {})
    length = units.get("points", "")
    table = (getattr(data, "scene", None) or {}).get("morphoelastic") or {}
    axes_names = ("R", "Z") if table.get("geometry") == "axisymmetric" else ("x", "y")
    y_down = (table.get("domain") == "tissue"
              and (table.get("tissue") or {}).get("kind") == "label_image")
    t = np.asarray(data["t"])
    i = t.size - 1
    x0 = np.asarray(data["points"], dtype=float)
    x = _current_points(data, i)
    tri = np.asarray(data["elements"], dtype=np.int64)
    fig, axes = pyplot().subplots(1, len(panels), figsize=(5.2 * len(panels), 4.4),
                                  constrained_layout=True, squeeze=False)
    for ax, (title, v, per_element, name) in zip(axes[0], panels):
        lo, hi, uniform = colour_range(v)
        if x.shape[1] == 2:
            ax.triplot(x0[:, 0], x0[:, 1], tri, color="0.8", lw=0.4)
            if per_element:
                art = ax.tripcolor(x[:, 0], x[:, 1], tri, facecolors=v, vmin=lo, vmax=hi)
            else:
                art = ax.tripcolor(x[:, 0], x[:, 1], tri, v, shading="gouraud", vmin=lo,
                                   vmax=hi)
        else:
            pts = x[tri].mean(axis=1) if per_element else x
            ref = x0[tri].mean(axis=1) if per_element else x0
            z = ref[:, 2]
            step = np.ptp(x0[:, 2]) / max(len(np.unique(x0[:, 2])) - 1, 1)
            mid = np.abs(z - np.median(z)) <= 0.5 * step + 1e-12
            art = ax.scatter(pts[mid, 0], pts[mid, 1], c=v[mid], s=10, vmin=lo, vmax=hi)
        if y_down:  # a label image's outline, as imshow shows it
            ax.invert_yaxis()
        ax.set(xlabel=labelled(axes_names[0], length), ylabel=labelled(axes_names[1], length),
               aspect="equal",
               title=f"{title}, deformed, {time_title(t[i], units.get('t'))}")
        add_colorbar(art, ax, labelled(title, units.get(name, "")), uniform=uniform)
    return save_figure(fig, png)


def _symmetric_components(dim):
    pairs = [(0, 0), (1, 1), (2, 2), (0, 1)] + ([(1, 2), (0, 2)] if dim == 3 else [])
    return [("xyz"[a] + "xyz"[b], a, b) for a, b in pairs]


def _element_sizes(x, tri):
    """Absolute areas/volumes of the simplices (reference mesh)."""
    e = np.stack([x[tri[:, k]] - x[tri[:, 0]] for k in range(1, tri.shape[1])], axis=1)
    return np.abs(np.linalg.det(e)) / (2.0 if x.shape[1] == 2 else 6.0)


def _to_nodes(values, tri, weights, n):
    """Per-element values (n_t, n_el, ...) as node values: the mean over the elements
    touching each node, weighted by their reference sizes."""
    v = np.asarray(values, dtype=float)
    shape = v.shape[2:]
    flat = v.reshape(v.shape[0], v.shape[1], -1) * weights[None, :, None]
    acc = np.zeros((v.shape[0], n, flat.shape[2]))
    den = np.zeros(n)
    for k in range(tri.shape[1]):
        np.add.at(acc, (slice(None), tri[:, k]), flat)
        np.add.at(den, tri[:, k], weights)
    return (acc / den[None, :, None]).reshape((v.shape[0], n) + shape)


def vtk_frames(scene, data):
    """What ``cellnet export`` writes: the mesh, displaced to each output's current shape,
    with point data: the nodal ``pressure``, ``water_potential`` and ``displacement``
    (a vector), and the symmetric components (``stress_xx``, ..., ``stress_xy``; plane
    strain's ``zz`` included) of the stored element tensors, ``det G`` as ``growth_det``
    and the elastic volume change ``J_A = sqrt(det(2E + 1))`` as ``elastic_volume_ratio``,
    each the mean over the elements around a node weighted by their reference sizes (the
    file keeps the element means). ValueError says why a run cannot be exported."""
    import meshio

    if "points" not in data or "elements" not in data or "t" not in data:
        raise ValueError("it stores no mesh or no output times")
    x, t = np.asarray(data["points"], dtype=float), np.asarray(data["t"])
    tri = np.asarray(data["elements"], dtype=np.int64)
    n, dim = x.shape
    mesh = meshio.Mesh(x, [("triangle" if dim == 2 else "tetra", tri)])
    fields = {}
    for name in ("pressure", "water_potential"):
        if name in data:
            fields[name] = np.asarray(data[name])
    points = None
    if "displacement" in data:
        u = np.asarray(data["displacement"])
        fields["displacement"] = np.concatenate(
            [u, np.zeros(u.shape[:2] + (3 - dim,))], axis=2) if dim == 2 else u
        points = x[None] + u
    w = _element_sizes(x, tri)
    for name in TENSOR_FIELDS:
        if name not in data:
            continue
        nodal = _to_nodes(data[name], tri, w, n)
        for suffix, a, b in _symmetric_components(dim):
            fields[f"{name}_{suffix}"] = nodal[:, :, a, b]
        if name == "growth":
            fields["growth_det"] = _to_nodes(np.linalg.det(np.asarray(data[name])), tri, w,
                                             n)
        if name == "strain":
            E = np.asarray(data[name])
            JA = np.sqrt(np.clip(np.linalg.det(2.0 * E + np.eye(3)), 0.0, None))
            fields["elastic_volume_ratio"] = _to_nodes(JA, tri, w, n)
    return mesh, t, fields, points
