"""ParaView export of vertex-model runs: frames at each output's vertex positions with the
per-cell fields, and the walls with the per-wall fields, read back with meshio; ``cellnet
export --vtk`` on a stored vertex run; ``cellnet plot --field`` drawing its deforming cells."""
import numpy as np
import pytest

import cellnet
from cellnet.io.export import tissue_mesh, write_vertex_vtk

meshio = pytest.importorskip("meshio")


@pytest.fixture(scope="module")
def run():
    net = cellnet.hex_lattice(3, 3)
    Y = np.linspace(0.8, 1.2, net.n_cells)  # unequal cells: the tissue deforms
    res = cellnet.VertexTissue(net, Y=Y, k=1.0, psi_star=0.05).simulate(
        (0.0, 0.5), t_eval=[0.0, 0.25, 0.5])
    return net, res


def _cells_of(mesh):
    """The written polygons (point arrays) and the concatenated cell data."""
    polys = [mesh.points[ids, :2] for block in mesh.cells for ids in block.data]
    data = {k: np.concatenate(v) for k, v in mesh.cell_data.items()}
    return polys, data


def test_vertex_run_frames_follow_the_vertices(tmp_path, run):
    net, res = run
    assert np.ptp(res.vertices[-1] - res.vertices[0]) > 1e-3  # the tissue did deform
    files = write_vertex_vtk(tmp_path / "v.pvd", res, net.geometry)
    assert [f.name for f in files] == ["v_0000.vtu", "v_0001.vtu", "v_0002.vtu", "v.pvd"]
    text = files[-1].read_text()
    assert text.count("<DataSet") == 3 and f'timestep="{float(res.t[1])!r}"' in text
    _, _, order = tissue_mesh(net.geometry)
    for k in range(3):
        mesh = meshio.read(files[k])
        assert np.all(mesh.points[:, 2] == 0.0)
        polys, data = _cells_of(mesh)
        assert len(polys) == net.n_cells
        for poly, c in zip(polys, order):
            np.testing.assert_allclose(poly, res.vertices[k][net.geometry.cell_vertices[c]],
                                       rtol=0, atol=1e-12)
        for name in ("volume", "pressure", "water_potential", "osmotic_pressure"):
            np.testing.assert_allclose(data[name], getattr(res, name)[k][order], rtol=1e-14)


def test_vertex_export_refuses_bad_arguments(tmp_path, run):
    net, res = run
    with pytest.raises(ValueError, match="fields: 'wall_strain'"):
        write_vertex_vtk(tmp_path / "b.pvd", res, net.geometry, fields=["wall_strain"])
    with pytest.raises(ValueError, match="points: expected shape"):
        cellnet.write_vtk(tmp_path / "b.pvd", net, times=res.t, points=res.vertices[:2])
    with pytest.raises(ValueError, match="points: per-time vertex positions need times"):
        cellnet.write_vtk(tmp_path / "b.vtu", net, points=res.vertices)
    assert not list(tmp_path.glob("b*"))


def test_cellnet_export_of_a_vertex_run(tmp_path, capsys):
    import h5py

    from cellnet.app.cli import main

    scene = tmp_path / "v.toml"
    scene.write_text('model = "vertex"\n[network]\nkind = "hex"\nnx = 3\nny = 3\n'
                     '[parameters]\nk = 1.0\npsi_star = 0.05\n[run]\nt_end = 0.5\n'
                     'n_output = 3\n')
    path = tmp_path / "v.h5"
    assert main(["run", str(scene), "-o", str(path), "-q", "--no-plot"]) == 0
    assert main(["export", str(path), "--vtk", "-q"]) == 0
    assert (tmp_path / "v.pvd").read_text().count("<DataSet") == 3
    with h5py.File(path, "r") as f:
        X, p, cyc = f["vertices"][...], f["pressure"][...], f["cell_vertices"][...]
    net = cellnet.hex_lattice(3, 3)
    _, _, order = tissue_mesh(net.geometry)
    for k in range(3):
        polys, data = _cells_of(meshio.read(tmp_path / f"v_{k:04d}.vtu"))
        for poly, c in zip(polys, order):
            row = cyc[c]
            np.testing.assert_allclose(poly, X[k][row[row >= 0]], rtol=0, atol=1e-12)
        np.testing.assert_allclose(data["pressure"], p[k][order], rtol=1e-14)

    # the export reads the cells the file keeps, never the tissue's source: a stored scene
    # that no longer builds the tissue exports the same cells, with their labels
    import json
    with h5py.File(path, "r+") as f:
        sc = json.loads(f.attrs["scene"])
        sc["network"]["nx"] = 7
        f.attrs["scene"] = json.dumps(sc)
    capsys.readouterr()
    assert main(["export", str(path), "--vtk", "-q", "-o", str(tmp_path / "r.pvd")]) == 0
    again, first = meshio.read(tmp_path / "r_0000.vtu"), meshio.read(tmp_path / "v_0000.vtu")
    np.testing.assert_array_equal(again.points, first.points)
    np.testing.assert_array_equal(np.concatenate(again.cell_data["cell_label"]),
                                  np.concatenate(first.cell_data["cell_label"]))
    for f in tmp_path.glob("r*"):
        f.unlink()
    # a file that is not a run and a run without stored vertices are refused by name,
    # before anything is written
    bad = tmp_path / "bad.h5"
    bad.write_text("not hdf5")
    capsys.readouterr()
    assert main(["export", str(bad), "--vtk", "-q"]) == 2
    assert "cannot read" in capsys.readouterr().err
    scene.write_text(scene.read_text() + '[output]\nfields = ["pressure"]\n')
    assert main(["run", str(scene), "-o", str(path), "-q", "--no-plot"]) == 0
    assert main(["export", str(path), "--vtk", "-q", "-o", str(tmp_path / "w.pvd")]) == 2
    err = capsys.readouterr().err
    assert "stores no vertex positions" in err and not (tmp_path / "w.pvd").exists()


@pytest.fixture(scope="module")
def divided(tmp_path_factory):
    """A stored run in which cells divide, every field stored."""
    from cellnet.app import scene as scenes
    from cellnet.app.models.vertex import VERTEX_FIELDS

    sc = scenes.validate_scene({
        "model": "vertex", "network": {"kind": "hex", "nx": 4, "ny": 3},
        "parameters": {"Y": {"type": "step", "axis": 0, "at": 2.0, "left": 1.0,
                             "right": 0.6}, "k": 2.0, "psi_star": 0.3, "tau": 0.5,
                       "e_star": 0.01},
        "physics": {"division": True}, "run": {"t_end": 1.5, "n_output": 5,
                                               "strain0": 0.05},
        "output": {"fields": list(VERTEX_FIELDS)}})
    outcome = scenes.compute(sc)
    res = outcome.result
    assert outcome.ok and outcome.summary["divisions"] > 0
    assert res.divided and len(set(res.topology)) >= 2
    path = tmp_path_factory.mktemp("div") / "d.h5"
    scenes.save_outcome(path, sc, outcome)
    return res, path


def test_divided_run_round_trips_with_its_topology_at_each_time(divided):
    from cellnet.app.models.vertex import load_vertex_result

    res, path = divided
    back = load_vertex_result(path)
    assert back.divided
    np.testing.assert_array_equal(back.t, res.t)
    np.testing.assert_array_equal(back.n_cells, res.n_cells)
    np.testing.assert_array_equal(back.topology, res.topology)
    for i in range(len(res.t)):
        for name in ("vertices", "pressure", "volume", "rest_length", "wall_length",
                     "wall_strain", "tension", "osmotic_pressure"):
            np.testing.assert_array_equal(getattr(back, name)[i], getattr(res, name)[i])
        np.testing.assert_array_equal(back.wall_vertices[i], res.wall_vertices[i])
        got, want = back.polygons(i), res.polygons(i)
        assert len(got) == len(want) == res.n_cells[i]
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(back.walls(i), res.walls(i))
    # the topology groups are independent of the padded fields: one per division epoch
    import h5py

    with h5py.File(path, "r") as f:
        assert sorted(f["topology"]) == [str(k) for k in sorted(set(res.topology))]
        for k in set(res.topology):
            i = int(np.flatnonzero(res.topology == k)[0])
            assert len(f[f"topology/{k}/cell_vertices"]) == res.n_cells[i]


def test_divided_run_exports_every_frame_with_its_own_cells(divided, tmp_path, capsys):
    from cellnet.app.cli import main
    from cellnet.app.models.vertex import load_vertex_result

    res, path = divided
    out = tmp_path / "d.pvd"
    assert main(["export", str(path), "--vtk", "-q", "-o", str(out)]) == 0
    assert out.read_text().count("<DataSet") == len(res.t)
    for direct in (False, True):
        if direct:  # the library call on the result read back, walls too
            files = write_vertex_vtk(tmp_path / "r.pvd", load_vertex_result(path),
                                     wall_fields=("wall_length", "tension"))
            assert files[-1].name == "r.pvd" and (tmp_path / "r_walls.pvd").exists()
        stem = "r" if direct else "d"
        for k in range(len(res.t)):
            mesh = meshio.read(tmp_path / f"{stem}_{k:04d}.vtu")
            polys, data = _cells_of(mesh)
            assert len(polys) == res.n_cells[k]
            # every written polygon is one of that output's cells, each once
            want = {tuple(np.round(p, 9).ravel()) for p in res.polygons(k)}
            assert {tuple(np.round(p, 9).ravel()) for p in polys} == want
            assert sorted(data["pressure"]) == pytest.approx(sorted(res.pressure[k]),
                                                              rel=1e-14)


def test_wall_fields_are_line_cells_read_back_by_meshio(divided, run, tmp_path):
    net, res = run
    names = ("wall_length", "rest_length", "wall_strain", "tension")
    files = write_vertex_vtk(tmp_path / "w.pvd", res, net.geometry, wall_fields=names)
    assert (tmp_path / "w_walls.pvd").read_text().count("<DataSet") == len(res.t)
    assert files[-1].name == "w.pvd"
    for k in range(len(res.t)):
        mesh = meshio.read(tmp_path / f"w_walls_{k:04d}.vtu")
        assert [b.type for b in mesh.cells] == ["line"]
        lines = mesh.cells[0].data
        assert len(lines) == net.geometry.n_walls
        np.testing.assert_array_equal(lines, net.geometry.wall_vertices)
        ends = mesh.points[lines][:, :, :2]
        length = np.hypot(*(ends[:, 1] - ends[:, 0]).T)  # independent of the result's
        np.testing.assert_allclose(mesh.cell_data["wall_length"][0], length, rtol=1e-12)
        for name in names:
            np.testing.assert_allclose(mesh.cell_data[name][0], getattr(res, name)[k],
                                       rtol=1e-14)
        np.testing.assert_allclose(mesh.cell_data["wall_strain"][0],
                                   length / res.rest_length[k] - 1.0, rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="wall_fields: 'pressure'"):
        write_vertex_vtk(tmp_path / "x.pvd", res, wall_fields=["pressure"])
    # a divided run: each frame with its own walls
    dres, _ = divided
    write_vertex_vtk(tmp_path / "dw.pvd", dres, wall_fields=["tension"])
    for k in range(len(dres.t)):
        mesh = meshio.read(tmp_path / f"dw_walls_{k:04d}.vtu")
        assert len(mesh.cells[0].data) == len(dres.wall_vertices[k])
        np.testing.assert_array_equal(mesh.cell_data["tension"][0], dres.tension[k])


def _small_run(tmp_path, fields):
    """A 3 x 3 hexagonal vertex run stored by ``cellnet run`` with these output fields."""
    from cellnet.app.cli import main

    scene = tmp_path / "v.toml"
    scene.write_text('model = "vertex"\n[network]\nkind = "hex"\nnx = 3\nny = 3\n'
                     '[parameters]\nk = 1.0\npsi_star = 0.05\n[run]\nt_end = 0.5\n'
                     f'n_output = 3\n[output]\nfields = {list(fields)!r}\n')
    path = tmp_path / "v.h5"
    assert main(["run", str(scene), "-o", str(path), "-q", "--no-plot"]) == 0
    return path


def _lengths(mesh):
    """The length of each line cell, measured from the written points."""
    ends = mesh.points[mesh.cells[0].data][:, :, :2]
    return np.hypot(*(ends[:, 1] - ends[:, 0]).T)


def test_cellnet_export_writes_the_walls_with_the_stored_wall_fields(tmp_path, capsys):
    import h5py

    from cellnet.app.cli import main

    path = _small_run(tmp_path, ["vertices", "pressure", "wall_length", "rest_length"])
    capsys.readouterr()
    assert main(["export", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"wrote {tmp_path / 'v.pvd'} (3 frames, fields pressure, cell_label)" in out
    assert f"wrote {tmp_path / 'v_walls.pvd'} (3 frames, fields rest_length, wall_length)" \
        in out
    assert (tmp_path / "v_walls.pvd").read_text().count("<DataSet") == 3
    n_walls = cellnet.hex_lattice(3, 3).geometry.n_walls
    with h5py.File(path, "r") as f:
        X, walls = f["vertices"][...], f["topology/0/wall_vertices"][...]
        L0, length = f["rest_length"][...], f["wall_length"][...]
    assert len(walls) == n_walls
    for k in range(3):
        mesh = meshio.read(tmp_path / f"v_walls_{k:04d}.vtu")
        assert [b.type for b in mesh.cells] == ["line"]
        assert len(mesh.cells[0].data) == n_walls
        np.testing.assert_allclose(mesh.points[:, :2], X[k], rtol=0, atol=1e-12)
        measured = _lengths(mesh)
        np.testing.assert_allclose(mesh.cell_data["wall_length"][0], measured, rtol=1e-12)
        np.testing.assert_allclose(measured, length[k], rtol=1e-12)
        np.testing.assert_array_equal(mesh.cell_data["rest_length"][0], L0[k])
        assert sorted(mesh.cell_data) == ["rest_length", "wall_length"]
    assert np.ptp(_lengths(meshio.read(tmp_path / "v_walls_0002.vtu")) - length[0]) > 1e-4

    # the default output fields hold one wall field, wall_strain; none: no walls series
    path = _small_run(tmp_path, ["vertices", "volume", "pressure", "wall_strain"])
    assert main(["export", str(path), "-q", "-o", str(tmp_path / "d.pvd")]) == 0
    assert sorted(meshio.read(tmp_path / "d_walls_0001.vtu").cell_data) == ["wall_strain"]
    path = _small_run(tmp_path, ["vertices", "pressure"])
    capsys.readouterr()
    assert main(["export", str(path), "-o", str(tmp_path / "n.pvd")]) == 0
    assert "walls" not in capsys.readouterr().out
    assert not list(tmp_path.glob("n_walls*"))


def test_divided_run_exports_each_outputs_walls(divided, tmp_path, capsys):
    import shutil

    import h5py

    from cellnet.app.cli import main
    from cellnet.app.models.vertex import load_vertex_result

    res, stored = divided
    path = tmp_path / "d.h5"
    shutil.copy(stored, path)
    with h5py.File(path, "r+") as f:  # a run stored without volumes still knows it divided
        del f["volume"]
    assert load_vertex_result(path).divided
    capsys.readouterr()
    assert main(["export", str(path)]) == 0
    assert "d_walls.pvd (5 frames, fields rest_length, wall_length, wall_strain, " \
           "tension)" in capsys.readouterr().out
    assert len(set(len(w) for w in res.wall_vertices)) > 1  # the walls did change
    for k in range(len(res.t)):
        mesh = meshio.read(tmp_path / f"d_walls_{k:04d}.vtu")
        np.testing.assert_array_equal(mesh.cells[0].data, res.wall_vertices[k])
        np.testing.assert_allclose(mesh.cell_data["wall_length"][0], _lengths(mesh),
                                   rtol=1e-12)
        np.testing.assert_array_equal(mesh.cell_data["tension"][0], res.tension[k])


def test_vertex_run_drawn_as_its_deforming_cells(tmp_path, capsys):
    import h5py
    from matplotlib.collections import PolyCollection

    from cellnet.app.cli import main
    from cellnet.app.plots import field_figure, pyplot

    path = _small_run(tmp_path, ["vertices", "pressure", "volume"])
    with h5py.File(path, "r") as f:
        X, p, t = f["vertices"][...], f["pressure"][...], f["t"][...]
        cycles = [row[row >= 0] for row in f["cell_vertices"][...]]
    fig = field_figure(path, "pressure", [0.0, 0.5])
    panels = [ax for ax in fig.axes if ax.collections and
              isinstance(ax.collections[0], PolyCollection)]
    assert len(panels) == 2
    (bar,) = [ax for ax in fig.axes if ax not in panels]
    assert bar.get_ylabel() == "pressure"  # the run file stores "1": nondimensional
    for ax, k in zip(panels, (0, 2)):
        coll = ax.collections[0]
        assert [path.vertices[:len(c)].tolist() for path, c in
                zip(coll.get_paths(), cycles)] == [X[k][c].tolist() for c in cycles]
        np.testing.assert_array_equal(coll.get_array(), p[k])
        assert ax.get_xlabel() == "x" and ax.get_ylabel() == "y"
        assert f"t = {t[k]:.3g}" in ax.get_title()
    assert np.ptp(X[2] - X[0]) > 1e-3  # the two panels' cells differ
    pyplot().close(fig)
    png = tmp_path / "p.png"
    assert main(["plot", str(path), "--field", "volume", "--times", "0", "0.5", "-o",
                 str(png), "-q"]) == 0
    assert png.stat().st_size > 5_000
    capsys.readouterr()
    assert main(["plot", str(path), "--field", "wall_strain", "--times", "0", "-o",
                 str(tmp_path / "w.png")]) == 2
    err = capsys.readouterr().err
    assert "--field: 'wall_strain'" in err and "available: volume, pressure" in err
    assert not (tmp_path / "w.png").exists()


def test_divided_run_drawn_with_each_times_cells(divided):
    from matplotlib.collections import PolyCollection

    from cellnet.app.plots import field_figure, pyplot

    res, path = divided
    fig = field_figure(path, "pressure", [res.t[0], res.t[-1]])
    panels = [ax for ax in fig.axes if ax.collections and
              isinstance(ax.collections[0], PolyCollection)]
    assert [len(ax.collections[0].get_paths()) for ax in panels] == \
        [res.n_cells[0], res.n_cells[-1]]
    assert res.n_cells[-1] > res.n_cells[0]
    np.testing.assert_array_equal(panels[-1].collections[0].get_array(), res.pressure[-1])
    pyplot().close(fig)
