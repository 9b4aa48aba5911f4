"""Drawing 2D tissues as their cells: polygons coloured by a per-cell field.

A tissue's picture is its cells, the way plant biologists look at heat maps, not dots at the
cell centres. :func:`draw_tissue` fills each cell polygon of a network's cell complex
(:attr:`cellnet.CellNetwork.geometry`) with the colour of a per-cell value and adds a colour
bar labelled with the field's name and unit. Periodic tissues are drawn in one period: a
cell crossing a side is drawn whole, around its centre (in its frame), so it overhangs the box
by at most one cell.
"""
from __future__ import annotations

import numpy as np

__all__ = ["draw_tissue", "draw_tissue_series", "draw_label_image", "cell_polygons",
           "number_text", "time_title", "add_colorbar", "colour_range"]


def number_text(x, digits=4):
    """``x`` as a reader writes it: ``1000``, ``0.25``, ``1.5e-05`` (at most ``digits``
    significant digits, no exponent between 1e-3 and 1e5, none of ``1e+03``)."""
    x = float(x)
    if not np.isfinite(x) or x == 0.0:
        return "0" if x == 0.0 else str(x)
    if 1e-3 <= abs(x) < 1e5:
        return np.format_float_positional(x, precision=digits, unique=True, fractional=False,
                                          trim="-")
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}e{int(exponent)}"


def time_title(t, unit=None):
    """``"t = 1000 s"`` (``"t = 1000"`` when the unit is empty or ``"1"``)."""
    return f"t = {number_text(t)}" + (f" {unit}" if unit and unit != "1" else "")


def colour_range(values, vmin=None, vmax=None):
    """``(lo, hi, uniform)``: the colour range of ``values`` (or the given bounds); a field
    uniform to round-off and solver noise (its spread within 1e-6 of its size, the default
    relative tolerance of the integrators) gets a range of +-5 % around its value (+-1 at
    zero) and ``uniform`` its value, else ``uniform`` is None."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    lo = float(vmin) if vmin is not None else (float(v.min()) if v.size else 0.0)
    hi = float(vmax) if vmax is not None else (float(v.max()) if v.size else 1.0)
    scale = max(abs(lo), abs(hi))
    if hi - lo <= 1e-6 * scale or scale == 0.0:
        mid = 0.5 * (lo + hi)
        half = 0.05 * abs(mid) if mid != 0.0 else 1.0
        return mid - half, mid + half, mid
    return lo, hi, None


def add_colorbar(mappable, ax, label="", *, uniform=None, **kw):
    """A colour bar of ``mappable`` beside ``ax`` (an axes or a list of them) labelled
    ``label``, with plain tick labels (no offset such as ``1e-15+2.505e-1``); for a uniform
    field (``uniform`` its value, see :func:`colour_range`) the label says so."""
    fig = (ax[0] if isinstance(ax, (list, tuple)) else ax).figure
    if uniform is not None:
        label = f"{label} (uniform: {number_text(uniform)})".strip()
    if isinstance(ax, (list, tuple)):
        cb = fig.colorbar(mappable, ax=ax, label=label, **kw)
    else:  # beside the axes, as tall as they are drawn (equal-aspect tissues too)
        kw.pop("shrink", None)
        cax = ax.inset_axes([1.03, 0.0, 0.045, 1.0])
        cb = fig.colorbar(mappable, cax=cax, label=label, **kw)
    formatter = cb.ax.yaxis.get_major_formatter()
    if hasattr(formatter, "set_useOffset"):
        formatter.set_useOffset(False)
    if uniform is not None:
        cb.set_ticks([uniform])
        cb.set_ticklabels([number_text(uniform)])
    return cb


def cell_polygons(network):
    """The cells of a 2D network as polygons: a list of ``(k, 2)`` arrays, ``[L]``.

    Raises
    ------
    ValueError
        ``network`` is not 2D or carries neither a cell complex nor outlines (a graph-only
        network).
    """
    g = getattr(network, "geometry", None)
    if network.dim != 2:
        raise ValueError(f"network: draw_tissue draws 2D tissues (got dim {network.dim}); "
                         f"export 3D tissues with cellnet.io.export.write_vtk")
    if g is None:
        outlines = getattr(network, "outlines", None)
        if outlines is not None:
            return [np.asarray(q) for q in outlines]
        raise ValueError("network: has no cell geometry (built from a graph); only networks "
                         "built from geometry or a label image can be drawn as cells")
    return [g.cell_polygon(c) for c in range(g.n_cells)]


def draw_tissue(network, values=None, *, ax=None, label=None, units=None, cmap="viridis",
                vmin=None, vmax=None, colorbar=True, edgecolor="k", linewidth=0.4,
                length_unit=None, y_down=None):
    """Draw a 2D tissue as its cells, coloured by ``values``.

    Parameters
    ----------
    network : cellnet.CellNetwork
        A 2D network with a cell complex (square, hex, Voronoi tissues).
    values : array_like, shape (n_cells,), optional
        One value per cell (e.g. a pressure at one time). Default: cells drawn unfilled.
    ax : matplotlib.axes.Axes, optional
        Default: a new figure's axes.
    label, units : str, optional
        The colour bar's label is ``"label [units]"``.
    cmap, vmin, vmax
        Colour map and its range (default: the range of ``values``).
    colorbar : bool
        Add a colour bar (when ``values`` are given).
    edgecolor, linewidth
        Cell outlines.
    length_unit : str, optional
        Unit of the axes (``x [unit]``, ``y [unit]``).
    y_down : bool, optional
        Draw ``y`` growing downwards, as ``imshow`` shows an image's rows (default: the
        network's ``y_down``, true for tissues read from a label image, whose ``y`` is the
        row coordinate), so a tissue looks as its image does.

    Returns
    -------
    matplotlib.collections.PolyCollection
        One polygon per cell, in cell order; its colour bar (if any) is ``collection.colorbar``.
    """
    from matplotlib.collections import PolyCollection

    polys = cell_polygons(network)
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    coll = PolyCollection(polys, edgecolors=edgecolor, linewidths=linewidth, cmap=cmap)
    if values is not None:
        v = np.asarray(values, dtype=np.float64)
        if v.shape != (network.n_cells,):
            raise ValueError(f"values: expected shape ({network.n_cells},), got {v.shape}")
        coll.set_array(v)
        lo, hi, uniform = colour_range(v, vmin, vmax)
        coll.set_clim(lo, hi)
    else:
        coll.set_facecolor("none")
    ax.add_collection(coll)
    allpts = np.concatenate(polys)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    pad = 0.02 * (hi - lo)
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    if y_down is None:
        y_down = bool(getattr(network, "y_down", False))
    if y_down:
        ax.invert_yaxis()
    ax.set_aspect("equal")
    suffix = f" [{length_unit}]" if length_unit else ""
    ax.set_xlabel("x" + suffix)
    ax.set_ylabel("y" + suffix)
    coll.colorbar = None
    if values is not None and colorbar:
        coll.colorbar = add_colorbar(coll, ax, _colorbar_label(label, units), uniform=uniform)
    return coll


def _colorbar_label(label, units):
    text = label or ""
    if units:
        text = f"{text} [{units}]".strip()
    return text


def draw_tissue_series(network, values, times, *, ncols=3, label=None, units=None,
                       time_unit=None, cmap="viridis", length_unit=None, y_down=None):
    """A grid of panels, one per output time, of a 2D tissue drawn as its cells.

    Parameters
    ----------
    network : cellnet.CellNetwork, or a list of them
        2D, with a cell complex; or one per time, for a tissue whose cells move or change
        (a vertex tissue deforming, its cells dividing): each panel is drawn with its own.
    values : array_like, shape (n_times, n_cells)
        The field at each time (time-first, as in run results). With one network per time,
        item ``k`` holds at least that network's ``n_cells`` values (the first ones are
        drawn: NaN padding after them is ignored).
    times : array_like, shape (n_times,)
        The times, written in each panel's title (``t = ... time_unit``).
    ncols : int
        Panels per row.
    label, units, cmap, length_unit, y_down
        As for :func:`draw_tissue`; one colour range and one colour bar for all panels.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    t = np.asarray(times, dtype=np.float64).ravel()
    if isinstance(network, (list, tuple)):
        if len(network) != t.size or len(values) != t.size:
            raise ValueError(f"network, values: expected one item per time ({t.size}), got "
                             f"{len(network)} and {len(values)}")
        nets = list(network)
        v = [np.asarray(row, dtype=np.float64).ravel() for row in values]
        for k, (net, row) in enumerate(zip(nets, v)):
            if row.size < net.n_cells:
                raise ValueError(f"values: at time index {k}, {row.size} values for "
                                 f"{net.n_cells} cells")
        v = [row[:net.n_cells] for net, row in zip(nets, v)]
    else:
        v = np.asarray(values, dtype=np.float64)
        if v.ndim != 2 or v.shape != (t.size, network.n_cells):
            raise ValueError(f"values: expected shape ({t.size}, {network.n_cells}) for "
                             f"{t.size} times, got {v.shape}")
        nets = [network] * t.size
    ncols = max(1, min(int(ncols), t.size))
    nrows = -(-t.size // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.2 * ncols + 1.0, 3.0 * nrows),
                             squeeze=False, constrained_layout=True)
    drawn = np.concatenate([np.ravel(row) for row in v])
    lo, hi, uniform = colour_range(drawn)
    coll = None
    for k, ax in enumerate(axes.ravel()):
        if k >= t.size:
            ax.set_axis_off()
            continue
        coll = draw_tissue(nets[k], v[k], ax=ax, cmap=cmap, vmin=lo, vmax=hi, colorbar=False,
                           length_unit=length_unit, y_down=y_down)
        ax.set_title(time_title(t[k], time_unit))
    add_colorbar(coll, axes.ravel().tolist(), _colorbar_label(label, units), uniform=uniform)
    return fig


def draw_label_image(labels, values, *, spacing=1.0, background=0, ax=None, label=None,
                     units=None, cmap="viridis", length_unit=None):
    """Draw a 2D label image with each cell's pixels coloured by its value.

    For tissues read by :func:`cellnet.from_label_image`: cell ``k`` is the ``k``-th
    smallest label (as there), the background is left blank. The image is shown as
    ``imshow`` shows it (row 0 at the top), on axes in the tissue's coordinates (``x`` along
    the columns, ``y`` down the rows).

    Parameters
    ----------
    labels : array_like of int, shape (n_y, n_x)
        The label image, indexed ``(row, col) = (y, x)``.
    values : array_like, shape (n_cells,)
        One value per cell.
    spacing : float or (float, float)
        Pixel size ``(dy, dx)``, ``[L]``.

    Returns
    -------
    matplotlib.image.AxesImage
    """
    from cellnet.tissues.label_image import _check_spacing, cell_labels

    arr = np.asarray(labels)
    if arr.ndim != 2:
        raise ValueError(f"labels: draw_label_image draws 2D images (got {arr.ndim}D)")
    cells = cell_labels(arr, background)
    v = np.asarray(values, dtype=np.float64)
    if v.shape != (cells.size,):
        raise ValueError(f"values: expected shape ({cells.size},), one per cell, got {v.shape}")
    h = _check_spacing(spacing, 2)
    idx = np.searchsorted(cells, arr)
    img = v[np.minimum(idx, cells.size - 1)]
    if background is not None:
        img = np.where(arr == background, np.nan, img)
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    lo, hi, uniform = colour_range(v)
    im = ax.imshow(img, origin="upper", cmap=cmap, interpolation="nearest", vmin=lo, vmax=hi,
                   extent=(0.0, arr.shape[1] * h[1], arr.shape[0] * h[0], 0.0))
    suffix = f" [{length_unit}]" if length_unit else ""
    ax.set_xlabel("x" + suffix)
    ax.set_ylabel("y" + suffix)
    im.colorbar = add_colorbar(im, ax, _colorbar_label(label, units), uniform=uniform)
    return im
