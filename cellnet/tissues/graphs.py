"""Networks from networkx graphs (:func:`from_networkx`); the inverse is
:meth:`cellnet.tissues.network.CellNetwork.to_networkx`."""

from __future__ import annotations

import numbers

import numpy as np

from .network import CellNetwork, _check_size, _check_values, _float_array

_EDGE_NAMES = ("wall_area", "distance", "offset", "wall", "kappa", "conductance")


def from_networkx(graph, *, dim=None, ignore=(), return_kappa=False):
    """Build a :class:`CellNetwork` from an undirected networkx graph.

    Parameters
    ----------
    graph : networkx.Graph or networkx.MultiGraph
        Nodes are cells, edges are walls (a MultiGraph may hold several walls between two
        cells of a periodic network). Nodes are relabelled ``0..n-1`` in ``sorted(graph.nodes)``
        order (so they must be mutually comparable). Attribute names:

        * node ``volume`` (required), ``[L]^dim``;
        * node ``position`` (required), a sequence of ``dim`` floats, ``[L]``;
        * node ``outer_area`` (default 0), ``[L]^(dim-1)``;
        * edge ``wall_area`` (default 1.0), ``[L]^(dim-1)``;
        * edge ``distance`` (default: the Euclidean distance between the positions, through
          the offset), ``[L]``;
        * edge ``offset`` (default zeros), ``dim`` integers for the edge read from the node
          that comes first in the sorted order to the other one (for a self-loop, as stored);
        * edge ``wall`` (optional): the wall's index. When every edge has one and they are
          ``0..m-1`` the walls are listed in that order; a partial or repeated set is an
          error. Without them the walls are sorted by their two node indices (parallel edges
          of a MultiGraph in ``graph.edges`` order), and a ``UserWarning`` says so when that
          differs from the order of ``graph.edges`` (an array of per-wall values kept in
          edge order would land on the wrong walls);
        * edge ``kappa`` (wall permeability per unit area, ``[L]/([T][P])``) or
          ``conductance`` (``kappa * wall_area``, ``[L]^dim/([T][P])``): per-wall values that
          travel with their walls, returned with ``return_kappa=True``;
        * graph ``periodic`` (default False), ``dim`` (optional, as the argument) and
          ``lattice_vectors`` (required when periodic, ignored otherwise).

        Any other edge attribute is refused by name (a misspelled ``area`` would otherwise
        leave every wall at area 1), unless listed in ``ignore``.
        :meth:`CellNetwork.to_networkx` writes exactly these names.
    dim : int, optional
        Spatial dimension. Positions with more coordinates are accepted only if the extra
        ones are zero on every node (dropped). Default: the graph's ``dim`` attribute, else
        the length of the positions, except that positions whose last coordinate is zero on
        every node are refused (a 2D network stored with ``z = 0`` would silently become 3D):
        pass ``dim`` then.
    ignore : sequence of str
        Edge attribute names to ignore.
    return_kappa : bool
        Also return the per-wall permeability from the edges' ``kappa`` or ``conductance``
        (every edge must carry one of them).

    Returns
    -------
    CellNetwork, or (CellNetwork, ndarray of shape (m,)) with ``return_kappa``
        Walls oriented from the smaller to the larger node index; the kappa array is in the
        network's wall order.
    """
    import networkx

    if not isinstance(graph, networkx.Graph):
        raise ValueError(f"graph: must be a networkx graph (got {type(graph).__name__})")
    if graph.is_directed():
        raise ValueError("graph: must be undirected")
    nodes, volume, outer, position, dim = _graph_nodes(graph, dim)
    periodic = bool(graph.graph.get("periodic", False))
    lattice = graph.graph.get("lattice_vectors", None)
    if periodic and lattice is None:
        raise ValueError("lattice_vectors: required when the graph attribute periodic is True")
    if not periodic:
        lattice = None
    rows = _graph_walls(graph, {u: k for k, u in enumerate(nodes)}, set(ignore), return_kappa)
    edges, wall_area, offset, distance = _wall_arrays(rows, position, dim, periodic, lattice)
    net = CellNetwork(volume, position, edges, wall_area, distance, outer_area=outer,
                      periodic=periodic, lattice_vectors=lattice, offset=offset)
    carried = [r[6] is not None or r[7] is not None for r in rows]
    if not return_kappa:
        if any(carried):
            raise ValueError("kappa: the graph's edges carry kappa or conductance; pass "
                             "return_kappa=True to receive them in the network's wall order")
        return net
    return net, _wall_kappa(rows, net.wall_area)


def _graph_nodes(graph, dim):
    """The nodes of a networkx graph in sorted order and their ``volume``, ``outer_area`` and
    ``position`` (n, dim) arrays, with the dimension (``dim``, else the graph's ``dim``
    attribute, else from the positions); see :func:`from_networkx`."""
    try:
        nodes = sorted(graph.nodes)
    except TypeError:
        raise ValueError("graph: node labels must be sortable") from None
    n = len(nodes)
    if n == 0:
        raise ValueError("network: has no cells")
    if dim is None:
        dim = graph.graph.get("dim", None)
    if dim is not None:
        dim = _check_size("dim", dim)
    volume = np.empty(n)
    outer = np.zeros(n)
    pos_list = []
    for k, u in enumerate(nodes):
        data = graph.nodes[u]
        if "volume" not in data:
            raise ValueError(f"volume: missing on node {u!r}")
        if "position" not in data:
            raise ValueError(f"position: missing on node {u!r}")
        for name, arr, default in (("volume", volume, None), ("outer_area", outer, 0.0)):
            try:
                arr[k] = data[name] if default is None else data.get(name, default)
            except (TypeError, ValueError):
                raise ValueError(f"{name}: must be a number (got {data.get(name)!r} on node "
                                 f"{u!r})") from None
        pos_list.append(np.atleast_1d(np.asarray(data["position"], dtype=np.float64)))
    ncoord = pos_list[0].shape[0]
    for k, p in enumerate(pos_list):
        if p.shape != (ncoord,):
            raise ValueError(f"position: expected {ncoord} coordinates on every node "
                             f"(got shape {p.shape} on node {nodes[k]!r})")
    position = np.array(pos_list).reshape(n, ncoord)
    if dim is None:
        if ncoord > 1 and n > 1 and not position[:, -1].any():
            raise ValueError(f"position: coordinate {ncoord - 1} is zero on every node; pass "
                             f"dim={ncoord - 1} to read a {ncoord - 1}D network (dropping it) "
                             f"or dim={ncoord} to keep it")
        dim = ncoord
    elif ncoord < dim:
        raise ValueError(f"position: {ncoord} coordinates on the nodes for dim={dim}")
    elif ncoord > dim:
        extra = position[:, dim:]
        if extra.any():
            k = int(np.argmax(extra.any(axis=1)))
            raise ValueError(f"position: dim={dim} but node {nodes[k]!r} has a non-zero "
                             f"coordinate beyond the first {dim} ({position[k].tolist()})")
        position = np.ascontiguousarray(position[:, :dim])
    return nodes, volume, outer, position, dim


def _graph_walls(graph, index, ignore, return_kappa):
    """One row ``(i, j, wall_area, distance, offset, wall, kappa, conductance, (u, v))`` per
    edge of ``graph`` (``i <= j`` node indices, missing values None), in the network's wall
    order: by the edges' ``wall`` index when they carry one, else sorted by ``(i, j)`` (with
    a ``UserWarning`` when that is not the order of ``graph.edges``, unless ``return_kappa``
    carries the per-wall values)."""
    import warnings

    rows = []
    for u, v, data in graph.edges(data=True):
        unknown = set(data) - set(_EDGE_NAMES) - ignore
        if unknown:
            name = sorted(unknown)[0]
            raise ValueError(f"{name}: unknown edge attribute (on the edge {u!r}-{v!r}); known "
                             f"are {', '.join(_EDGE_NAMES)} (pass ignore=[{name!r}] to skip "
                             f"it)")
        if "kappa" in data and "conductance" in data:
            raise ValueError(f"kappa: the edge {u!r}-{v!r} carries both kappa and conductance")
        iu, iv = index[u], index[v]
        if iu > iv:
            iu, iv = iv, iu
        rows.append((iu, iv, data.get("wall_area", 1.0), data.get("distance", None),
                     data.get("offset", None), data.get("wall", None),
                     data.get("kappa", None), data.get("conductance", None), (u, v)))
    m = len(rows)
    walls = [r[5] for r in rows]
    given = [w is not None for w in walls]
    if any(given):
        if not all(given) or not all(isinstance(w, numbers.Integral) for w in walls) \
                or sorted(walls) != list(range(m)):
            raise ValueError("wall: when given, every edge needs one and they must be the "
                             f"integers 0..{m - 1}, each once")
        return sorted(rows, key=lambda r: r[5])
    order = sorted(range(m), key=lambda b: (rows[b][0], rows[b][1]))  # stable
    if order != list(range(m)) and not return_kappa:
        # stacklevel 3: the caller of from_networkx
        warnings.warn("from_networkx: the walls are sorted by their two cells, which is not "
                      "the order of graph.edges; per-wall values kept in edge order would "
                      "land on the wrong walls (give each edge a 'wall' index, or carry "
                      "them on the edges as 'kappa' or 'conductance')", UserWarning,
                      stacklevel=3)
    return [rows[b] for b in order]


def _wall_arrays(rows, position, dim, periodic, lattice):
    """``(edges, wall_area, offset, distance)`` of the wall rows of :func:`_graph_walls`
    (distance: the given one, else through the offset between the positions)."""
    m = len(rows)
    edges = np.array([(r[0], r[1]) for r in rows], dtype=np.int64).reshape(m, 2)
    try:
        wall_area = np.array([r[2] for r in rows], dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("wall_area: must be numbers") from None
    offset = np.zeros((m, dim), dtype=np.int64)
    for b, r in enumerate(rows):
        if r[4] is not None:
            o = np.atleast_1d(np.asarray(r[4]))
            if o.shape != (dim,):
                raise ValueError(f"offset: expected {dim} integers on every edge "
                                 f"(got shape {o.shape} at wall {b})")
            if o.dtype.kind not in "iuf" or o.dtype.kind == "b" or np.any(o != np.round(o)):
                raise ValueError(f"offset: must be integers (got {r[4]!r} at wall {b})")
            offset[b] = o.astype(np.int64)
    distance = np.empty(m)
    need = [b for b, r in enumerate(rows) if r[3] is None]
    if need:
        need = np.array(need)
        bond = position[edges[need, 1]] - position[edges[need, 0]]
        if periodic:
            lv = _float_array("lattice_vectors", lattice, f"({dim}, {dim})", (dim, dim))
            bond = bond + offset[need] @ lv
        distance[need] = np.linalg.norm(bond, axis=1)
    for b, r in enumerate(rows):
        if r[3] is not None:
            try:
                distance[b] = r[3]
            except (TypeError, ValueError):
                raise ValueError(f"distance: must be a number (got {r[3]!r} at wall {b})") \
                    from None
    return edges, wall_area, offset, distance


def _wall_kappa(rows, wall_area):
    """The per-wall permeability from the rows' ``kappa`` or ``conductance / wall_area``."""
    kappa = np.empty(len(rows))
    for b, r in enumerate(rows):
        try:
            if r[6] is not None:
                kappa[b] = r[6]
            elif r[7] is not None:
                kappa[b] = float(r[7]) / wall_area[b]
            else:
                raise ValueError(f"kappa: missing on the edge {r[8][0]!r}-{r[8][1]!r} (give "
                                 f"every edge kappa or conductance)")
        except (TypeError, ValueError) as exc:
            if str(exc).startswith("kappa: missing"):
                raise
            raise ValueError(f"kappa: must be a number (on the edge {r[8][0]!r}-{r[8][1]!r})") \
                from None
    _check_values("kappa", kappa, "wall", positive=False)
    return kappa
