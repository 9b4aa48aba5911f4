"""Tests for cellnet.tissues.network: geometry of the builders, validation, conversions."""

import networkx
import numpy as np
import pytest
import scipy.sparse

from cellnet.tissues.graphs import from_networkx
from cellnet.tissues.lattices import chain, cubic_lattice, hex_lattice, square_lattice
from cellnet.tissues.network import CellNetwork
from cellnet.tissues.voronoi import voronoi_tissue
from cellnet.tissues.voronoi import _voronoi_cells

SQ3 = np.sqrt(3.0)
ARRAYS = ("volume", "position", "edges", "wall_area", "distance", "outer_area", "offset")


def arrays(net):
    return {name: getattr(net, name) for name in ARRAYS}


def revalidate(net):
    """Rebuild ``net`` through the validating constructor (builders skip the O(m log m) checks)."""
    return CellNetwork(net.volume, net.position, net.edges, net.wall_area, net.distance,
                       outer_area=net.outer_area, periodic=net.periodic,
                       lattice_vectors=net.lattice_vectors, offset=net.offset)


def assert_same(a, b):
    assert a.periodic == b.periodic
    if a.lattice_vectors is None:
        assert b.lattice_vectors is None
    else:
        np.testing.assert_array_equal(a.lattice_vectors, b.lattice_vectors)
    for name in ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype, name
        np.testing.assert_array_equal(x, y, err_msg=name)


def assert_canonical(net):
    i, j = net.edges[:, 0], net.edges[:, 1]
    assert np.all(i <= j)
    for b in np.flatnonzero(i == j):
        nz = net.offset[b][net.offset[b] != 0]
        assert nz.size and nz[0] > 0


# ------------------------------------------------------------------------------------ chain

def test_chain_uniform():
    net = chain(4, 2.0)
    assert (net.n_cells, net.n_walls, net.dim) == (4, 3, 1)
    np.testing.assert_array_equal(net.volume, [2, 2, 2, 2])
    np.testing.assert_array_equal(net.position[:, 0], [1, 3, 5, 7])
    np.testing.assert_array_equal(net.edges, [[0, 1], [1, 2], [2, 3]])
    np.testing.assert_array_equal(net.wall_area, [1, 1, 1])
    np.testing.assert_array_equal(net.distance, [2, 2, 2])
    np.testing.assert_array_equal(net.outer_area, [1, 0, 0, 1])
    assert not net.periodic and net.lattice_vectors is None
    np.testing.assert_array_equal(net.offset, np.zeros((3, 1)))
    assert net.edges.dtype == np.int64 and net.offset.dtype == np.int64
    assert net.volume.dtype == np.float64


def test_chain_variable_lengths():
    lengths = np.array([1.0, 2.0, 4.0])
    net = chain(3, lengths)
    np.testing.assert_allclose(net.position[:, 0], [0.5, 2.0, 5.0])
    np.testing.assert_allclose(net.distance, [1.5, 3.0])
    np.testing.assert_allclose(net.bond_vectors()[:, 0], net.distance)
    lengths[0] = 10.0  # the network holds a copy
    assert net.volume[0] == 1.0


def test_chain_single_cell():
    net = chain(1, 3.0)
    assert net.n_walls == 0
    np.testing.assert_array_equal(net.outer_area, [2.0])
    assert net.edges.shape == (0, 2)


def test_chain_periodic():
    net = chain(3, [1.0, 2.0, 3.0], periodic=True)
    assert net.n_walls == 3 and net.periodic
    np.testing.assert_array_equal(net.lattice_vectors, [[6.0]])
    np.testing.assert_array_equal(net.outer_area, 0)
    np.testing.assert_allclose(net.distance, [1.5, 2.5, 2.0])
    np.testing.assert_allclose(np.abs(net.bond_vectors()[:, 0]), net.distance)
    assert_canonical(net)
    revalidate(net)


@pytest.mark.parametrize("n", [1, 2])
def test_chain_periodic_small(n):
    net = revalidate(chain(n, periodic=True))
    assert net.n_walls == n
    np.testing.assert_allclose(np.abs(net.bond_vectors()[:, 0]), 1.0)


def test_chain_large_is_vectorised():
    net = chain(10**6)
    assert net.n_walls == 10**6 - 1
    assert net.volume.sum() == 10**6


# ------------------------------------------------------------------------------------ lattices

def test_square_bounded_geometry():
    nx, ny, s = 4, 3, 0.5
    net = square_lattice(nx, ny, spacing=s)
    assert (net.n_cells, net.dim) == (12, 2)
    assert net.n_walls == nx * (ny - 1) + ny * (nx - 1)
    np.testing.assert_allclose(net.volume, s**2)
    np.testing.assert_allclose(net.wall_area, s)
    np.testing.assert_allclose(net.distance, s)
    assert net.outer_area.sum() == pytest.approx(2 * (nx + ny) * s)
    np.testing.assert_allclose(net.outer_area.reshape(ny, nx),
                               s * np.array([[2, 1, 1, 2], [1, 0, 0, 1], [2, 1, 1, 2]]))
    np.testing.assert_allclose(net.position[5], [1.5 * s, 1.5 * s])  # ix=1, iy=1
    np.testing.assert_allclose(np.linalg.norm(net.bond_vectors(), axis=1), s)
    assert_canonical(net)
    revalidate(net)


@pytest.mark.parametrize("nx, ny", [(1, 1), (2, 1), (1, 3), (2, 2), (4, 3)])
def test_square_periodic(nx, ny):
    net = square_lattice(nx, ny, spacing=2.0, periodic=True)
    assert net.n_walls == 2 * nx * ny
    np.testing.assert_array_equal(net.outer_area, 0)
    np.testing.assert_array_equal(net.lattice_vectors, np.diag([2.0 * nx, 2.0 * ny]))
    np.testing.assert_allclose(np.linalg.norm(net.bond_vectors(), axis=1), 2.0)
    assert_canonical(net)
    revalidate(net)


def test_hex_bounded_geometry():
    d = 2.0
    net = hex_lattice(3, 2, spacing=d)
    assert net.n_cells == 6
    # right walls (nx-1) ny + between rows (ny-1)(2 nx - 1)
    assert net.n_walls == 2 * 2 + 1 * 5
    np.testing.assert_allclose(net.volume, SQ3 / 2 * d**2)
    np.testing.assert_allclose(net.wall_area, d / SQ3)
    np.testing.assert_allclose(net.distance, d)
    np.testing.assert_allclose(np.linalg.norm(net.bond_vectors(), axis=1), d)
    deg = np.bincount(net.edges.ravel(), minlength=6)
    np.testing.assert_allclose(net.outer_area, (6 - deg) * d / SQ3)
    # row 1 is shifted by d/2
    np.testing.assert_allclose(net.position[3] - net.position[0], [d / 2, SQ3 / 2 * d])
    # total perimeter: 6 sides per cell, inner walls counted twice
    assert net.outer_area.sum() == pytest.approx((6 * 6 - 2 * net.n_walls) * d / SQ3)
    revalidate(net)


@pytest.mark.parametrize("nx, ny", [(1, 2), (2, 2), (3, 4), (5, 6)])
def test_hex_periodic(nx, ny):
    d = 0.7
    net = hex_lattice(nx, ny, spacing=d, periodic=True)
    assert net.n_walls == 3 * nx * ny
    np.testing.assert_allclose(np.linalg.norm(net.bond_vectors(), axis=1), d)
    np.testing.assert_allclose(net.lattice_vectors, [[nx * d, 0], [0, ny * SQ3 / 2 * d]])
    # the cells tile the period
    assert net.volume.sum() == pytest.approx(abs(np.linalg.det(net.lattice_vectors)))
    np.testing.assert_array_equal(np.bincount(net.edges.ravel(), minlength=nx * ny), 6)
    assert_canonical(net)
    revalidate(net)


def test_hex_periodic_needs_even_ny():
    with pytest.raises(ValueError, match="^ny: must be even"):
        hex_lattice(4, 3, periodic=True)
    hex_lattice(4, 3)  # fine when bounded


def test_cubic_bounded_geometry():
    nx, ny, nz, s = 3, 2, 4, 0.5
    net = cubic_lattice(nx, ny, nz, spacing=s)
    assert (net.n_cells, net.dim) == (24, 3)
    assert net.n_walls == (nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1)
    np.testing.assert_allclose(net.volume, s**3)
    np.testing.assert_allclose(net.wall_area, s**2)
    np.testing.assert_allclose(net.distance, s)
    np.testing.assert_allclose(np.linalg.norm(net.bond_vectors(), axis=1), s)
    assert net.outer_area.sum() == pytest.approx(2 * (nx * ny + ny * nz + nz * nx) * s**2)
    np.testing.assert_allclose(net.position[1 + nx * (1 + ny * 2)], [1.5 * s, 1.5 * s, 2.5 * s])
    revalidate(net)


@pytest.mark.parametrize("shape", [(1, 1, 1), (2, 3, 1), (3, 3, 3)])
def test_cubic_periodic(shape):
    net = cubic_lattice(*shape, spacing=1.5, periodic=True)
    assert net.n_walls == 3 * np.prod(shape)
    np.testing.assert_allclose(np.linalg.norm(net.bond_vectors(), axis=1), 1.5)
    np.testing.assert_array_equal(net.outer_area, 0)
    assert_canonical(net)
    revalidate(net)


def test_square_large_is_vectorised():
    net = square_lattice(1000, 1000)
    assert net.n_walls == 2 * 1000 * 999


def test_arrays_are_read_only():
    net = square_lattice(3, 3, periodic=True)
    for name in ARRAYS + ("lattice_vectors",):
        arr = getattr(net, name)
        with pytest.raises(ValueError):
            arr[...] = 0
    with pytest.raises(AttributeError):
        net.volume = np.ones(9)


def test_pickle_round_trip():
    import pickle

    net = hex_lattice(3, 2, periodic=True)
    back = pickle.loads(pickle.dumps(net))
    assert_same(net, back)
    assert not back.volume.flags.writeable and not back.lattice_vectors.flags.writeable


def test_constructor_copies_input():
    vol = np.ones(2)
    net = CellNetwork(vol, [[0.0], [1.0]], [[0, 1]], [1.0], [1.0])
    assert vol.flags.writeable
    vol[0] = 5.0
    assert net.volume[0] == 1.0
    assert net.outer_area.shape == (2,) and not net.outer_area.any()


# ------------------------------------------------------------------------------------ Voronoi

@pytest.mark.parametrize("periodic", [True, False])
@pytest.mark.parametrize("n", [1, 2, 7, 60, 400])
def test_voronoi_areas_sum_to_box(periodic, n):
    box = (2.0, 1.5)
    net = voronoi_tissue(n, box=box, seed=3, periodic=periodic)
    assert net.n_cells == n and net.dim == 2
    assert net.volume.sum() == pytest.approx(3.0, abs=1e-12)
    assert np.all((net.position >= 0) & (net.position <= box))
    if periodic:
        np.testing.assert_array_equal(net.outer_area, 0)
        np.testing.assert_array_equal(net.lattice_vectors, np.diag(box))
    else:
        assert net.outer_area.sum() == pytest.approx(2 * (2.0 + 1.5), abs=1e-12)


@pytest.mark.parametrize("periodic", [True, False])
@pytest.mark.parametrize("n", [5, 40])
def test_voronoi_elongated_box(periodic, n):
    net = voronoi_tissue(n, box=(10.0, 0.5), seed=1, periodic=periodic)
    assert net.volume.sum() == pytest.approx(5.0, abs=1e-12)
    if periodic:
        assert net.n_walls == 3 * n
    else:
        assert net.outer_area.sum() == pytest.approx(21.0, abs=1e-12)


@pytest.mark.parametrize("n", [3, 50, 300])
def test_voronoi_periodic_euler(n):
    # on a torus with degree-3 vertices: E = 3 F, i.e. mean 6 neighbours
    net = voronoi_tissue(n, seed=11)
    assert net.n_walls == 3 * n
    deg = np.bincount(net.edges.ravel(), minlength=n)
    assert deg.mean() == 6
    assert_canonical(net)


@pytest.mark.parametrize("periodic", [True, False])
def test_voronoi_ridges_perpendicular_bisectors(periodic):
    rng = np.random.default_rng(5)
    box = (1.0, 2.0)
    pts = rng.uniform(size=(200, 2)) * box
    cells = _voronoi_cells(pts, box, periodic)
    e, o = cells["edges"], cells["offset"]
    bond = pts[e[:, 1]] + o @ np.diag(box) - pts[e[:, 0]]
    v1, v2 = cells["ridge_vertices"][:, 0], cells["ridge_vertices"][:, 1]
    ridge = v2 - v1
    cos = np.abs((bond * ridge).sum(1)) / (np.linalg.norm(bond, axis=1)
                                          * np.linalg.norm(ridge, axis=1))
    assert cos.max() < 1e-9
    # the ridge line passes through the bond midpoint
    w = pts[e[:, 0]] + bond / 2 - v1
    assert np.max(np.abs(w[:, 0] * ridge[:, 1] - w[:, 1] * ridge[:, 0])
                  / np.linalg.norm(ridge, axis=1)) < 1e-12
    np.testing.assert_allclose(np.linalg.norm(ridge, axis=1), cells["wall_area"], rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(bond, axis=1), cells["distance"], rtol=1e-14)


@pytest.mark.parametrize("periodic", [True, False])
def test_voronoi_network_matches_geometry(periodic):
    net = voronoi_tissue(150, box=(1.0, 2.0), seed=2, periodic=periodic)
    np.testing.assert_allclose(np.linalg.norm(net.bond_vectors(), axis=1), net.distance,
                               rtol=1e-14)
    # for a Voronoi cell, area = sum over its walls of wall length * (distance / 2) / 2
    # (plus the triangles on the box boundary, for bounded tissues)
    if periodic:
        area = np.zeros(net.n_cells)
        tri = net.wall_area * net.distance / 4
        np.add.at(area, net.edges[:, 0], tri)
        np.add.at(area, net.edges[:, 1], tri)
        np.testing.assert_allclose(area, net.volume, rtol=1e-10)


def test_voronoi_reproducible_by_seed():
    a = voronoi_tissue(80, seed=42, lloyd_iterations=2)
    b = voronoi_tissue(80, seed=42, lloyd_iterations=2)
    c = voronoi_tissue(80, seed=43, lloyd_iterations=2)
    assert_same(a, b)
    assert not np.array_equal(a.position, c.position)
    rng = np.random.default_rng(42)
    np.testing.assert_array_equal(voronoi_tissue(80, seed=42).position,
                                  rng.uniform(size=(80, 2)))


@pytest.mark.parametrize("periodic", [True, False])
def test_lloyd_regularises(periodic):
    var = [voronoi_tissue(200, seed=1, lloyd_iterations=k, periodic=periodic).volume.var()
           for k in (0, 1, 5)]
    assert var[0] > var[1] > var[2]
    net = voronoi_tissue(200, seed=1, lloyd_iterations=5, periodic=periodic)
    assert net.volume.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all((net.position >= 0) & (net.position <= 1))


@pytest.mark.parametrize("periodic", [True, False])
@pytest.mark.parametrize("clustered", [False, True])
def test_voronoi_margin_matches_full_tiling(monkeypatch, periodic, clustered):
    # only the images within a margin of the box enter Qhull; the result must equal the full
    # 3 x 3 tiling (or full mirroring), also when the margin has to grow (clustered points
    # leave big empty cells)
    import cellnet.tissues.voronoi as network

    rng = np.random.default_rng(7)
    box = (1.0, 0.8)
    pts = rng.uniform(size=(600, 2)) * box
    if clustered:
        pts[:590] *= 0.15
    calls = []
    real = network._surround

    def spy(points, box_, periodic_, margin):
        calls.append(margin)
        return real(points, box_, periodic_, margin)

    monkeypatch.setattr(network, "_surround", spy)
    fast = _voronoi_cells(pts, box, periodic)
    assert calls[-1] is not None and (len(calls) > 1) == clustered
    monkeypatch.setattr(network, "_surround", lambda p, b, per, m: real(p, b, per, None))
    full = _voronoi_cells(pts, box, periodic)
    key = lambda c: np.lexsort(np.column_stack([c["edges"], c["offset"]]).T)  # noqa: E731
    kf, kr = key(fast), key(full)
    np.testing.assert_array_equal(fast["edges"][kf], full["edges"][kr])
    np.testing.assert_array_equal(fast["offset"][kf], full["offset"][kr])
    np.testing.assert_allclose(fast["wall_area"][kf], full["wall_area"][kr], rtol=1e-10,
                               atol=1e-14)
    np.testing.assert_allclose(fast["volume"], full["volume"], rtol=1e-10)
    np.testing.assert_allclose(fast["outer_area"], full["outer_area"], rtol=1e-10, atol=1e-14)


def test_voronoi_periodic_is_translation_invariant():
    # shifting all generators on the torus gives the same cells (same areas, same walls)
    rng = np.random.default_rng(9)
    pts = rng.uniform(size=(40, 2))
    a = _voronoi_cells(pts, (1.0, 1.0), True)
    b = _voronoi_cells(np.mod(pts + [0.37, 0.81], 1.0), (1.0, 1.0), True)
    np.testing.assert_allclose(a["volume"], b["volume"], rtol=1e-10)
    assert sorted(np.round(a["wall_area"], 10)) == sorted(np.round(b["wall_area"], 10))


# ------------------------------------------------------------------------------------ methods

@pytest.mark.parametrize("net", [
    chain(5, [1.0, 2.0, 1.0, 3.0, 1.0]),
    chain(2, periodic=True),
    square_lattice(2, 3, periodic=True),
    hex_lattice(3, 3),
    voronoi_tissue(30, seed=4),
], ids=["chain", "chain-periodic-2", "square-periodic", "hex", "voronoi"])
def test_laplacian(net):
    rng = np.random.default_rng(0)
    c = rng.uniform(0.5, 2.0, net.n_walls)
    L = net.laplacian(c)
    assert isinstance(L, scipy.sparse.csr_matrix) and L.shape == (net.n_cells,) * 2
    np.testing.assert_allclose(np.asarray(L.sum(axis=1)).ravel(), 0, atol=1e-12)
    assert abs(L - L.T).max() == 0
    assert np.all(np.linalg.eigvalsh(L.toarray()) < 1e-12)
    # (L psi)_i = sum_j c_ij (psi_j - psi_i)
    psi = rng.normal(size=net.n_cells)
    i, j = net.edges[:, 0], net.edges[:, 1]
    flux = c * (psi[j] - psi[i])
    expected = np.zeros(net.n_cells)
    np.add.at(expected, i, flux)
    np.add.at(expected, j, -flux)
    np.testing.assert_allclose(L @ psi, expected, atol=1e-12)
    B = net.incidence()
    np.testing.assert_allclose((-B.T @ scipy.sparse.diags(c) @ B).toarray(), L.toarray(),
                               atol=1e-14)
    np.testing.assert_allclose(net.laplacian(2.0).toarray(),
                               net.laplacian(np.full(net.n_walls, 2.0)).toarray())


def test_laplacian_chain_values():
    L = chain(3).laplacian([1.0, 2.0]).toarray()
    np.testing.assert_array_equal(L, [[-1, 1, 0], [1, -3, 2], [0, 2, -2]])


def test_laplacian_self_image_walls_cancel():
    L = square_lattice(1, 1, periodic=True).laplacian(1.0)
    assert L.nnz == 0 and L.shape == (1, 1)


@pytest.mark.parametrize("bad, msg", [([1.0], "^conductance: expected shape"),
                                      ([1.0, -1.0], "^conductance: must be finite"),
                                      ([1.0, np.nan], "^conductance: must be finite")])
def test_laplacian_validation(bad, msg):
    with pytest.raises(ValueError, match=msg):
        chain(3).laplacian(bad)


def test_bond_vectors_periodic_direction():
    net = square_lattice(3, 1, spacing=1.0, periodic=True)
    bv = net.bond_vectors()
    # x walls: 0-1, 1-2 and the wrap 0 -> image of 2 at x = -0.5
    wrap = np.flatnonzero((net.edges[:, 0] == 0) & (net.edges[:, 1] == 2))
    np.testing.assert_allclose(bv[wrap], [[-1.0, 0.0]])
    assert net.offset[wrap].tolist() == [[-1, 0]]


# ------------------------------------------------------------------------------------ networkx

@pytest.mark.parametrize("net", [
    chain(4, [1.0, 2.0, 3.0, 4.0]),
    chain(3, periodic=True),
    chain(1, periodic=True),
    square_lattice(3, 2),
    square_lattice(2, 2, periodic=True),
    hex_lattice(3, 4, periodic=True),
    cubic_lattice(2, 2, 2, periodic=True),
    voronoi_tissue(25, seed=1),
    voronoi_tissue(25, seed=1, periodic=False),
], ids=lambda net: repr(net))
def test_networkx_round_trip(net):
    G = net.to_networkx()
    assert isinstance(G, networkx.Graph)
    assert G.number_of_nodes() == net.n_cells
    assert G.number_of_edges() == net.n_walls
    back = from_networkx(G)
    assert_same(net, back)


def test_to_networkx_attributes():
    net = square_lattice(2, 1, periodic=True)  # two walls between cells 0 and 1
    G = net.to_networkx()
    assert isinstance(G, networkx.MultiGraph)
    assert G.graph["periodic"] is True
    np.testing.assert_array_equal(G.graph["lattice_vectors"], [[2.0, 0.0], [0.0, 1.0]])
    assert G.nodes[1]["volume"] == 1.0
    assert G.nodes[1]["position"] == (1.5, 0.5)
    offsets = sorted(d["offset"] for u, v, d in G.edges(data=True) if {u, v} == {0, 1})
    assert offsets == [(-1, 0), (0, 0)]
    assert type(square_lattice(2, 2).to_networkx()) is networkx.Graph


def test_from_networkx_defaults_and_relabelling():
    G = networkx.Graph()
    G.add_node("c", volume=3.0, position=(2.0, 0.0))
    G.add_node("a", volume=1.0, position=(0.0, 0.0), outer_area=0.5)
    G.add_node("b", volume=2.0, position=(0.0, 1.0))
    G.add_edge("b", "a")
    G.add_edge("c", "a", wall_area=2.5, distance=7.0)
    # graph.edges lists c-a before a-b: sorted by their cells the walls come the other way
    with pytest.warns(UserWarning, match="walls are sorted by their two cells"):
        net = from_networkx(G)
    # nodes in sorted order: a -> 0, b -> 1, c -> 2
    np.testing.assert_array_equal(net.volume, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(net.outer_area, [0.5, 0.0, 0.0])
    np.testing.assert_array_equal(net.edges, [[0, 1], [0, 2]])
    np.testing.assert_array_equal(net.wall_area, [1.0, 2.5])
    np.testing.assert_array_equal(net.distance, [1.0, 7.0])
    assert not net.periodic and net.lattice_vectors is None


def test_from_networkx_periodic_offset_convention():
    # two cells on a ring of period 4: 0 at x=0.5, 1 at x=1.5; the wrap wall seen from 0 goes
    # to the image of 1 at 1.5 - 4 = -2.5
    G = networkx.MultiGraph(periodic=True, lattice_vectors=[[4.0]])
    G.add_node(0, volume=1.0, position=[0.5])
    G.add_node(1, volume=3.0, position=[1.5])
    G.add_edge(1, 0, offset=[0])
    G.add_edge(1, 0, offset=[-1])  # offset for the edge read from node 0 to node 1
    net = from_networkx(G)
    np.testing.assert_allclose(net.distance, [1.0, 3.0])
    np.testing.assert_allclose(net.bond_vectors()[:, 0], [1.0, -3.0])


def test_from_networkx_errors():
    G = networkx.Graph()
    G.add_node(0, position=(0.0,))
    with pytest.raises(ValueError, match="^volume: missing"):
        from_networkx(G)
    G = networkx.Graph()
    G.add_node(0, volume=1.0)
    with pytest.raises(ValueError, match="^position: missing"):
        from_networkx(G)
    with pytest.raises(ValueError, match="^network: has no cells"):
        from_networkx(networkx.Graph())
    G = networkx.Graph(periodic=True)
    G.add_node(0, volume=1.0, position=(0.0,))
    with pytest.raises(ValueError, match="^lattice_vectors: required"):
        from_networkx(G)
    G = networkx.Graph()
    G.add_node(0, volume=1.0, position=(0.0, 0.0))
    G.add_node(1, volume=1.0, position=(1.0,))
    with pytest.raises(ValueError, match="^position: expected 2 coordinates"):
        from_networkx(G)
    G = networkx.Graph()
    G.add_node(0, volume=1.0, position=(0.0,))
    G.add_node(1, volume=1.0, position=(1.0,))
    with pytest.raises(ValueError, match="^network: is disconnected \\(2 components\\)"):
        from_networkx(G)
    G.add_node(2, volume=-1.0, position=(2.0,))
    G.add_edges_from([(0, 1), (1, 2)])
    with pytest.raises(ValueError, match="^volume: must be finite and > 0 \\(got -1.0 at cell 2"):
        from_networkx(G)
    with pytest.raises(ValueError, match="^graph: must be undirected"):
        from_networkx(networkx.DiGraph())


# ------------------------------------------------------------------------------------ validation

def good():
    """A valid 3-cell 1D network as keyword arguments."""
    return dict(volume=[1.0, 1.0, 1.0], position=[[0.5], [1.5], [2.5]],
                edges=[[0, 1], [1, 2]], wall_area=[1.0, 1.0], distance=[1.0, 1.0],
                outer_area=[1.0, 0.0, 1.0])


def good_periodic():
    return dict(good(), edges=[[0, 1], [1, 2], [0, 2]], wall_area=[1.0] * 3,
                distance=[1.0] * 3, outer_area=None, periodic=True,
                lattice_vectors=[[3.0]], offset=[[0], [0], [-1]])


def test_good_networks_build():
    net = CellNetwork(**good())
    assert (net.n_cells, net.n_walls, net.dim) == (3, 2, 1)
    net = CellNetwork(**good_periodic())
    np.testing.assert_allclose(net.bond_vectors()[:, 0], [1.0, 1.0, -1.0])
    CellNetwork([1.0], [[0.0, 0.0]], [], [], [])  # one cell, no walls
    # a wall to the cell's own image is allowed when periodic (one cell per period)
    CellNetwork([1.0], [[0.0]], [[0, 0]], [1.0], [1.0], periodic=True,
                lattice_vectors=[[1.0]], offset=[[1]])


CASES = [
    ("volume", dict(volume=[1.0, np.nan, 1.0]),
     "^volume: must be finite and > 0 \\(got nan at cell 1\\)"),
    ("volume", dict(volume=[1.0, 0.0, 1.0]), "^volume: must be finite and > 0"),
    ("volume", dict(volume=[1.0, -2.0, 1.0]), "^volume: must be finite and > 0"),
    ("volume", dict(volume=[1.0, np.inf, 1.0]), "^volume: must be finite and > 0"),
    ("volume", dict(volume=[[1.0, 1.0, 1.0]]), "^volume: expected shape \\(n,\\), got \\(1, 3\\)"),
    ("empty", dict(volume=[], position=np.zeros((0, 1)), edges=[], wall_area=[], distance=[],
                   outer_area=None), "^network: has no cells"),
    ("position", dict(position=[0.5, 1.5, 2.5]), "^position: expected shape \\(3, dim\\)"),
    ("position", dict(position=[[0.5], [1.5]]), "^position: expected shape"),
    ("position", dict(position=[[0.5], [np.nan], [2.5]]), "^position: must be finite"),
    ("edges", dict(edges=[[0, 1, 2], [1, 2, 0]]), "^edges: expected shape \\(m, 2\\)"),
    ("edges", dict(edges=[[0, 1], [1, 3]]), "^edges: cell index out of range"),
    ("edges", dict(edges=[[0, 1], [-1, 2]]), "^edges: cell index out of range"),
    ("edges", dict(edges=[[0, 1], [1.5, 2]]), "^edges: must be integers"),
    ("edges", dict(edges=[[0, 1], [2, 2]]), "^edges: self-loop at wall 1"),
    ("edges", dict(edges=[[0, 1], [1, 0]]), "^edges: duplicate wall between cells 0 and 1"),
    ("wall_area", dict(wall_area=[1.0, 0.0]),
     "^wall_area: must be finite and > 0 \\(got 0.0 at wall 1\\)"),
    ("wall_area", dict(wall_area=[np.nan, 1.0]), "^wall_area: must be finite and > 0"),
    ("wall_area", dict(wall_area=[1.0]), "^wall_area: expected shape \\(2,\\), got \\(1,\\)"),
    ("distance", dict(distance=[1.0, -1.0]), "^distance: must be finite and > 0"),
    ("distance", dict(distance=[np.inf, 1.0]), "^distance: must be finite and > 0"),
    ("distance", dict(distance=[1.0, 1.0, 1.0]), "^distance: expected shape"),
    ("outer_area", dict(outer_area=[1.0, -0.1, 1.0]), "^outer_area: must be finite and >= 0"),
    ("outer_area", dict(outer_area=[1.0, np.nan, 1.0]), "^outer_area: must be finite and >= 0"),
    ("outer_area", dict(outer_area=[1.0, 1.0]), "^outer_area: expected shape \\(3,\\)"),
    ("disconnected", dict(volume=[1.0] * 5, position=np.arange(5.0)[:, None], outer_area=None),
     "^network: is disconnected \\(3 components\\)"),
    ("offset", dict(offset=[[0], [1]]), "^offset: must be zero when periodic is False"),
    ("lattice_vectors", dict(lattice_vectors=[[3.0]]), "^lattice_vectors: must be None"),
]


@pytest.mark.parametrize("name, change, msg", CASES,
                         ids=[f"{c[0]}-{k}" for k, c in enumerate(CASES)])
def test_validation(name, change, msg):
    with pytest.raises(ValueError, match=msg):
        CellNetwork(**dict(good(), **change))


PERIODIC_CASES = [
    ("lattice_vectors", dict(lattice_vectors=None), "^lattice_vectors: required"),
    ("lattice_vectors", dict(lattice_vectors=[[3.0, 0.0]]),
     "^lattice_vectors: expected shape \\(1, 1\\)"),
    ("lattice_vectors", dict(lattice_vectors=[[0.0]]), "^lattice_vectors: must be non-singular"),
    ("lattice_vectors", dict(lattice_vectors=[[np.nan]]), "^lattice_vectors: must be finite"),
    ("offset", dict(offset=[[0], [0]]), "^offset: expected shape \\(3, 1\\)"),
    ("offset", dict(offset=[[0], [0], [0.5]]), "^offset: must be integers"),
    ("edges", dict(edges=[[0, 1], [1, 2], [2, 2]], offset=[[0], [0], [0]]),
     "^edges: self-loop at wall 2 \\(cell 2 to itself with zero offset\\)"),
    # the same wall from the other side: (2, 0, +1) == (0, 2, -1)
    ("edges", dict(edges=[[0, 1], [2, 0], [0, 2]], offset=[[0], [1], [-1]]),
     "^edges: duplicate wall between cells 0 and 2 with offset \\[-1\\]"),
    ("edges", dict(edges=[[0, 1], [1, 2], [0, 2], [0, 0], [0, 0]], wall_area=[1.0] * 5,
                   distance=[1.0] * 5, offset=[[0], [0], [-1], [1], [-1]]),
     "^edges: duplicate wall between cells 0 and 0"),
]


@pytest.mark.parametrize("name, change, msg", PERIODIC_CASES,
                         ids=[f"{c[0]}-{k}" for k, c in enumerate(PERIODIC_CASES)])
def test_validation_periodic(name, change, msg):
    with pytest.raises(ValueError, match=msg):
        CellNetwork(**dict(good_periodic(), **change))


def test_parallel_walls_with_different_offsets_are_allowed():
    net = CellNetwork(**dict(good_periodic(), edges=[[0, 1], [1, 2], [2, 0]],
                             offset=[[0], [0], [1]]))
    assert net.n_walls == 3


BUILDER_CASES = [
    (chain, (0,), {}, "^n: must be an integer >= 1 \\(got 0\\)"),
    (chain, (2.5,), {}, "^n: must be an integer >= 1"),
    (chain, (True,), {}, "^n: must be an integer >= 1"),
    (chain, ("3",), {}, "^n: must be an integer >= 1"),
    (chain, (3, [1.0, 2.0]), {},
     "^cell_length: expected a scalar or shape \\(3,\\), got \\(2,\\)"),
    (chain, (3, [1.0, 0.0, 1.0]), {},
     "^cell_length: must be finite and > 0 \\(got 0.0 at cell 1\\)"),
    (chain, (3, np.nan), {}, "^cell_length: must be finite and > 0"),
    (square_lattice, (0, 3), {}, "^nx: must be an integer >= 1"),
    (square_lattice, (3, -1), {}, "^ny: must be an integer >= 1"),
    (square_lattice, (3, 3.0), {}, "^ny: must be an integer >= 1"),
    (square_lattice, (3, 3), dict(spacing=0.0), "^spacing: must be a finite number > 0"),
    (square_lattice, (3, 3), dict(spacing=np.inf), "^spacing: must be a finite number > 0"),
    (hex_lattice, (0, 2), {}, "^nx: must be an integer >= 1"),
    (hex_lattice, (2, 0), {}, "^ny: must be an integer >= 1"),
    (hex_lattice, (2, 2), dict(spacing=-1.0), "^spacing: must be a finite number > 0"),
    (hex_lattice, (2, 3), dict(periodic=True), "^ny: must be even when periodic \\(got 3\\)"),
    (cubic_lattice, (1, 1, 0), {}, "^nz: must be an integer >= 1"),
    (cubic_lattice, (1, 0.5, 1), {}, "^ny: must be an integer >= 1"),
    (cubic_lattice, (1, 1, 1), dict(spacing="a"), "^spacing: must be a finite number > 0"),
    (voronoi_tissue, (0,), {}, "^n_cells: must be an integer >= 1"),
    (voronoi_tissue, (10.5,), {}, "^n_cells: must be an integer >= 1"),
    (voronoi_tissue, (10,), dict(box=(1.0, 0.0)), "^box: must be two finite lengths > 0"),
    (voronoi_tissue, (10,), dict(box=(1.0, 1.0, 1.0, 1.0)),
     "^box: must be two finite lengths > 0"),
    (voronoi_tissue, (10,), dict(lloyd_iterations=-1),
     "^lloyd_iterations: must be an integer >= 0"),
    (voronoi_tissue, (10,), dict(lloyd_iterations=1.5), "^lloyd_iterations: must be an integer"),
    (voronoi_tissue, (10,), dict(seed=-3), "^seed: not a valid seed"),
]


@pytest.mark.parametrize("builder, args, kwargs, msg", BUILDER_CASES,
                         ids=[f"{c[0].__name__}-{k}" for k, c in enumerate(BUILDER_CASES)])
def test_builder_validation(builder, args, kwargs, msg):
    with pytest.raises(ValueError, match=msg):
        builder(*args, **kwargs)


def test_numpy_integer_sizes_accepted():
    net = square_lattice(np.int64(3), np.int32(2))
    assert net.n_cells == 6
