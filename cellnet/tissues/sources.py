"""The tissue sources: one table from a tissue *kind* to how its tissue is made.

Every place that makes a :class:`cellnet.CellNetwork` from a description (the scenes of the
network, chain, vertex and field models, the validity studies, ``cellnet export`` and
``cellnet plot``) reads :data:`SOURCES`, so a new kind or a new option of a kind appears in
all of them at once. A description is a dict ``{"kind": KIND, option: value, ...}``::

    from cellnet.tissues.sources import build_tissue, SOURCES

    net = build_tissue({"kind": "hex", "nx": 8, "ny": 6})
    net = build_tissue({"kind": "label_image", "path": "builtin:meristem"}, geometry=True)
    SOURCES["voronoi"].keys          # its options, each with default, type and bound

Each :class:`Source` holds

- ``keys``: the options (:class:`Key`: name, type, default, bound, help), in a small
  vocabulary of its own (``"integer"``, ``"number"``, ``"boolean"``, ``"text"``,
  ``"numbers"``, ``"spacing"``) that a scene schema turns into its checkers; the library
  never imports the application layer;
- ``dimension(options)``: the tissue's dimension, or None when only the data can say (a
  label image's file);
- ``build(options, geometry, image=None)``: the network; ``geometry=True`` asks for a cell
  complex (:attr:`cellnet.CellNetwork.geometry`) where the kind has none by default (a 2D
  label image: its polygons, :func:`cellnet.tissues.label_image.polygon_complex`);
  ``image`` is a label image read already;
- ``read(path)``: the file reader of kinds that read a file (``label_image``:
  :func:`cellnet.read_label_image`), else None;
- ``cells(options)``: the number of cells before building (None when unknown), for memory
  checks, and ``count_key``, the option that sets it.

Kinds: ``square``, ``hex``, ``cubic`` (lattices), ``voronoi`` (2D or 3D by the length of
``box``), ``chain`` and ``label_image`` (a ``.npy``/``.npz``/``.tif`` file, or
``builtin:meristem``, the synthetic meristem image shipped in :mod:`cellnet.data`).
"""
from __future__ import annotations

import math
import numbers as _numbers
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .label_image import BUILTIN_IMAGES, read_label_image

__all__ = ["Key", "Source", "SOURCES", "KINDS", "BUILTIN_IMAGES", "complete_options",
           "build_tissue", "tissue_dimension", "read_label_image"]

#: the value types of :class:`Key`
TYPES = ("integer", "number", "boolean", "text", "numbers", "spacing")


@dataclass(frozen=True)
class Key:
    """One option of a tissue kind.

    Attributes
    ----------
    name : str
    type : str
        One of :data:`TYPES`: ``"integer"``, ``"number"`` (finite), ``"boolean"``, ``"text"``
        (a non-empty string), ``"numbers"`` (a list of numbers, of one of ``lengths``),
        ``"spacing"`` (a number, or a list of them, one per image axis).
    default : object
        The value when the option is not given; None: absent unless given (``required``
        says whether it must be given).
    minimum : float or None
        The bound of numbers and integers (each entry of lists), ``> minimum`` if
        ``strict`` else ``>= minimum``.
    strict : bool
    lengths : tuple of int
        ``"numbers"``: the allowed list lengths (empty: any non-empty list).
    required : bool
    help : str
        One line for the scene reference.
    """

    name: str
    type: str
    default: Any = None
    minimum: float | None = None
    strict: bool = False
    lengths: tuple = ()
    required: bool = False
    help: str = ""

    def __post_init__(self):
        if self.type not in TYPES:
            raise ValueError(f"type: expected one of {TYPES}, got {self.type!r}")

    @property
    def bound(self) -> str:
        """The bound in words (``"> 0"``, ``">= 1"``) or ``""``."""
        if self.minimum is None:
            return ""
        return f"{'>' if self.strict else '>='} {self.minimum:g}"

    @property
    def expected(self) -> str:
        """What a value must be, in words (the message of :meth:`check`)."""
        b = f" {self.bound}" if self.bound else ""
        if self.type == "integer":
            return f"an integer{b}"
        if self.type == "number":
            return f"a number{b}" if b else "a finite number"
        if self.type == "boolean":
            return "true or false"
        if self.type == "text":
            return "a non-empty string (a file path)"
        if self.type == "numbers":
            n = " or ".join(str(k) for k in self.lengths)
            return f"a list of {n} numbers{b}" if n else f"a non-empty list of numbers{b}"
        return f"a number{b} or a list of them (one per image axis)"

    def _in_bound(self, x) -> bool:
        return self.minimum is None or (x > self.minimum if self.strict else
                                        x >= self.minimum)

    def _number(self, v) -> bool:
        return (isinstance(v, _numbers.Real) and not isinstance(v, bool)
                and math.isfinite(v) and self._in_bound(v))

    def check(self, value):
        """The value normalised (``int``, ``float``, ``bool``, ``str`` or a list of floats).

        Raises
        ------
        ValueError
            ``"expected <what>, got <value>"`` (the caller names the option).
        """
        t, v = self.type, value
        if t == "integer":
            ok = isinstance(v, _numbers.Integral) and not isinstance(v, bool) \
                and self._in_bound(v)
            out = int(v) if ok else None
        elif t == "number":
            ok = self._number(v)
            out = float(v) if ok else None
        elif t == "boolean":
            ok, out = isinstance(v, bool), v
        elif t == "text":
            ok, out = isinstance(v, str) and bool(v), v
        else:
            many = isinstance(v, (list, tuple))
            if t == "spacing" and not many:
                ok = self._number(v)
                out = float(v) if ok else None
            else:
                ok = many and len(v) > 0 and all(self._number(x) for x in v) and (
                    not self.lengths or len(v) in self.lengths)
                out = [float(x) for x in v] if ok else None
        if not ok:
            raise ValueError(f"expected {self.expected}, got {value!r}")
        return out


@dataclass(frozen=True)
class Source:
    """How the tissue of one kind is made (see the module notes).

    Attributes
    ----------
    kind : str
    keys : tuple of Key
    build : callable ``(options, geometry, image=None) -> CellNetwork``
    dimension : callable ``options -> int or None``
    read : callable ``path -> (labels, spacing or None)``, or None
    cells : callable ``options -> float or None``
    count_key : str or None
        The option that sets the number of cells (named by a memory check).
    help : str
    """

    kind: str
    keys: tuple
    build: Callable
    dimension: Callable
    read: Callable | None = None
    cells: Callable = field(default=lambda options: None)
    count_key: str | None = None
    help: str = ""

    def key(self, name) -> Key:
        """The :class:`Key` called ``name`` (KeyError if the kind has none)."""
        for k in self.keys:
            if k.name == name:
                return k
        raise KeyError(name)

    @property
    def names(self) -> tuple:
        """The option names, in table order."""
        return tuple(k.name for k in self.keys)

    @property
    def periodic_allowed(self) -> bool:
        """Whether the kind takes ``periodic``."""
        return "periodic" in self.names


# ------------------------------------------------------------------------------------------
# the builders
# ------------------------------------------------------------------------------------------

def _lattice(name):
    def build(o, geometry, image=None):
        from . import lattices

        sizes = [o[k] for k in ("nx", "ny", "nz") if k in o]
        return getattr(lattices, name)(*sizes, o["spacing"], periodic=o["periodic"])
    return build


def _voronoi(o, geometry, image=None):
    from .voronoi import voronoi_tissue

    return voronoi_tissue(o["n"], box=tuple(o["box"]), seed=o["seed"],
                          lloyd_iterations=o["lloyd_iterations"], periodic=o["periodic"])


def _chain(o, geometry, image=None):
    from .lattices import chain

    return chain(o["n"], o["spacing"], periodic=o["periodic"])


def _label_image(o, geometry, image=None):
    """The network of a label-image file (or of ``image``, its ``(labels, spacing)`` read
    already): the file's pixel size unless ``spacing`` is given (the default 1 defers to the
    file's); polygons when ``geometry`` or ``outline_tolerance``."""
    from .label_image import from_label_image

    labels, file_spacing = read_label_image(o["path"]) if image is None else image
    spacing = o["spacing"]
    if file_spacing is not None and spacing == 1.0:
        spacing = file_spacing
    tolerance = o.get("outline_tolerance")
    polygons = bool(geometry) or tolerance is not None
    if polygons and labels.ndim != 2:
        raise ValueError(f"path: {o['path']}: a {labels.ndim}D image has no cell polygons "
                         "(only 2D label images give cells with geometry)")
    return from_label_image(labels, spacing=spacing, background=o["background"],
                            polygons=polygons, outline_tolerance=tolerance)


_NX = Key("nx", "integer", 10, 1, help="cells along x")
_NY = Key("ny", "integer", 10, 1, help="cells along y")
_NZ = Key("nz", "integer", 4, 1, help="cells along z")
_SPACING = Key("spacing", "number", 1.0, 0, strict=True, help="centre distance (length)")
_PERIODIC = Key("periodic", "boolean", False, help="periodic in every direction")


def _product(*names):
    return lambda o: float(np.prod([float(o[k]) for k in names]))


#: kind -> :class:`Source` (the order is the order of the documentation and of errors)
SOURCES = {s.kind: s for s in (
    Source("square", (_NX, _NY, _SPACING, _PERIODIC), _lattice("square_lattice"),
           lambda o: 2, cells=_product("nx", "ny"), count_key="nx",
           help="square cells on an nx x ny grid (cellnet.square_lattice)"),
    Source("hex", (_NX, _NY, _SPACING, _PERIODIC), _lattice("hex_lattice"), lambda o: 2,
           cells=_product("nx", "ny"), count_key="nx",
           help="hexagonal cells, nx x ny (cellnet.hex_lattice)"),
    Source("cubic", (_NX, _NY, _NZ, _SPACING, _PERIODIC), _lattice("cubic_lattice"),
           lambda o: 3, cells=_product("nx", "ny", "nz"), count_key="nx",
           help="cubic cells on an nx x ny x nz grid (cellnet.cubic_lattice)"),
    Source("voronoi", (Key("n", "integer", 50, 2, help="number of cells"),
                       Key("box", "numbers", [7.0, 7.0], 0, strict=True, lengths=(2, 3),
                           help="side lengths of the box (2 or 3: the dimension)"),
                       Key("seed", "integer", 0, 0, help="seed of the generator points"),
                       Key("lloyd_iterations", "integer", 0, 0,
                           help="Lloyd relaxations of the generators"),
                       _PERIODIC),
           _voronoi, lambda o: len(o["box"]), cells=_product("n"), count_key="n",
           help="Voronoi cells of random generators in a box (cellnet.voronoi_tissue)"),
    Source("chain", (Key("n", "integer", 50, 2, help="number of cells"),
                     Key("spacing", "number", 1.0, 0, strict=True, help="cell length"),
                     _PERIODIC),
           _chain, lambda o: 1, cells=_product("n"), count_key="n",
           help="a row of cells along x (cellnet.chain)"),
    Source("label_image",
           (Key("path", "text", required=True,
                help="a .npy, .npz or .tif label image, or builtin:meristem"),
            Key("spacing", "spacing", 1.0, 0, strict=True,
                help="pixel size, one or one per axis (1: the file's, if it has one)"),
            Key("background", "integer", 0, help="the label of the outside"),
            Key("outline_tolerance", "number", None, 0, strict=True,
                help="pixels: outer walls follow the outline as polylines (2D polygons)")),
           _label_image, lambda o: None, read=read_label_image,
           help="a segmented image: every label a cell (cellnet.from_label_image)"),
)}

#: the kinds, in table order
KINDS = tuple(SOURCES)


def _source(kind) -> Source:
    if kind not in SOURCES:
        raise ValueError(f"kind: expected one of {', '.join(map(repr, KINDS))}, got "
                         f"{kind!r}")
    return SOURCES[kind]


def complete_options(spec) -> dict:
    """A tissue description checked and completed with its kind's defaults.

    Parameters
    ----------
    spec : dict
        ``{"kind": KIND, option: value, ...}``.

    Returns
    -------
    dict
        ``kind`` and every option of the kind that has a default or was given.

    Raises
    ------
    ValueError
        ``"<option>: ..."`` naming an option of another kind, a bad value or a missing
        required option.
    """
    spec = dict(spec)
    source = _source(spec.pop("kind", None))
    out = {"kind": source.kind}
    for name, value in spec.items():
        if name not in source.names:
            raise ValueError(f"{name}: not used by kind {source.kind!r} (its keys: "
                             f"{', '.join(('kind',) + source.names)})")
        try:
            out[name] = source.key(name).check(value)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    for key in source.keys:
        if key.name not in out:
            if key.required:
                raise ValueError(f"{key.name}: required for kind {source.kind!r} "
                                 f"({key.help})")
            if key.default is not None:
                out[key.name] = key.default
    return out


def build_tissue(spec, *, geometry=False, image=None):
    """The :class:`cellnet.CellNetwork` a tissue description names.

    Parameters
    ----------
    spec : dict
        ``{"kind": KIND, option: value, ...}`` (:data:`SOURCES`; missing options take their
        defaults).
    geometry : bool
        Ask for a cell complex where the kind has none by default (a 2D label image's
        polygons); kinds built from geometry carry one anyway.
    image : (labels, spacing or None), optional
        ``label_image``: the image :func:`read_label_image` read from ``spec["path"]``
        already (so that a caller who looks at it first reads it once).

    Raises
    ------
    ValueError
        ``"<option>: ..."`` from :func:`complete_options`, the reader or the builder.
    """
    options = complete_options(spec)
    if image is not None and options["kind"] != "label_image":
        raise ValueError(f"image: only for kind 'label_image', not {options['kind']!r}")
    return SOURCES[options["kind"]].build(options, geometry, image)


def tissue_dimension(spec):
    """The dimension of the tissue a (completed) description names, or None when only its
    data can say (a label image's file)."""
    return SOURCES[spec["kind"]].dimension(spec)
