"""Standard figures of stored runs (``cellnet plot``): each model's adapter draws its own
from the datasets of the file; this module reads the file and holds the shared helpers."""
from __future__ import annotations

import json

import numpy as np

from .registry import MODELS, adapter, models_with


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (figures go to files)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def two_panels(height=4.2):
    """A figure of two panels side by side: ``(fig, (ax1, ax2))``."""
    return pyplot().subplots(1, 2, figsize=(11, height), constrained_layout=True)


def six_times(n_times):
    """Indices of (at most) six output times spread over ``n_times``, for profile plots."""
    return np.unique(np.linspace(0, n_times - 1, 6).astype(int))


def save_figure(fig, png) -> bool:
    """Write ``fig`` to ``png`` (120 dpi, cropped to what is drawn) and close it; True."""
    fig.savefig(png, dpi=120, bbox_inches="tight")
    pyplot().close(fig)
    return True


class RunData(dict):
    """The datasets of a stored run (name -> array), with ``units`` (name -> the dataset's
    ``units`` attribute, where it has one) and ``length_unit`` (the run's length unit, or
    ``""``) so that figures can label their axes and colour bars, and ``scene`` (the stored
    scene, ``{}`` if none) so that an adapter can rebuild what the file does not store;
    ``time_unit`` (the unit of the output times) and ``y_down`` (the tissue came from a
    label image: figures draw ``y`` downwards, as ``imshow`` shows the image)."""

    units: dict
    length_unit: str
    scene: dict
    time_unit: str = ""
    y_down: bool = False


def read_run(path):
    """The model name and every dataset of a stored run, as a :class:`RunData`."""
    import h5py

    data = RunData()
    data.units = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            data[name] = obj[...]
            if "units" in obj.attrs:
                data.units[name] = _text(obj.attrs["units"])

    with h5py.File(path, "r") as f:
        model = _text(f.attrs.get("model", "network"))
        f.visititems(visit)
        try:
            data.length_unit = _text(json.loads(f.attrs.get("units", "{}")).get("length", ""))
        except (TypeError, ValueError):
            data.length_unit = ""
        try:
            data.scene = json.loads(f.attrs.get("scene", "{}"))
        except (TypeError, ValueError):
            data.scene = {}
    data.time_unit = data.units.get("t", data.units.get("time", ""))
    data.y_down = image_tissue(data.scene)
    return model, data


def image_tissue(scene):
    """Whether a stored scene's tissue is a label image (drawn with ``y`` downwards)."""
    if not isinstance(scene, dict):
        return False
    tables = [scene.get("network"), (scene.get("field") or {}).get("tissue")]
    return any(isinstance(t, dict) and t.get("kind") == "label_image" for t in tables)


def labelled(name, unit):
    """``"name [unit]"``, or ``name`` alone when the unit is empty or ``"1"``
    (dimensionless, or a nondimensional run)."""
    return f"{name} [{unit}]" if unit and unit != "1" else name


def plot_file(path, png) -> bool:
    """Draw the standard figure of a stored run into ``png`` (a sweep's: its summary against
    the swept parameter); False if nothing to draw."""
    if is_sweep_file(path):
        return plot_sweep(path, png)
    model, data = read_run(path)
    if model not in MODELS:  # files of older versions: drawn as networks
        model = "network"
    return bool(adapter(model).plot(data, png))


class FieldPlotError(ValueError):
    """A ``cellnet plot --field/--times`` request the stored run cannot answer (a field it
    does not store, a time outside the run, a run without cells to draw)."""


class StoredCells:
    """The cells of a stored 2D run (``/network/cell_polygon_points`` and
    ``cell_polygon_start``) in the shape :func:`cellnet.draw_tissue` reads a network in:
    ``dim``, ``n_cells`` and ``geometry.cell_polygon(c)``; no network is rebuilt.

    Parameters
    ----------
    points : array_like, shape (n_corners, 2)
        The cells' corners, cell after cell, each cell counter-clockwise (length).
    start : array_like of int, shape (n_cells + 1,)
        Cell ``c``'s corners are ``points[start[c]:start[c + 1]]``.
    length_unit : str
        The unit of ``points`` where the run file names it on their dataset rather than in
        its ``units`` attribute (vertex runs); ``""``: the file's.
    """

    dim = 2

    def __init__(self, points, start, length_unit=""):
        self.points = np.asarray(points, dtype=np.float64)
        self.start = np.asarray(start, dtype=np.int64)
        self.n_cells = self.start.size - 1
        self.geometry = self
        self.length_unit = length_unit

    def cell_polygon(self, c):
        """The vertices of cell ``c``, ``(k, 2)``, counter-clockwise."""
        return self.points[self.start[c]:self.start[c + 1]]


def nearest_times(t, asked, *, rtol=1e-9):
    """Indices of the stored times ``t`` nearest to each of ``asked`` (in the asked order).

    Raises
    ------
    FieldPlotError
        A time before the first or after the last stored time (beyond ``rtol`` of the run's
        span), or a run without stored times.
    """
    t = np.asarray(t, dtype=np.float64)
    if t.size == 0:
        raise FieldPlotError("the run stores no output times")
    slack = rtol * max(t[-1] - t[0], abs(t[-1]), 1.0)
    asked = np.asarray(asked, dtype=np.float64).ravel()
    outside = asked[(asked < t[0] - slack) | (asked > t[-1] + slack) | ~np.isfinite(asked)]
    if outside.size:
        raise FieldPlotError(f"--times: {', '.join(f'{x:g}' for x in outside)} outside the "
                             f"run (stored times {t[0]:g} to {t[-1]:g})")
    return np.abs(t[None, :] - asked[:, None]).argmin(axis=1)


def field_figure(path, field, times, *, ncols=3):
    """The 2D tissue of a stored run drawn as its cells, coloured by ``field`` at the stored
    times nearest to ``times``: a grid of panels with one colour range and one colour bar
    labelled ``"field [unit]"`` (the dataset's ``units`` attribute), axes in the run's length
    unit. The model's adapter says which fields it can draw (its ``cell_fields(data)`` hook);
    a tissue that deforms (the vertex model) is drawn with each time's own cells.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    FieldPlotError
        The run's model draws no cells, the run stores no cell polygons, ``field`` is not one
        of the drawable fields (they are listed), or a time lies outside the run.
    """
    import h5py

    from cellnet.io.drawing import draw_tissue_series

    model, data = read_run(path)
    if model not in MODELS:  # files of older versions: drawn as networks
        model = "network"
    hook = adapter(model).cell_fields
    if hook is None:
        able = models_with("cell_fields")
        raise FieldPlotError(f"{path} is a run of model {model!r}; only runs of "
                             f"{', '.join(repr(m) for m in able)} are drawn as cells with "
                             "--field/--times")
    cells, fields = hook(data)
    if field not in fields:
        raise FieldPlotError(f"--field: {field!r} is not a stored cell field of {path} "
                             f"(available: {', '.join(fields) or 'none'})")
    k = nearest_times(data["t"], times)
    if getattr(cells, "dim", 2) == 3:  # a 3D tissue: three orthogonal sections per time
        from cellnet.io.sections import draw_sections_series

        pyplot()
        unit = data.units.get(field, "")
        return draw_sections_series(cells, fields[field][k], data["t"][k], label=field,
                                    units=None if unit == "1" else unit,
                                    time_unit=data.time_unit,
                                    length_unit=data.length_unit)
    if isinstance(cells, list):  # one set of cells per stored output: the chosen ones
        cells = [cells[i] for i in k]
    with h5py.File(path, "r") as f:
        unit = f[field].attrs.get("units", "")
        time_unit = f["t"].attrs.get("units", "")
        length_unit = json.loads(f.attrs.get("units", "{}")).get("length", "") or \
            (cells[0] if isinstance(cells, list) else cells).length_unit
    time_unit = _text(time_unit)
    pyplot()  # the Agg backend before draw_tissue_series makes its figure
    unit, length_unit = _text(unit), _text(length_unit)
    return draw_tissue_series(cells, fields[field][k], data["t"][k], ncols=ncols, label=field,
                              units=None if unit == "1" else unit,
                              length_unit=None if length_unit == "1" else length_unit,
                              # "t = 1" rather than "t = 1 1" in dimensionless runs
                              time_unit=None if time_unit in ("", "1") else time_unit,
                              y_down=data.y_down)


def _text(attr):
    return attr.decode() if isinstance(attr, bytes) else str(attr)


def plot_field_file(path, png, field, times) -> bool:
    """:func:`field_figure` written to ``png``; True."""
    return save_figure(field_figure(path, field, times), png)


# -- sweeps: a summary quantity against the swept key ------------------------------------

def is_sweep_file(path):
    """Whether ``path`` is a file written by :func:`cellnet.app.sweep.write_sweep`."""
    import h5py

    with h5py.File(path, "r") as f:
        return f.attrs.get("kind") == "sweep" or ("grid" in f and "ok" in f and
                                                   "summary" in f)


#: summary quantities drawn by default, the first one the file has
DEFAULT_QUANTITIES = ("mean_pressure", "max_pressure", "zeta_dot", "Sigma", "t_end")


def plot_sweep(path, png, quantity=None):
    """Draw a sweep's summary ``quantity`` (default: the first of
    :data:`DEFAULT_QUANTITIES` the file has) against the first swept key, one line per
    value of the second (further keys: one line per combination), axes labelled with the
    units; points that failed are left out. Returns True.

    Raises
    ------
    ValueError
        ``quantity: ...`` for a quantity the file does not hold (the available ones are
        listed), or a first swept key that is not numeric.
    """
    import h5py

    with h5py.File(path, "r") as f:
        swept = json.loads(f.attrs.get("swept", "[]")) or sorted(f["grid"])
        available = sorted(f["summary"]) if "summary" in f else []
        available = [a for a in available if a not in swept]
        if quantity is None:
            quantity = next((q for q in DEFAULT_QUANTITIES if q in available),
                            available[0] if available else None)
        if quantity not in available:
            raise ValueError(f"quantity: {quantity!r} is not a summary of {path} "
                             f"(available: {', '.join(available) or 'none'})")
        y = f[f"summary/{quantity}"][...]
        y_unit = str(f[f"summary/{quantity}"].attrs.get("units", ""))
        ok = f["ok"][...].astype(bool)
        keys = [f[f"grid/{k}"] for k in swept]
        x = keys[0][...]
        x_unit = str(keys[0].attrs.get("units", ""))
        rest = [k[...] for k in keys[1:]]
    if x.dtype.kind not in "fiu":
        raise ValueError(f"quantity: the first swept key {swept[0]} is not numeric")
    fig, ax = pyplot().subplots(figsize=(6, 4), constrained_layout=True)
    groups = {}
    for i in range(x.size):
        label = ", ".join(f"{k} = {_text(v[i])}" for k, v in zip(swept[1:], rest))
        groups.setdefault(label, []).append(i)
    for label, idx in groups.items():
        idx = [i for i in idx if ok[i]]
        order = np.argsort(x[idx])
        ax.plot(x[idx][order], y[idx][order], "o-", label=label or None)
    ax.set(xlabel=labelled(swept[0], x_unit), ylabel=labelled(quantity, y_unit),
           title=f"{quantity} across the sweep ({int(ok.sum())} of {ok.size} points)")
    ax.yaxis.get_major_formatter().set_useOffset(False)
    if len(groups) > 1:
        ax.legend(fontsize=8)
    return save_figure(fig, png)


def _text(v):
    from cellnet.io.drawing import number_text

    if isinstance(v, bytes):
        return v.decode()
    try:
        return number_text(float(v))
    except (TypeError, ValueError):
        return str(v)
