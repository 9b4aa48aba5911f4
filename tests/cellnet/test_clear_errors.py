"""Every traceback of issue 23's campaign is a clear error naming the file, key, label, wall
or vertex (deliverable 5), and strings and booleans are refused by name (S9)."""
from types import SimpleNamespace

import numpy as np
import pytest

import cellnet
from cellnet.app.cli import EXIT_BAD_INPUT, main


def _complex(X, cells):
    """A duck-typed 2D cell complex from vertex positions and counter-clockwise cycles."""
    walls, wv, wc, cw = {}, [], [], []
    for i, cyc in enumerate(cells):
        ws = []
        for a, b in zip(cyc, cyc[1:] + cyc[:1]):
            key = tuple(sorted((a, b)))
            if key not in walls:
                walls[key] = len(wv)
                wv.append(list(key))
                wc.append([i, -1])
            else:
                wc[walls[key]][1] = i
            ws.append(walls[key])
        cw.append(ws)
    return SimpleNamespace(vertices=np.array(X, float), wall_vertices=np.array(wv),
                           wall_cells=np.array(wc), cell_vertices=[np.array(c) for c in cells],
                           cell_walls=[np.array(w) for w in cw], dim=2, periodic=False)


SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]


@pytest.mark.parametrize("X, cells, message", [
    (SQUARE + [[2, 1], [2, 2], [1, 2]], [[0, 1, 2, 3], [2, 4, 5, 6]],
     r"vertex 2 is a hinge: cells \[0, 1\] meet there at a single point"),
    (SQUARE + [[3, 0], [4, 0], [4, 1], [3, 1]], [[0, 1, 2, 3], [4, 5, 6, 7]],
     r"the cells form 2 separate pieces \(first cells \[0, 1\]\)"),
    (SQUARE + [[1, 0]], [[0, 1, 4, 2, 3]],
     r"wall 1 \(vertices 1-4, between cells 0 and the outside\) has zero length"),
    (SQUARE + [[5, 5]], [[0, 1, 2, 3]], r"vertex 4 lies on no wall"),
])
def test_vertex_geometry_the_mechanics_cannot_hold_is_named(X, cells, message):
    # these once ran into a ZeroDivisionError or a "singular Jacobian ... near a bifurcation"
    from cellnet.vertex import VertexTissue

    with pytest.raises(ValueError, match="geometry: " + message):
        VertexTissue(_complex(X, cells))
    VertexTissue(_complex(SQUARE + [[2, 0], [2, 1]], [[0, 1, 2, 3], [1, 4, 5, 2]]))  # fine


@pytest.mark.parametrize("value", ["1", True, [1.0, "1"], [True, 1.0]])
def test_strings_and_booleans_are_no_numbers(value):
    from continuum.field import HydraulicField
    from continuum.meshes import rectangle
    from cellnet.tissues.label_image import from_label_image

    lab = np.zeros((6, 6), int)
    lab[:3], lab[3:] = 1, 2
    with pytest.raises(ValueError, match="^spacing"):
        from_label_image(lab, spacing=value)
    with pytest.raises(ValueError, match="^box"):
        cellnet.voronoi_tissue(10, box=value if np.ndim(value) else (value, 1.0))
    if np.ndim(value) == 0:
        mesh = rectangle(np.linspace(0, 1, 4), np.linspace(0, 1, 4))
        with pytest.raises(ValueError, match="^K"):
            HydraulicField(mesh, K=value)
        with pytest.raises(ValueError, match="^spacing"):
            cellnet.square_lattice(3, 3, value)


def test_a_voronoi_generator_on_the_box_side_is_named():
    # it once failed later, inside the cell construction, with a cycle error
    with pytest.raises(ValueError, match=r"points: point 0 \(\[0.0, 0.5\]\) lies on a side"):
        cellnet.voronoi_tissue(None, points=[[0.0, 0.5], [0.5, 0.5], [0.7, 0.2]],
                               periodic=False)
    cellnet.voronoi_tissue(None, points=[[0.0, 0.5], [0.5, 0.5], [0.7, 0.2]], periodic=True)


def test_a_disc_inside_a_full_ring_names_the_labels():
    from cellnet.tissues.label_image import from_label_image

    n = 60
    y, x = np.mgrid[:n, :n] - n / 2 + 0.5
    r = np.hypot(x, y)
    lab = np.zeros((n, n), int)
    lab[r < 25] = 7
    lab[r < 12] = 3
    with pytest.raises(ValueError, match="the cells labelled 3 and 7 share a wall but have "
                                         "the same centroid"):
        from_label_image(lab)


@pytest.mark.parametrize("suffix, head", [(".npz", b""), (".npz", b"PK\x03\x04"),
                                          (".npy", b""), (".npy", b"\x93NUMPY"),
                                          (".tif", b"")])
def test_a_damaged_image_file_is_named_in_the_scene_error(tmp_path, capsys, suffix, head):
    image = tmp_path / f"cells{suffix}"
    image.write_bytes(head + bytes(range(256)) * 2)
    for model in ("network", "vertex"):
        scene = tmp_path / f"{model}.toml"
        scene.write_text(f'model = "{model}"\n[network]\nkind = "label_image"\n'
                         f'path = "{image}"\n')
        assert main(["run", str(scene), "-o", str(tmp_path / "o.h5"), "--no-plot"]) \
            == EXIT_BAD_INPUT
        err = capsys.readouterr().err
        assert "network.path" in err and f"cells{suffix}: cannot read" in err, err
    import zipfile

    good = tmp_path / "good.npz"
    np.savez(good, labels=np.ones((4, 4), int))
    with zipfile.ZipFile(good) as z:  # a valid archive whose 'labels' member is cut short
        data = z.read("labels.npy")
    with zipfile.ZipFile(tmp_path / "cut.npz", "w") as z:
        z.writestr("labels.npy", data[:60])
    from cellnet.tissues.label_image import read_label_image

    with pytest.raises(ValueError, match=r"cut.npz: cannot read its array 'labels'"):
        read_label_image(tmp_path / "cut.npz")


def test_a_vertex_label_image_scene_without_a_path(tmp_path, capsys):
    scene = tmp_path / "v.toml"
    scene.write_text('model = "vertex"\n[network]\nkind = "label_image"\n')
    assert main(["run", str(scene), "-o", str(tmp_path / "o.h5")]) == EXIT_BAD_INPUT
    assert "network.path" in capsys.readouterr().err
