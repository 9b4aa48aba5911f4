"""Figures fit for a paper: every built-in scene is run, stored and drawn (``cellnet plot``'s
figure); its axes carry the stored units, its titles read ``t = 1000 s``, a uniform field's
colour bar says so instead of showing round-off."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.axes  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cellnet.app import plots  # noqa: E402
from cellnet.app.builtin import BUILTIN_SCENES  # noqa: E402
from cellnet.app.runs import compute, save_outcome  # noqa: E402
from cellnet.app.validate import load_scene, validate_scene  # noqa: E402
from cellnet.io.drawing import colour_range, number_text, time_title  # noqa: E402

SLOW = {"compare-competition", "compare-tip", "compare-disc", "fig5-cylinder-maps",
        "fig6-apparent-modulus", "fig7-dynamic-cylinder", "fig8b-sphere"}
SI = {"length": "um", "time": "s", "pressure": "MPa"}


def _texts(fig):
    """Every axis label, title and colour-bar label of a figure, and the offset texts of
    its axes (after drawing)."""
    fig.canvas.draw()
    labels, offsets = [], []
    for ax in fig.findobj(lambda o: isinstance(o, matplotlib.axes.Axes)):
        labels += [ax.get_xlabel(), ax.get_ylabel(), ax.get_title()]
        offsets += [ax.xaxis.get_offset_text().get_text(),
                    ax.yaxis.get_offset_text().get_text()]
    return [t for t in labels if t], offsets


def _draw(tmp_path, monkeypatch, scene):
    seen = {}
    original = plots.save_figure

    def keep(fig, png):
        seen["texts"] = _texts(fig)
        return original(fig, png)
    monkeypatch.setattr(plots, "save_figure", keep)
    outcome = compute(scene, out_dir=str(tmp_path))
    path = save_outcome(tmp_path / "run.h5", scene, outcome)
    png = tmp_path / "run.png"
    assert plots.plot_file(path, png)
    assert png.stat().st_size > 5_000
    return seen["texts"]


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW
                                  else n for n in BUILTIN_SCENES])
def test_every_builtin_scene_is_drawn_with_readable_labels(tmp_path, monkeypatch, name):
    labels, offsets = _draw(tmp_path, monkeypatch, load_scene(name))
    assert labels
    for text in labels:  # no "[1]" of a nondimensional run, no "1^dim", no "t = 1e+03"
        assert "[1]" not in text and "^dim" not in text and "e+0" not in text, text


SI_SCENES = {
    "network": dict(model="network", network={"kind": "hex", "nx": 5, "ny": 5},
                    parameters={"k": 1.0, "psi_star": 0.05}, run={"t_end": 2000.0}),
    "chain": dict(model="chain", chain={"n": 30}, run={"t_end": 2000.0, "n_output": 5}),
    "vertex": dict(model="vertex", network={"kind": "hex", "nx": 3, "ny": 3},
                   run={"t_end": 2000.0, "n_output": 3}, parameters={"tau": 1000.0}),
    "field": dict(model="field", field={"cells": [6, 6]}, run={"t_end": 2000.0,
                                                              "n_output": 3},
                  parameters={"tau": 1000.0}),
    "morphoelastic": dict(model="morphoelastic", morphoelastic={"cells": [3, 3]},
                          run={"t_end": 2000.0, "n_output": 3, "rtol": 1e-4},
                          parameters={"tau": 1000.0, "K": 1e-3, "k": 1e-3}),
}


@pytest.mark.parametrize("model", list(SI_SCENES))
def test_axes_colour_bars_and_titles_carry_the_stored_units(tmp_path, monkeypatch, model):
    sc = SI_SCENES[model]
    if model in ("network", "chain"):
        sc = dict(sc, parameters=dict(sc.get("parameters", {}), tau=1000.0))
    labels, offsets = _draw(tmp_path, monkeypatch, validate_scene(dict(sc, units=SI)))
    joined = " | ".join(labels)
    assert "[um]" in joined and "[MPa]" in joined, joined
    if model != "chain":  # tissues: titles name the time with its unit
        assert "t = 2000 s" in joined, joined
    else:
        assert "time [s]" in joined
    assert not any(offsets), offsets


def test_a_uniform_field_says_so_instead_of_round_off(tmp_path, monkeypatch):
    # no water moves: every cell keeps the same pressure (to round-off)
    scene = validate_scene(dict(model="network", network={"kind": "square", "nx": 4, "ny": 4},
                                parameters={"kappa": 1.0}, units=SI,
                                run={"t_end": 1.0, "n_output": 2, "strain0": 0.2505}))
    labels, offsets = _draw(tmp_path, monkeypatch, scene)
    bar = [t for t in labels if t.startswith("pressure")]
    assert bar and "(uniform:" in bar[0], labels
    assert not any(offsets)
    lo, hi, uniform = colour_range(np.full(5, 0.2505) + np.array([0, 1e-16, 0, -1e-16, 0]))
    assert uniform == pytest.approx(0.2505) and hi - lo == pytest.approx(0.1 * 0.2505)
    assert colour_range([0.0, 0.0])[:2] == (-1.0, 1.0)
    assert colour_range([1.0, 2.0]) == (1.0, 2.0, None)


def test_numbers_in_titles_read_as_written():
    assert time_title(1000.0, "s") == "t = 1000 s"
    assert time_title(1.0, "1") == "t = 1"
    assert number_text(0.25) == "0.25" and number_text(2.5e-5) == "2.5e-5"
    assert number_text(1.23456e7) == "1.235e7" and number_text(0) == "0"
    assert number_text(1 / 3) == "0.3333"


@pytest.mark.slow
def test_the_field_study_draws_the_label_image_tissue_as_its_cells(tmp_path, monkeypatch):
    """The field study's picture of the label-image kind shows that tissue's own cells, not
    the rectangles of another study (9 s)."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    from homogenisation import field_validity as FV

    seen = []
    monkeypatch.setattr(plt.Figure, "savefig", lambda fig, *a, **k: seen.append(fig))
    FV._picture(tmp_path, kind="label_image")
    (fig,) = seen
    cells = fig.axes[0].collections[0]
    net = FV.tissue_network("label_image", 0.25, aspect=4.0)
    assert isinstance(cells, PolyCollection) and len(cells.get_paths()) == net.n_cells
    assert fig.axes[0].yaxis_inverted()  # as the image shows it
