"""``model = "field"`` scenes: run, store (mesh and nodal fields), plot, errors by key."""
import h5py
import numpy as np
import pytest

from cellnet.app.cli import EXIT_BAD_INPUT, EXIT_OK, main
from cellnet.app.scene import SceneError, load_scene

SCENE = '''model = "field"
[field]
domain = "rectangle"
size = [4.0, 2.0]
cells = [12, 6]
boundary = {left = {type = "robin", coefficient = 1.0, psi = 0.2}}
[parameters]
E = {type = "step", axis = 0, at = 2.0, left = 1.0, right = 0.7}
K = [[1.0, 0.2], [0.2, 0.5]]
[run]
t_end = 0.5
n_output = 3
'''


def test_field_scene_runs_stores_the_mesh_and_plots(tmp_path):
    scene = tmp_path / "f.toml"
    scene.write_text(SCENE)
    out = tmp_path / "f.h5"
    assert main(["run", str(scene), "-o", str(out), "--no-plot", "-q"]) == EXIT_OK
    with h5py.File(out, "r") as f:
        points, elements = f["points"][...], f["elements"][...]
        p = f["pressure"][...]
        assert f["t"].shape == (3,)
    assert points.shape == (13 * 7, 2) and elements.shape == (2 * 12 * 6, 3)
    assert p.shape == (3, 13 * 7)
    # the same run through the model directly
    from continuum import meshes
    from continuum.field import HydraulicField

    mesh = meshes.rectangle(np.linspace(0, 4, 13), np.linspace(0, 2, 7))
    field = HydraulicField(mesh, E=lambda x: np.where(x[:, 0] < 2.0, 1.0, 0.7),
                           K=np.array([[1.0, 0.2], [0.2, 0.5]]), tau=1.0, eps_star=0.1,
                           k=1.0, psi_star=0.15,
                           boundary={"left": ("robin", 1.0, 0.2)})
    res = field.simulate((0, 0.5), strain0=0.1, t_eval=[0, 0.25, 0.5])
    assert np.allclose(p, res.pressure, atol=1e-12)
    assert main(["plot", str(out), "-q"]) == EXIT_OK
    assert (tmp_path / "f_plot.png").stat().st_size > 10_000


def test_field_scene_on_a_tissue_outline_and_a_disc(tmp_path):
    for i, body in enumerate([
            '[field]\ndomain = "tissue"\ntissue = {kind = "hex", nx = 4, ny = 4}\n'
            'refinements = 0\nboundary = {outline = {type = "dirichlet", psi = 0.1}}\n',
            '[field]\ndomain = "disc"\nsize = [1.0]\ncells = [2]\n'
            'boundary = {rim = {type = "dirichlet", psi = 0.1}}\n']):
        scene = tmp_path / f"s{i}.toml"
        scene.write_text('model = "field"\n' + body + '[run]\nt_end = 0.2\nn_output = 2\n')
        assert main(["run", str(scene), "-o", str(tmp_path / f"s{i}.h5"), "--no-plot",
                     "-q"]) == EXIT_OK


@pytest.mark.parametrize("body, key", [
    ('[field]\nsize = [1.0]\n', "field.size"),
    ('[field]\ndomain = "file"\n', "field.mesh"),
    ('[field]\nboundary = {left = {type = "dirichlet"}}\n', "field.boundary.left.psi"),
    ('[parameters]\nK = [[1.0, 2.0]]\n', "parameters.K"),
    ('[field]\ntissue = {kind = "blob"}\ndomain = "tissue"\n', "field.tissue"),
])
def test_bad_field_scenes_name_the_key(body, key, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('model = "field"\n' + body)
    with pytest.raises(SceneError) as info:
        load_scene(str(path))
    assert info.value.key.startswith(key)


def test_model_errors_name_the_parameter(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('model = "field"\n[field]\nboundary = {nowhere = {type = "dirichlet", '
                    'psi = 0.0}}\n')
    assert main(["run", str(path), "-o", str(tmp_path / "x.h5"), "--no-plot"]) == \
        EXIT_BAD_INPUT
    assert "nowhere" in capsys.readouterr().err
    path.write_text('model = "field"\n[parameters]\nK = [[1.0, 2.0], [2.0, 1.0]]\n')
    assert main(["run", str(path), "-o", str(tmp_path / "x.h5"), "--no-plot"]) == \
        EXIT_BAD_INPUT
    assert "positive semi-definite" in capsys.readouterr().err


@pytest.mark.slow
def test_cellnet_compare_field_quick(tmp_path, capsys):
    assert main(["compare", "field", "--quick", "-o", str(tmp_path)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "rectangle-isotropic" in out
    names = {p.name for p in tmp_path.iterdir()}
    assert {"field_validity.csv", "field_validity.json", "field_validity_errors.png",
            "field_validity_fields.png"} <= names


def test_cellnet_export_writes_the_mesh_with_nodal_fields(tmp_path):
    """A 2D run and a 3D run exported for ParaView: one .vtu per output time (triangles or
    tetrahedra with point data), read back with meshio against the stored file; the derived
    volume strain and growth from the stored volumes."""
    import meshio

    scene3 = ('model = "field"\n[field]\ndomain = "box"\nsize = [2.0, 1.0, 1.0]\n'
              'cells = [4, 2, 2]\nboundary = {left = {type = "dirichlet", psi = 0.1}}\n'
              '[run]\nt_end = 0.3\nn_output = 2\n')
    for name, text, kind in (("f2", SCENE, "triangle"), ("f3", scene3, "tetra")):
        scene = tmp_path / f"{name}.toml"
        scene.write_text(text)
        h5 = tmp_path / f"{name}.h5"
        assert main(["run", str(scene), "-o", str(h5), "--no-plot", "-q"]) == EXIT_OK
        pvd = tmp_path / f"{name}.pvd"
        assert main(["export", str(h5), "--vtk", "-o", str(pvd), "-q"]) == EXIT_OK
        with h5py.File(h5, "r") as f:
            stored = {k: f[k][...] for k in ("t", "points", "elements", "pressure", "volume",
                                             "grown_volume", "node_volume")}
        text = pvd.read_text()
        frames = sorted(tmp_path.glob(f"{name}_*.vtu"))
        assert len(frames) == stored["t"].size == text.count("<DataSet")
        for k, frame in enumerate(frames):
            m = meshio.read(frame)
            assert np.allclose(m.points[:, :stored["points"].shape[1]], stored["points"])
            assert np.array_equal(m.cells_dict[kind], stored["elements"])
            pd = m.point_data
            assert np.allclose(pd["pressure"], stored["pressure"][k])
            assert np.allclose(pd["volume_strain"],
                               stored["volume"][k] / stored["grown_volume"][k] - 1.0)
            assert np.allclose(pd["growth"], stored["grown_volume"][k] / stored["node_volume"])
        # the turgor is E times the volume strain (E = 1 in the 3D scene)
        if name == "f3":
            assert np.allclose(pd["pressure"], pd["volume_strain"])


def test_field_run_opens_in_xarray_with_named_dimensions(tmp_path):
    """The stored field run names its axes: time (a coordinate of the output times), node,
    axis, element, element_vertex; no phony dimensions, values as h5py reads them."""
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    scene = tmp_path / "f.toml"
    scene.write_text(SCENE)
    out = tmp_path / "f.h5"
    assert main(["run", str(scene), "-o", str(out), "--no-plot", "-q"]) == EXIT_OK
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert not [d for d in ds.sizes if str(d).startswith("phony")]
        assert ds.sizes["time"] == 3 and ds.sizes["node"] == 13 * 7
        assert ds.sizes["element"] == 2 * 12 * 6 and ds.sizes["element_vertex"] == 3
        assert ds["pressure"].dims == ("time", "node")
        assert ds["points"].dims == ("node", "axis")
        assert ds["elements"].dims == ("element", "element_vertex")
        with h5py.File(out, "r") as f:
            assert np.array_equal(ds["pressure"].values, f["pressure"][...])
            assert np.array_equal(ds["time"].values, f["t"][...])


def test_export_refuses_a_stored_mesh_whose_elements_point_past_the_points(tmp_path, capsys):
    """issue 23 S10: a damaged field file once exported as an invalid VTK with exit 0."""
    scene = tmp_path / "f.toml"
    scene.write_text(SCENE)
    h5 = tmp_path / "f.h5"
    assert main(["run", str(scene), "-o", str(h5), "--no-plot", "-q"]) == EXIT_OK
    with h5py.File(h5, "r+") as f:
        n = f["points"].shape[0]
        elements = f["elements"][...]
        elements[3, 1] = n + 7
        f["elements"][...] = elements
    capsys.readouterr()
    assert main(["export", str(h5), "--vtk", "-q"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert f"triangle element 3 refers to point {n + 7}, but there are {n} points" in err
    assert not list(tmp_path.glob("f*.vtu")) and not (tmp_path / "f.pvd").exists()


def test_a_field_sweep_expands_into_validated_points():
    """A completed field scene validates again (a sweep re-checks each point): the default
    ``field.mesh = ""`` means no mesh file, not a bad one."""
    import tomllib

    from cellnet.app.validate import expand_sweep, validate_scene

    scene = tomllib.loads(SCENE + "[sweep]\n\"parameters.k\" = [0.5, 2.0]\n")
    points = expand_sweep(validate_scene(scene))
    assert [p["parameters"]["k"] for p in points] == [0.5, 2.0]
    assert all(p["field"]["mesh"] == "" for p in points)
