"""Tissues drawn as cells and exported for ParaView: what is drawn / written is the tissue."""
import matplotlib

matplotlib.use("Agg")

import meshio  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import cellnet  # noqa: E402
from cellnet.io.drawing import draw_tissue  # noqa: E402
from cellnet.io.export import write_vtk  # noqa: E402


def polygon_area(x):
    return 0.5 * np.sum(x[:, 0] * np.roll(x[:, 1], -1) - np.roll(x[:, 0], -1) * x[:, 1])


@pytest.mark.parametrize("net", [cellnet.hex_lattice(4, 3), cellnet.voronoi_tissue(30, seed=2),
                                 cellnet.voronoi_tissue(30, seed=2, periodic=False)],
                         ids=["hex", "voronoi-periodic", "voronoi"])
def test_draw_tissue_polygons_colours_and_colour_bar(net):
    import matplotlib.pyplot as plt

    p = np.linspace(0.1, 0.4, net.n_cells)
    coll = draw_tissue(net, p, label="pressure", units="MPa", length_unit="um")
    paths = coll.get_paths()
    assert len(paths) == net.n_cells
    # each drawn polygon is the cell: its area is the cell's volume (unit thickness)
    for path, v in zip(paths, net.volume):
        x = path.vertices[:-1] if np.allclose(path.vertices[0], path.vertices[-1]) \
            else path.vertices
        assert abs(polygon_area(x)) == pytest.approx(v, rel=1e-10)
    np.testing.assert_array_equal(coll.get_array(), p)
    assert coll.get_clim() == (0.1, 0.4)
    assert coll.colorbar.ax.get_ylabel() == "pressure [MPa]"
    ax = coll.axes
    assert ax.get_xlabel() == "x [um]" and ax.get_ylabel() == "y [um]"
    plt.close(ax.figure)


def test_draw_tissue_refuses_what_it_cannot_draw():
    with pytest.raises(ValueError, match="^network: draw_tissue draws 2D"):
        draw_tissue(cellnet.cubic_lattice(2, 2, 2))
    g = cellnet.square_lattice(3, 3).to_networkx()
    with pytest.raises(ValueError, match="^network: has no cell geometry"):
        draw_tissue(cellnet.from_networkx(g))
    with pytest.raises(ValueError, match=r"^values: expected shape \(9,\)"):
        draw_tissue(cellnet.square_lattice(3, 3), np.ones(4))


def read_cells(path):
    m = meshio.read(path)
    return m, [c for c in m.cells]


@pytest.mark.parametrize("periodic", [False, True])
def test_vtk_2d_round_trip(tmp_path, periodic):
    net = cellnet.voronoi_tissue(25, seed=4, periodic=periodic)
    p = np.arange(net.n_cells, dtype=float)
    write_vtk(tmp_path / "t.vtu", net, {"pressure": p})
    m = meshio.read(tmp_path / "t.vtu")
    areas, values = [], []
    for block, data in zip(m.cells, m.cell_data["pressure"]):
        assert block.type == "polygon"
        for ids, val in zip(block.data, data):
            areas.append(polygon_area(m.points[ids, :2]))
            values.append(val)
    # every cell once, with its own value, and the right area
    values = np.array(values, dtype=int)
    np.testing.assert_array_equal(np.sort(values), np.arange(net.n_cells))
    np.testing.assert_allclose(np.array(areas), net.volume[values], rtol=1e-10)


@pytest.mark.parametrize("periodic", [False, True])
def test_vtk_3d_polyhedra_round_trip(tmp_path, periodic):
    net = cellnet.voronoi_tissue(20, box=(1.0, 1.0, 1.0), seed=5, periodic=periodic)
    write_vtk(tmp_path / "t.vtu", net, {"cell": np.arange(net.n_cells, dtype=float)})
    m = meshio.read(tmp_path / "t.vtu")
    vols, values = [], []
    for block, data in zip(m.cells, m.cell_data["cell"]):
        assert block.type.startswith("polyhedron")
        for faces, val in zip(block.data, data):
            # divergence theorem over the faces (oriented outward)
            x0 = m.points[faces[0][0]]
            v = 0.0
            for f in faces:
                y = m.points[f] - x0
                v += sum(np.dot(y[0], np.cross(y[k], y[k + 1])) for k in range(1, len(f) - 1))
            vols.append(v / 6.0)
            values.append(val)
    values = np.array(values, dtype=int)
    np.testing.assert_array_equal(np.sort(values), np.arange(net.n_cells))
    np.testing.assert_allclose(vols, net.volume[values], rtol=1e-10)


def test_vtk_time_series(tmp_path):
    net = cellnet.hex_lattice(3, 3)
    t = np.array([0.0, 0.5, 1.0])
    p = np.outer(t, np.arange(net.n_cells))
    files = write_vtk(tmp_path / "run.pvd", net, {"pressure": p}, times=t)
    assert [f.name for f in files] == ["run_0000.vtu", "run_0001.vtu", "run_0002.vtu",
                                       "run.pvd"]
    text = (tmp_path / "run.pvd").read_text()
    assert text.count("<DataSet") == 3 and 'timestep="0.5"' in text
    last = meshio.read(files[2])
    got = np.concatenate(last.cell_data["pressure"])
    assert sorted(got) == sorted(p[2])
    with pytest.raises(ValueError, match="^fields: 'pressure' must have shape"):
        write_vtk(tmp_path / "bad.pvd", net, {"pressure": p[:2]}, times=t)


def test_draw_tissue_series_one_panel_per_time():
    import matplotlib.pyplot as plt

    from cellnet.io.drawing import draw_tissue_series

    net = cellnet.voronoi_tissue(20, seed=1)
    t = np.array([0.0, 0.5, 1.0, 2.0])
    v = np.outer(1 + t, np.arange(net.n_cells))
    fig = draw_tissue_series(net, v, t, ncols=3, label="pressure", units="MPa", time_unit="s")
    panels = [ax for ax in fig.axes if ax.collections and ax.get_label() != "<colorbar>"]
    assert len(panels) == 4
    assert [ax.get_title() for ax in panels] == ["t = 0 s", "t = 0.5 s", "t = 1 s", "t = 2 s"]
    # one colour range for all panels, one labelled colour bar
    assert {ax.collections[0].get_clim() for ax in panels} == {(0.0, 3.0 * 19)}
    bars = [ax for ax in fig.axes if ax.get_ylabel() == "pressure [MPa]"]
    assert len(bars) == 1
    plt.close(fig)
    with pytest.raises(ValueError, match="^values: expected shape"):
        draw_tissue_series(net, v[:2], t)


def test_draw_tissue_series_with_each_times_own_cells():
    import matplotlib.pyplot as plt

    from cellnet.io.drawing import draw_tissue_series

    small, big = cellnet.hex_lattice(2, 2), cellnet.hex_lattice(3, 2)
    v = np.full((2, big.n_cells), np.nan)  # padded as the rows of a divided run
    v[0, :small.n_cells], v[1] = 1.0, np.arange(big.n_cells) + 2.0
    fig = draw_tissue_series([small, big], v, [0.0, 1.0])
    panels = [ax for ax in fig.axes if ax.collections and ax.get_label() != "<colorbar>"]
    assert [len(ax.collections[0].get_paths()) for ax in panels] == [4, 6]
    np.testing.assert_array_equal(panels[0].collections[0].get_array(), [1.0] * 4)
    assert panels[0].collections[0].get_clim() == (1.0, big.n_cells + 1.0)
    plt.close(fig)
    with pytest.raises(ValueError, match="^network, values: expected one item per time"):
        draw_tissue_series([small], v, [0.0, 1.0])
    with pytest.raises(ValueError, match="^values: at time index 1, 4 values for 6 cells"):
        draw_tissue_series([small, big], [v[0], v[1, :4]], [0.0, 1.0])


def test_draw_label_image_colours_each_cell():
    import matplotlib.pyplot as plt

    from cellnet.data import meristem_image
    from cellnet.io.drawing import draw_label_image

    labels, spacing = meristem_image()
    net = cellnet.from_label_image(labels, spacing=spacing)
    values = np.arange(net.n_cells, dtype=float)
    im = draw_label_image(labels, values, spacing=spacing, label="cell", units="1",
                          length_unit="um")
    img = im.get_array()
    blank = np.ma.getmaskarray(img) | np.isnan(np.ma.getdata(img))
    np.testing.assert_array_equal(blank, labels == 0)  # the background is left blank
    img = np.ma.getdata(img)
    # every cell's pixels carry its value (cells in increasing label order)
    lab = np.sort(np.unique(labels[labels > 0]))
    k = 17
    np.testing.assert_array_equal(img[labels == lab[k]], k)
    assert im.colorbar.ax.get_ylabel() == "cell [1]"
    # as imshow shows the image: x to the right, y (the rows) downwards
    assert im.get_extent() == [0.0, 60.0, 40.0, 0.0]
    assert im.axes.yaxis_inverted() and not im.axes.xaxis_inverted()
    plt.close(im.axes.figure)
