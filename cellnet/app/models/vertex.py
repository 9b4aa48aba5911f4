"""Adapter of ``model = "vertex"``: :class:`cellnet.VertexTissue` on a bounded 2D tissue
(hexagonal, square or Voronoi cells, or a 2D label image's polygons, see
:func:`cellnet.tissues.label_image.polygon_complex`), parameters as numbers, per-cell lists or fields.

The ``[network]`` table is the network model's, a tissue source of
:mod:`cellnet.tissues.sources` (2D bounded kinds only; a label image's ``outline_tolerance``
shapes its outer walls); ``[parameters]``
holds the wall modulus ``Y``, ``tau``, ``e_star`` (per cell, or fields of position: walls
take their cells' mean), the conductances and the water sources; ``[physics]`` the osmolyte
mode, the outer-wall modulus factor and division (Errera's rule).
"""
from __future__ import annotations

import numpy as np

from cellnet.app.outcome import Outcome
from cellnet.app.schema import (POSITIVE, SceneError, boolean, choice, is_number, make_field,
                      model_error, number, output_table, output_times_of, run_table,
                      source_schema)
from .network import _check_kind_keys, build_network, cell_parameters

__all__ = ["SCHEMA", "build", "compute", "datasets", "plot", "final_profiles",
           "simulated_time", "cross_check", "vtk_frames", "vtk_extra", "cell_fields",
           "load_vertex_result", "stored_topologies"]

VERTEX_FIELDS = ("vertices", "volume", "pressure", "water_potential", "osmotic_pressure",
                 "rest_length", "wall_length", "wall_strain", "tension")
#: the stored fields with one value per wall (the others are per cell, or ``vertices``)
WALL_FIELDS = ("rest_length", "wall_length", "wall_strain", "tension")
#: quantity (a name of :data:`cellnet.io.units.QUANTITIES`, written in the scene's
#: ``[units]``) and description of each stored field
_DESCRIPTIONS = {
    "vertices": ("length", "vertex positions (time, vertex, xy)"),
    "volume": ("area", "cell water volume (area, unit thickness) (time, cell)"),
    "pressure": ("pressure", "cell turgor, the multiplier of the area constraint (time, cell)"),
    "water_potential": ("pressure", "cell water potential p - pi (time, cell)"),
    "osmotic_pressure": ("pressure", "cell osmotic pressure pi (time, cell)"),
    "rest_length": ("length", "wall rest length (time, wall)"),
    "wall_length": ("length", "wall length between its vertices (time, wall)"),
    "wall_strain": ("1", "wall elastic strain l/L - 1 (time, wall)"),
    "tension": ("tension", "wall tension Y e, force per unit thickness (time, wall)"),
}
UNITS = True  # computed in the units of the scene's [units] table
KINDS_2D = ("hex", "square", "voronoi", "label_image")

SCHEMA = {
    "network": source_schema(KINDS_2D, "hex"),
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
    if net.get("periodic"):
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

    net = build_network(scene, polygons=True)
    p, phys = scene["parameters"], scene["physics"]
    fields = {k: make_field(v, net, f"parameters.{k}",
                            walls=net.geometry.wall_cells if k == "kappa" else None)
              for k, v in p.items()}
    # fields of position: the model evaluates Y, tau, e_star, kappa at wall midpoints and
    # the rest at cell centroids, so a field table works for every parameter
    try:
        model = VertexTissue(net, **fields, osmolytes=phys["osmolytes"],
                             outer_wall_factor=phys["outer_wall_factor"],
                             division=phys["division"])
    except ValueError as exc:
        raise model_error(exc) from exc
    model.length_unit = getattr(net, "length_unit", None)  # a label image's (run_units)
    model.cell_label = getattr(net, "cell_label", None)  # the segmentation's labels
    return model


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
    from cellnet.numerics.errors import IntegrationError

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


def _table(cycles):
    """Vertex cycles of different lengths as one ``-1``-padded int table."""
    width = max(len(c) for c in cycles)
    table = np.full((len(cycles), width), -1, dtype=np.int64)
    for i, c in enumerate(cycles):
        table[i, :len(c)] = c
    return table


#: netCDF dimensions of the stored fields (after the leading ``time``)
_DIMS = dict(vertices=("vertex", "axis"), rest_length=("wall",), wall_length=("wall",),
             wall_strain=("wall",), tension=("wall",))


def datasets(scene, outcome, stored):
    """Output times, the asked fields (time first; padded with NaN after divisions, with the
    counts per output), and the topology over time: ``topology/<k>/cell_vertices`` (vertex
    cycles, -1 padded) and ``topology/<k>/wall_vertices`` of every distinct topology ``k``
    (a new one after each division), ``topology_index`` (the ``k`` of each output) and, for
    older readers, ``cell_vertices``, the cells of the last output.

    Every dataset names its axes as netCDF dimensions (``time``, whose coordinate holds the
    output times, ``cell``, ``vertex``, ``wall``, ``axis``, ``corner``; in a topology group
    ``epoch_cell``, ``epoch_wall``, ``epoch_corner`` and ``end``, that epoch's counts), so
    the file opens in xarray with ``engine="h5netcdf"``."""
    from cellnet.io.units import unit

    from ._tissue import run_units

    res = outcome.result
    if res is None or len(res.t) == 0:
        return {}, {}
    units = run_units(scene, outcome.tissue)
    seconds = unit(units, "time")
    out = {"time": (res.t, seconds, "output time (the coordinate of the time dimension)",
                    True, ("time",)),
           "t": (res.t, seconds, "output time", True, ("time",)),
           "n_cells": (res.n_cells, "1", "number of cells at each output", True, ("time",))}
    for name in scene["output"]["fields"]:
        quantity, desc = _DESCRIPTIONS[name]
        value = getattr(res, name)
        if isinstance(value, list):
            value = _padded(value, np.nan)
            desc += ", NaN-padded where cells divided"
        out[name] = (np.asarray(value, dtype=float), unit(units, quantity, 2), desc, True,
                     ("time",) + _DIMS.get(name, ("cell",)))
    index = np.asarray(res.topology if res.topology is not None else np.zeros(len(res.t)),
                       dtype=np.int64)
    out["topology_index"] = (index, "1", "the topology/<k> group of each output (cells and "
                             "walls change when cells divide)", True, ("time",))
    for k in np.unique(index):
        i = int(np.flatnonzero(index == k)[0])
        cycles = res.cell_vertices[i] if res.divided else res.cell_vertices
        walls = res.wall_vertices[i] if res.divided else res.wall_vertices
        out[f"topology/{k}/cell_vertices"] = (
            _table(cycles), "1", "counter-clockwise vertex cycle of each cell (-1 padded)",
            False, ("epoch_cell", "epoch_corner"))
        out[f"topology/{k}/wall_vertices"] = (
            np.asarray(walls, dtype=np.int64), "1", "the two vertices of each wall", False,
            ("epoch_wall", "end"))
    labels = getattr(outcome.tissue, "cell_label", None)
    n0 = int(np.asarray(res.n_cells)[0])
    out["cell_label"] = (np.arange(n0) if labels is None else np.asarray(labels), "1",
                         "segmentation label of each initial cell (a label image's; else "
                         "the cell index)", False, ("initial_cell",))
    cycles = res.cell_vertices[-1] if res.divided else res.cell_vertices
    out["cell_vertices"] = (_table(cycles), "1", "counter-clockwise vertex cycle of each "
                            "cell at the last output (-1 padded)", False, ("cell", "corner"))
    return out, {"scalars": dict(outcome.summary)}


def stored_topologies(data):
    """The topology of each stored output: a list (one item per output) of
    ``(cell cycles, wall_vertices)``, the cycles a list of int arrays; outputs of one
    topology share the same objects. ``wall_vertices`` is None in files written before the
    topology was stored over time (they hold only the last output's cells)."""
    n_t = len(data["t"])
    if "topology_index" not in data:  # older files: one set of cells
        table = np.asarray(data["cell_vertices"])
        one = ([row[row >= 0] for row in table], None)
        return [one] * n_t
    cache = {}
    out = []
    for k in np.asarray(data["topology_index"], dtype=np.int64):
        if k not in cache:
            table = np.asarray(data[f"topology/{k}/cell_vertices"])
            cache[k] = ([row[row >= 0] for row in table],
                        np.asarray(data[f"topology/{k}/wall_vertices"], dtype=np.int64))
        out.append(cache[k])
    return out


def load_vertex_result(path):
    """A stored vertex run read back as a :class:`cellnet.VertexResult`.

    The fields that were stored come back (``None`` for the others), with the NaN padding of
    divided runs removed: then, as :meth:`cellnet.VertexTissue.simulate` returns them, one
    array per output, and ``cell_vertices`` / ``wall_vertices`` per output.
    """
    import json

    import h5py

    from cellnet.app.plots import read_run

    model, data = read_run(path)
    if model != "vertex":
        raise ValueError(f"path: {path} is a run of model {model!r}, not 'vertex'")
    with h5py.File(path, "r") as f:
        success, message = bool(f.attrs["success"]), str(f.attrs["message"])
        scene = json.loads(f.attrs.get("scene", "{}"))
    return _stored_result(data, stats=dict(scene.get("summary", {})), success=success,
                          message=message)


def _stored_result(data, **attrs):
    """The :class:`cellnet.VertexResult` of a run's datasets (:func:`load_vertex_result`
    without the file; ``attrs`` are its ``stats``, ``success`` and ``message``)."""
    from cellnet.vertex import VertexResult

    topo = stored_topologies(data)
    index = np.asarray(data.get("topology_index", np.zeros(len(data["t"]))), dtype=np.int64)
    divided = np.unique(index).size > 1
    n_cells = np.asarray(data["n_cells"], dtype=np.int64)
    n_walls = [len(w) if w is not None else None for _, w in topo]
    fields = {}
    for name in VERTEX_FIELDS:
        if name not in data:
            continue
        arr = np.asarray(data[name])
        if not divided:
            fields[name] = arr
        elif name == "vertices":
            n_v = [1 + int((np.concatenate(cyc) if w is None else w).max()) for cyc, w in topo]
            fields[name] = [row[:m] for row, m in zip(arr, n_v)]
        elif name in WALL_FIELDS:
            fields[name] = [row[:m] for row, m in zip(arr, n_walls)]
        else:
            fields[name] = [row[:m] for row, m in zip(arr, n_cells)]
    cycles = [c for c, _ in topo] if divided else topo[0][0]
    walls = [w for _, w in topo] if divided else topo[0][1]
    return VertexResult(t=np.asarray(data["t"]), **{n: fields.get(n) for n in VERTEX_FIELDS},
                        cell_vertices=cycles, n_cells=n_cells, wall_vertices=walls,
                        topology=index, **attrs)


def final_profiles(result):
    """The last pressure and volume of each cell (sweeps)."""
    return {"pressure": np.asarray(result.pressure[-1], dtype=float),
            "volume": np.asarray(result.volume[-1], dtype=float)}


def plot(data, png):
    """The deformed cells at the first and last output, coloured by turgor (or volume)."""
    from matplotlib.collections import PolyCollection

    from cellnet.app.plots import labelled, save_figure, two_panels
    from cellnet.io.drawing import add_colorbar, colour_range, time_title

    if "t" not in data or data["t"].size == 0 or "vertices" not in data \
            or "cell_vertices" not in data:
        return False
    name = next((n for n in ("pressure", "volume") if n in data), None)
    t, X = data["t"], data["vertices"]
    units = getattr(data, "units", {})
    topo = stored_topologies(data)
    fig, (ax1, ax2) = two_panels(5)
    for ax, i in ((ax1, 0), (ax2, len(t) - 1)):
        cycles = topo[i][0]
        polys = [X[i][c] for c in cycles]  # each output with its own cells
        values = None if name is None else np.asarray(data[name][i])[:len(polys)]
        pc = PolyCollection(polys, array=values, cmap="viridis", edgecolors="k",
                            linewidths=0.4)
        ax.add_collection(pc)
        ax.autoscale_view()
        if getattr(data, "y_down", False):  # a label image's cells, as imshow shows it
            ax.invert_yaxis()
        ax.set(aspect="equal", title=f"{time_title(t[i], units.get('t'))}, "
                                     f"{len(polys)} cells",
               xlabel=labelled("x", units.get("vertices", "")),
               ylabel=labelled("y", units.get("vertices", "")))
        if values is not None:
            lo, hi, uniform = colour_range(values)
            pc.set_clim(lo, hi)
            add_colorbar(pc, ax, labelled(name, units.get(name, "")), uniform=uniform,
                         shrink=0.8)
    return save_figure(fig, png)


def vtk_frames(scene, data):
    """What ``cellnet export --vtk`` writes (:func:`cellnet.write_vtk`'s arguments): the
    cells, the output times, the stored per-cell fields and the stored vertex positions of
    each output (the deforming cells). Without divisions the cells are the complex rebuilt
    from the stored scene (checked against the stored cells); after divisions, one set of
    cells per output, read from its stored topology. ValueError says why a run cannot be
    exported (no stored vertices, a scene that no longer rebuilds the stored cells)."""
    from cellnet.io.export import VERTEX_CELL_FIELDS, _Polygons

    _check_cells_stored(data, ValueError)
    fields = {name: data[name] for name in VERTEX_CELL_FIELDS if name in data}
    topo = stored_topologies(data)
    n = np.asarray(data.get("n_cells", [len(data["cell_vertices"])]))
    if "cell_label" in data and np.all(n == len(data["cell_label"])):
        fields["cell_label"] = np.broadcast_to(np.asarray(data["cell_label"], dtype=float),
                                               (len(n), len(data["cell_label"])))
    if len({id(c) for c, _ in topo}) > 1 or np.any(n != n[0]) or "topology_index" in data:
        # the cells the file keeps, each output with its topology: no source read again
        X = data["vertices"]
        shared = {}
        frames = []
        for k, (cycles, walls) in enumerate(topo):
            if id(cycles) not in shared:
                shared[id(cycles)] = _Polygons(cycles, 1 + int(walls.max()))
            frames.append(shared[id(cycles)])
        return frames, data["t"], fields, X
    g = build_network(scene, polygons=True).geometry
    table = np.asarray(data["cell_vertices"])
    same = len(table) == g.n_cells and all(
        np.array_equal(row[row >= 0], c) for row, c in zip(table, g.cell_vertices))
    if not same:
        raise ValueError("the stored scene does not rebuild the stored cells")
    return g, data["t"], fields, data["vertices"]


def _check_cells_stored(data, error):
    """Raise ``error`` (ValueError or FieldPlotError) where the run does not store each
    output's cells at its vertex positions: no vertices, or cells that divided in a file of
    an older version (it holds only the last output's cells)."""
    if "t" not in data or "vertices" not in data or "cell_vertices" not in data:
        raise error("it stores no vertex positions (add 'vertices' to output.fields)")
    n = np.asarray(data.get("n_cells", [len(data["cell_vertices"])]))
    if "topology_index" not in data and np.any(n != n[0]):
        raise error("cells divided during the run and this file (of an older version) "
                    "stores only the last output's cells")


def vtk_extra(scene, data, out):
    """What ``cellnet export`` writes besides the cells' series ``out``: the walls of each
    output as VTK line cells at that output's vertex positions, with the stored per-wall
    fields (any of ``wall_length``, ``rest_length`` in length, ``wall_strain``, ``tension``
    in force per unit thickness) as cell data, in ``<stem>_walls.pvd`` beside ``out``
    (frames ``<stem>_walls_<k>.vtu``); after divisions each frame holds that output's walls.
    Nothing is written when the run stores no per-wall field. Called after
    :func:`vtk_frames` accepted the run.

    Returns
    -------
    list of (list of pathlib.Path, list of str)
        Per series written: its files (the ``.pvd`` last) and its fields.

    Raises
    ------
    ValueError
        Before anything is written: non-finite vertex positions, fewer stored values than
        walls.
    """
    from cellnet.io.export import _write_walls

    names = [name for name in WALL_FIELDS if name in data]
    if not names:
        return []
    res = _stored_result(data)
    if res.wall_vertices is None:
        # a file of an older version, undivided (vtk_frames refuses divided ones): the
        # walls of the tissue the stored scene rebuilds, whose cells vtk_frames checked
        res.wall_vertices = build_network(scene, polygons=True).geometry.wall_vertices
    files = _write_walls(out, res, {name: getattr(res, name) for name in names})
    return [(files, names)]


def cell_fields(data):
    """What ``cellnet plot --field/--times`` draws: the cells of every stored output at
    that output's vertex positions (a list of :class:`cellnet.app.plots.StoredCells`, one
    per output, their unit the stored vertices'; after divisions each output's own cells)
    and the stored per-cell fields, name -> ``(n_t, n_cells)``, NaN-padded after divisions.
    FieldPlotError if the run does not store each output's cells (no vertices, or an older
    file of a divided run)."""
    from cellnet.io.export import VERTEX_CELL_FIELDS

    from cellnet.app.plots import FieldPlotError, StoredCells

    _check_cells_stored(data, FieldPlotError)
    unit = getattr(data, "units", {}).get("vertices", "")
    cells = []
    for x, (cycles, _) in zip(np.asarray(data["vertices"]), stored_topologies(data)):
        start = np.concatenate([[0], np.cumsum([len(c) for c in cycles])])
        cells.append(StoredCells(x[np.concatenate(cycles)], start, length_unit=unit))
    return cells, {name: data[name] for name in VERTEX_CELL_FIELDS if name in data}
