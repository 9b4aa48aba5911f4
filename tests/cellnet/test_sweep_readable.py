"""Sweeps users can read: the swept parameters as coordinates, positions and units stored,
``cellnet plot`` of a sweep draws the chosen quantity against the parameter, a clear hint
when the sweep extra is missing, progress on one line."""
import builtins

import h5py
import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cellnet.app.cli import EXIT_BAD_INPUT, EXIT_ERROR, EXIT_OK, main  # noqa: E402
from cellnet.app.plots import plot_sweep  # noqa: E402
from cellnet.app.sweep import run_point, write_sweep  # noqa: E402
from cellnet.app.validate import expand_sweep, validate_scene  # noqa: E402

SI = {"length": "um", "time": "s", "pressure": "MPa"}


def _sweep_file(tmp_path):
    scene = validate_scene(dict(model="network", network={"kind": "hex", "nx": 4, "ny": 3},
                                parameters={"k": 1.0}, units=SI,
                                run={"t_end": 0.5, "n_output": 3},
                                sweep={"parameters.psi_star": [0.02, 0.05, 0.08],
                                       "parameters.E": [1.0, 2.0]}))
    points = expand_sweep(scene)
    results = [run_point(p) for p in points]  # as the Dask workers run them
    out = tmp_path / "s.h5"
    write_sweep(out, scene, points, results)
    return out, points, results


def test_sweep_file_has_coordinates_positions_and_units(tmp_path):
    xr = pytest.importorskip("xarray")
    out, points, results = _sweep_file(tmp_path)
    with h5py.File(out, "r") as f:
        assert f["summary/mean_pressure"].attrs["units"] == "MPa"
        assert f["pressure"].attrs["units"] == "MPa" and f["volume"].attrs["units"] == "um2"
        assert f["position"].shape == (6, 12, 2) and f["position"].attrs["units"] == "um"
        assert f["parameters.psi_star"].attrs["units"] == "MPa"
        np.testing.assert_array_equal(f["cell_label"][0], np.arange(12))
    with xr.open_dataset(out, engine="h5netcdf", group="summary") as ds:
        mp = ds["mean_pressure"]
        assert "parameters.psi_star" in mp.coords and "parameters.E" in mp.coords
        grid = mp.set_index(point=["parameters.psi_star", "parameters.E"]).unstack("point")
        assert grid.shape == (3, 2)
        value = float(grid.sel({"parameters.psi_star": 0.05, "parameters.E": 2.0}))
        k = next(i for i, p in enumerate(points)
                 if p["parameters"]["psi_star"] == 0.05 and p["parameters"]["E"] == 2.0)
        assert value == results[k]["summary"]["mean_pressure"]
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["pressure"].dims == ("point", "cell")
        assert "parameters.E" in ds["pressure"].coords
        np.testing.assert_allclose(ds["position"].values[0], results[0]["profiles"]["position"])


def test_cellnet_plot_of_a_sweep_draws_the_quantity_against_the_parameter(tmp_path,
                                                                          monkeypatch):
    from cellnet.app import plots

    out, points, results = _sweep_file(tmp_path)
    seen = []
    original = plots.save_figure
    monkeypatch.setattr(plots, "save_figure", lambda fig, png: seen.append(fig) or
                        original(fig, png))
    assert main(["plot", str(out), "-o", str(tmp_path / "a.png"), "-q"]) == EXIT_OK
    (fig,) = seen
    (ax,) = fig.axes
    assert ax.get_xlabel() == "parameters.psi_star [MPa]"
    assert ax.get_ylabel() == "mean_pressure [MPa]"
    assert len(ax.lines) == 2  # one line per value of parameters.E
    x, y = ax.lines[0].get_data()
    np.testing.assert_array_equal(x, [0.02, 0.05, 0.08])
    E1 = [r["summary"]["mean_pressure"] for r, p in zip(results, points)
          if p["parameters"]["E"] == 1.0]
    np.testing.assert_allclose(y, E1)
    assert main(["plot", str(out), "--field", "max_pressure", "-o",
                 str(tmp_path / "b.png"), "-q"]) == EXIT_OK
    assert seen[-1].axes[0].get_ylabel() == "max_pressure [MPa]"
    assert main(["plot", str(out), "--field", "nope", "-o", str(tmp_path / "c.png")]) \
        == EXIT_BAD_INPUT
    with pytest.raises(ValueError, match="available: .*mean_pressure"):
        plot_sweep(out, tmp_path / "d.png", "nope")


def test_a_missing_sweep_extra_gets_a_hint(tmp_path, monkeypatch, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text('[sweep]\n"parameters.k" = [0.5, 1.0]\n')
    real = builtins.__import__

    def no_dask(name, *args, **kw):
        if name.startswith("dask"):
            raise ModuleNotFoundError("No module named 'dask'")
        return real(name, *args, **kw)
    monkeypatch.setattr(builtins, "__import__", no_dask)
    assert main(["sweep", str(scene), "-o", str(tmp_path / "x.h5")]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert "pip install 'cellnet[sweep]'" in err and "Traceback" not in err
    assert not (tmp_path / "x.h5").exists()
