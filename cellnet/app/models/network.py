"""Adapter of ``model = "network"``: any cellnet geometry (square, hex, cubic, Voronoi in 2D
or 3D, chain, a segmented label image) and the full :class:`cellnet.Tissue`, parameters as
numbers, per-cell lists or fields.

``kind = "label_image"`` reads ``path``: a ``.npy`` array, a ``.npz`` with ``labels`` (and
optionally ``spacing``), a ``.tif``/``.tiff`` stack (tifffile), or ``"builtin:meristem"`` for
the synthetic meristem-like image shipped with the package; relative paths are relative to the
working directory. ``spacing`` (a length or one per axis) overrides the file's unless left at
its default 1.
"""
from __future__ import annotations

import numpy as np

from cellnet.app.schema import (NONNEGATIVE, POSITIVE, SceneError, boolean, choice, field_value,
                      integer, is_number, make_field, model_error, number, numbers,
                      output_table, run_table)
from ._tissue import (CHECKPOINTS, TISSUE_FIELDS, UNITS, check_memory, compute,
                      final_profiles, plot, save, simulated_time)

__all__ = ["SCHEMA", "CHECKPOINTS", "build", "compute", "save", "plot", "final_profiles",
           "simulated_time", "vtk_frames", "cell_fields", "NETWORK_KINDS"]

NETWORK_KINDS = ("square", "hex", "cubic", "voronoi", "chain", "label_image")
KIND_KEYS = {
    "square": ("nx", "ny", "spacing", "periodic"),
    "hex": ("nx", "ny", "spacing", "periodic"),
    "cubic": ("nx", "ny", "nz", "spacing", "periodic"),
    "voronoi": ("n", "box", "seed", "lloyd_iterations", "periodic"),
    "chain": ("n", "spacing", "periodic"),
    "label_image": ("path", "spacing", "background"),
}
_AT_LEAST_1 = integer("an integer >= 1", lambda x: x >= 1)


def _text(key, v):
    if not isinstance(v, str) or not v:
        raise SceneError(key, f"expected a non-empty string (a file path), got {v!r}")
    return v


def _spacing(key, v):
    """A length > 0 or a list of them (one per image axis)."""
    if isinstance(v, list):
        return numbers("a list of numbers > 0", lambda x: x > 0)(key, v)
    return number(*POSITIVE)(key, v)
_NONNEG_INT = integer("an integer >= 0", lambda x: x >= 0)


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
    "network": {"kind": (choice(*NETWORK_KINDS), "square"),
                "nx": (_AT_LEAST_1, 10), "ny": (_AT_LEAST_1, 10), "nz": (_AT_LEAST_1, 4),
                "n": (integer("an integer >= 2", lambda x: x >= 2), 50),
                "spacing": (_spacing, 1.0),
                "periodic": (boolean(), False),
                "box": (numbers("a list of 2 or 3 numbers > 0 (2D or 3D)", lambda x: x > 0),
                        [7.0, 7.0]),
                "path": (_text, None),
                "background": (integer(), 0),
                "seed": (_NONNEG_INT, 0),
                "lloyd_iterations": (_NONNEG_INT, 0)},
    "parameters": cell_parameters("E", "eps_star"),
    "physics": {"growth": (choice("linear", "green"), "linear"),
                "osmolytes": (choice("fixed", "conserved"), "fixed"),
                "division": (boolean(), False)},
    "run": run_table(t_end=1.0, n_output=11, strain0=0.02),
    "output": output_table(TISSUE_FIELDS),
}


def _check_kind_keys(given, out):
    """Keep only the keys of the network's kind (refusing others that were given)."""
    net = out["network"]
    kind = net["kind"]
    for sub in given.get("network", {}):
        if sub != "kind" and sub not in KIND_KEYS[kind]:
            raise SceneError(f"network.{sub}", f"not used by kind {kind!r} (its keys: "
                                               f"{', '.join(('kind',) + KIND_KEYS[kind])})")
    out["network"] = {k: v for k, v in net.items()  # the completed table: its keys only
                      if k == "kind" or k in KIND_KEYS[kind]}
    return net


def cross_check(given, out):
    """Kind keys, division on open chains only, field axes within the network's dimension,
    a positive ``pi`` with conserved osmolytes."""
    net = _check_kind_keys(given, out)
    kind = net["kind"]
    if out["physics"]["division"] and (kind != "chain" or net["periodic"]):
        raise SceneError("physics.division", "expected false unless network.kind = "
                                             "'chain' (division is implemented for open "
                                             "chains only)")
    if kind != "label_image" and isinstance(net.get("spacing"), list):
        raise SceneError("network.spacing", f"expected a number for kind {kind!r}")
    if kind == "voronoi" and len(net["box"]) not in (2, 3):
        raise SceneError("network.box", f"expected 2 or 3 numbers (a 2D or 3D tissue), got "
                                        f"{len(net['box'])}")
    if kind == "label_image" and "path" not in net:
        raise SceneError("network.path", "required for kind 'label_image' (a .npy, .npz or "
                                         ".tif file, or 'builtin:meristem')")
    dim = {"chain": 1, "cubic": 3, "label_image": 3}.get(kind, 2)
    if kind == "voronoi":
        dim = len(net["box"])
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
    size_keys = {"square": ("nx", "ny"), "hex": ("nx", "ny"), "cubic": ("nx", "ny", "nz"),
                 "voronoi": ("n",), "chain": ("n",)}.get(kind)
    if size_keys:  # a label image's size is known only once it is read
        n_cells = float(np.prod([float(net[k]) for k in size_keys]))
        check_memory(out, n_cells, dim, f"network.{size_keys[0]}")


def build_network(scene, polygons=False):
    """The :class:`cellnet.CellNetwork` of the scene's ``[network]`` table (a label image's
    with its polygonal complex attached when ``polygons``: the vertex model's)."""
    import cellnet

    n = scene["network"]
    kind = n["kind"]
    if kind == "square":
        return cellnet.square_lattice(n["nx"], n["ny"], n["spacing"], periodic=n["periodic"])
    if kind == "hex":
        return cellnet.hex_lattice(n["nx"], n["ny"], n["spacing"], periodic=n["periodic"])
    if kind == "cubic":
        return cellnet.cubic_lattice(n["nx"], n["ny"], n["nz"], n["spacing"],
                                periodic=n["periodic"])
    if kind == "voronoi":
        return cellnet.voronoi_tissue(n["n"], box=tuple(n["box"]), seed=n["seed"],
                                 lloyd_iterations=n["lloyd_iterations"],
                                 periodic=n["periodic"])
    if kind == "label_image":
        from cellnet.tissues.label_image import from_label_image

        labels, file_spacing = read_label_image(n["path"])
        spacing, length_unit = image_spacing(scene, file_spacing)
        check_background(labels, n["background"], n["path"])
        try:
            net = from_label_image(labels, spacing=spacing, background=n["background"],
                                   polygons=polygons)
        except ValueError as exc:
            raise SceneError("network.path", f"{n['path']}: {exc}") from exc
        net.length_unit = length_unit  # the run file's length unit (run_units)
        return net
    return cellnet.chain(n["n"], n["spacing"], periodic=n["periodic"])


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


def read_label_image(path):
    """``(labels, spacing or None)`` from a label-image file (see the module notes)."""
    import pathlib

    import numpy as np

    if path == "builtin:meristem":
        from cellnet.data import meristem_image

        return meristem_image()
    p = pathlib.Path(path)
    if not p.is_file():
        raise SceneError("network.path", f"no such file: {path}")
    suffix = p.suffix.lower()
    if suffix == ".npy":
        return np.load(p), None
    if suffix == ".npz":
        with np.load(p) as d:
            if "labels" not in d:
                raise SceneError("network.path", f"{path}: expected an array 'labels' "
                                                 f"(found {sorted(d.files)})")
            return d["labels"], (d["spacing"] if "spacing" in d else None)
    if suffix in (".tif", ".tiff"):
        import tifffile

        return tifffile.imread(p), None
    raise SceneError("network.path", f"expected a .npy, .npz or .tif file, got {path}")


def build(scene):
    """The :class:`cellnet.Tissue` with the scene's parameters and fields."""
    from cellnet.tissue import Tissue

    net = build_network(scene)
    p, phys = scene["parameters"], scene["physics"]
    try:
        return Tissue(net, **{k: make_field(v) for k, v in p.items()},
                      growth=phys["growth"], osmolytes=phys["osmolytes"],
                      division=phys["division"])
    except ValueError as exc:
        raise model_error(exc) from exc


def vtk_frames(scene, data):
    """What ``cellnet export --vtk`` writes (:func:`cellnet.write_vtk`'s arguments): the
    tissue rebuilt from the stored scene, the output times and the stored per-cell fields;
    fixed geometry (``points`` None). ValueError says why a run cannot be exported."""
    from cellnet.io.storage import FIELDS

    if "network" not in scene or "t" not in data:
        raise ValueError("it stores no tissue run (no scene network or no output times)")
    net = build_network(scene)
    if net.geometry is None:
        raise ValueError(f"its tissue (kind {scene['network'].get('kind')!r}) has no cell "
                         "geometry to export")
    t = data["t"]
    fields = {name: data[name] for name in FIELDS
              if name in data and data[name].shape == (t.size, net.n_cells)}
    return net, t, fields, None


def cell_fields(data):
    """What ``cellnet plot --field/--times`` draws: the stored cells of a 2D tissue
    (:class:`cellnet.app.plots.StoredCells`) and the stored per-cell fields, name ->
    ``(n_t, n_cells)``. FieldPlotError if the run stores no cell polygons (chains, 3D
    tissues, label images, graph-only networks)."""
    from cellnet.app.plots import FieldPlotError, StoredCells
    from cellnet.io.storage import FIELDS

    if "network/cell_polygon_points" not in data or "t" not in data:
        raise FieldPlotError("the run stores no cell polygons (only 2D tissues built from "
                             "geometry are drawn as cells)")
    cells = StoredCells(data["network/cell_polygon_points"], data["network/cell_polygon_start"])
    shape = (data["t"].size, cells.n_cells)
    return cells, {name: data[name] for name in FIELDS
                   if name in data and data[name].shape == shape}
