"""What the chain and network adapters share: runs of :class:`cellnet.Tissue`, their files,
summaries and figures."""
from __future__ import annotations

import os

import numpy as np

from cellnet.app.outcome import Outcome
from cellnet.app.schema import SceneError, model_error, output_times_of

TISSUE_FIELDS = ("volume", "grown_volume", "pressure", "water_potential", "osmotic_pressure")
CHECKPOINTS = True  # chain and network runs take --checkpoint-every and --restart
UNITS = True  # computed in the units of the scene's [units] table


def _available_memory():
    """Bytes of memory available to a new run (``MemAvailable`` on Linux), or None."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


#: Doubles per cell a run holds besides its outputs: parameters, state, Rodas4 stages,
#: walls and (2D/3D) the sparse factorisation of the stage matrix. A rough allowance, not
#: measured: it serves to refuse what cannot fit (1e9 cells), not as a memory budget.
WORKING_DOUBLES = {1: 80, 2: 400, 3: 2000}


def check_memory(scene, n_cells, dim, key):
    """Refuse (``SceneError`` on ``key``) a scene whose run cannot fit in memory.

    The estimate is ``8 n_cells (7 n_times + w)`` bytes: the volumes and grown volumes kept
    at each output time and the five fields assembled from them, plus ``w`` working doubles
    per cell (:data:`WORKING_DOUBLES`).
    """
    n_times = len(output_times_of(scene))
    need = 8.0 * n_cells * (7 * n_times + WORKING_DOUBLES[dim])
    available = _available_memory()
    if available is not None and need > available:
        raise SceneError(key, f"the run needs about {need / 1e9:.3g} GB of memory "
                              f"({n_cells:.3g} cells x {n_times} output times), more than "
                              f"the {available / 1e9:.3g} GB available; use fewer cells or "
                              "output times")
    return need


def simulated_time(scene):
    """The end of the simulated time span (``run.t_end``)."""
    return scene["run"]["t_end"]


def run(scene, tissue, context):
    """Simulate ``tissue`` as the scene says: ``(result, ok, message)``.

    A numerical failure gives the partial result (``ok`` False); a bad restart file or a
    model argument raises :class:`SceneError`.
    """
    from cellnet.tissue import IntegrationError

    r = scene["run"]
    try:
        result = tissue.simulate((0.0, r["t_end"]), strain0=r["strain0"],
                                 t_eval=output_times_of(scene), rtol=r["rtol"],
                                 restart=context.restart, callbacks=context.callbacks)
    except IntegrationError as exc:
        return exc.partial, False, str(exc)
    except ValueError as exc:
        if str(exc).startswith("restart"):
            raise SceneError("restart", str(exc).partition(": ")[2]) from exc
        raise model_error(exc) from exc
    return result, True, "reached the end of t_span"


def summarise_network(tissue, result) -> dict:
    """Scalars of a network run at its last output time."""
    if len(result.t) == 0:
        return {"t_end": float("nan"), "n_cells": int(tissue.network.n_cells)}
    p = np.asarray(result.pressure[-1])
    V = np.asarray(result.volume[-1])
    V0 = np.asarray(result.volume[0])
    return {"t_end": float(result.t[-1]), "n_cells": int(p.size),
            "mean_pressure": float(p.mean()), "min_pressure": float(p.min()),
            "max_pressure": float(p.max()), "volume_ratio": float(V.sum() / V0.sum()),
            "divisions": int(result.stats.get("divisions", 0)),
            "water_balance_error": float(result.stats.get("water_balance_error", 0.0))}


def compute(scene, tissue, context):
    """Run a network scene: an :class:`Outcome` with the network summary."""
    result, ok, message = run(scene, tissue, context)
    return Outcome(scene["model"], ok, message, summarise_network(tissue, result), result,
                   tissue)


def save(path, scene, stored, outcome):
    """Write the run with :func:`cellnet.io.storage.save_result` (only the asked fields)."""
    from cellnet.io import storage

    return storage.save_result(path, outcome.result, network=outcome.tissue.network,
                               scene=stored, fields=scene["output"]["fields"],
                               model=outcome.model,
                               units=run_units(scene, outcome.tissue.network),
                               parameters=tissue_parameters(outcome.tissue))


def run_units(scene, network=None):
    """The unit names of a tissue run's file: the scene's ``[units]`` table (missing names
    ``"1"``, nondimensional), the length taken from a label image's pixel size when the
    table names none (``network.length_unit``, set by the network adapter's reader;
    ``network`` may be the model object holding it)."""
    from cellnet.io.units import check_units

    given = scene.get("units") or {}
    units = check_units(given)
    image_unit = getattr(network, "length_unit", None) or \
        getattr(getattr(network, "network", None), "length_unit", None)  # a Tissue's
    if "length" not in given and image_unit:
        units["length"] = image_unit
    return units


def tissue_parameters(tissue):
    """The per-cell (and per-wall ``kappa``) parameter arrays of a tissue, for the file (of
    the initial cells: with division the daughters inherit their mother's values)."""
    return {"E": (tissue.E, "pressure", "elastic modulus E_i per cell"),
            "tau": (tissue.tau, "time", "wall synthesis time tau_i per cell (inf: no growth)"),
            "eps_star": (tissue.eps_star, "1", "strain threshold of growth per cell"),
            "k": (tissue.k, "rate", "bulk exchange rate k_i per cell"),
            "psi_star": (tissue.psi_star, "pressure", "bulk source water potential per cell"),
            "pi": (tissue.pi, "pressure", "osmotic pressure per cell (initial if conserved)"),
            "kappa_outer": (tissue.kappa_outer, "conductance",
                            "outer-wall conductance per unit area per cell"),
            "psi_outer": (tissue.psi_outer, "pressure", "water potential outside per cell"),
            "kappa": (tissue.kappa, "conductance",
                      "wall conductance per unit area per wall (network/edges order)")}


def final_profiles(result) -> dict:
    """The last stored pressure and volume of each cell (sweeps)."""
    return {"pressure": np.asarray(result.pressure[-1], dtype=float),
            "volume": np.asarray(result.volume[-1], dtype=float)}


def _plot_line(data, t, name):
    """Profiles at six times and the space-time map of ``name`` along a chain, the axes and
    the colour bar labelled with the stored units."""
    from cellnet.app.plots import labelled, six_times, two_panels
    from cellnet.io.drawing import add_colorbar, colour_range, time_title

    units = getattr(data, "units", {})
    length = getattr(data, "length_unit", "")
    time_unit = getattr(data, "time_unit", "")
    p = data[name]
    fig, (ax1, ax2) = two_panels(4)
    if "volume" in data:
        V = data["volume"]
        x = np.nancumsum(V, axis=1) - 0.5 * V  # current cell centres
        xlabel = labelled("position", length)
    else:
        x = np.broadcast_to(np.arange(p.shape[1]), p.shape)
        xlabel = "cell index"
    for i in six_times(t.size):
        ax1.plot(x[i], p[i], label=time_title(t[i], time_unit))
    ax1.set(xlabel=xlabel, ylabel=labelled(name, units.get(name, "")))
    ax1.yaxis.get_major_formatter().set_useOffset(False)
    ax1.legend(fontsize=8)
    lo, hi, uniform = colour_range(p)
    mesh = ax2.pcolormesh(np.arange(p.shape[1]), t, p, shading="auto", vmin=lo, vmax=hi)
    ax2.set(xlabel="cell index", ylabel=labelled("time", time_unit), title=name)
    add_colorbar(mesh, ax2, labelled(name, units.get(name, "")), uniform=uniform)
    return fig


def plot(data, png) -> bool:
    """The pressure (or the first stored field) along a chain, or on the cells of a 2D/3D
    tissue at the last time."""
    from cellnet.app.plots import save_figure

    if "t" not in data or data["t"].size == 0:
        return False
    t = data["t"]
    name = next((n for n in ("pressure", "water_potential", "volume", "grown_volume",
                             "osmotic_pressure") if n in data), None)
    if name is None:
        return False
    pos = data.get("network/position")
    if (pos.shape[1] if pos is not None else 1) == 1:
        fig = _plot_line(data, t, name)
    elif pos.shape[1] == 3 and _sections(data) is not None:
        fig = _plot_sections(data, t, name, _sections(data))
    else:
        fig = _plot_cells(data, t, name, pos)
    return save_figure(fig, png)


def _sections(data):
    """The 3D cells the run file keeps (polyhedra or a label image), or None."""
    from cellnet.io.sections import stored_cells

    cells = stored_cells(data)
    return cells if cells is not None and cells.dim == 3 else None


def _plot_sections(data, t, name, cells):
    """``name`` at the last time on three orthogonal sections through the 3D tissue."""
    from cellnet.app.plots import pyplot
    from cellnet.io.drawing import time_title
    from cellnet.io.sections import draw_sections

    pyplot()
    unit = getattr(data, "units", {}).get(name, "")
    last = np.asarray(data[name][-1])[:cells.n_cells]
    fig = draw_sections(cells, last, label=name, units=None if unit == "1" else unit,
                        length_unit=getattr(data, "length_unit", ""))
    fig.suptitle(f"{name}, {time_title(t[-1], getattr(data, 'time_unit', ''))}")
    return fig


def _plot_cells(data, t, name, pos):
    """``name`` at the last time on the cells of a 2D tissue (dots at the centres of a 3D or
    graph-only one), the axes and the colour bar labelled with the stored units; a tissue
    read from a label image is drawn with ``y`` downwards, as ``imshow`` shows the image."""
    from cellnet.app.plots import labelled, pyplot
    from cellnet.io.drawing import add_colorbar, colour_range, time_title

    units = getattr(data, "units", {})
    length = getattr(data, "length_unit", "")
    fig, ax = pyplot().subplots(figsize=(6, 5), constrained_layout=True)
    last = data[name][-1][: pos.shape[0]]
    lo, hi, uniform = colour_range(last)
    if "network/cell_polygon_points" in data and last.size + 1 == \
            data["network/cell_polygon_start"].size:
        # the tissue drawn as its cells
        from matplotlib.collections import PolyCollection

        p, s = data["network/cell_polygon_points"], data["network/cell_polygon_start"]
        sc = PolyCollection([p[s[c]:s[c + 1]] for c in range(last.size)],
                            edgecolors="k", linewidths=0.3)
        sc.set_array(last)
        sc.set_clim(lo, hi)
        ax.add_collection(sc)
        ax.autoscale_view()
    else:
        sc = ax.scatter(pos[:, 0], pos[:, 1], c=last, s=20, vmin=lo, vmax=hi)
    if getattr(data, "y_down", False):
        ax.invert_yaxis()
    ax.set(aspect="equal",
           title=f"{name}, {time_title(t[-1], getattr(data, 'time_unit', ''))}",
           xlabel=labelled("x", length), ylabel=labelled("y", length))
    add_colorbar(sc, ax, labelled(name, units.get(name, "")), uniform=uniform)
    return fig
