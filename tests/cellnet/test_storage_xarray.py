"""Stored network runs open in xarray with named dimensions (netCDF-4 dimension scales), and
plain h5py reading keeps working."""
import h5py
import numpy as np
import pytest

import cellnet
from cellnet.io.storage import load_result, save_result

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


def test_save_datasets_names_dimensions_coordinates_and_indices(tmp_path):
    from cellnet.io.storage import save_datasets

    t = np.linspace(0.0, 1.0, 5)
    p = np.arange(15.0).reshape(5, 3)
    s = np.array([0.0, 0.5, 0.5, 1.0])  # a repeated node (a breakpoint) is allowed
    path = save_datasets(tmp_path / "d.h5", {
        "t": (t, "tau", "output time", True, ("time",)),
        "time": (t, "tau", "output time", True, ("time",)),
        "p": (p, "E0", "pressure", True, ("time", "cell")),
        "S0": (np.array([-1.0, 0.0, 1.0]), "L_h", "material centres", False, ("cell",)),
        "plain": (np.ones(2), "1", "no dims given", False),
        "k0/s": (s, "L_h", "nodes", False, ("s",)),
        "k0/v": (np.outer(t, s), "L_h/tau", "velocity", True, ("time", "s"))},
        groups={"scalars": {"a": 1.5}})
    with h5py.File(path, "r") as f:  # plain h5py: the arrays as given
        np.testing.assert_array_equal(f["p"][...], p)
        np.testing.assert_array_equal(f["k0/s"][...], s)
        assert f["p"].maxshape == (None, 3) and f["time"].maxshape == (None,)
        assert f["cell"].attrs["units"] == "1"
    ds = xr.open_dataset(path, engine="h5netcdf", phony_dims="sort")
    assert ds["p"].dims == ("time", "cell") and ds["t"].dims == ("time",)
    np.testing.assert_array_equal(ds["time"].values, t)  # the coordinate's values
    np.testing.assert_array_equal(ds["cell"].values, [0, 1, 2])  # an index
    np.testing.assert_array_equal(ds["p"].values, p)
    assert ds["time"].attrs["units"] == "1" and ds["time"].attrs["scale"] == "tau"
    assert len([d for d in ds.sizes if d.startswith("phony_dim")]) == 1  # "plain" only
    ds.close()
    k0 = xr.open_dataset(path, engine="h5netcdf", group="k0", phony_dims="sort")
    assert k0["v"].dims == ("time", "s")  # "time" found in the parent group
    np.testing.assert_array_equal(k0["s"].values, s)
    np.testing.assert_array_equal(k0["v"].values, np.outer(t, s))
    k0.close()


def test_attach_dims_refuses_a_wrong_count_or_length(tmp_path):
    from cellnet.io.storage import save_datasets

    with pytest.raises(ValueError, match="'p' has 2 axes"):
        save_datasets(tmp_path / "a.h5", {"p": (np.ones((2, 3)), "1", "p", True,
                                                ("time",))})
    with pytest.raises(ValueError, match="length 3"):
        save_datasets(tmp_path / "b.h5", {
            "time": (np.ones(2), "1", "t", True, ("time",)),
            "p": (np.ones((3, 3)), "1", "p", True, ("time", "cell"))})
    with pytest.raises(ValueError, match="expected \\(array, units"):
        save_datasets(tmp_path / "c.h5", {"p": (np.ones(2), "1")})
    assert not list(tmp_path.iterdir())  # nothing left behind


def test_network_parameters_open_with_the_network_dimensions(tmp_path):
    from cellnet.app.models._tissue import tissue_parameters

    net = cellnet.voronoi_tissue(10, seed=3, periodic=False)
    tissue = cellnet.Tissue(net, kappa=2.0, k=1.0, psi_star=0.05)
    res = tissue.simulate((0.0, 0.2), t_eval=np.linspace(0.0, 0.2, 3))
    path = save_result(tmp_path / "run.h5", res, network=net,
                       parameters=tissue_parameters(tissue))
    par = xr.open_dataset(path, engine="h5netcdf", group="network/parameters")
    assert par["E"].dims == ("cell",) and par["kappa"].dims == ("wall",)
    assert par.sizes == {"cell": net.n_cells, "wall": net.n_walls}
    np.testing.assert_array_equal(par["kappa"].values, tissue.kappa)
    par.close()
