"""``cellnet compare field --tissue SCENE`` on a network scene: the continuum's validity on the
scene's own tissue, parameters and boundary conditions
(:func:`homogenisation.tissue_validity.tissue_validity_study`).

The scene's :class:`cellnet.Tissue` (its network, per-cell parameters and outer-wall exchange),
its label image when the tissue is one (the continuum's mesh is the image's pixels), its
geometric fields (``step``, ``exponential``, the regions ``disc``/``ball``/``box``/``ellipse``)
as the smooth fields of the comparison, and its run's ``t_end`` and ``strain0``. Other scenes
(vertex, field) have no network parameters: they keep the soft-patch study on their tissue.
"""
from __future__ import annotations

import json

import numpy as np

__all__ = ["OPTIONS", "scene_tissue_validity"]

#: ``--set KEY=VALUE`` options of the study (passed to ``tissue_validity_study``).
OPTIONS = ("tolerance", "mode", "boundary", "nodes", "block", "depth", "rtol", "t_end")
#: The field types that are functions of position (a random field is per cell: not smooth).
SMOOTH = ("step", "exponential", "disc", "ball", "box", "ellipse")


def scene_tissue_validity(source, out_dir, *, h=None, quick=False, settings=()):
    """Run the study on the network scene ``source`` (a built-in name or a TOML file) into
    ``out_dir``; None when the scene is not a network scene.

    Parameters
    ----------
    h : sequence of float, optional
        Cell sizes ``l/L_h`` (``--h``); default the scene's own ``L_h/l`` times 1/4 ... 4
        (quick: 1/2, 1, 2).
    settings : sequence of str
        ``KEY=VALUE`` items (``--set``), keys in :data:`OPTIONS`.

    Returns
    -------
    dict or None
        ``name``, ``rows``, ``answers`` (the lines to print), ``files``.
    """
    from homogenisation.tissue_validity import FIELD_NAMES, run_tissue_validity

    from . import scene as scenes
    from .models.network import image_spacing, read_image
    from .schema import make_field
    from .validate import prepare

    sc = scenes.load_scene(source)
    if sc["model"] != "network":
        return None
    options = {}
    for item in settings or ():
        key, sep, text = item.partition("=")
        if not sep or key not in OPTIONS:
            raise ValueError(f"--set: the study on a network scene's tissue takes "
                             f"{', '.join(OPTIONS)} (KEY=VALUE), got {item!r}")
        try:
            options[key] = json.loads(text)
        except ValueError:
            options[key] = text
    tissue = prepare(sc)
    n = sc["network"]
    if n["kind"] == "label_image":
        labels, file_spacing = read_image(n["path"])
        spacing, _ = image_spacing(sc, file_spacing)
        options.update(labels=labels, spacing=spacing, background=n["background"])
    fields = {}
    for name, spec in sc["parameters"].items():
        if name in FIELD_NAMES and isinstance(spec, dict) and spec.get("type") in SMOOTH:
            fields[name] = make_field(spec)
    if fields:
        options["fields"] = fields
    run = sc.get("run", {})
    if "t_end" not in options and run.get("t_end") is not None:
        options["t_end"] = run["t_end"]
    if run.get("strain0") is not None:
        options["strain0"] = run["strain0"]
    if h:
        if any(not (np.isfinite(x) and x > 0) for x in h):
            raise ValueError(f"--h: expected cell sizes l/L_h > 0, got {list(h)}")
        options["cells_per_Lh"] = [1.0 / float(x) for x in h]
    elif quick:
        options["cells_per_Lh"] = "quick"
    out = run_tissue_validity(out_dir, tissue, **options)
    return dict(name="tissue_validity", rows=out["result"].table(), answers=out["lines"],
                files=out["files"])
