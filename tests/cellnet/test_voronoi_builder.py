"""The vectorised Voronoi builder against the per-face reference it replaced
(:mod:`cellnet.tissues._voronoi_reference`), and the flat-array cell complex's checks."""
import pickle

import numpy as np
import pytest

import cellnet
from cellnet import CellComplex
from cellnet.tissues import _voronoi_reference as reference
from cellnet.tissues.geometry import _rebuild
from cellnet.tissues.voronoi import _voronoi_complex


def _points(n, dim, seed, kind):
    box = np.array([1.0, 1.3, 0.8][:dim])
    rng = np.random.default_rng(seed)
    if kind == "uniform":
        pts = rng.uniform(size=(n, dim)) * box
    elif kind == "clustered":  # big empty cells: the margin of images has to grow
        pts = rng.uniform(size=(n, dim)) * box
        pts[: n - 5] *= 0.2
    else:  # a grid: degenerate Voronoi vertices that have to be merged
        m = round(n ** (1.0 / dim))
        axes = [(np.arange(m) + 0.5) * (L / m) for L in box]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    return pts, box


def _assert_same_cycle(v, o, v_ref, o_ref):
    """The same polygon (vertices and offsets), possibly starting at another vertex: where
    the vertices farthest from the face's mean tie (square faces of a grid), the two builders
    may start the counter-clockwise cycle at different ones."""
    assert v.shape == v_ref.shape
    k = int(np.flatnonzero(v == v_ref[0])[0]) if np.any(v == v_ref[0]) else 0
    np.testing.assert_array_equal(np.roll(v, -k), v_ref)
    np.testing.assert_array_equal(np.roll(o, -k, axis=0), o_ref)


CASES = [(n, dim, periodic, seed, kind)
         for dim in (2, 3) for periodic in (True, False)
         for n, seed, kind in ((1, 0, "uniform"), (2, 1, "uniform"), (7, 2, "uniform"),
                               (60, 3, "uniform"), (150, 4, "clustered"),
                               (64 if dim == 3 else 49, 0, "grid"))]


@pytest.mark.parametrize("n, dim, periodic, seed, kind", CASES)
def test_same_complex_as_the_reference(n, dim, periodic, seed, kind):
    pts, box = _points(n, dim, seed, kind)
    new = _voronoi_complex(pts, box, periodic)
    old = reference.voronoi_complex(pts, box, periodic)
    # same walls in the same order, same vertices, same polygons
    np.testing.assert_array_equal(new.wall_cells, old.wall_cells)
    np.testing.assert_array_equal(new.wall_offset, old.wall_offset)
    np.testing.assert_allclose(new.vertices, old.vertices, rtol=0, atol=1e-12)
    assert len(new._wv) == len(old.wv)
    for w in range(new.n_walls):
        _assert_same_cycle(new._wv[w], new._wvo[w], old.wv[w], old.wvo[w])
    for c in range(n):
        np.testing.assert_array_equal(new.cell_walls[c], old.cell_walls[c])
        np.testing.assert_array_equal(new.cell_wall_side[c], old.cell_side[c])
        if dim == 2:
            np.testing.assert_array_equal(new.cell_vertices[c], old.cell_vertices[c])
            np.testing.assert_array_equal(new.cell_vertex_offset[c],
                                          old.cell_vertex_offset[c])
    # same measures
    np.testing.assert_allclose(new.wall_areas(), old.wall_areas(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(new.outer_areas(), old.outer_areas(), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(new.cell_volumes(), old.cell_volumes(), rtol=1e-12)
    np.testing.assert_allclose(new.cell_centroids(), old.cell_centroids(), rtol=1e-12,
                               atol=1e-14)
    assert new.cell_volumes().sum() == pytest.approx(np.prod(box), rel=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("periodic", [True, False])
def test_same_network_as_the_reference(dim, periodic):
    pts, box = _points(80, dim, 5, "uniform")
    net = cellnet.voronoi_tissue(None, box=box, points=pts, periodic=periodic)
    old, _ = reference.voronoi_network(pts, box, periodic)
    np.testing.assert_array_equal(net.edges, old.edges)
    np.testing.assert_array_equal(net.offset, old.offset)
    for name in ("volume", "wall_area", "distance", "outer_area"):
        np.testing.assert_allclose(getattr(net, name), getattr(old, name), rtol=1e-12,
                                   atol=1e-15, err_msg=name)


def test_lists_and_flat_arrays_give_the_same_complex():
    g = cellnet.voronoi_tissue(30, box=(1.0, 1.0, 1.0), seed=1).geometry
    again = CellComplex(g.vertices, g.face_vertices, g.face_cells, g.n_cells, periodic=True,
                        box=g.box, wall_offset=g.face_offset,
                        wall_vertex_offset=g.face_vertex_offset)
    np.testing.assert_array_equal(again.cell_volumes(), g.cell_volumes())
    for c in range(g.n_cells):
        np.testing.assert_array_equal(again.cell_faces[c], g.cell_faces[c])
    # a complex pickled in the list layout still loads
    old = _rebuild(g.vertices, g.face_vertices, g.face_cells, g.n_cells, True, g.box,
                   g.face_offset, g.face_vertex_offset)
    np.testing.assert_array_equal(old.wall_areas(), g.wall_areas())
    back = pickle.loads(pickle.dumps(g))
    np.testing.assert_array_equal(back.wall_areas(), g.wall_areas())
    assert not back.face_vertices[0].flags.writeable


SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]


@pytest.mark.parametrize("walls, cells, n, msg", [
    ([[0, 1], [1, 2], [2, 3]], [[0, -1]] * 3, 1, "the walls of cell 0 do not form one cycle"),
    ([[0, 1], [2, 3]], [[0, -1]] * 2, 1, "the walls of cell 0 do not close into a cycle"),
    ([[0, 1], [0, 2], [1, 0], [2, 0]], [[0, -1]] * 4, 1,
     "cell 0 has two walls leaving vertex 0"),
    ([[0, 1], [1, 0], [2, 3], [3, 2]], [[0, -1]] * 4, 1, "do not form one cycle"),
    ([[0, 1], [1, 2], [2, 3], [3, 0]], [[0, -1]] * 4, 2, "^wall_cells: cell 1 has no walls"),
    ([[0, 1], [1, 2, 3], [2, 3], [3, 0]], [[0, -1]] * 4, 1, "wall 1 has 3 vertices"),
    ([[0, 1], [1, 2], [2, 7], [7, 0]], [[0, -1]] * 4, 1, "wall 2 refers to a missing vertex"),
])
def test_2d_complex_errors(walls, cells, n, msg):
    with pytest.raises(ValueError, match=msg):
        CellComplex(SQUARE, walls, cells, n)


def test_3d_complex_errors():
    v = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    ok = CellComplex(v, faces, [[0, -1]] * 4, 1)
    assert ok.cell_volumes()[0] == pytest.approx(1.0 / 6.0)
    with pytest.raises(ValueError, match=r"^face_vertices: the faces of cell 0 do not close "
                                         r"\(edge 2-1\)"):
        CellComplex(v, faces[:3], [[0, -1]] * 3, 1)
    with pytest.raises(ValueError, match="^wall_cells: cell 1 has no faces"):
        CellComplex(v, faces, [[0, -1]] * 4, 2)
    with pytest.raises(ValueError, match="^wall_vertex_offset: expected one offset"):
        CellComplex(v, faces, [[0, -1]] * 4, 1, wall_vertex_offset=[np.zeros((2, 3))] * 4)
