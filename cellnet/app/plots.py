"""Standard figures of stored runs (``cellnet plot``): each model's adapter draws its own
from the datasets of the file; this module reads the file and holds the shared helpers."""
from __future__ import annotations

import numpy as np

from .registry import MODELS, adapter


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
    """Write ``fig`` to ``png`` (120 dpi) and close it; True."""
    fig.savefig(png, dpi=120)
    pyplot().close(fig)
    return True


def read_run(path):
    """The model name and every dataset (name -> array) of a stored run."""
    import h5py

    with h5py.File(path, "r") as f:
        model = f.attrs.get("model", "network")
        if isinstance(model, bytes):
            model = model.decode()
        data = {}
        f.visititems(lambda name, obj: data.__setitem__(name, obj[...])
                     if isinstance(obj, h5py.Dataset) else None)
    return model, data


def plot_file(path, png) -> bool:
    """Draw the standard figure of a stored run into ``png``; False if nothing to draw."""
    model, data = read_run(path)
    if model not in MODELS:  # files of older versions: drawn as networks
        model = "network"
    return bool(adapter(model).plot(data, png))
