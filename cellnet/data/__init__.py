"""Data shipped with the package, each made by a script beside it (so its origin is
reproducible): ``meristem_2d.npz``, a synthetic 2D meristem-like label image
(:mod:`cellnet.data.make_meristem`)."""
import pathlib

import numpy as np

__all__ = ["meristem_image"]


def meristem_image():
    """The synthetic meristem-like label image: ``(labels, spacing)``.

    ``labels`` (160, 240) int32 indexed ``(row, col) = (y, x)``, apex up as ``imshow``
    shows it, background 0 outside the dome, 148 cells with shuffled labels; ``spacing``
    (2,) um per pixel ``(dy, dx)``. Load it with
    ``cellnet.from_label_image(labels, spacing=spacing)``.
    """
    with np.load(pathlib.Path(__file__).with_name("meristem_2d.npz")) as d:
        return d["labels"], d["spacing"]
