"""Cell complexes of the tissue builders: closure, measures, topology, periodic images."""
import pickle

import numpy as np
import pytest
import scipy.spatial

import cellnet
from cellnet import CellComplex
from cellnet.tissues.voronoi import _voronoi_cells

BUILDERS = {
    "square": lambda: cellnet.square_lattice(4, 3, spacing=0.5),
    "square-periodic": lambda: cellnet.square_lattice(4, 3, spacing=0.5, periodic=True),
    "square-periodic-1x1": lambda: cellnet.square_lattice(1, 1, periodic=True),
    "hex": lambda: cellnet.hex_lattice(5, 4, spacing=2.0),
    "hex-periodic": lambda: cellnet.hex_lattice(5, 4, spacing=2.0, periodic=True),
    "cubic": lambda: cellnet.cubic_lattice(3, 2, 4, spacing=0.5),
    "cubic-periodic": lambda: cellnet.cubic_lattice(3, 2, 4, spacing=0.5, periodic=True),
    "cubic-periodic-1x2x1": lambda: cellnet.cubic_lattice(1, 2, 1, periodic=True),
    "voronoi": lambda: cellnet.voronoi_tissue(80, box=(2.0, 1.5), seed=3, periodic=False),
    "voronoi-periodic": lambda: cellnet.voronoi_tissue(80, box=(2.0, 1.5), seed=3),
    "voronoi-periodic-2": lambda: cellnet.voronoi_tissue(2, box=(2.0, 1.5), seed=3),
    "voronoi3d": lambda: cellnet.voronoi_tissue(60, box=(1.0, 2.0, 1.5), seed=5,
                                                periodic=False),
    "voronoi3d-periodic": lambda: cellnet.voronoi_tissue(60, box=(1.0, 2.0, 1.5), seed=5),
    "voronoi3d-periodic-3": lambda: cellnet.voronoi_tissue(3, box=(1.0, 1.0, 1.0), seed=1),
    "voronoi3d-lloyd": lambda: cellnet.voronoi_tissue(40, box=(1.0, 1.0, 1.0), seed=2,
                                                      lloyd_iterations=3),
}


@pytest.fixture(params=sorted(BUILDERS), scope="module")
def net(request):
    return BUILDERS[request.param]()


def test_network_measures_are_the_complex_ones(net):
    g = net.geometry
    assert isinstance(g, CellComplex) and g.dim == net.dim and g.n_cells == net.n_cells
    assert g.periodic == net.periodic
    m = net.n_walls
    np.testing.assert_allclose(g.cell_volumes(), net.volume, rtol=1e-12)
    np.testing.assert_allclose(g.wall_areas()[:m], net.wall_area, rtol=1e-12)
    np.testing.assert_allclose(g.outer_areas(), net.outer_area, rtol=1e-12, atol=1e-14)
    # walls 0..m-1 are the network's walls, then the outer ones
    np.testing.assert_array_equal(g.wall_cells[:m], net.edges)
    np.testing.assert_array_equal(g.wall_offset[:m], net.offset)
    assert np.all(g.wall_cells[m:, 1] == -1)


def test_volumes_and_outer_areas_fill_the_box(net):
    g = net.geometry
    if g.box is None:  # a bounded hex patch is not a box
        return
    assert g.cell_volumes().sum() == pytest.approx(np.prod(g.box), rel=1e-12)
    if net.periodic:
        assert not g.outer_areas().any()
    else:
        surface = 2 * (np.prod(g.box) / g.box).sum() if g.dim == 3 else 2 * g.box.sum()
        assert g.outer_areas().sum() == pytest.approx(surface, rel=1e-12)


def test_every_inner_wall_has_two_cells(net):
    g = net.geometry
    seen = np.zeros((g.n_walls, 2), dtype=int)
    for c, (walls, sides) in enumerate(zip(g.cell_walls, g.cell_wall_side)):
        for w, s in zip(walls, sides):
            assert (g.wall_cells[w, s] == c)
            seen[w, s] += 1
    inner = g.wall_cells[:, 1] >= 0
    np.testing.assert_array_equal(seen[:, 0], 1)
    np.testing.assert_array_equal(seen[:, 1], inner.astype(int))


def test_euler_characteristic(net):
    # a bounded tissue is a disc / ball (1), a periodic one a torus (0)
    assert net.geometry.euler_characteristic() == (0 if net.periodic else 1)


def test_periodic_images_consistent(net):
    g = net.geometry
    box = g.box if g.periodic else 0.0
    for w in range(g.n_walls):
        x0 = g.wall_coordinates(w, 0)
        if g.wall_cells[w, 1] < 0:
            continue
        # the same wall seen from the second cell, moved by the offset into the first frame
        x1 = g.wall_coordinates(w, 1)[::-1] + g.wall_offset[w] * box
        np.testing.assert_allclose(x1, x0, atol=1e-12)
    # every occurrence of a vertex is its stored position plus whole periods
    if g.periodic:
        assert np.all((g.vertices >= 0) & (g.vertices < g.box))


def test_walls_separate_the_cells_across_them(net):
    # the wall's normal (2D: the wall rotated clockwise; 3D: its vector area) points from the
    # first cell's centre to the second's image, so each cell lies on its own side
    g = net.geometry
    pos = net.position
    box = g.box if g.periodic else 0.0
    for w in range(net.n_walls):
        i, j = g.wall_cells[w]
        x = g.wall_coordinates(w, 0)
        if g.dim == 2:
            t = x[1] - x[0]
            normal = np.array([t[1], -t[0]])
        else:
            y = x - x[0]
            normal = 0.5 * np.cross(y[1:-1], y[2:]).sum(axis=0)
        mid = x.mean(axis=0)
        assert normal @ (mid - pos[i]) > 0
        assert normal @ (pos[j] + g.wall_offset[w] * box - mid) > 0


def test_2d_cycles_are_counter_clockwise_and_chained():
    for name in ("square", "hex-periodic", "voronoi", "voronoi-periodic"):
        g = BUILDERS[name]().geometry
        for c in range(g.n_cells):
            x = g.cell_polygon(c)
            area = 0.5 * np.sum(x[:, 0] * np.roll(x[:, 1], -1) - np.roll(x[:, 0], -1) * x[:, 1])
            assert area > 0
            k = len(g.cell_vertices[c])
            for j, (w, s) in enumerate(zip(g.cell_walls[c], g.cell_wall_side[c])):
                ends = g.wall_coordinates(w, s)
                np.testing.assert_allclose(ends[0], x[j], atol=1e-12)
                np.testing.assert_allclose(ends[1], x[(j + 1) % k], atol=1e-12)


def test_2d_voronoi_complex_matches_the_ridge_fans():
    # independent computation: fans of triangles from the generators over Qhull's ridges
    rng = np.random.default_rng(4)
    for periodic in (True, False):
        pts = rng.uniform(size=(150, 2)) * (1.0, 2.0)
        net = cellnet.voronoi_tissue(None, box=(1.0, 2.0), points=pts, periodic=periodic)
        ref = _voronoi_cells(pts, (1.0, 2.0), periodic)
        np.testing.assert_allclose(net.volume, ref["volume"], rtol=1e-11)
        np.testing.assert_allclose(net.outer_area, ref["outer_area"], rtol=1e-11, atol=1e-14)
        np.testing.assert_allclose(net.geometry.cell_centroids(), ref["centroid"], rtol=1e-10)
        key = lambda e, o: np.lexsort(np.column_stack([e, o]).T)  # noqa: E731
        a, b = key(net.edges, net.offset), key(ref["edges"], ref["offset"])
        np.testing.assert_array_equal(net.edges[a], ref["edges"][b])
        np.testing.assert_allclose(net.wall_area[a], ref["wall_area"][b], rtol=1e-11)


@pytest.mark.parametrize("periodic", [True, False])
def test_3d_voronoi_volumes_against_convex_hulls(periodic):
    # independent computation: the convex hull of each cell's vertices (cells are convex)
    net = cellnet.voronoi_tissue(50, box=(1.0, 1.0, 2.0), seed=8, periodic=periodic)
    g = net.geometry
    for c in range(g.n_cells):
        x = np.concatenate([g.wall_coordinates(w, s)
                            for w, s in zip(g.cell_faces[c], g.cell_face_side[c])])
        hull = scipy.spatial.ConvexHull(x)
        assert hull.volume == pytest.approx(net.volume[c], rel=1e-10)
        # the generator lies inside its cell
        assert np.all(hull.equations[:, :3] @ net.position[c] + hull.equations[:, 3] < 0)


@pytest.mark.parametrize("periodic", [True, False])
def test_3d_voronoi_faces_are_perpendicular_bisectors(periodic):
    net = cellnet.voronoi_tissue(70, box=(1.5, 1.0, 1.0), seed=9, periodic=periodic)
    g = net.geometry
    bond = net.bond_vectors()
    np.testing.assert_allclose(np.linalg.norm(bond, axis=1), net.distance, rtol=1e-13)
    for w in range(net.n_walls):
        x = g.wall_coordinates(w)
        d = bond[w] / np.linalg.norm(bond[w])
        mid = net.position[net.edges[w, 0]] + 0.5 * bond[w]
        np.testing.assert_allclose((x - mid) @ d, 0.0, atol=1e-12)


def test_3d_periodic_voronoi_is_translation_invariant():
    rng = np.random.default_rng(3)
    pts = rng.uniform(size=(30, 3))
    a = cellnet.voronoi_tissue(None, box=(1.0, 1.0, 1.0), points=pts)
    b = cellnet.voronoi_tissue(None, box=(1.0, 1.0, 1.0), points=np.mod(pts + [0.3, 0.6, 0.9],
                                                                        1.0))
    np.testing.assert_allclose(a.volume, b.volume, rtol=1e-10)
    assert a.n_walls == b.n_walls
    np.testing.assert_allclose(np.sort(a.wall_area), np.sort(b.wall_area), rtol=1e-9)


def test_3d_lloyd_regularises():
    var = [cellnet.voronoi_tissue(100, box=(1.0, 1.0, 1.0), seed=1,
                                  lloyd_iterations=k).volume.var() for k in (0, 1, 4)]
    assert var[0] > var[1] > var[2]


def test_random_points_are_the_documented_ones():
    net = cellnet.voronoi_tissue(20, box=(1.0, 2.0, 3.0), seed=7)
    np.testing.assert_array_equal(net.position,
                                  np.random.default_rng(7).uniform(size=(20, 3)) * (1, 2, 3))


def test_geometry_survives_pickling():
    for name in ("hex-periodic", "voronoi3d-periodic"):
        net = BUILDERS[name]()
        g = net.geometry
        back = pickle.loads(pickle.dumps(net)).geometry
        np.testing.assert_array_equal(back.vertices, g.vertices)
        np.testing.assert_array_equal(back.wall_cells, g.wall_cells)
        np.testing.assert_allclose(back.cell_volumes(), g.cell_volumes())


def test_graph_only_networks_have_no_geometry():
    assert cellnet.chain(4).geometry is None
    net = cellnet.square_lattice(3, 3)
    assert cellnet.from_networkx(net.to_networkx()).geometry is None


def test_geometry_checked_against_the_network():
    net = cellnet.square_lattice(3, 2)
    other = cellnet.square_lattice(2, 3).geometry
    with pytest.raises(ValueError, match="^geometry: its inner walls"):
        cellnet.CellNetwork(net.volume, net.position, net.edges, net.wall_area, net.distance,
                            geometry=other)
    with pytest.raises(ValueError, match="^geometry: must be a cellnet.CellComplex"):
        cellnet.CellNetwork(net.volume, net.position, net.edges, net.wall_area, net.distance,
                            geometry="square")
    ok = cellnet.CellNetwork(net.volume, net.position, net.edges, net.wall_area, net.distance,
                             geometry=net.geometry)
    assert ok.geometry is net.geometry


def test_complex_rejects_open_cells():
    # a square cell missing a side does not close into a cycle
    v = [[0, 0], [1, 0], [1, 1], [0, 1]]
    with pytest.raises(ValueError, match="^wall_vertices: the walls of cell 0"):
        CellComplex(v, [[0, 1], [1, 2], [2, 3]], [[0, -1]] * 3, 1)
    ok = CellComplex(v, [[0, 1], [1, 2], [2, 3], [3, 0]], [[0, -1]] * 4, 1)
    assert ok.cell_volumes()[0] == pytest.approx(1.0)
    assert ok.euler_characteristic() == 1


# ------------------------------------------------------------- given generators, affine map

def test_given_points_are_the_random_ones_when_equal():
    pts = np.random.default_rng(5).uniform(size=(40, 2)) * (2.0, 1.0)
    a = cellnet.voronoi_tissue(40, box=(2.0, 1.0), seed=5, periodic=False)
    b = cellnet.voronoi_tissue(None, box=(2.0, 1.0), points=pts, periodic=False)
    np.testing.assert_array_equal(a.edges, b.edges)
    np.testing.assert_array_equal(a.volume, b.volume)


def test_cubic_generators_give_cubic_cells():
    # Voronoi cells of a cubic grid of generators are the cubes of cubic_lattice
    s = 0.25
    g = (np.arange(4) + 0.5) * s
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    for periodic in (True, False):
        net = cellnet.voronoi_tissue(None, box=(1.0, 1.0, 1.0), points=pts, periodic=periodic)
        np.testing.assert_allclose(net.volume, s ** 3, rtol=1e-12)
        assert net.n_walls == cellnet.cubic_lattice(4, 4, 4, periodic=periodic).n_walls
        np.testing.assert_allclose(net.wall_area, s * s, rtol=1e-10)
        assert net.geometry.euler_characteristic() == (0 if periodic else 1)


@pytest.mark.parametrize("periodic", [True, False])
def test_affine_map_stretches_the_tissue(periodic):
    A = np.diag([3.0, 0.5])
    pts = np.random.default_rng(1).uniform(size=(60, 2))
    ref = cellnet.voronoi_tissue(None, points=pts, periodic=periodic)
    net = cellnet.voronoi_tissue(None, points=pts, periodic=periodic, affine=A)
    np.testing.assert_allclose(net.position, pts @ A.T)
    np.testing.assert_allclose(net.volume, 1.5 * ref.volume, rtol=1e-12)
    np.testing.assert_array_equal(net.edges, ref.edges)
    g, h = net.geometry, ref.geometry
    for w in range(net.n_walls):
        np.testing.assert_allclose(g.wall_coordinates(w), h.wall_coordinates(w) @ A.T,
                                   atol=1e-12)
    assert net.volume.sum() == pytest.approx(1.5, rel=1e-12)
    if periodic:
        np.testing.assert_allclose(net.lattice_vectors, A)
        assert g.euler_characteristic() == 0
    else:
        assert net.outer_area.sum() == pytest.approx(2 * (3.0 + 0.5), rel=1e-12)


def test_lloyd_in_the_stretched_metric():
    # Lloyd steps of the stretched tissue move the generators to the centroids of the
    # stretched cells, which are the images of the unstretched cells' centroids
    A = np.array([[2.0, 0.6], [0.0, 1.0]])
    pts = np.random.default_rng(2).uniform(size=(50, 2))
    ref = cellnet.voronoi_tissue(None, points=pts, periodic=False, lloyd_iterations=3)
    net = cellnet.voronoi_tissue(None, points=pts, periodic=False, lloyd_iterations=3,
                                 affine=A)
    np.testing.assert_allclose(net.position, ref.position @ A.T, atol=1e-12)
    # a fixed point of Lloyd in the stretched metric: generators near their cells' centroids
    moved = np.linalg.norm(net.geometry.cell_centroids() - net.position, axis=1)
    first = cellnet.voronoi_tissue(None, points=pts, periodic=False, affine=A)
    moved0 = np.linalg.norm(first.geometry.cell_centroids() - first.position, axis=1)
    assert moved.mean() < 0.5 * moved0.mean()
    assert net.volume.sum() == pytest.approx(abs(np.linalg.det(A)), rel=1e-12)


@pytest.mark.parametrize("kwargs, msg", [
    (dict(n_cells=None, points=[[0.5, 0.5], [1.5, 0.5]]), "^points: must lie in the box"),
    (dict(n_cells=None, points=[[0.5, 0.5], [0.5, 0.5]]), "^points: points 0 and 1 coincide"),
    (dict(n_cells=3, points=[[0.5, 0.5], [0.2, 0.5]]), "^n_cells: 3 but points has 2 rows"),
    (dict(n_cells=None, points=[[0.5, 0.5, 0.5]]), r"^points: expected shape \(n, 2\)"),
    (dict(n_cells=4, affine=[[1.0, 2.0], [0.5, 1.0]]), "^affine: must be a finite non-singular"),
    (dict(n_cells=4, affine=[[1.0, 0.2], [0.0, 1.0]]), "^affine: must be diagonal"),
    (dict(n_cells=4, affine=[[1.0, 0.0]]), r"^affine: expected shape \(2, 2\)"),
])
def test_voronoi_given_points_validation(kwargs, msg):
    n = kwargs.pop("n_cells")
    with pytest.raises(ValueError, match=msg):
        cellnet.voronoi_tissue(n, **kwargs)
