"""Getting a network in from networkx: per-wall values on the edges, the wall order rule,
unknown attributes refused by name, the dimension explicit or checked."""
import warnings

import networkx
import numpy as np
import pytest

import cellnet
from homogenisation import effective_permeability


def throat_graph(n=12, seed=0, z=False):
    """A random cubic-ish pore network built throat by throat (edges not in sorted order)."""
    rng = np.random.default_rng(seed)
    G = networkx.Graph()
    for k in range(n):
        p = (k % 4 + 0.5, k // 4 + 0.5) + ((0.0,) if z else ())
        G.add_node(k, volume=1.0, position=p)
    throats = [(a, b) for a in range(n) for b in range(a + 1, n)
               if abs(a % 4 - b % 4) + abs(a // 4 - b // 4) == 1]
    rng.shuffle(throats)
    kappa = rng.lognormal(0.0, 0.5, len(throats))
    for (a, b), k in zip(throats, kappa):
        G.add_edge(b, a, kappa=k)
    return G, throats, kappa


def test_kappa_travels_with_its_wall():
    G, throats, kappa = throat_graph()
    net, kap = cellnet.from_networkx(G, return_kappa=True)
    # each wall's kappa is the one of its throat, whatever the order
    lookup = {tuple(sorted(t)): k for t, k in zip(throats, kappa)}
    np.testing.assert_array_equal(kap, [lookup[tuple(e)] for e in net.edges.tolist()])
    # conductance = kappa * area is accepted too
    H = G.copy()
    for u, v, d in H.edges(data=True):
        d["wall_area"] = 2.0
        d["conductance"] = 2.0 * d.pop("kappa")
    net2, kap2 = cellnet.from_networkx(H, return_kappa=True)
    np.testing.assert_allclose(kap2, kap, rtol=1e-15)


def test_kappa_on_edges_is_not_dropped_silently():
    G, _, _ = throat_graph()
    # (the walls' order differs from graph.edges: warned before the refusal)
    with pytest.raises(ValueError, match="^kappa: the graph's edges carry kappa"), \
            pytest.warns(UserWarning, match="walls are sorted by their two cells"):
        cellnet.from_networkx(G)
    u, v = next(iter(G.edges))
    del G.edges[u, v]["kappa"]
    with pytest.raises(ValueError, match="^kappa: missing on the edge"):
        cellnet.from_networkx(G, return_kappa=True)


def test_resorting_warns_and_wall_index_keeps_the_order():
    G, throats, kappa = throat_graph()
    for u, v, d in G.edges(data=True):
        del d["kappa"]
    with pytest.warns(UserWarning, match="walls are sorted by their two cells"):
        net = cellnet.from_networkx(G)
    # with a wall index the throat order is kept and no warning is given
    for w, (a, b) in enumerate(throats):
        G.edges[a, b]["wall"] = w
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ordered = cellnet.from_networkx(G)
    np.testing.assert_array_equal(ordered.edges, np.sort(np.array(throats), axis=1))
    # the throat-ordered kappa array now sits on the right walls: the same conductance
    # matrix as with kappa carried on the edges
    H, _, _ = throat_graph()
    carried, kap = cellnet.from_networkx(H, return_kappa=True)
    diff = ordered.laplacian(kappa * ordered.wall_area) - carried.laplacian(kap)
    assert abs(diff).max() < 1e-15
    assert net.n_walls == ordered.n_walls
    G.edges[throats[0]]["wall"] = 1
    with pytest.raises(ValueError, match="^wall: when given"):
        cellnet.from_networkx(G)


def test_unknown_edge_attribute_refused_by_name():
    G, _, _ = throat_graph()
    for u, v, d in G.edges(data=True):
        del d["kappa"]
    u, v = next(iter(G.edges))
    G.edges[u, v]["area"] = 3.0
    with pytest.raises(ValueError, match="^area: unknown edge attribute"):
        cellnet.from_networkx(G)
    with pytest.warns(UserWarning):
        net = cellnet.from_networkx(G, ignore=["area"])
    np.testing.assert_array_equal(net.wall_area, 1.0)


def test_dimension_explicit_or_checked():
    G, _, _ = throat_graph(z=True)
    for u, v, d in G.edges(data=True):
        del d["kappa"]
    with pytest.raises(ValueError, match="^position: coordinate 2 is zero on every node"):
        cellnet.from_networkx(G)
    with pytest.warns(UserWarning):
        net2 = cellnet.from_networkx(G, dim=2)
    with pytest.warns(UserWarning):
        net3 = cellnet.from_networkx(G, dim=3)
    assert net2.dim == 2 and net3.dim == 3
    G.nodes[0]["position"] = (0.5, 0.5, 1.0)
    with pytest.raises(ValueError, match="^position: dim=2 but node 0 has a non-zero"):
        cellnet.from_networkx(G, dim=2)
    # the round trip carries dim: a layer of a 3D lattice stays 3D
    net = cellnet.square_lattice(3, 3)
    back = cellnet.from_networkx(net.to_networkx())
    assert back.dim == 2
