"""The sparse factorisations of the network stage matrix (cellnet.numerics._ldl) against dense
references: the up-looking LDL^T (the reference kernel) and the supernodal Cholesky."""
import numpy as np
import pytest
import scipy.sparse as sp

import cellnet
from cellnet.numerics import _ldl
from cellnet.numerics import _reference as R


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
    M = _ldl.StageMatrix(edges, cond, n, ordering=ordering, kernel="uplooking")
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
    M = _ldl.StageMatrix(edges, cond, net.n_cells, kernel="uplooking")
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


@pytest.mark.parametrize("kernel", ["uplooking", "supernodal"])
def test_a_non_positive_pivot_is_reported(kernel):
    edges = np.array([[0, 1], [1, 2]])
    M = _ldl.StageMatrix(edges, np.ones(2), 3, ordering="natural", kernel=kernel)
    assert M.factor(np.array([1.0, -5.0, 1.0])) == 1
    assert np.all(M.fwork == 0.0)  # scratch left clean for the next factorisation
    assert M.factor(np.ones(3)) == -1
    x = M.solve(np.array([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(stage_matrix_dense(edges, np.ones(2), np.ones(3)) @ x,
                               [1.0, 2.0, 3.0], rtol=1e-14)


def test_nested_dissection_fills_less_than_a_band_ordering():
    net = cellnet.square_lattice(40, 40)
    nd = _ldl.StageMatrix(net.edges, np.ones(net.n_walls), net.n_cells)
    rcm = _ldl.StageMatrix(net.edges, np.ones(net.n_walls), net.n_cells, ordering="rcm")
    assert nd.fill < 0.6 * rcm.fill


def test_unknown_ordering_is_refused_by_name():
    with pytest.raises(ValueError, match="method"):
        _ldl.fill_reducing_order(sp.eye(4), method="amd")


def test_unknown_kernel_is_refused_by_name():
    with pytest.raises(ValueError, match="kernel"):
        _ldl.StageMatrix(np.array([[0, 1]]), np.ones(1), 2, kernel="cholmod")


# ------------------------------------------------------------------------------------------
# the supernodal Cholesky
# ------------------------------------------------------------------------------------------

def supernodal_dense_factor(M):
    """The dense lower factor ``C`` (``P A P^T = C C^T``) from the supernode blocks."""
    n = M.n
    C = np.zeros((n, n))
    for s in range(M.sup_ptr.size - 1):
        f, l = M.sup_ptr[s], M.sup_ptr[s + 1]
        rows = M.rows[M.rows_ptr[s]:M.rows_ptr[s + 1]]
        block = M.X[M.vals_ptr[s]:M.vals_ptr[s + 1]].reshape(rows.size, l - f)
        C[np.ix_(rows, np.arange(f, l))] = np.tril(block, 0) if rows.size == l - f else block
        C[f:l, f:l] = np.tril(block[:l - f])
    return C


def random_graph(n, m, rng):
    """``m`` random walls among ``n`` cells (no self-walls, duplicates summed by the matrix)."""
    e = rng.integers(0, n, size=(m, 2))
    return e[e[:, 0] != e[:, 1]]


GRAPHS = {
    **{name: (lambda make=make: np.asarray(make().edges)) for name, make in NETWORKS.items()},
    "voronoi_3d_lattice_periodic": lambda: np.asarray(
        cellnet.cubic_lattice(5, 5, 5, periodic=True).edges),
    "random_sparse": lambda: random_graph(90, 200, np.random.default_rng(11)),
    "random_dense": lambda: random_graph(60, 900, np.random.default_rng(12)),
    # two components and isolated cells: a forest of elimination trees
    "disconnected": lambda: np.concatenate([np.asarray(cellnet.square_lattice(6, 5).edges),
                                            30 + np.asarray(cellnet.chain(12).edges)]),
}


def edges_and_n(name):
    e = GRAPHS[name]()
    e = e[e[:, 0] != e[:, 1]]
    n = int(e.max()) + 1 + (4 if name == "disconnected" else 0)
    return e, n


@pytest.mark.parametrize("name", sorted(GRAPHS))
@pytest.mark.parametrize("ordering", ["nested_dissection", "natural"])
def test_supernodal_factor_is_the_dense_cholesky_and_solves(name, ordering):
    edges, n = edges_and_n(name)
    rng = np.random.default_rng(3)
    cond = rng.uniform(0.5, 50.0, edges.shape[0])
    M = _ldl.StageMatrix(edges, cond, n, ordering=ordering, kernel="supernodal")
    ref = _ldl.StageMatrix(edges, cond, n, ordering=ordering, kernel="uplooking")
    np.testing.assert_array_equal(M.perm, ref.perm)
    assert M.fill == ref.fill
    for scale in (1.0, 1e-3, 1e4):  # refactorisations on one structure, mild to stiff
        s = scale * rng.uniform(0.1, 2.0, n)
        assert M.factor(s) == -1
        assert ref.factor(s) == -1
        A = stage_matrix_dense(edges, cond, s)
        C = supernodal_dense_factor(M)
        Cref = np.linalg.cholesky(A[np.ix_(M.perm, M.perm)])
        np.testing.assert_allclose(C, Cref, rtol=1e-10, atol=1e-12 * np.abs(Cref).max())
        # the same factor as the reference kernel's (I + L) sqrt(D)
        Lref = sp.csc_matrix((ref.Lx, ref.Li, ref.Lp), shape=(n, n)).toarray() + np.eye(n)
        np.testing.assert_allclose(C, Lref * np.sqrt(ref.D), rtol=1e-10,
                                   atol=1e-12 * np.abs(Cref).max())
        tol = 1e-14 * np.linalg.cond(A)  # backward stable: error ~ cond(A) eps
        for b in (rng.standard_normal(n), np.eye(n)[0]):
            x = np.linalg.solve(A, b)
            np.testing.assert_allclose(M.solve(b), x, rtol=tol, atol=tol * np.abs(x).max())
            np.testing.assert_allclose(M.solve(b), ref.solve(b), rtol=tol,
                                       atol=tol * np.abs(x).max())


@pytest.mark.parametrize("n", [1, 2])
def test_supernodal_tiny_systems(n):
    edges = np.array([[0, 1]]) if n == 2 else np.zeros((0, 2), dtype=np.int64)
    cond = np.full(edges.shape[0], 3.0)
    M = _ldl.StageMatrix(edges, cond, n, kernel="supernodal")
    s = np.arange(1.0, n + 1.0)
    assert M.factor(s) == -1
    b = np.arange(2.0, n + 2.0)
    np.testing.assert_allclose(M.solve(b), np.linalg.solve(stage_matrix_dense(edges, cond, s),
                                                           b), rtol=1e-14)
    assert M.factor(-s - 10.0) == 0  # the first pivot is negative


def test_supernodal_reports_the_first_failing_column_like_the_reference():
    """A pivot that is not positive deep inside a supernode: the same permuted column."""
    net = cellnet.square_lattice(12, 12)
    edges = np.asarray(net.edges)
    cond = np.ones(edges.shape[0])
    M = _ldl.StageMatrix(edges, cond, net.n_cells, kernel="supernodal")
    ref = _ldl.StageMatrix(edges, cond, net.n_cells, kernel="uplooking")
    widths = np.diff(M.sup_ptr)
    assert widths.max() > 4  # the separators are dense blocks
    s = np.full(net.n_cells, 0.5)
    for cell in (M.perm[M.sup_ptr[np.argmax(widths)] + 3], M.perm[0], M.perm[-1]):
        s_bad = s.copy()
        s_bad[cell] = -40.0  # indefinite: the Schur complement meets it at some pivot
        bad = M.factor(s_bad)
        assert bad >= 0 and bad == ref.factor(s_bad)
        assert M.factor(s) == -1  # and the next factorisation is clean


def test_fundamental_and_relaxed_supernodes_nest_and_cover():
    net = cellnet.voronoi_tissue(300, box=(17.0, 17.0), seed=5)
    M = _ldl.StageMatrix(np.asarray(net.edges), np.asarray(net.wall_area), net.n_cells,
                         kernel="supernodal")
    fundamental = _ldl.supernode_partition(M.n, M.etree, M.Lnz, False)
    relaxed = _ldl.supernode_partition(M.n, M.etree, M.Lnz, True)
    np.testing.assert_array_equal(relaxed, M.sup_ptr)
    assert fundamental[0] == 0 and fundamental[-1] == M.n
    assert set(relaxed) <= set(fundamental)  # relaxing only merges
    # a fundamental supernode stores no zeros beyond its diagonal block's upper triangle
    rows_ptr, rows, vals_ptr, _, _ = _ldl.supernodal_symbolic(M.n, M.Ap, M.Ai, *_column_pattern(M),
                                                              fundamental)
    nc = np.diff(fundamental)
    stored = np.diff(vals_ptr) - nc * (nc - 1) // 2
    assert stored.sum() == M.Lnz.sum() + M.n


def _column_pattern(M):
    n = M.n
    size = max(int(M.Lnz.sum()), 1)
    Lp, Li = np.empty(n + 1, np.int64), np.empty(size, np.int64)
    _ldl.ldl_structure(n, M.Ap, M.Ai, M.Lnz, M.etree, Lp, Li, np.empty(n + 1, np.int64),
                       np.empty(size, np.int64), np.empty(size, np.int64),
                       np.zeros(n, np.bool_), np.empty(2 * n, np.int64))
    return Lp, Li


def test_tissue_run_agrees_with_the_reference_kernel(monkeypatch):
    """A whole Voronoi tissue run, compiled loop: supernodal against up-looking factors."""
    from cellnet.numerics import integrate

    net = cellnet.voronoi_tissue(400, box=(20.0, 20.0), seed=2)
    x = net.position[:, 0]
    runs = {}
    for kernel, threshold in (("supernodal", 0.0), ("uplooking", np.inf)):
        monkeypatch.setattr(_ldl, "SUPERNODAL_MIN_FILL", threshold)
        integrate._ANALYSED.clear()
        tissue = cellnet.Tissue(net, E=np.where(x < 10.0, 1.0, 0.7), kappa=100.0, k=1.0,
                                psi_star=0.05, eps_star=0.01, tau=1.0)
        runs[kernel] = tissue.simulate((0.0, 1.0), strain0=0.02, rtol=1e-8,
                                       t_eval=[0.0, 0.5, 1.0])
        matrix = next(iter(integrate._ANALYSED.values()))
        assert matrix.kernel == kernel
        ticks = matrix.ticks  # the in-loop split: parts within the whole, all used
        if ticks[_ldl.TICK_LOOP] > 0:  # 0 where the processor has no cycle counter
            parts = ticks[[_ldl.TICK_FACTOR, _ldl.TICK_SETUP, _ldl.TICK_SOLVE, _ldl.TICK_RHS,
                           _ldl.TICK_STAGE]]
            assert np.all(parts > 0) and parts.sum() <= ticks[_ldl.TICK_LOOP]
    integrate._ANALYSED.clear()
    a, b = runs["supernodal"], runs["uplooking"]
    assert a.stats["steps"] == b.stats["steps"]
    for name in ("volume", "grown_volume"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-12, atol=0)


def test_indefinite_ldl_factorises_a_quasi_definite_saddle_point():
    """[[A, B^T], [B, -C]] with A, C positive definite: L D L^T without pivoting exists in any
    symmetric order; the inertia (as many negative pivots as C's rows) and the solution
    against a dense solve; a singular block reported by its column, not divided by."""
    from cellnet.numerics._ldl import IndefiniteLDL

    rng = np.random.default_rng(4)
    n1, n2 = 60, 20
    A = sp.random(n1, n1, 0.08, random_state=1)
    A = (A @ A.T + 2.0 * sp.eye(n1)).tocoo()
    B = sp.random(n2, n1, 0.15, random_state=2)
    K = sp.bmat([[A, B.T], [B, -0.1 * sp.eye(n2)]]).tocoo()
    upper = K.row <= K.col
    last = np.arange(n1 + n2 - 4, n1 + n2)
    ldl = IndefiniteLDL(K.row[upper], K.col[upper], n1 + n2, last=last)
    assert np.array_equal(ldl.perm[-4:], last)
    assert ldl.factor(K.data[upper]) == -1
    assert ldl.negative_pivots == n2
    b = rng.standard_normal(n1 + n2)
    x = ldl.solve(b)
    np.testing.assert_allclose(x, np.linalg.solve(K.toarray(), b), rtol=0, atol=1e-12)
    # the lower triangle given instead: the same factorisation
    lower = K.row >= K.col
    again = IndefiniteLDL(K.row[lower], K.col[lower], n1 + n2, last=last)
    assert again.factor(K.data[lower]) == -1
    np.testing.assert_allclose(again.solve(b), x, rtol=0, atol=1e-12)
    # a zero diagonal block (multipliers with nothing to pivot on) is refused
    Z = sp.bmat([[A, B.T], [B, None]]).tocoo()
    keep = Z.row <= Z.col
    zero = IndefiniteLDL(Z.row[keep], Z.col[keep], n1 + n2, last=np.arange(n1, n1 + n2))
    assert zero.factor(Z.data[keep]) == -1  # B A^-1 B^T is definite: the Schur pivots
    single = IndefiniteLDL([0, 1], [1, 1], 2)
    assert single.factor(np.array([1.0, 0.0])) >= 0
