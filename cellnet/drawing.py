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

__all__ = ["draw_tissue", "cell_polygons"]


def cell_polygons(network):
    """The cells of a 2D network as polygons: a list of ``(k, 2)`` arrays, ``[L]``.

    Raises
    ------
    ValueError
        ``network`` is not 2D or carries no cell complex (a graph-only network).
    """
    g = getattr(network, "geometry", None)
    if network.dim != 2:
        raise ValueError(f"network: draw_tissue draws 2D tissues (got dim {network.dim}); "
                         f"export 3D tissues with cellnet.export.write_vtk")
    if g is None:
        raise ValueError("network: has no cell geometry (built from a graph); only networks "
                         "built from geometry can be drawn as cells")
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
        text = label or ""
        if units:
            text = f"{text} [{units}]".strip()
        coll.colorbar = ax.figure.colorbar(coll, ax=ax, label=text)
    return coll
