"""Regions in scenes: per-cell values by a list of labels, a geometric region or a second
label image, for every per-cell parameter of the network and vertex models.

A region field is a table with ``type`` and the value ``inside`` it and ``outside`` it::

    E = {type = "labels", labels = [12, 40, 41], inside = 0.5, outside = 1.0}
    E = {type = "disc", centre = [30.0, 12.0], radius = 8.0, inside = 0.5, outside = 1.0}
    E = {type = "ball", centre = [20.0, 20.0, 9.0], radius = 6.0, inside = 0.5, outside = 1.0}
    E = {type = "box", low = [0.0, 0.0], high = [20.0, 15.0], inside = 0.5, outside = 1.0}
    E = {type = "ellipse", centre = [30.0, 20.0], semi_axes = [12.0, 6.0], angle = 30.0,
         inside = 0.5, outside = 1.0}
    E = {type = "image", path = "zones.tif", values = {1 = 0.5, 2 = 0.8}, outside = 1.0}

``labels``
    The cells whose segmentation label is listed (label-image tissues; for generated
    tissues the label of cell ``k`` is ``k``, as their run files store it). A listed label
    that is no cell of the tissue is an error.
``disc`` / ``ball``, ``box``, ``ellipse``
    The cells whose centre lies in the region (positions ``(x, y[, z])`` in the tissue's
    length unit, see :doc:`/conventions`; a wall, for ``kappa``, by its midpoint).
    ``ellipse``: semi-axes along ``x, y[, z]`` before turning by ``angle`` degrees
    counter-clockwise about the centre (2D only).
``image``
    A second label image of the same shape as the tissue's (e.g. zones drawn in napari over
    the segmentation): each cell takes the value of the region label covering most of its
    pixels, ``outside`` where that is a label not in ``values`` (or 0). Label-image tissues
    only. TOML keys are strings: ``values = {"1" = 0.5}`` and ``{1 = 0.5}`` are the same.

For per-wall parameters (``kappa``), label and image regions give a wall the mean of its two
cells' values (an outer wall its cell's).
"""
from __future__ import annotations

import numpy as np

from .checkers import SceneError, bad, integer, number, numbers

#: region field types -> their keys and defaults (``None``: required)
REGION_KEYS = {
    "labels": {"labels": None, "inside": None, "outside": None},
    "disc": {"centre": None, "radius": None, "inside": None, "outside": None},
    "ball": {"centre": None, "radius": None, "inside": None, "outside": None},
    "box": {"low": None, "high": None, "inside": None, "outside": None},
    "ellipse": {"centre": None, "semi_axes": None, "angle": 0.0, "inside": None,
                "outside": None},
    "image": {"path": None, "values": None, "outside": None},
}
#: the region types that need the tissue's cells (not only positions)
CELL_REGIONS = ("labels", "image")

__all__ = ["REGION_KEYS", "CELL_REGIONS", "check_region", "region_callable",
           "region_cell_values", "cell_labels_of"]


def check_region(key, v, expected, ok):
    """The validated region table ``v`` of the parameter ``key`` (see the module notes)."""
    kind = v["type"]
    spec = REGION_KEYS[kind]
    out = {"type": kind}
    value = number(expected or "a finite number", ok)
    for sub, x in v.items():
        if sub == "type":
            continue
        k = f"{key}.{sub}"
        if sub not in spec:
            raise SceneError(k, f"unknown key of a {kind!r} region (expected "
                                f"{sorted(spec)})")
        if sub in ("inside", "outside"):
            out[sub] = value(k, x)
        elif sub == "labels":
            if not isinstance(x, list) or not x:
                bad(k, "a non-empty list of integer labels", x)
            out[sub] = [integer("an integer label")(f"{k}[{i}]", y) for i, y in enumerate(x)]
        elif sub in ("centre", "low", "high"):
            out[sub] = numbers("a list of 2 or 3 coordinates (x, y[, z])")(k, x)
            if len(out[sub]) not in (2, 3):
                bad(k, "a list of 2 or 3 coordinates (x, y[, z])", x)
        elif sub == "semi_axes":
            out[sub] = numbers("a list of 2 or 3 lengths > 0", lambda a: a > 0)(k, x)
        elif sub == "radius":
            out[sub] = number("> 0", lambda a: a > 0)(k, x)
        elif sub == "angle":
            out[sub] = number()(k, x)
        elif sub == "path":
            if not isinstance(x, str) or not x:
                bad(k, "a non-empty string (a label-image file)", x)
            out[sub] = x
        elif sub == "values":
            out[sub] = _region_values(k, x, value)
    for sub, default in spec.items():
        if sub not in out:
            if default is None:
                raise SceneError(f"{key}.{sub}", f"missing (a {kind!r} region needs "
                                                 f"{sorted(spec)})")
            out[sub] = default
    coords = [out[s] for s in ("centre", "low", "high", "semi_axes") if s in out]
    if len({len(c) for c in coords}) > 1:
        raise SceneError(f"{key}.{'high' if kind == 'box' else 'semi_axes'}",
                         "expected as many coordinates as "
                         + ("low" if kind == "box" else "centre"))
    if kind == "box" and any(h <= lo for lo, h in zip(out["low"], out["high"])):
        raise SceneError(f"{key}.high", f"expected each coordinate > low ({out['low']}), "
                                        f"got {out['high']}")
    if kind == "ball" and len(out["centre"]) != 3:
        raise SceneError(f"{key}.centre", "expected 3 coordinates (a ball is 3D; a disc 2D)")
    if kind == "disc" and len(out["centre"]) != 2:
        raise SceneError(f"{key}.centre", "expected 2 coordinates (a disc is 2D; a ball 3D)")
    if kind == "ellipse" and out["angle"] != 0.0 and len(out["centre"]) != 2:
        raise SceneError(f"{key}.angle", "expected 0: a turned ellipse is 2D")
    return out


def _region_values(key, x, value):
    """``{label: value}`` from a TOML table (string keys) or a dict."""
    if not isinstance(x, dict) or not x:
        bad(key, "a non-empty table {label = value}", x)
    out = {}
    for lab, v in x.items():
        try:
            label = int(str(lab).strip())
        except ValueError:
            bad(f"{key}.{lab}", "an integer label as key", lab)
        out[str(label)] = value(f"{key}.{lab}", v)
    return out


def region_callable(spec):
    """The callable of positions ``(n, dim) -> (n,)`` of a geometric region."""
    kind = spec["type"]

    def f(pos):
        x = np.asarray(pos, dtype=float)
        if x.ndim == 1:
            x = x[:, None]
        dim = len(spec["centre"] if "centre" in spec else spec["low"])
        if x.shape[1] != dim:
            raise ValueError(f"{kind}: the region has {dim} coordinates, the tissue is "
                             f"{x.shape[1]}-D")
        if kind in ("disc", "ball"):
            inside = np.linalg.norm(x - spec["centre"], axis=1) <= spec["radius"]
        elif kind == "box":
            inside = np.all((x >= spec["low"]) & (x <= spec["high"]), axis=1)
        else:
            d = x - spec["centre"]
            if spec["angle"]:
                a = np.deg2rad(spec["angle"])
                c, s = np.cos(a), np.sin(a)
                d = d @ np.array([[c, -s], [s, c]])  # into the ellipse's own axes
            inside = np.sum((d / spec["semi_axes"]) ** 2, axis=1) <= 1.0
        return np.where(inside, spec["inside"], spec["outside"])
    f.spec = spec
    return f


def cell_labels_of(network):
    """The segmentation label of each cell: ``network.cell_label`` (label-image tissues),
    else the cell index."""
    labels = getattr(network, "cell_label", None)
    return np.arange(network.n_cells) if labels is None else np.asarray(labels)


def region_cell_values(spec, network, key):
    """The per-cell values ``(n_cells,)`` of a ``labels`` or ``image`` region on
    ``network``; SceneError on ``key`` (the parameter) for labels that are no cell, an
    image of another shape, or a tissue without a label image."""
    if spec["type"] == "labels":
        labels = cell_labels_of(network)
        missing = sorted(set(spec["labels"]) - set(labels.tolist()))
        if missing:
            raise SceneError(f"{key}.labels", f"no cell has the label(s) {missing} (the "
                                              f"tissue's {labels.size} cells have labels "
                                              f"{int(labels.min())}..{int(labels.max())})")
        return np.where(np.isin(labels, spec["labels"]), spec["inside"], spec["outside"])
    image = getattr(network, "label_image", None)
    if image is None:
        raise SceneError(f"{key}.type", "an 'image' region needs a tissue read from a label "
                                        "image (network.kind = 'label_image')")
    from cellnet.tissues.label_image import read_label_image

    try:
        zones, _ = read_label_image(spec["path"])
    except ValueError as exc:
        raise SceneError(f"{key}.path", str(exc).partition(": ")[2]) from exc
    if np.shape(zones) != np.shape(image):
        raise SceneError(f"{key}.path", f"{spec['path']} has shape {np.shape(zones)}, the "
                                        f"tissue's label image {np.shape(image)}")
    labels = cell_labels_of(network)
    img = np.asarray(image).ravel()
    z = np.asarray(zones).ravel().astype(np.int64)
    cell = np.searchsorted(labels, img)
    inside = (cell < labels.size) & (labels[np.minimum(cell, labels.size - 1)] == img)
    cell, z = cell[inside], z[inside]
    zl, zi = np.unique(z, return_inverse=True)
    counts = np.zeros((labels.size, zl.size), dtype=np.int64)
    np.add.at(counts, (cell, zi), 1)
    majority = zl[np.argmax(counts, axis=1)]
    table = {int(k): v for k, v in spec["values"].items()}
    return np.array([table.get(int(m), spec["outside"]) for m in majority])


def per_wall(cell_values, walls):
    """Per-wall values from per-cell ones: the mean of a wall's two cells (``walls``
    ``(m, 2)``; ``-1``: the outside, the wall then takes its cell's value)."""
    v = np.asarray(cell_values, dtype=float)
    w = np.asarray(walls)
    a = v[w[:, 0]]
    b = np.where(w[:, 1] >= 0, v[np.maximum(w[:, 1], 0)], a)
    return 0.5 * (a + b)
