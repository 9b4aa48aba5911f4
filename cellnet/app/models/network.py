"""Adapter of ``model = "network"``: any cellnet geometry (square, hex, cubic, Voronoi in 2D
or 3D, chain, a segmented label image) and the full :class:`cellnet.Tissue`, parameters as
numbers, per-cell lists or fields.

The ``[network]`` table is a tissue description of :mod:`cellnet.tissues.sources` (its
``kind`` and that kind's options, with their defaults and checks from the table).
``kind = "label_image"`` reads ``path``: a ``.npy`` array, a ``.npz`` with ``labels`` (and
optionally ``spacing``), a ``.tif``/``.tiff`` stack (tifffile), or ``"builtin:meristem"`` for
the synthetic meristem-like image shipped with the package
(:func:`cellnet.read_label_image`); relative paths are relative to the working directory.
``spacing`` (a length or one per axis) overrides the file's unless left at its default 1;
``outline_tolerance`` (pixels) attaches the cells' polygons (2D images), their outer walls
following the outline.
"""
from __future__ import annotations

import numpy as np

from cellnet.app.schema import (NONNEGATIVE, POSITIVE, SceneError, boolean, build_source, choice,
                      complete_source, field_value, is_number, make_field, model_error,
                      output_table, run_table, source_schema)
from cellnet.tissues.sources import KINDS as NETWORK_KINDS
from cellnet.tissues.sources import SOURCES
from ._tissue import (CHECKPOINTS, TISSUE_FIELDS, UNITS, check_memory, compute,
                      final_profiles, plot, save, simulated_time)

__all__ = ["SCHEMA", "CHECKPOINTS", "build", "compute", "save", "plot", "final_profiles",
           "simulated_time", "vtk_frames", "cell_fields", "NETWORK_KINDS"]


def cell_parameters(stiffness, threshold):
    """The ``[parameters]`` table of a tissue of cells exchanging water (the network and the
    vertex model): the stiffness (``E`` or the wall modulus ``Y``, > 0), ``tau`` (> 0, inf: no
    growth), the growth threshold (``eps_star`` or ``e_star``, >= 0) and the water exchange
    (``kappa``, ``k``, ``psi_star``, ``pi``, ``kappa_outer``, ``psi_outer``)."""
    return {stiffness: (field_value(*POSITIVE), 1.0),
            "tau": (field_value("> 0 (inf: no growth)", lambda x: x > 0, allow_inf=True), 1.0),
            threshold: (field_value(*NONNEGATIVE), 0.0),
            "kappa": (field_value(*NONNEGATIVE), 1.0),
            "k": (field_value(*NONNEGATIVE), 0.0),
            "psi_star": (field_value(), 0.0),
            "pi": (field_value(*NONNEGATIVE), 0.0),
            "kappa_outer": (field_value(*NONNEGATIVE), 0.0),
            "psi_outer": (field_value(), 0.0)}

SCHEMA = {
    "network": source_schema(NETWORK_KINDS, "square"),
    "parameters": cell_parameters("E", "eps_star"),
    "physics": {"growth": (choice("linear", "green"), "linear"),
                "osmolytes": (choice("fixed", "conserved"), "fixed"),
                "division": (boolean(), False)},
    "run": run_table(t_end=1.0, n_output=11, strain0=0.02),
    "output": output_table(TISSUE_FIELDS),
}


def _check_kind_keys(given, out):
    """Keep only the options of the network's kind, with that kind's defaults and checks
    (refusing others that were given, and a missing required one)."""
    out["network"] = complete_source("network", given.get("network"), out["network"])
    return out["network"]


def cross_check(given, out):
    """Kind keys, division on open chains only, field axes within the network's dimension,
    a positive ``pi`` with conserved osmolytes, a run that fits in memory."""
    net = _check_kind_keys(given, out)
    kind = net["kind"]
    source = SOURCES[kind]
    if out["physics"]["division"] and (kind != "chain" or net["periodic"]):
        raise SceneError("physics.division", "expected false unless network.kind = "
                                             "'chain' (division is implemented for open "
                                             "chains only)")
    dim = source.dimension(net) or 3  # a label image's is known once it is read
    for sub, v in out["parameters"].items():
        if isinstance(v, dict) and v.get("axis", 0) >= dim:
            raise SceneError(f"parameters.{sub}.axis", f"expected an axis < {dim} (the "
                                                       f"{kind} network is {dim}-D), got "
                                                       f"{v['axis']}")
    if out["physics"]["osmolytes"] == "conserved":
        pi = out["parameters"]["pi"]
        if is_number(pi) and pi <= 0:
            raise SceneError("parameters.pi", "expected > 0 with physics.osmolytes = "
                                              "'conserved'")
    n_cells = source.cells(net)
    if n_cells is not None:  # a label image's size is known only once it is read
        check_memory(out, n_cells, dim, f"network.{source.count_key}")


def build_network(scene, polygons=False):
    """The :class:`cellnet.CellNetwork` of the scene's ``[network]`` table, made by its
    tissue source (:mod:`cellnet.tissues.sources`; a 2D label image's with its polygons
    attached when ``polygons``: the vertex model's, the field's outline, the export's)."""
    n = scene["network"]
    if n["kind"] != "label_image":
        return build_source("network", n, geometry=polygons)
    labels, file_spacing = read_image(n["path"])
    spacing, length_unit = image_spacing(scene, file_spacing)
    check_background(labels, n["background"], n["path"])
    net = build_source("network", dict(n, spacing=spacing), geometry=polygons,
                       image=(labels, None))
    net.length_unit = length_unit  # the run file's length unit (run_units)
    return net


def read_image(path):
    """``(labels, spacing or None)`` of a label-image scene's file
    (:func:`cellnet.read_label_image`); its errors are :class:`SceneError` on
    ``network.path``."""
    from cellnet.tissues.sources import read_label_image

    try:
        return read_label_image(path)
    except ValueError as exc:
        raise SceneError("network.path", str(exc).partition(": ")[2]) from exc


class LengthUnitWarning(UserWarning):
    """A label image's lengths stay in pixels: neither the scene's ``network.spacing`` nor
    the file states the pixel size."""


#: the length unit of a pixel size read from a file (OME-TIFF's default, ImageJ's micron, the
#: shipped meristem's)
FILE_LENGTH_UNIT = "um"


def image_spacing(scene, file_spacing):
    """``(spacing, length unit or None)`` of a label-image scene.

    The scene's ``network.spacing`` when given (not its default 1), in the scene's length
    unit; else the file's pixel size (micrometres), converted to the scene's
    ``units.length`` when that names another known length unit; else 1 with a
    :class:`LengthUnitWarning` that lengths are in pixels.
    """
    import warnings

    from cellnet.io.units import LENGTH_IN_METRES

    n = scene["network"]
    spacing = n["spacing"]
    wanted = (scene.get("units") or {}).get("length")
    if spacing != 1.0:  # the default spacing defers to the file's
        return spacing, None
    if file_spacing is None:
        warnings.warn(f"network.spacing: {n['path']} states no pixel size and the scene "
                      "gives none: lengths (positions, volumes, wall areas) are in pixels"
                      + (f", not in {wanted}" if wanted else "")
                      + "; set network.spacing (one length, or one per image axis)",
                      LengthUnitWarning, stacklevel=2)
        return spacing, None
    spacing = np.asarray(file_spacing, dtype=float)
    if wanted is None or wanted == FILE_LENGTH_UNIT:
        return spacing.tolist(), FILE_LENGTH_UNIT
    if wanted in LENGTH_IN_METRES:
        factor = LENGTH_IN_METRES[FILE_LENGTH_UNIT] / LENGTH_IN_METRES[wanted]
        return (spacing * factor).tolist(), wanted
    raise SceneError("units.length", f"{wanted!r}: the pixel size of {n['path']} is in "
                                     f"{FILE_LENGTH_UNIT}, which cannot be converted to it "
                                     f"(known: {', '.join(LENGTH_IN_METRES)}); give "
                                     f"network.spacing in {wanted}")


def check_background(labels, background, path):
    """A background label that no pixel carries is an error (the outside would otherwise
    become a cell, or vanish unnoticed); the default 0 on an image without it means that
    every label is a cell."""
    if background is None or background == 0:
        return
    arr = np.asarray(labels)
    if not np.any(arr == background):
        present = np.unique(arr)
        shown = ", ".join(str(int(v)) for v in present[:8]) + (", ..." if present.size > 8
                                                              else "")
        raise SceneError("network.background", f"label {background} does not occur in "
                                               f"{path} (labels {shown}); give the label "
                                               "of the outside (the default 0 when every "
                                               "label is a cell)")


def build(scene):
    """The :class:`cellnet.Tissue` with the scene's parameters and fields."""
    from cellnet.tissue import Tissue

    net = build_network(scene)
    p, phys = scene["parameters"], scene["physics"]
    fields = {k: make_field(v, net, f"parameters.{k}",  # regions: SceneError on their key
                            walls=net.edges if k == "kappa" else None) for k, v in p.items()}
    try:
        return Tissue(net, **fields,
                      growth=phys["growth"], osmolytes=phys["osmolytes"],
                      division=phys["division"])
    except ValueError as exc:
        raise model_error(exc) from exc


def vtk_frames(scene, data):
    """What ``cellnet export --vtk`` writes (:func:`cellnet.write_vtk`'s arguments): the
    tissue rebuilt from the stored scene by its tissue source (a 2D label image as its cell
    polygons), the output times and the stored per-cell fields; fixed geometry (``points``
    None). ValueError says why a run cannot be exported."""
    from cellnet.io.storage import FIELDS

    if "network" not in scene or "t" not in data:
        raise ValueError("it stores no tissue run (no scene network or no output times)")
    stored = stored_tissue(data)
    if stored is not None:  # the cells the file keeps: no source is read again
        t = data["t"]
        fields = {name: data[name] for name in FIELDS
                  if name in data and data[name].shape == (t.size, stored.n_cells)}
        if "network/cell_label" in data and not hasattr(stored, "labels"):
            fields["cell_label"] = np.broadcast_to(
                np.asarray(data["network/cell_label"], dtype=float), (t.size, stored.n_cells))
        return stored, t, fields, None
    net = build_network(scene, polygons=scene["network"].get("kind") == "label_image")
    if net.geometry is None:
        raise ValueError(f"its tissue (kind {scene['network'].get('kind')!r}) has no cell "
                         "geometry to export")
    t = data["t"]
    fields = {name: data[name] for name in FIELDS
              if name in data and data[name].shape == (t.size, net.n_cells)}
    return net, t, fields, None


def stored_tissue(data):
    """The cells a run file keeps (:mod:`cellnet.io.sections`): a 2D tissue's polygons or a
    3D one's polyhedra (:class:`~cellnet.io.sections.CellMesh`), a 3D label image
    (:class:`~cellnet.io.sections.LabelVolume`); None for files without them (chains,
    graph-only networks, files of older versions)."""
    from cellnet.io.sections import CellMesh, LabelVolume, stored_cells

    if "network/cell_polygon_points" in data:
        p, s = data["network/cell_polygon_points"], data["network/cell_polygon_start"]
        return CellMesh(p, [[np.arange(s[c], s[c + 1])] for c in range(s.size - 1)])
    cells = stored_cells(data)
    if isinstance(cells, LabelVolume) and cells.dim == 2:
        return None
    return cells


def cell_fields(data):
    """What ``cellnet plot --field/--times`` draws: the stored cells of a 2D tissue
    (:class:`cellnet.app.plots.StoredCells`; a 2D label image's polygons rebuilt from the
    stored scene by its tissue source, as the file stores none) and the stored per-cell
    fields, name -> ``(n_t, n_cells)``. FieldPlotError if the run has no cell polygons
    (chains, 3D tissues, graph-only networks, an image no longer where the scene says)."""
    from cellnet.app.plots import FieldPlotError, StoredCells
    from cellnet.io.storage import FIELDS

    if "t" not in data:
        raise FieldPlotError("the run stores no output times")
    stored = stored_tissue(data)
    if stored is not None and stored.dim == 3:  # drawn as sections
        shape = (data["t"].size, stored.n_cells)
        return stored, {name: data[name] for name in FIELDS
                        if name in data and data[name].shape == shape}
    if "network/cell_polygon_points" in data:
        cells = StoredCells(data["network/cell_polygon_points"],
                            data["network/cell_polygon_start"])
    else:
        cells = _image_cells(getattr(data, "scene", None) or {}, FieldPlotError, StoredCells)
    shape = (data["t"].size, cells.n_cells)
    return cells, {name: data[name] for name in FIELDS
                   if name in data and data[name].shape == shape}


def _image_cells(scene, error, stored_cells):
    """The cell polygons of a 2D label-image run, rebuilt from its stored scene."""
    net = scene.get("network") or {}
    if net.get("kind") != "label_image":
        raise error("the run stores no cell polygons (only 2D tissues built from geometry "
                    "and 2D label images are drawn as cells)")
    try:
        g = build_network(scene, polygons=True).geometry
    except ValueError as exc:
        raise error(f"its label image cannot be drawn as cells: {exc}") from exc
    start = np.concatenate([[0], np.cumsum([len(c) for c in g.cell_vertices])])
    return stored_cells(np.asarray(g.vertices)[np.concatenate(g.cell_vertices)], start)
