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

__all__ = ["draw_tissue", "draw_tissue_series", "draw_label_image", "cell_polygons"]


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
                length_unit=None):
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
        coll.set_clim(vmin if vmin is not None else np.nanmin(v),
                      vmax if vmax is not None else np.nanmax(v))
    else:
        coll.set_facecolor("none")
    ax.add_collection(coll)
    allpts = np.concatenate(polys)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    pad = 0.02 * (hi - lo)
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    ax.set_aspect("equal")
    suffix = f" [{length_unit}]" if length_unit else ""
    ax.set_xlabel("x" + suffix)
    ax.set_ylabel("y" + suffix)
    coll.colorbar = None
    if values is not None and colorbar:
        coll.colorbar = ax.figure.colorbar(coll, ax=ax, label=_colorbar_label(label, units))
    return coll


def _colorbar_label(label, units):
    text = label or ""
    if units:
        text = f"{text} [{units}]".strip()
    return text


def draw_tissue_series(network, values, times, *, ncols=3, label=None, units=None,
                       time_unit=None, cmap="viridis", length_unit=None):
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
    label, units, cmap, length_unit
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
    lo, hi = float(np.nanmin(drawn)), float(np.nanmax(drawn))
    coll = None
    for k, ax in enumerate(axes.ravel()):
        if k >= t.size:
            ax.set_axis_off()
            continue
        coll = draw_tissue(nets[k], v[k], ax=ax, cmap=cmap, vmin=lo, vmax=hi, colorbar=False,
                           length_unit=length_unit)
        ax.set_title(f"t = {t[k]:.3g}" + (f" {time_unit}" if time_unit else ""))
    fig.colorbar(coll, ax=axes.ravel().tolist(), label=_colorbar_label(label, units))
    return fig


def draw_label_image(labels, values, *, spacing=1.0, background=0, ax=None, label=None,
                     units=None, cmap="viridis", length_unit=None):
    """Draw a 2D label image with each cell's pixels coloured by its value.

    For tissues read by :func:`cellnet.from_label_image`, which have no polygons: cell ``k``
    is the ``k``-th smallest label (as there), the background is left blank.

    Parameters
    ----------
    labels : array_like of int, shape (n_x, n_y)
        The label image (axis 0 is x).
    values : array_like, shape (n_cells,)
        One value per cell.
    spacing : float or (float, float)
        Pixel size, ``[L]``.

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
    im = ax.imshow(img.T, origin="lower", cmap=cmap, interpolation="nearest",
                   extent=(0.0, arr.shape[0] * h[0], 0.0, arr.shape[1] * h[1]))
    suffix = f" [{length_unit}]" if length_unit else ""
    ax.set_xlabel("x" + suffix)
    ax.set_ylabel("y" + suffix)
    im.colorbar = ax.figure.colorbar(im, ax=ax, label=_colorbar_label(label, units))
    return im
