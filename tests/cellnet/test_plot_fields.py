"""``cellnet plot FILE --field NAME --times ...``: a stored 2D run drawn as its cells."""
import h5py
import numpy as np
import pytest
from matplotlib.collections import PolyCollection

from cellnet.app.plots import FieldPlotError, field_figure, nearest_times, pyplot
from cellnet.app.cli import EXIT_BAD_INPUT, EXIT_OK, main

SCENE = ("model = 'network'\n[network]\nkind = 'hex'\nnx = 4\nny = 3\n"
         "[parameters]\nk = 1.0\npsi_star = 0.2\n[run]\nt_end = 2.0\nn_output = 5\n")


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    d = tmp_path_factory.mktemp("plotfields")
    scene = d / "s.toml"
    scene.write_text(SCENE)
    out = d / "s.h5"
    assert main(["run", str(scene), "-o", str(out), "--no-plot", "-q"]) == EXIT_OK
    with h5py.File(out, "r+") as f:  # a unit to find on the colour bar
        f["pressure"].attrs["units"] = "MPa"
    return out


def test_cli_writes_the_png(stored, tmp_path):
    png = tmp_path / "p.png"
    assert main(["plot", str(stored), "--field", "pressure", "--times", "0", "1", "2",
                 "-o", str(png), "-q"]) == EXIT_OK
    assert png.stat().st_size > 10_000


def test_figure_draws_one_panel_per_time_cells_and_one_colour_bar(stored):
    fig = field_figure(stored, "pressure", [0, 1.1, 2])
    with h5py.File(stored, "r") as f:
        n_cells = f["network/cell_polygon_start"].size - 1
        t = f["t"][...]
        p = f["pressure"][...]
    assert n_cells == 12
    panels = [ax for ax in fig.axes if ax.collections and
              isinstance(ax.collections[0], PolyCollection)]
    assert len(panels) == 3
    bars = [ax for ax in fig.axes if ax not in panels and ax.get_visible()]
    assert len(bars) == 1
    assert "pressure [MPa]" in bars[0].get_ylabel()
    nearest = t[[0, 2, 4]]  # t = 0, 0.5, 1, 1.5, 2: 1.1 -> 1
    for ax, tk, pk in zip(panels, nearest, p[[0, 2, 4]]):
        coll = ax.collections[0]
        assert len(coll.get_paths()) == n_cells
        np.testing.assert_allclose(coll.get_array(), pk)
        assert coll.get_clim() == (np.nanmin(p[[0, 2, 4]]), np.nanmax(p[[0, 2, 4]]))
        assert f"t = {tk:.3g}" in ax.get_title()
        assert ax.get_xlabel().startswith("x") and ax.get_ylabel().startswith("y")
    pyplot().close(fig)


def test_nearest_times():
    t = np.array([0.0, 0.5, 1.0])
    np.testing.assert_array_equal(nearest_times(t, [0.7, 0.0, 1.0, 0.2]), [1, 0, 2, 0])
    with pytest.raises(FieldPlotError, match="--times: 1.5 outside the run"):
        nearest_times(t, [0.5, 1.5])


@pytest.mark.parametrize("extra, words", [
    (["--field", "stress", "--times", "0"], ["--field", "'stress'", "available: ",
                                             "pressure"]),
    (["--field", "pressure", "--times", "3"], ["--times: 3 outside the run", "0 to 2"]),
    (["--field", "pressure"], ["--field and --times go together"]),
])
def test_bad_requests_exit_2_with_a_clear_message(stored, tmp_path, capsys, extra, words):
    png = tmp_path / "p.png"
    assert main(["plot", str(stored), "-o", str(png), *extra]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    for w in words:
        assert w in err
    assert not png.exists()


def test_runs_without_cells_are_refused(tmp_path, capsys):
    scene = tmp_path / "c.toml"
    scene.write_text("[chain]\nn = 10\n[run]\nt_end = 0.2\nn_output = 3\n")
    out = tmp_path / "c.h5"
    assert main(["run", str(scene), "-o", str(out), "--no-plot", "-q"]) == EXIT_OK
    assert main(["plot", str(out), "--field", "pressure", "--times", "0"]) == EXIT_BAD_INPUT
    assert "only runs of 'network'" in capsys.readouterr().err


def test_default_plot_labels_the_colour_bar_and_axes_with_the_stored_units(stored):
    from cellnet.app.models._tissue import _plot_cells
    from cellnet.app.plots import read_run

    model, data = read_run(stored)
    assert data.units["pressure"] == "MPa"
    fig = _plot_cells(data, data["t"], "pressure", data["network/position"])
    (tissue_ax,) = fig.axes
    (bar_ax,) = tissue_ax.child_axes  # the colour bar beside the tissue, at its height
    assert bar_ax.get_ylabel().startswith("pressure [MPa]")  # uniform here: says so
    assert len(tissue_ax.collections[0].get_paths()) == 12  # drawn as its 12 cells
    assert tissue_ax.get_xlabel().startswith("x")
    pyplot().close(fig)
