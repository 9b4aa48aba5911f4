"""Adapter of ``model = "field"``: the hydraulic continuum on a 2D/3D mesh
(:class:`continuum.HydraulicField`), nondimensional or in any consistent units.

Scene::

    model = "field"
    [field]
    domain = "rectangle"          # "rectangle" | "box" | "disc" | "file" | "tissue"
    size = [4.0, 4.0]             # rectangle/box side lengths; disc: [radius]
    cells = [32, 32]              # grid cells per side (rectangle/box); disc: [refinements]
    mesh = "tissue.msh"           # domain = "file": any triangle/tetrahedron mesh meshio reads
    tissue = {kind = "hex", nx = 8, ny = 8, spacing = 0.5}   # domain = "tissue": its outline
    # (any bounded tissue source: square, hex, cubic, voronoi, label_image; a 2D label
    # image, e.g. {kind = "label_image", path = "builtin:meristem"}, by its cell polygons)
    refinements = 1               # domain = "tissue": refinements of the cut cells
    growth = "linear"
    boundary = {left = {type = "robin", coefficient = 1.0, psi = 0.2}}   # parts by name
    [parameters]                  # numbers, per-node lists or field tables
    E = 1.0, tau = 1.0, eps_star = 0.1, k = 1.0, psi_star = 0.15, pi = 0.0
    K = 1.0                       # a number or a tensor [[Kxx, Kxy], [Kxy, Kyy]]
    [run]
    t_end, n_output, rtol, strain0, method ("rodas4" | "BDF" | "Radau")

Boundary parts: ``left``/``right``/``bottom``/``top`` (and ``front``/``back`` in 3D) of the
generated boxes, ``rim`` of the disc, ``outline`` of a tissue, the tagged facet sets of a
mesh file, or ``boundary`` for the whole boundary. Stored: the mesh (``points``,
``elements``), the lumped node volumes and the asked nodal fields (time, node).
``cellnet export`` writes the run for ParaView (the mesh with nodal fields per output time).
"""
from __future__ import annotations

import numpy as np

from cellnet.app.outcome import Outcome
from cellnet.app.schema import (NONNEGATIVE, POSITIVE, SceneError, bad, boundary, choice, field_value,
                      integer, is_number, make_field, model_error, number, numbers,
                      output_table, output_times_of, run_table)

FIELD_FIELDS = ("pressure", "volume", "grown_volume", "water_potential")
#: quantity (:data:`cellnet.io.units.QUANTITIES`, in the scene's ``[units]``) and description
_UNITS = {"pressure": ("pressure", "turgor p at the nodes"),
          "volume": ("volume", "nodal water volume V_i = m_i v_i"),
          "grown_volume": ("volume", "nodal grown volume G_i = m_i g_i"),
          "water_potential": ("pressure", "water potential psi = p - pi at the nodes")}
UNITS = True  # computed in the units of the scene's [units] table
DOMAINS = ("rectangle", "box", "disc", "file", "tissue")
#: the tissue sources whose outline the ``tissue`` domain meshes (:mod:`cellnet.tissues.sources`)
TISSUE_KINDS = ("square", "hex", "cubic", "voronoi", "label_image")


def _string(key, v):
    # "" (the default) means no mesh file: a completed scene, as a sweep re-checks it, keeps it;
    # cross_check asks for a file where domain = "file"
    if not isinstance(v, str):
        bad(key, "a string (a mesh file)", v)
    return v


def _boundaries(key, v):
    """``{part = condition}`` with the rod's condition tables."""
    if not isinstance(v, dict):
        bad(key, "a table {part = condition}", v)
    check = boundary()
    return {part: check(f"{key}.{part}", spec) for part, spec in v.items()}


def _tissue_table(key, v):
    """A tissue description of :mod:`cellnet.tissues.sources` whose cells have an outline
    (a bounded 2D/3D tissue), checked and completed with its kind's defaults."""
    from cellnet.tissues.sources import complete_options

    if not isinstance(v, dict) or v.get("kind") not in TISSUE_KINDS:
        bad(key, f"a table {{kind = one of {list(TISSUE_KINDS)}, ...}}", v)
    try:
        out = complete_options(v)
    except ValueError as exc:
        name, _, message = str(exc).partition(": ")
        raise SceneError(f"{key}.{name}", message) from exc
    if out.get("periodic"):
        raise SceneError(f"{key}.periodic", "expected false: a periodic tissue has no outline "
                                            "to mesh")
    return out


def _tensor(key, v):
    """A number or a symmetric 2x2 / 3x3 list of lists."""
    if is_number(v):
        return number(*NONNEGATIVE)(key, v)
    rows = v if isinstance(v, list) else None
    if (not rows or len(rows) not in (2, 3)
            or not all(isinstance(r, list) and len(r) == len(rows) for r in rows)
            or not all(is_number(x) for r in rows for x in r)):
        bad(key, "a number or a square list of lists [[Kxx, Kxy], [Kxy, Kyy]]", v)
    return [[float(x) for x in r] for r in rows]


SCHEMA = {
    "field": {"domain": (choice(*DOMAINS), "rectangle"),
              "size": (numbers("a list of 1 to 3 numbers > 0", lambda x: x > 0), [4.0, 4.0]),
              "cells": (numbers("a list of 1 to 3 integers >= 1", lambda x: x >= 1 and
                                float(x).is_integer()), [32, 32]),
              "mesh": (_string, ""),
              "tissue": (_tissue_table, {"kind": "hex"}),
              "refinements": (integer("an integer >= 0", lambda x: x >= 0), 1),
              "growth": (choice("linear", "green"), "linear"),
              "boundary": (_boundaries, {})},
    "parameters": {"E": (field_value(*POSITIVE), 1.0),
                   "tau": (field_value("> 0 (inf: no growth)", lambda x: x > 0,
                                       allow_inf=True), 1.0),
                   "eps_star": (field_value(*NONNEGATIVE), 0.1),
                   "k": (field_value(*NONNEGATIVE), 1.0),
                   "psi_star": (field_value(), 0.15),
                   "pi": (field_value(), 0.0),
                   "K": (_tensor, 1.0)},
    "run": dict(run_table(t_end=1.0, n_output=11, strain0=0.1),
                method=(choice("rodas4", "BDF", "Radau"), "rodas4")),
    "output": output_table(FIELD_FIELDS),
}


def cross_check(given, out):
    """Sizes and cell counts match the domain's dimension; a file domain names its mesh."""
    f = out["field"]
    dom = f["domain"]
    need = {"rectangle": 2, "box": 3, "disc": 1}.get(dom)
    if need is not None:
        if len(f["size"]) != need:
            raise SceneError("field.size", f"expected {need} number(s) for domain {dom!r}, "
                                           f"got {f['size']}")
        if len(f["cells"]) != need:
            raise SceneError("field.cells", f"expected {need} integer(s) for domain {dom!r}, "
                                            f"got {f['cells']}")
    if dom == "file" and not f["mesh"]:
        raise SceneError("field.mesh", "missing (domain = 'file' reads this mesh file)")


def simulated_time(scene):
    """The end of the simulated time span (``run.t_end``)."""
    return scene["run"]["t_end"]


def _mesh(scene):
    from continuum import meshes

    f = scene["field"]
    dom = f["domain"]
    if dom in ("rectangle", "box"):
        grids = [np.linspace(0.0, s, int(c) + 1) for s, c in zip(f["size"], f["cells"])]
        return meshes.rectangle(*grids) if dom == "rectangle" else meshes.box(*grids)
    if dom == "disc":
        return meshes.disc(f["size"][0], refinements=int(f["cells"][0]))
    if dom == "file":
        return f["mesh"]
    net = build_network(scene)
    try:
        mesh, _ = meshes.from_cell_complex(net, refinements=f["refinements"])
    except ValueError as exc:
        raise SceneError("field.tissue", str(exc)) from exc
    mesh.length_unit = getattr(net, "length_unit", None)  # a label image's (run_units)
    return mesh


def build_network(scene, polygons=True):
    """The tissue whose outline a ``domain = "tissue"`` scene meshes (with its cell complex;
    SceneError for the other domains)."""
    from cellnet.app.schema import build_source

    f = scene["field"]
    if f["domain"] != "tissue":
        raise SceneError("field.domain", f"the scene's domain is {f['domain']!r}, not a "
                                         "tissue (domain = 'tissue')")
    t = f["tissue"]
    if t.get("kind") != "label_image":
        return build_source("field.tissue", t, geometry=True)
    # a label image: its pixel size and length unit as the network model takes them
    from .network import image_spacing, read_image

    labels, file_spacing = read_image(t["path"])
    spacing, unit = image_spacing({"network": t, "units": scene.get("units")}, file_spacing)
    net = build_source("field.tissue", dict(t, spacing=spacing), geometry=True,
                       image=(labels, None))
    net.length_unit = unit
    return net


def build(scene):
    """The :class:`continuum.HydraulicField` of the scene."""
    from continuum.field import HydraulicField

    f, p = scene["field"], scene["parameters"]
    conditions = {}
    for part, spec in f["boundary"].items():
        if spec == "no-flux":
            conditions[part] = "no-flux"
        elif spec["type"] == "dirichlet":
            conditions[part] = ("dirichlet", spec["psi"])
        else:
            conditions[part] = ("robin", spec["coefficient"], spec["psi"])
    try:
        mesh = _mesh(scene)
        K = p["K"] if is_number(p["K"]) else np.array(p["K"])
        field = HydraulicField(mesh, E=make_field(p["E"]), tau=make_field(p["tau"]),
                               eps_star=make_field(p["eps_star"]), k=make_field(p["k"]),
                               psi_star=make_field(p["psi_star"]), pi=make_field(p["pi"]),
                               K=K, boundary=conditions or None, growth=f["growth"])
        field.length_unit = getattr(mesh, "length_unit", None)  # a label image's
        return field
    except ValueError as exc:
        if isinstance(exc, SceneError):
            raise
        name = str(exc).partition(":")[0]
        table = "field" if name.startswith(("mesh", "boundary", "growth")) else "parameters"
        raise model_error(exc, table) from exc


def _summary(field, res):
    summary = {"n_nodes": int(field.n_nodes), "dim": int(field.dim), "h": float(field.h)}
    if res is not None and len(res.t):
        p = res.pressure[-1]
        summary.update(t_end=float(res.t[-1]), min_pressure=float(p.min()),
                       max_pressure=float(p.max()),
                       total_volume=float(res.volume[-1].sum()),
                       total_grown_volume=float(res.grown_volume[-1].sum()),
                       water_balance_error=float(res.stats.get("water_balance_error", 0.0)))
    return summary


def compute(scene, field, context):
    """Run the field with the trackers as callbacks; a numerical failure keeps the partial
    result."""
    from cellnet.tissue import IntegrationError

    r = scene["run"]
    ok, message = True, "reached the end of t_span"
    try:
        res = field.simulate((0.0, r["t_end"]), strain0=r["strain0"], rtol=r["rtol"],
                             t_eval=output_times_of(scene), method=r["method"],
                             callbacks=context.callbacks)
    except IntegrationError as exc:
        res, ok, message = exc.partial, False, str(exc)
    return Outcome("field", ok, message, _summary(field, res), res, tissue=field)


def datasets(scene, outcome, stored):
    """Output times, the mesh and the asked nodal fields (time, node).

    Every dataset names its axes as netCDF dimensions (``time``, whose coordinate holds the
    output times, ``node``, ``axis``, ``element``, ``element_vertex``), so the file opens in
    xarray with ``engine="h5netcdf"``."""
    from cellnet.io.units import unit

    from ._tissue import run_units

    res, out = outcome.result, {}
    field = outcome.tissue
    units = run_units(scene, field)  # the scene's [units], a label image's length unit
    dim = field.dim
    out["points"] = (np.ascontiguousarray(field.x), unit(units, "length"),
                     "mesh node coordinates (node, dim)", False, ("node", "axis"))
    out["elements"] = (np.ascontiguousarray(field.mesh.t.T), "1",
                       "node indices of each triangle/tetrahedron (element, dim + 1)", False,
                       ("element", "element_vertex"))
    out["node_volume"] = (field.node_volume, unit(units, "volume", dim),
                          "lumped reference volume per node", False, ("node",))
    if res is not None:
        seconds = unit(units, "time")
        out["time"] = (res.t, seconds, "output time (the coordinate of the time dimension)",
                       True, ("time",))
        out["t"] = (res.t, seconds, "output time", True, ("time",))
        for name in scene["output"]["fields"]:
            quantity, description = _UNITS[name]
            out[name] = (getattr(res, name), unit(units, quantity, dim), description, True,
                         ("time", "node"))
    return out, {}


def vtk_frames(scene, data):
    """What ``cellnet export`` writes (:func:`cellnet.write_vtk`'s arguments): the stored
    mesh (a ``meshio.Mesh`` of its triangles or tetrahedra), the output times and the nodal
    fields (point data): the stored ones, the lumped ``node_volume`` and, where the run
    stored volumes, the elastic volume strain ``V/G - 1`` and the growth ``G/m`` (grown
    volume per reference volume); fixed points (the domain is in material coordinates).
    ValueError says why a run cannot be exported."""
    import meshio

    if "points" not in data or "elements" not in data or "t" not in data:
        raise ValueError("it stores no mesh or no output times")
    x, t = np.asarray(data["points"]), np.asarray(data["t"])
    elements = np.asarray(data["elements"], dtype=np.int64)
    mesh = meshio.Mesh(x, [("triangle" if x.shape[1] == 2 else "tetra", elements)])
    shape = (t.size, x.shape[0])
    fields = {name: np.asarray(data[name]) for name in FIELD_FIELDS
              if name in data and np.shape(data[name]) == shape}
    m = np.asarray(data["node_volume"]) if "node_volume" in data else None
    if "volume" in fields and "grown_volume" in fields:
        fields["volume_strain"] = fields["volume"] / fields["grown_volume"] - 1.0
    if "grown_volume" in fields and m is not None:
        fields["growth"] = fields["grown_volume"] / m
    if m is not None:
        fields["node_volume"] = np.broadcast_to(m, shape)
    return mesh, t, fields, None


def final_profiles(result):
    """The last nodal pressure and volume."""
    return {"pressure": np.asarray(result.pressure[-1], dtype=float),
            "volume": np.asarray(result.volume[-1], dtype=float)}


def plot(data, png):
    """The first stored field at the first and last output times on the mesh (2D), or on
    the nodes near the mid-plane ``z`` (3D)."""
    from cellnet.app.plots import labelled, save_figure, two_panels
    from cellnet.io.drawing import add_colorbar, colour_range, time_title

    name = next((n for n in FIELD_FIELDS if n in data), None)
    if name is None or "t" not in data or data["t"].size == 0 or "points" not in data:
        return False
    x, y, t = data["points"], data[name], data["t"]
    units = getattr(data, "units", {})
    length = units.get("points", "")
    fig, axes = two_panels(4)
    for ax, i in zip(axes, (0, t.size - 1)):
        lo, hi, uniform = colour_range(y[i])
        if x.shape[1] == 2:
            art = ax.tripcolor(x[:, 0], x[:, 1], data["elements"], y[i], shading="gouraud",
                               vmin=lo, vmax=hi)
        else:
            z = x[:, 2]
            mid = np.abs(z - np.median(z)) <= 0.5 * (np.ptp(z) / max(len(np.unique(z)) - 1,
                                                                      1)) + 1e-12
            art = ax.scatter(x[mid, 0], x[mid, 1], c=y[i][mid], s=8, vmin=lo, vmax=hi)
        if getattr(data, "y_down", False):  # a label image's outline, as imshow shows it
            ax.invert_yaxis()
        ax.set(xlabel=labelled("x", length), ylabel=labelled("y", length),
               title=f"{name}, {time_title(t[i], units.get('t'))}", aspect="equal")
        add_colorbar(art, ax, labelled(name, units.get(name, "")), uniform=uniform)
    return save_figure(fig, png)
