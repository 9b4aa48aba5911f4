"""The sparse LDL^T of the network stage matrix (cellnet._ldl) against dense references."""
import numpy as np
import pytest
import scipy.sparse as sp

import cellnet
from cellnet import _ldl
from cellnet import _reference as R


def stage_matrix_dense(edges, cond, s):
    n = s.size
    off = sp.coo_matrix((np.r_[cond, cond], (np.r_[edges[:, 0], edges[:, 1]],
                                             np.r_[edges[:, 1], edges[:, 0]])),
                        shape=(n, n)).toarray()
    return np.diag(s + off.sum(axis=1)) - off


NETWORKS = {
    "voronoi_periodic": lambda: cellnet.voronoi_tissue(150, box=(12.0, 12.0), seed=3),
    "voronoi_bounded": lambda: cellnet.voronoi_tissue(120, box=(11.0, 11.0), seed=4,
                                                      periodic=False),
    "square_periodic": lambda: cellnet.square_lattice(9, 8, periodic=True),
    "cubic": lambda: cellnet.cubic_lattice(5, 4, 6),
    "chain": lambda: cellnet.chain(40),
}


@pytest.mark.parametrize("name", sorted(NETWORKS))
@pytest.mark.parametrize("ordering", ["nested_dissection", "rcm", "natural"])
def test_factors_and_solve_match_dense_cholesky(name, ordering):
    net = NETWORKS[name]()
    rng = np.random.default_rng(7)
    edges = np.asarray(net.edges)
    edges = edges[edges[:, 0] != edges[:, 1]]  # a periodic self-wall is no off-diagonal
    cond = rng.uniform(0.5, 50.0, edges.shape[0])
    n = net.n_cells
    M = _ldl.StageMatrix(edges, cond, n, ordering=ordering)
    assert sorted(M.perm) == list(range(n))
    for scale in (1.0, 30.0):  # a second numeric factorisation on the same structure
        s = scale * rng.uniform(0.1, 2.0, n)
        assert M.factor(s) == -1
        A = stage_matrix_dense(edges, cond, s)
        Lref, Dref = R.ldl_factor_dense(A[np.ix_(M.perm, M.perm)])
        L = sp.csc_matrix((M.Lx, M.Li, M.Lp), shape=(n, n)).toarray() + np.eye(n)
        np.testing.assert_allclose(M.D, Dref, rtol=1e-12)
        np.testing.assert_allclose(L, Lref, rtol=1e-10, atol=1e-12)
        b = rng.standard_normal(n)
        np.testing.assert_allclose(M.solve(b), np.linalg.solve(A, b), rtol=1e-10,
                                   atol=1e-12 * np.abs(np.linalg.solve(A, b)).max())


def test_refactor_agrees_with_the_traversing_factorisation():
    """ldl_refactor (fixed pattern, no tree traversal) against ldl_numeric (QDLDL's form)."""
    net = cellnet.voronoi_tissue(300, box=(17.0, 17.0), seed=5)
    edges = np.asarray(net.edges)
    cond = np.asarray(net.wall_area) * 10.0
    M = _ldl.StageMatrix(edges, cond, net.n_cells)
    s = np.linspace(1.0, 3.0, net.n_cells)
    assert M.factor(s) == -1
    n = net.n_cells
    Lp, Li, Lx = np.empty(n + 1, np.int64), np.empty(M.Li.size, np.int64), np.empty(M.Lx.size)
    D, Dinv = np.empty(n), np.empty(n)
    bad = _ldl.ldl_numeric(n, M.Ap, M.Ai, M.Ax, Lp, Li, Lx, D, Dinv, M.Lnz, M.etree,
                           np.zeros(n, np.bool_), np.empty(3 * n, np.int64), np.zeros(n))
    assert bad == -1
    np.testing.assert_array_equal(Lp, M.Lp)
    A1 = sp.csc_matrix((Lx, Li, Lp), shape=(n, n)).toarray()
    A2 = sp.csc_matrix((M.Lx, M.Li, M.Lp), shape=(n, n)).toarray()
    np.testing.assert_allclose(A1, A2, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(D, M.D, rtol=1e-13)


def test_a_non_positive_pivot_is_reported():
    edges = np.array([[0, 1], [1, 2]])
    M = _ldl.StageMatrix(edges, np.ones(2), 3, ordering="natural")
    assert M.factor(np.array([1.0, -5.0, 1.0])) == 1
    assert np.all(M.fwork == 0.0)  # scratch left clean for the next factorisation
    assert M.factor(np.ones(3)) == -1


def test_nested_dissection_fills_less_than_a_band_ordering():
    net = cellnet.square_lattice(40, 40)
    nd = _ldl.StageMatrix(net.edges, np.ones(net.n_walls), net.n_cells)
    rcm = _ldl.StageMatrix(net.edges, np.ones(net.n_walls), net.n_cells, ordering="rcm")
    assert nd.fill < 0.6 * rcm.fill


def test_unknown_ordering_is_refused_by_name():
    with pytest.raises(ValueError, match="method"):
        _ldl.fill_reducing_order(sp.eye(4), method="amd")
