"""Algebraic-multigrid-preconditioned conjugate gradients for the stage matrix, compiled.

On large 3D networks the sparse LDL^T of the Rosenbrock stage matrix ``A = diag(s) - L``
(``L`` the conductance Laplacian) fills in too much; conjugate gradients preconditioned by
one V-cycle of smoothed-aggregation algebraic multigrid cost O(n) per solve instead. The
work splits as:

1. **hierarchy** (pyamg, in Python, rarely): the aggregation and the smoothed prolongators
   ``P_l`` of ``A`` for a reference shift ``s_ref`` (:class:`Hierarchy`). Since the coarse
   operators are Galerkin products ``P^T A P`` and ``A`` is linear in ``s``, each coarse level
   is stored as two parts on one pattern, ``A_l = L_l + S_l`` with ``L_l`` the Galerkin product
   of the Laplacian and ``S_l`` that of ``diag(s_ref)``;
2. **update** (compiled, every step, :func:`amg_update`): the fine level gets the step's exact
   diagonal, every coarse level ``L_l + c S_l`` with ``c = sum(s) / sum(s_ref)`` (exact
   Galerkin whenever ``s`` is a multiple of ``s_ref``; the diagonal shift follows
   ``sigma = 1/(h gamma)``, mostly a common factor), and the coarsest level is factorised
   densely (Cholesky);
3. **solves** (compiled, every stage, :func:`pcg`): CG preconditioned by one V-cycle with one
   symmetric Gauss-Seidel sweep (forward then backward) before and after each coarse
   correction, which keeps the preconditioner symmetric positive definite whatever the
   coarse operators are.

The hierarchy is rebuilt only when ``c`` leaves ``[1/drift, drift]`` (the caller's rule: the
time loop returns a status, Python rebuilds and resumes).

Cell order: the hierarchy works on the cells renumbered by reverse Cuthill-McKee
(``order``, the last of :attr:`Hierarchy.arrays`); :func:`pcg` takes and returns vectors in
the caller's numbering and permutes them itself. Voronoi tissues number their cells in the
random order of their seeds, so the neighbours of a cell lie anywhere in memory; in the
bandwidth-reducing order the Gauss-Seidel sweeps and products read nearby entries, and the
sweeps, which follow the order, also smooth better. Measured side by side on a 3D Voronoi
tissue of 10^5 cells (idle 2-core machine): 24 ms instead of 35 ms per CG iteration and 10
instead of 12 iterations (1.7x per solve); at 10^4 cells the iteration costs the same (it
fits in cache) and 8 instead of 10 iterations are needed.

Stopping rule and water balance: see :func:`pcg`.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit

from ._ldl import fill_reducing_order

FASTMATH = {"reassoc", "contract", "arcp", "nsz"}

#: pyamg's coarsest level is at most this many unknowns: it is refactorised densely every step
#: (a 100 x 100 Cholesky is ~0.1 ms), so it is kept small.
MAX_COARSE = 100


def _csr(m):
    m = sp.csr_matrix(m)
    m.sum_duplicates()
    m.sort_indices()
    return m


def _on_pattern(m, pattern):
    """Values of ``m`` at the nonzeros of ``pattern`` (both CSR, ``m``'s pattern inside it)."""
    coo = pattern.tocoo()
    return np.asarray(m[coo.row, coo.col]).ravel()


def laplacian_parts(edges, cond, n):
    """``-L`` (degree on the diagonal, ``-c`` off it) as sorted CSR, and the diagonal's positions."""
    i, j = edges[:, 0], edges[:, 1]
    off = sp.coo_matrix((np.concatenate([cond, cond]), (np.concatenate([i, j]),
                                                        np.concatenate([j, i]))), shape=(n, n))
    off = _csr(off)
    degree = np.asarray(off.sum(axis=1)).ravel()
    neg_lap = _csr(sp.diags(degree + 1.0) - off)  # +1: a stored diagonal in every row
    neg_lap.setdiag(degree)
    return neg_lap, degree


def _diag_positions(m):
    """Index into ``m.data`` of each row's diagonal entry (``m`` CSR with sorted indices)."""
    rows = np.repeat(np.arange(m.shape[0]), np.diff(m.indptr))
    pos = np.flatnonzero(m.indices == rows)
    if pos.size != m.shape[0]:
        raise ValueError("amg: a level has no stored diagonal entry")
    return pos.astype(np.int64)


class Hierarchy:
    """A smoothed-aggregation hierarchy of ``diag(s_ref) - L`` flattened for the compiled V-cycle.

    Parameters
    ----------
    edges : (m, 2) int array
        Cell pairs sharing a wall.
    cond : (m,) array
        Wall conductances (volume / (time pressure)).
    n : int
        Number of cells.
    s_ref : (n,) array
        Positive diagonal shift the hierarchy is built for (volume / (time pressure)).

    All arrays of the hierarchy are in the reverse Cuthill-McKee numbering of the cells
    (``order[k]`` is the cell of row ``k``) except the vectors :func:`pcg` and
    :func:`amg_update` take, which are in the caller's.

    Attributes
    ----------
    arrays : tuple
        What :func:`amg_update` and :func:`pcg` take, in their order (``lv_n`` ... ``order``).
    levels : int
        Number of levels.
    complexity : float
        Operator complexity: stored nonzeros of all levels over those of the fine level.
    """

    def __init__(self, edges, cond, n, s_ref):
        import pyamg

        s_ref = np.asarray(s_ref, dtype=np.float64)
        if s_ref.shape != (n,) or not np.all(s_ref > 0):
            raise ValueError("s_ref: expected n positive shifts")
        edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        order = cell_order(edges, n)
        rank = np.empty(n, dtype=np.int64)
        rank[order] = np.arange(n)
        edges, s_ref = rank[edges], s_ref[order]
        neg_lap, degree = laplacian_parts(edges, np.asarray(cond, float), n)
        A0 = neg_lap.copy()
        A0.data[_diag_positions(A0)] += s_ref
        # 'local' (Gershgorin) weighting of the prolongation smoother: pyamg's default
        # estimates a spectral radius from a random start vector, so two builds would differ
        ml = pyamg.smoothed_aggregation_solver(
            A0, symmetry="symmetric", max_coarse=MAX_COARSE,
            smooth=("jacobi", {"omega": 4.0 / 3.0, "weighting": "local"}))
        Ps = [_csr(lvl.P) for lvl in ml.levels[:-1]]
        Ls, Ss = [neg_lap], [_csr(sp.diags(s_ref))]
        pats = [A0]
        for P in Ps:
            R = _csr(P.T)
            Lc = _csr(R @ Ls[-1] @ P)
            Sc = _csr(R @ Ss[-1] @ P)
            pat = _csr(abs(Lc) + abs(Sc) + sp.eye(P.shape[1]))  # no cancellation in the pattern
            Ls.append(Lc)
            Ss.append(Sc)
            pats.append(pat)
        self.levels = len(pats)
        self.s_ref_sum = float(s_ref.sum())
        lv_n = np.array([p.shape[0] for p in pats], dtype=np.int64)
        a_ip = np.zeros(self.levels + 1, dtype=np.int64)
        a_dat = np.zeros(self.levels + 1, dtype=np.int64)
        v_off = np.zeros(self.levels + 1, dtype=np.int64)
        for l, p in enumerate(pats):
            a_ip[l + 1] = a_ip[l] + p.shape[0] + 1
            a_dat[l + 1] = a_dat[l] + p.nnz
            v_off[l + 1] = v_off[l] + p.shape[0]
        A_ptr = np.concatenate([p.indptr.astype(np.int64) for p in pats])
        A_ind = np.concatenate([p.indices.astype(np.int64) for p in pats])
        A_L = np.concatenate([neg_lap.data] + [_on_pattern(Ls[l], pats[l])
                                               for l in range(1, self.levels)])
        A_S = np.concatenate([np.zeros(neg_lap.nnz)] + [_on_pattern(Ss[l], pats[l])
                                                        for l in range(1, self.levels)])
        A_diag = np.concatenate([_diag_positions(p) for p in pats])
        A_dat = A_L + A_S
        A_dat[A_diag[:n]] += s_ref
        p_ip = np.zeros(self.levels, dtype=np.int64)
        p_dat = np.zeros(self.levels, dtype=np.int64)
        for l, P in enumerate(Ps):
            p_ip[l + 1] = p_ip[l] + P.shape[0] + 1
            p_dat[l + 1] = p_dat[l] + P.nnz
        if Ps:
            P_ptr = np.concatenate([P.indptr.astype(np.int64) for P in Ps])
            P_ind = np.concatenate([P.indices.astype(np.int64) for P in Ps])
            P_dat = np.concatenate([P.data.astype(np.float64) for P in Ps])
        else:
            P_ptr, P_ind, P_dat = (np.zeros(1, np.int64), np.zeros(1, np.int64),
                                   np.zeros(1))
        nc = int(lv_n[-1])
        self.complexity = float(a_dat[-1] / a_dat[1])
        self.arrays = (lv_n, a_ip, a_dat, A_ptr, A_ind, A_dat, A_L, A_S, A_diag, degree,
                       p_ip, p_dat, P_ptr, P_ind, P_dat, v_off, np.empty(v_off[-1]),
                       np.empty(v_off[-1]), np.empty(v_off[-1]), np.empty((nc, nc)), order)
        self.n = n

    def update(self, s):
        """Set the operators for the shift ``s`` (:func:`amg_update`); False if not SPD."""
        return amg_update(np.asarray(s, dtype=np.float64),
                          float(np.sum(s)) / self.s_ref_sum, *self.arrays)

    def solve(self, b, tol, maxiter=100):
        """``A^{-1} b`` by :func:`pcg` to ``max|r| <= tol``: ``(x, iterations)``, -1 if not converged."""
        n = self.n
        x = np.empty(n)
        work = np.empty((6, n))
        it = pcg(np.asarray(b, dtype=np.float64), x, float(tol), int(maxiter), work,
                 *self.arrays)
        return x, it


def cell_order(edges, n):
    """Reverse Cuthill-McKee order of the cells (:func:`cellnet.numerics._ldl.fill_reducing_order`):
    ``order[k]`` is the cell numbered ``k``, so that cells sharing a wall get nearby numbers."""
    adjacency = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return fill_reducing_order(adjacency, "rcm")


@njit(cache=True)
def _cholesky(a):
    """In-place lower Cholesky of a dense SPD matrix; False if a pivot is not positive."""
    m = a.shape[0]
    for j in range(m):
        d = a[j, j]
        for k in range(j):
            d -= a[j, k] * a[j, k]
        if not d > 0.0:
            return False
        d = np.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, m):
            v = a[i, j]
            for k in range(j):
                v -= a[i, k] * a[j, k]
            a[i, j] = v / d
    return True


@njit(cache=True)
def amg_update(s, c, lv_n, a_ip, a_dat, A_ptr, A_ind, A_dat, A_L, A_S, A_diag, degree,
               p_ip, p_dat, P_ptr, P_ind, P_dat, v_off, X, Bv, Rv, chol, order):
    """The hierarchy's operators for the diagonal shift ``s`` of this step (``s`` in the
    caller's numbering of the cells).

    Fine level: ``A_0 = diag(s) - L`` exactly. Coarse levels: ``L_l + c S_l`` (``c`` the
    shift's drift factor ``sum(s)/sum(s_ref)``). The coarsest level is factorised (dense
    Cholesky into ``chol``). Returns False when that factorisation fails (not SPD).
    """
    n = lv_n[0]
    for i in range(n):
        A_dat[A_diag[i]] = degree[i] + s[order[i]]
    for k in range(a_dat[1], a_dat[lv_n.size]):
        A_dat[k] = A_L[k] + c * A_S[k]
    last = lv_n.size - 1
    nc = lv_n[last]
    base = a_dat[last]
    ip0 = a_ip[last]
    for i in range(nc):
        for j in range(nc):
            chol[i, j] = 0.0
        for k in range(A_ptr[ip0 + i], A_ptr[ip0 + i + 1]):
            chol[i, A_ind[base + k]] = A_dat[base + k]
    return _cholesky(chol)


@njit(cache=True, fastmath=FASTMATH)
def _gauss_seidel(ptr, ind, dat, diag, x, b, forward):
    """One Gauss-Seidel sweep on ``A x = b`` (CSR rows ``ptr, ind, dat``; ``diag`` positions)."""
    m = x.size
    for k in range(m):
        i = k if forward else m - 1 - k
        acc = b[i]
        for p in range(ptr[i], ptr[i + 1]):
            acc -= dat[p] * x[ind[p]]
        x[i] += acc / dat[diag[i]]


@njit(cache=True, fastmath=FASTMATH)
def _residual(ptr, ind, dat, x, b, r):
    for i in range(x.size):
        acc = b[i]
        for p in range(ptr[i], ptr[i + 1]):
            acc -= dat[p] * x[ind[p]]
        r[i] = acc


@njit(cache=True)
def vcycle(b, z, lv_n, a_ip, a_dat, A_ptr, A_ind, A_dat, A_L, A_S, A_diag, degree,
           p_ip, p_dat, P_ptr, P_ind, P_dat, v_off, X, Bv, Rv, chol):
    """``z = B b``, one V-cycle from a zero guess (symmetric positive definite ``B``;
    ``b`` and ``z`` in the hierarchy's numbering)."""
    nl = lv_n.size
    Bv[:lv_n[0]] = b
    for l in range(nl - 1):
        m = lv_n[l]
        vo = v_off[l]
        ptr = A_ptr[a_ip[l]:a_ip[l + 1]]
        ind = A_ind[a_dat[l]:a_dat[l + 1]]
        dat = A_dat[a_dat[l]:a_dat[l + 1]]
        dg = A_diag[vo:vo + m]
        x = X[vo:vo + m]
        bl = Bv[vo:vo + m]
        r = Rv[vo:vo + m]
        x[:] = 0.0
        _gauss_seidel(ptr, ind, dat, dg, x, bl, True)
        _gauss_seidel(ptr, ind, dat, dg, x, bl, False)
        _residual(ptr, ind, dat, x, bl, r)
        # restrict: b_{l+1} = P^T r
        mc = lv_n[l + 1]
        bc = Bv[v_off[l + 1]:v_off[l + 1] + mc]
        bc[:] = 0.0
        pp = P_ptr[p_ip[l]:p_ip[l + 1]]
        pi = P_ind[p_dat[l]:p_dat[l + 1]]
        pd = P_dat[p_dat[l]:p_dat[l + 1]]
        for i in range(m):
            ri = r[i]
            for k in range(pp[i], pp[i + 1]):
                bc[pi[k]] += pd[k] * ri
    # coarsest: dense Cholesky solve
    last = nl - 1
    mc = lv_n[last]
    vo = v_off[last]
    for i in range(mc):
        v = Bv[vo + i]
        for k in range(i):
            v -= chol[i, k] * X[vo + k]
        X[vo + i] = v / chol[i, i]
    for i in range(mc - 1, -1, -1):
        v = X[vo + i]
        for k in range(i + 1, mc):
            v -= chol[k, i] * X[vo + k]
        X[vo + i] = v / chol[i, i]
    for l in range(nl - 2, -1, -1):
        m = lv_n[l]
        vo = v_off[l]
        x = X[vo:vo + m]
        xc = X[v_off[l + 1]:v_off[l + 1] + lv_n[l + 1]]
        pp = P_ptr[p_ip[l]:p_ip[l + 1]]
        pi = P_ind[p_dat[l]:p_dat[l + 1]]
        pd = P_dat[p_dat[l]:p_dat[l + 1]]
        for i in range(m):
            acc = 0.0
            for k in range(pp[i], pp[i + 1]):
                acc += pd[k] * xc[pi[k]]
            x[i] += acc
        ptr = A_ptr[a_ip[l]:a_ip[l + 1]]
        ind = A_ind[a_dat[l]:a_dat[l + 1]]
        dat = A_dat[a_dat[l]:a_dat[l + 1]]
        dg = A_diag[vo:vo + m]
        bl = Bv[vo:vo + m]
        _gauss_seidel(ptr, ind, dat, dg, x, bl, True)
        _gauss_seidel(ptr, ind, dat, dg, x, bl, False)
    z[:] = X[:lv_n[0]]


@njit(cache=True, fastmath=FASTMATH)
def _dot(a, b):
    acc = 0.0
    for i in range(a.size):
        acc += a[i] * b[i]
    return acc


@njit(cache=True, fastmath=FASTMATH)
def _max_abs(a):
    m = 0.0
    for i in range(a.size):
        v = abs(a[i])
        if v > m:
            m = v
    return m


@njit(cache=True)
def pcg(b, x, tol, maxiter, work, lv_n, a_ip, a_dat, A_ptr, A_ind, A_dat, A_L, A_S, A_diag,
        degree, p_ip, p_dat, P_ptr, P_ind, P_dat, v_off, X, Bv, Rv, chol, order):
    """Solve ``A x = b`` (the fine level of the hierarchy) by V-cycle-preconditioned CG.

    Stops when ``max_i |r_i| <= tol`` (``r = b - A x``, the recursive residual), from a zero
    guess. Then the true residual is computed once and ``x`` is shifted by the constant
    ``sum(r) / sum(s)``, which makes ``sum(b - A x)`` vanish to round-off: since the Laplacian's
    columns sum to zero, ``sum(A x) = sum(s x)``, and the sum of the residual is exactly the
    water a stage solve would create or lose, so the network's water balance stays at
    round-off whatever ``tol`` is. The shift is at most ``max|r| / mean(s)``, within the
    solve's error bound (below).

    Error bound: ``A = diag(s) + (-L)`` is strictly diagonally dominant by ``s`` (an M-matrix),
    so ``max|x - x*| <= max|r| / min(s)``; the caller picks ``tol`` from it.

    ``b`` and ``x`` are in the caller's numbering of the cells; the iteration runs in the
    hierarchy's (``order``). ``work`` is (6, n) scratch. Returns the number of iterations, or
    -1 if ``maxiter`` was reached (``x`` then holds the last iterate).
    """
    n = b.size
    r = work[0]
    z = work[1]
    p = work[2]
    q = work[3]
    xo = work[4]  # x and b in the hierarchy's numbering
    bo = work[5]
    ptr = A_ptr[a_ip[0]:a_ip[1]]
    ind = A_ind[a_dat[0]:a_dat[1]]
    dat = A_dat[a_dat[0]:a_dat[1]]
    for i in range(n):
        xo[i] = 0.0
        bo[i] = b[order[i]]
        r[i] = bo[i]
    it = 0
    if _max_abs(r) > tol:
        vcycle(r, z, lv_n, a_ip, a_dat, A_ptr, A_ind, A_dat, A_L, A_S, A_diag, degree,
               p_ip, p_dat, P_ptr, P_ind, P_dat, v_off, X, Bv, Rv, chol)
        for i in range(n):
            p[i] = z[i]
        rz = _dot(r, z)
        converged = False
        while it < maxiter:
            it += 1
            for i in range(n):
                acc = 0.0
                for k in range(ptr[i], ptr[i + 1]):
                    acc += dat[k] * p[ind[k]]
                q[i] = acc
            alpha = rz / _dot(p, q)
            for i in range(n):
                xo[i] += alpha * p[i]
                r[i] -= alpha * q[i]
            if _max_abs(r) <= tol:
                converged = True
                break
            vcycle(r, z, lv_n, a_ip, a_dat, A_ptr, A_ind, A_dat, A_L, A_S, A_diag, degree,
                   p_ip, p_dat, P_ptr, P_ind, P_dat, v_off, X, Bv, Rv, chol)
            rz_new = _dot(r, z)
            beta = rz_new / rz
            rz = rz_new
            for i in range(n):
                p[i] = z[i] + beta * p[i]
        if not converged:
            for i in range(n):
                x[order[i]] = xo[i]
            return -1
    # water: make the residual sum vanish (see the docstring)
    _residual(ptr, ind, dat, xo, bo, r)
    rsum = 0.0
    ssum = 0.0
    for i in range(n):
        rsum += r[i]
        ssum += dat[A_diag[i]] - degree[i]
    shift = rsum / ssum
    for i in range(n):
        x[order[i]] = xo[i] + shift
    return it
