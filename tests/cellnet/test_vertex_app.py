"""The vertex model's scene adapter: validation, a run stored and read back, its figure,
division stored with padded arrays, bad scenes named."""
import h5py
import numpy as np
import pytest

from cellnet.app import scene as scenes
from cellnet.app.plots import plot_file
from cellnet.app.scene import SceneError


def small(**over):
    sc = {"model": "vertex", "network": {"kind": "hex", "nx": 4, "ny": 3},
          "parameters": {"Y": {"type": "step", "axis": 0, "at": 2.0, "left": 1.0,
                               "right": 0.6}, "k": 1.0, "psi_star": 0.05, "e_star": 0.01},
          "run": {"t_end": 0.5, "n_output": 3, "strain0": 0.05}}
    for key, value in over.items():
        sc.setdefault(key, {}).update(value)
    return scenes.validate_scene(sc)


def test_vertex_scene_runs_and_stores_its_cells(tmp_path):
    sc = small()
    outcome = scenes.compute(sc)
    assert outcome.ok and outcome.summary["n_cells"] == 12
    assert abs(outcome.summary["water_balance_error"]) < 1e-12
    path = tmp_path / "v.h5"
    scenes.save_outcome(path, sc, outcome)
    res = outcome.result
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(f["vertices"][...], res.vertices)
        np.testing.assert_array_equal(f["pressure"][...], res.pressure)
        assert f["pressure"].attrs["units"] == "1"  # nondimensional, as network files
        cyc = f["cell_vertices"][...]
        assert [list(r[r >= 0]) for r in cyc] == [list(c) for c in res.cell_vertices]
    assert plot_file(path, tmp_path / "v.png")
    assert (tmp_path / "v.png").stat().st_size > 5_000


def test_vertex_figure_labels_its_axes_and_colour_bar(tmp_path, monkeypatch):
    from cellnet.app import plots
    from cellnet.app.models import vertex as adapter

    sc = small()
    path = tmp_path / "v.h5"
    scenes.save_outcome(path, sc, scenes.compute(sc))
    figures = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, png: figures.append(fig) or True)
    assert adapter.plot(plots.read_run(path)[1], tmp_path / "v.png")
    (fig,) = figures
    from matplotlib.collections import PolyCollection

    panels = [ax for ax in fig.axes
              if ax.collections and isinstance(ax.collections[0], PolyCollection)]
    bars = [bar for ax in panels for bar in ax.child_axes]  # beside each panel
    assert len(panels) == 2 and len(bars) == 2
    for ax in panels:  # a nondimensional run: no "[1]"
        assert ax.get_xlabel() == "x" and ax.get_ylabel() == "y"
    assert all(bar.get_ylabel() == "pressure" for bar in bars)
    plots.pyplot().close(fig)


def test_dividing_vertex_scene_pads_its_arrays(tmp_path):
    sc = small(parameters={"k": 2.0, "psi_star": 0.3, "tau": 0.5},
               physics={"division": True}, run={"t_end": 1.5, "n_output": 4})
    outcome = scenes.compute(sc)
    assert outcome.ok and outcome.summary["divisions"] > 0
    path = tmp_path / "d.h5"
    scenes.save_outcome(path, sc, outcome)
    with h5py.File(path, "r") as f:
        n = f["n_cells"][...]
        V = f["volume"][...]
        assert n[-1] > n[0] and V.shape == (4, n.max())
        for i in range(4):
            assert np.all(np.isfinite(V[i, :n[i]])) and np.all(np.isnan(V[i, n[i]:]))
    assert plot_file(path, tmp_path / "d.png")


@pytest.mark.parametrize("over,key", [
    (dict(network={"periodic": True, "ny": 4}), "network.periodic"),
    (dict(network={"kind": "chain"}), "network.kind"),
    (dict(run={"strain0": 0.0}), "run.strain0"),
    (dict(parameters={"Y": -1.0}), "parameters.Y"),
])
def test_bad_vertex_scenes_are_named(over, key):
    with pytest.raises(SceneError) as info:
        small(**over)
    assert key in str(info.value)


def test_stored_vertex_runs_open_in_xarray_with_named_dimensions(tmp_path):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    from cellnet.app.models.vertex import VERTEX_FIELDS

    sc = small(parameters={"k": 2.0, "psi_star": 0.3, "tau": 0.5},
               physics={"division": True}, run={"t_end": 1.5, "n_output": 4},
               output={"fields": list(VERTEX_FIELDS)})
    outcome = scenes.compute(sc)
    res = outcome.result
    assert res.divided
    path = tmp_path / "x.h5"
    scenes.save_outcome(path, sc, outcome)
    ds = xr.open_dataset(path, engine="h5netcdf")
    assert not [d for d in ds.sizes if d.startswith("phony_dim")]
    n_v = max(len(x) for x in res.vertices)
    n_w = max(len(w) for w in res.wall_vertices)
    assert ds.sizes["time"] == 4 and ds.sizes["cell"] == res.n_cells.max()
    assert ds.sizes["vertex"] == n_v and ds.sizes["wall"] == n_w and ds.sizes["axis"] == 2
    assert ds["vertices"].dims == ("time", "vertex", "axis")
    for name in ("volume", "pressure", "water_potential", "osmotic_pressure"):
        assert ds[name].dims == ("time", "cell")
    for name in ("rest_length", "wall_length", "wall_strain", "tension"):
        assert ds[name].dims == ("time", "wall")
    assert ds["cell_vertices"].dims == ("cell", "corner")
    np.testing.assert_array_equal(ds["time"].values, res.t)  # the coordinate: output times
    k = 2
    np.testing.assert_array_equal(ds["pressure"].values[k, :res.n_cells[k]], res.pressure[k])
    np.testing.assert_array_equal(ds["tension"].sel(time=res.t[k]).values[
        :len(res.wall_vertices[k])], res.tension[k])
    ds.close()
    for epoch in sorted(set(res.topology)):
        i = int(np.flatnonzero(res.topology == epoch)[0])
        g = xr.open_dataset(path, engine="h5netcdf", group=f"topology/{epoch}")
        assert g["cell_vertices"].dims == ("epoch_cell", "epoch_corner")
        assert g["wall_vertices"].dims == ("epoch_wall", "end")
        assert g.sizes["epoch_cell"] == res.n_cells[i]
        np.testing.assert_array_equal(g["wall_vertices"].values, res.wall_vertices[i])
        g.close()


def test_vertex_scene_on_the_shipped_meristem_image_runs(tmp_path):
    from cellnet.app.cli import EXIT_OK, main

    scene = tmp_path / "m.toml"
    scene.write_text('model = "vertex"\n[network]\nkind = "label_image"\n'
                     'path = "builtin:meristem"\n[parameters]\ne_star = 0.01\npi = 0.3\n'
                     '[run]\nt_end = 0.5\nn_output = 3\nstrain0 = 0.05\n')
    out = tmp_path / "m.h5"
    assert main(["run", str(scene), "-o", str(out), "-q"]) == EXIT_OK
    with h5py.File(out, "r") as f:
        assert f["pressure"].shape == (3, 148) and np.all(np.isfinite(f["vertices"][...]))
    assert (tmp_path / "m.png").stat().st_size > 5_000
