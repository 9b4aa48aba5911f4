"""Adapter of ``model = "vertex"``: :class:`cellnet.VertexTissue` on a bounded 2D tissue
(hexagonal, square or Voronoi cells), parameters as numbers, per-cell lists or fields.

The ``[network]`` table is the network model's (2D bounded kinds only); ``[parameters]``
holds the wall modulus ``Y``, ``tau``, ``e_star`` (per cell, or fields of position: walls
take their cells' mean), the conductances and the water sources; ``[physics]`` the osmolyte
mode, the outer-wall modulus factor and division (Errera's rule).
"""
from __future__ import annotations

import numpy as np

from ..outcome import Outcome
from ..schema import (POSITIVE, SceneError, boolean, choice, is_number, make_field,
                      model_error, number, output_table, output_times_of, run_table)
from .network import SCHEMA as _NETWORK_SCHEMA
from .network import _check_kind_keys, build_network, cell_parameters

__all__ = ["SCHEMA", "build", "compute", "datasets", "plot", "final_profiles",
           "simulated_time", "cross_check", "vtk_frames"]

VERTEX_FIELDS = ("vertices", "volume", "pressure", "water_potential", "rest_length",
                 "wall_strain", "tension")
_DESCRIPTIONS = {
    "vertices": ("length", "vertex positions (time, vertex, xy)"),
    "volume": ("length^2", "cell water volume (area, unit thickness) (time, cell)"),
    "pressure": ("pressure", "cell turgor, the multiplier of the area constraint (time, cell)"),
    "water_potential": ("pressure", "cell water potential p - pi (time, cell)"),
    "rest_length": ("length", "wall rest length (time, wall)"),
    "wall_strain": ("1", "wall elastic strain l/L - 1 (time, wall)"),
    "tension": ("force/length", "wall tension Y e (time, wall)"),
}
KINDS_2D = ("hex", "square", "voronoi")

SCHEMA = {
    "network": dict(_NETWORK_SCHEMA["network"], kind=(choice(*KINDS_2D), "hex")),
    "parameters": cell_parameters("Y", "e_star"),
    "physics": {"osmolytes": (choice("fixed", "conserved"), "fixed"),
                "outer_wall_factor": (number(*POSITIVE), 1.0),
                "division": (boolean(), False)},
    "run": run_table(t_end=1.0, n_output=11, strain0=0.05),
    "output": output_table(VERTEX_FIELDS, ["vertices", "volume", "pressure", "wall_strain"]),
}


def cross_check(given, out):
    """Kind keys of the network, a bounded tissue, a positive ``pi`` with conserved
    osmolytes, a positive initial strain (a tissue at zero tension is a mechanism)."""
    net = _check_kind_keys(given, out)
    if net["periodic"]:
        raise SceneError("network.periodic", "expected false: the vertex model needs a "
                                             "bounded tissue")
    if out["physics"]["osmolytes"] == "conserved":
        pi = out["parameters"]["pi"]
        if is_number(pi) and pi <= 0:
            raise SceneError("parameters.pi", "expected > 0 with physics.osmolytes = "
                                              "'conserved'")
    s0 = out["run"]["strain0"]
    if is_number(s0) and s0 <= 0:
        raise SceneError("run.strain0", "expected > 0: the walls start in tension (at zero "
                                        f"tension the tissue is a mechanism), got {s0}")


def simulated_time(scene):
    """The end of the simulated time span (``run.t_end``)."""
    return scene["run"]["t_end"]


def build(scene):
    """The :class:`cellnet.VertexTissue` of the scene."""
    from cellnet.vertex import VertexTissue

    net = build_network(scene)
    p, phys = scene["parameters"], scene["physics"]
    fields = {k: make_field(v) for k, v in p.items()}
    # fields of position: the model evaluates Y, tau, e_star, kappa at wall midpoints and
    # the rest at cell centroids, so a field table works for every parameter
    try:
        return VertexTissue(net, **fields, osmolytes=phys["osmolytes"],
                            outer_wall_factor=phys["outer_wall_factor"],
                            division=phys["division"])
    except ValueError as exc:
        raise model_error(exc) from exc


def _summary(model, res):
    if res is None or len(res.t) == 0:
        return {"t_end": float("nan"), "n_cells": int(model.complex.n_cells)}
    p = np.asarray(res.pressure[-1])
    V, V0 = np.asarray(res.volume[-1]), np.asarray(res.volume[0])
    e = np.asarray(res.wall_strain[-1])
    return {"t_end": float(res.t[-1]), "n_cells": int(p.size),
            "mean_pressure": float(p.mean()), "min_pressure": float(p.min()),
            "max_pressure": float(p.max()), "volume_ratio": float(V.sum() / V0.sum()),
            "min_wall_strain": float(e.min()), "max_wall_strain": float(e.max()),
            "divisions": int(res.stats.get("divisions", 0)),
            "water_balance_error": float(res.stats.get("water_balance_error", 0.0)),
            "equilibrium_residual": float(res.stats.get("equilibrium_residual", 0.0))}


def compute(scene, model, context):
    """Run the tissue; a loss of stability or a tracker's stop keeps the partial result."""
    from cellnet.errors import IntegrationError

    r = scene["run"]
    try:
        res = model.simulate((0.0, r["t_end"]), strain0=r["strain0"],
                             t_eval=output_times_of(scene), rtol=r["rtol"],
                             callbacks=context.callbacks)
        ok, message = True, "reached the end of t_span"
    except IntegrationError as exc:
        res, ok, message = exc.partial, False, str(exc)
    except ValueError as exc:
        raise model_error(exc) from exc
    return Outcome("vertex", ok, message, _summary(model, res), res, model)


def _padded(rows, fill):
    """Per-output arrays of different lengths (cells divided) as one padded array."""
    rows = [np.asarray(a) for a in rows]
    n = max(a.shape[0] for a in rows)
    out = np.full((len(rows), n) + rows[0].shape[1:], fill, dtype=float)
    for i, a in enumerate(rows):
        out[i, :a.shape[0]] = a
    return out


def datasets(scene, outcome, stored):
    """Output times, the asked fields (time first; padded with NaN after divisions, with the
    counts per output) and the cells of the last output (vertex cycles, -1 padded)."""
    res = outcome.result
    if res is None or len(res.t) == 0:
        return {}, {}
    out = {"t": (res.t, "time", "output time", True),
           "n_cells": (res.n_cells, "1", "number of cells at each output", True)}
    for name in scene["output"]["fields"]:
        units, desc = _DESCRIPTIONS[name]
        value = getattr(res, name)
        if isinstance(value, list):
            value = _padded(value, np.nan)
            desc += ", NaN-padded where cells divided"
        out[name] = (np.asarray(value, dtype=float), units, desc, True)
    cycles = res.cell_vertices[-1] if res.divided else res.cell_vertices
    width = max(len(c) for c in cycles)
    table = np.full((len(cycles), width), -1, dtype=np.int64)
    for i, c in enumerate(cycles):
        table[i, :len(c)] = c
    out["cell_vertices"] = (table, "1", "counter-clockwise vertex cycle of each cell at the "
                            "last output (-1 padded)", False)
    return out, {"scalars": dict(outcome.summary)}


def final_profiles(result):
    """The last pressure and volume of each cell (sweeps)."""
    return {"pressure": np.asarray(result.pressure[-1], dtype=float),
            "volume": np.asarray(result.volume[-1], dtype=float)}


def plot(data, png):
    """The deformed cells at the first and last output, coloured by turgor (or volume)."""
    from matplotlib.collections import PolyCollection

    from ..plots import save_figure, two_panels

    if "t" not in data or data["t"].size == 0 or "vertices" not in data \
            or "cell_vertices" not in data:
        return False
    name = next((n for n in ("pressure", "volume") if n in data), None)
    t, X, table = data["t"], data["vertices"], np.asarray(data["cell_vertices"])
    last = [X[-1][row[row >= 0]] for row in table]
    fig, (ax1, ax2) = two_panels(5)
    n0 = int(data["n_cells"][0]) if "n_cells" in data else len(table)
    first = [X[0][row[row >= 0]] for row in table[:n0]] if n0 == len(table) else None
    for ax, polys, i in ((ax1, first, 0), (ax2, last, -1)):
        if polys is None:
            ax.set_axis_off()
            ax.set_title("(topology changed by division)")
            continue
        values = None if name is None else np.asarray(data[name][i])[:len(polys)]
        pc = PolyCollection(polys, array=values, cmap="viridis", edgecolors="k",
                            linewidths=0.4)
        ax.add_collection(pc)
        ax.autoscale_view()
        ax.set(aspect="equal", title=f"t = {t[i]:.3g}")
        ax.set_axis_off()
        if values is not None:
            fig.colorbar(pc, ax=ax, shrink=0.8, label=name)
    return save_figure(fig, png)


def vtk_frames(scene, data):
    """What ``cellnet export --vtk`` writes (:func:`cellnet.write_vtk`'s arguments): the
    complex rebuilt from the stored scene, the output times, the stored per-cell fields and
    the stored vertex positions of each output (the deforming cells). ValueError says why a
    run cannot be exported (no stored vertices, divisions, a scene that no longer rebuilds
    the stored cells)."""
    from cellnet.export import VERTEX_CELL_FIELDS

    if "t" not in data or "vertices" not in data or "cell_vertices" not in data:
        raise ValueError("it stores no vertex positions (add 'vertices' to output.fields)")
    n = np.asarray(data.get("n_cells", [len(data["cell_vertices"])]))
    if np.any(n != n[0]):
        raise ValueError("cells divided during the run, so its outputs do not share one set "
                         "of cells; only runs without division can be exported")
    g = build_network(scene).geometry
    table = np.asarray(data["cell_vertices"])
    same = len(table) == g.n_cells and all(
        np.array_equal(row[row >= 0], c) for row, c in zip(table, g.cell_vertices))
    if not same:
        raise ValueError("the stored scene does not rebuild the stored cells")
    fields = {name: data[name] for name in VERTEX_CELL_FIELDS if name in data}
    return g, data["t"], fields, data["vertices"]
