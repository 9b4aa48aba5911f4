"""Stored network runs open in xarray with named dimensions (netCDF-4 dimension scales), and
plain h5py reading keeps working."""
import h5py
import numpy as np
import pytest

import cellnet
from cellnet.app.storage import load_result, save_result

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")


def test_network_run_opens_in_xarray(tmp_path):
    net = cellnet.voronoi_tissue(12, seed=1, periodic=False)
    res = cellnet.Tissue(net, kappa=2.0, k=1.0, psi_star=0.05).simulate(
        (0.0, 0.5), t_eval=np.linspace(0.0, 0.5, 4))
    path = save_result(tmp_path / "run.h5", res, network=net,
                       units={"length": "um", "time": "s", "pressure": "MPa"})
    ds = xr.open_dataset(path, engine="h5netcdf")
    assert ds["pressure"].dims == ("time", "cell")
    assert ds.sizes["time"] == 4 and ds.sizes["cell"] == 12
    np.testing.assert_allclose(ds["time"].values, res.t)
    np.testing.assert_allclose(ds["pressure"].values, res.pressure)
    assert ds["pressure"].attrs["units"] == "MPa" and ds["time"].attrs["units"] == "s"
    geo = xr.open_dataset(path, engine="h5netcdf", group="network")
    assert geo["edges"].dims == ("wall", "side") and geo["position"].dims == ("cell", "axis")
    np.testing.assert_allclose(geo["wall_area"].values, net.wall_area)
    ds.close()
    geo.close()
    # plain h5py and load_result still read it
    back = load_result(path)
    np.testing.assert_allclose(back.pressure, res.pressure)
    with h5py.File(path, "r") as f:
        np.testing.assert_allclose(f["t"][...], res.t)


def test_2d_runs_store_their_cell_polygons_and_are_drawn_as_cells(tmp_path):
    from cellnet.app.models._tissue import plot
    from cellnet.app.plots import read_run

    net = cellnet.voronoi_tissue(15, seed=2, periodic=False)
    res = cellnet.Tissue(net, kappa=2.0, k=1.0, psi_star=0.05).simulate((0.0, 0.2))
    path = save_result(tmp_path / "run.h5", res, network=net)
    _, data = read_run(path)
    start, pts = data["network/cell_polygon_start"], data["network/cell_polygon_points"]
    assert start.size == net.n_cells + 1
    for c in range(net.n_cells):
        x = pts[start[c]:start[c + 1]]
        area = 0.5 * np.sum(x[:, 0] * np.roll(x[:, 1], -1) - np.roll(x[:, 0], -1) * x[:, 1])
        assert area == pytest.approx(net.volume[c], rel=1e-12)
    assert plot(data, tmp_path / "run.png") and (tmp_path / "run.png").stat().st_size > 0
    geo = xr.open_dataset(path, engine="h5netcdf", group="network")
    assert geo["cell_polygon_points"].dims == ("polygon_point", "axis")
    geo.close()
