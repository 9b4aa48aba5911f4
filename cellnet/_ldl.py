"""Sparse LDL^T of a symmetric positive-definite matrix with a fixed pattern, compiled.

The network model's Rosenbrock stage matrix ``diag(s) - L`` (``L`` the conductance
Laplacian) keeps its sparsity pattern for as long as the topology does; only its diagonal
follows the step size. So the work splits in three, done at different rates:

1. **ordering** (once per topology): a fill-reducing symmetric permutation, nested dissection
   from METIS (:func:`fill_reducing_order`, through ``pymetis``);
2. **symbolic analysis** (once per topology): the elimination tree and the column counts of
   ``L`` (:func:`ldl_symbolic`), and where each cell's diagonal sits in the permuted upper
   triangle (:func:`StageMatrix`);
3. **numeric factorisation** (every step, :func:`ldl_numeric`) and the triangular solves
   (every stage, :func:`ldl_solve`).

The kernels follow QDLDL's up-looking algorithm (Stellato, Banjac, Goulart et al., the OSQP
project, Apache 2.0; the ``qdldl`` Python package wraps the C code): written again here with
numba so that the compiled network time loop calls them without going through Python, and
so that the symbolic part is computed once instead of at every factorisation. No pivoting:
the matrix is symmetric positive definite whenever the stage is accepted (the caller checks
``s > 0``), and a non-positive pivot is reported.

Each kernel has its plain numpy/scipy twin in :mod:`cellnet._reference`
(:func:`cellnet._reference.ldl_solve_dense`) used by the tests.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit


@njit(cache=True)
def ldl_symbolic(n, Ap, Ai, Lnz, etree, work):
    """Elimination tree and column counts of ``L`` for the upper triangle ``(Ap, Ai)``.

    Parameters
    ----------
    n : int
        Order of the matrix.
    Ap, Ai : int arrays
        CSC column pointers and row indices of the upper triangle (diagonal included) of the
        permuted matrix; rows sorted or not.
    Lnz, etree, work : (n,) int arrays
        Outputs: nonzeros per column of the strictly lower factor, the elimination tree
        (parent of each column, ``-1`` for a root), and scratch.

    Returns
    -------
    int
        Total nonzeros of ``L`` (strictly lower part), or ``-1`` if an entry lies below the
        diagonal (the input is not an upper triangle).
    """
    for i in range(n):
        work[i] = 0
        Lnz[i] = 0
        etree[i] = -1
    for j in range(n):
        work[j] = j
        for p in range(Ap[j], Ap[j + 1]):
            i = Ai[p]
            if i > j:
                return -1
            while work[i] != j:
                if etree[i] == -1:
                    etree[i] = j
                Lnz[i] += 1
                work[i] = j
                i = etree[i]
    total = 0
    for i in range(n):
        total += Lnz[i]
    return total


@njit(cache=True)
def ldl_numeric(n, Ap, Ai, Ax, Lp, Li, Lx, D, Dinv, Lnz, etree, marks, iwork, fwork):
    """Numeric factorisation ``A = L D L^T`` on the structure of :func:`ldl_symbolic`.

    ``Lp`` (n + 1), ``Li``, ``Lx`` (sum of ``Lnz``) receive the unit lower factor in CSC
    (diagonal not stored), ``D`` and ``Dinv`` (n) the pivots and their inverses. ``marks``
    (n, bool), ``iwork`` (3 n, int) and ``fwork`` (n) are scratch.

    Returns
    -------
    int
        ``-1`` on success, otherwise the (permuted) column whose pivot was not positive.
    """
    y_idx = iwork[:n]
    elim = iwork[n:2 * n]
    next_space = iwork[2 * n:3 * n]
    Lp[0] = 0
    for i in range(n):
        marks[i] = False
        fwork[i] = 0.0
        D[i] = 0.0
        Lp[i + 1] = Lp[i] + Lnz[i]
        next_space[i] = Lp[i]
    for k in range(n):
        n_y = 0
        for p in range(Ap[k], Ap[k + 1]):
            b = Ai[p]
            if b == k:
                D[k] = Ax[p]
                continue
            fwork[b] = Ax[p]
            nxt = b
            if not marks[nxt]:
                marks[nxt] = True
                elim[0] = nxt
                n_e = 1
                nxt = etree[b]
                while nxt != -1 and nxt < k:
                    if marks[nxt]:
                        break
                    marks[nxt] = True
                    elim[n_e] = nxt
                    n_e += 1
                    nxt = etree[nxt]
                while n_e > 0:
                    n_e -= 1
                    y_idx[n_y] = elim[n_e]
                    n_y += 1
        for i in range(n_y - 1, -1, -1):
            c = y_idx[i]
            end = next_space[c]
            yc = fwork[c]
            for j in range(Lp[c], end):
                fwork[Li[j]] -= Lx[j] * yc
            Li[end] = k
            lx = yc * Dinv[c]
            Lx[end] = lx
            D[k] -= yc * lx
            next_space[c] = end + 1
            fwork[c] = 0.0
            marks[c] = False
        if not D[k] > 0.0:
            return k
        Dinv[k] = 1.0 / D[k]
    return -1


@njit(cache=True)
def ldl_structure(n, Ap, Ai, Lnz, etree, Lp, Li, Rp, Rc, Rpos, marks, iwork):
    """The pattern of ``L`` by columns (``Lp, Li``) and by rows (``Rp, Rc, Rpos``).

    Runs the elimination-tree traversal of the up-looking factorisation once, without
    values: row ``k`` of ``L`` holds the columns ``Rc[Rp[k]:Rp[k+1]]`` (increasing, a
    topological order of the elimination tree), whose entries sit at ``Lx[Rpos[...]]``.
    With this, :func:`ldl_numeric` does no graph work at all. ``Rp`` has ``n + 1`` entries,
    ``Rc`` and ``Rpos`` as many as ``Li``; ``marks`` (n, bool) and ``iwork`` (2 n) are
    scratch.
    """
    next_space = iwork[:n]
    stack = iwork[n:2 * n]
    Lp[0] = 0
    for i in range(n):
        marks[i] = False
        Lp[i + 1] = Lp[i] + Lnz[i]
        next_space[i] = Lp[i]
    Rp[0] = 0
    for k in range(n):
        start = Rp[k]
        count = 0
        for p in range(Ap[k], Ap[k + 1]):
            nxt = Ai[p]
            while nxt != -1 and nxt < k and not marks[nxt]:
                marks[nxt] = True
                stack[count] = nxt
                count += 1
                nxt = etree[nxt]
        row = Rc[start:start + count]
        for c in range(count):
            row[c] = stack[c]
        row.sort()
        for c in range(count):
            col = row[c]
            marks[col] = False
            pos = next_space[col]
            Li[pos] = k
            Rpos[start + c] = pos
            next_space[col] = pos + 1
        Rp[k + 1] = start + count


@njit(cache=True)
def ldl_refactor(n, Ap, Ai, Ax, Lp, Li, Lx, Rp, Rc, Rpos, D, Dinv, fwork):
    """Numeric factorisation ``A = L D L^T`` on the pattern of :func:`ldl_structure`.

    The fixed-pattern counterpart of :func:`ldl_numeric`: the same operations without the
    elimination-tree traversal (the updates of a row are applied in increasing column order,
    so results agree with :func:`ldl_numeric` to round-off, not bit for bit). ``fwork`` (n) must hold zeros on entry
    and does on exit.

    Returns
    -------
    int
        ``-1`` on success, otherwise the (permuted) column whose pivot was not positive.
    """
    for k in range(n):
        d = 0.0
        for p in range(Ap[k], Ap[k + 1]):
            b = Ai[p]
            if b == k:
                d = Ax[p]
            else:
                fwork[b] = Ax[p]
        for r in range(Rp[k], Rp[k + 1]):
            c = Rc[r]
            end = Rpos[r]
            yc = fwork[c]
            for j in range(Lp[c], end):
                fwork[Li[j]] -= Lx[j] * yc
            lx = yc * Dinv[c]
            Lx[end] = lx
            d -= yc * lx
            fwork[c] = 0.0
        D[k] = d
        if not d > 0.0:
            for i in range(n):
                fwork[i] = 0.0
            return k
        Dinv[k] = 1.0 / d
    return -1


@njit(cache=True)
def ldl_solve(n, Lp, Li, Lx, Dinv, perm, b, x, work):
    """Solve ``A x = b`` with the factors of the permuted matrix ``A[perm][:, perm]``.

    ``work`` (n) is scratch; ``b`` is not modified.
    """
    for i in range(n):
        work[i] = b[perm[i]]
    for i in range(n):
        wi = work[i]
        for j in range(Lp[i], Lp[i + 1]):
            work[Li[j]] -= Lx[j] * wi
    for i in range(n):
        work[i] *= Dinv[i]
    for i in range(n - 1, -1, -1):
        wi = work[i]
        for j in range(Lp[i], Lp[i + 1]):
            wi -= Lx[j] * work[Li[j]]
        work[i] = wi
    for i in range(n):
        x[perm[i]] = work[i]


def fill_reducing_order(adjacency, method="nested_dissection"):
    """A symmetric fill-reducing permutation of a matrix's graph.

    Parameters
    ----------
    adjacency : scipy.sparse matrix (n, n)
        Any matrix with the pattern to order (its diagonal is ignored).
    method : {"nested_dissection", "rcm", "natural"}
        METIS nested dissection (``pymetis``), reverse Cuthill-McKee (scipy; a band ordering,
        far more fill in 2D and 3D, kept for comparison) or the identity.

    Returns
    -------
    perm : (n,) int64 array
        New position ``k`` holds old index ``perm[k]``.
    """
    n = adjacency.shape[0]
    if method == "natural" or n <= 2:
        return np.arange(n, dtype=np.int64)
    pattern = sp.csr_matrix(adjacency, copy=True)
    pattern.setdiag(0)
    pattern.eliminate_zeros()
    pattern = (pattern + pattern.T).tocsr()
    pattern.sort_indices()
    if method == "rcm":
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        return np.asarray(reverse_cuthill_mckee(pattern, symmetric_mode=True), dtype=np.int64)
    if method != "nested_dissection":
        raise ValueError(f"method: expected 'nested_dissection', 'rcm' or 'natural', "
                         f"got {method!r}")
    if pattern.nnz == 0:
        return np.arange(n, dtype=np.int64)
    import pymetis

    graph = pymetis.CSRAdjacency(pattern.indptr.astype(np.int32),
                                 pattern.indices.astype(np.int32))
    perm, _ = pymetis.nested_dissection(graph)
    return np.asarray(perm, dtype=np.int64)


class StageMatrix:
    """The stage matrix ``diag(s) - L`` of a network, ordered and analysed once.

    Parameters
    ----------
    edges : (m, 2) int array
        Cell pairs sharing a wall.
    cond : (m,) array
        Wall conductances (the off-diagonal entries are ``-cond``).
    n : int
        Number of cells.
    ordering : str
        Passed to :func:`fill_reducing_order`.

    Attributes
    ----------
    arrays : tuple
        The arrays the compiled network loop takes (see :attr:`arrays`).
    fill : float
        Nonzeros of ``L + D`` per cell.
    """

    def __init__(self, edges, cond, n, ordering="nested_dissection"):
        edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        cond = np.asarray(cond, dtype=np.float64)
        i, j = edges[:, 0], edges[:, 1]
        off = sp.coo_matrix((np.concatenate([cond, cond]), (np.concatenate([i, j]),
                                                            np.concatenate([j, i]))),
                            shape=(n, n)).tocsr()
        off.sum_duplicates()
        self.degree = np.asarray(off.sum(axis=1)).ravel()   # sum_j c_ij: -L's diagonal
        self.perm = fill_reducing_order(off, ordering)
        inv = np.empty(n, dtype=np.int64)
        inv[self.perm] = np.arange(n)
        # permuted matrix -L + I (the identity only marks the diagonal), upper triangle
        base = (-off + sp.eye(n, format="csr")).tocoo()
        r, c = inv[base.row], inv[base.col]
        keep = r <= c
        upper = sp.csc_matrix((base.data[keep], (r[keep], c[keep])), shape=(n, n))
        upper.sum_duplicates()
        upper.sort_indices()
        self.Ap = upper.indptr.astype(np.int64)
        self.Ai = upper.indices.astype(np.int64)
        self.Ax = upper.data.astype(np.float64)
        # position in Ax of each cell's diagonal (cell i sits at permuted column inv[i])
        self.diag_pos = np.empty(n, dtype=np.int64)
        for col in range(n):
            rows = self.Ai[self.Ap[col]:self.Ap[col + 1]]
            self.diag_pos[self.perm[col]] = self.Ap[col] + np.searchsorted(rows, col)
        self.Lnz = np.empty(n, dtype=np.int64)
        self.etree = np.empty(n, dtype=np.int64)
        total = ldl_symbolic(n, self.Ap, self.Ai, self.Lnz, self.etree,
                             np.empty(n, dtype=np.int64))
        if total < 0:
            raise RuntimeError("StageMatrix: internal error, the permuted matrix is not upper")
        self.n = n
        size = max(total, 1)
        self.Lp = np.empty(n + 1, dtype=np.int64)
        self.Li = np.empty(size, dtype=np.int64)
        self.Lx = np.zeros(size)
        self.Rp = np.empty(n + 1, dtype=np.int64)
        self.Rc = np.empty(size, dtype=np.int64)
        self.Rpos = np.empty(size, dtype=np.int64)
        ldl_structure(n, self.Ap, self.Ai, self.Lnz, self.etree, self.Lp, self.Li, self.Rp,
                      self.Rc, self.Rpos, np.zeros(n, dtype=np.bool_),
                      np.empty(2 * n, dtype=np.int64))
        self.D = np.empty(n)
        self.Dinv = np.empty(n)
        self.fwork = np.zeros(n)
        self.work = np.empty(n)
        self.fill = (total + n) / max(n, 1)

    @property
    def arrays(self):
        """What the compiled loop needs: ``(perm, Ap, Ai, Ax, diag_pos, degree, Lp, Li, Lx,
        Rp, Rc, Rpos, D, Dinv, fwork, work)``."""
        return (self.perm, self.Ap, self.Ai, self.Ax, self.diag_pos, self.degree, self.Lp,
                self.Li, self.Lx, self.Rp, self.Rc, self.Rpos, self.D, self.Dinv,
                self.fwork, self.work)

    def factor(self, s):
        """Factorise ``diag(s) - L``; return ``-1`` or the failing permuted column."""
        self.Ax[self.diag_pos] = s + self.degree
        return ldl_refactor(self.n, self.Ap, self.Ai, self.Ax, self.Lp, self.Li, self.Lx,
                            self.Rp, self.Rc, self.Rpos, self.D, self.Dinv, self.fwork)

    def solve(self, b):
        """``x`` with ``(diag(s) - L) x = b`` for the last factorised ``s``."""
        x = np.empty(self.n)
        ldl_solve(self.n, self.Lp, self.Li, self.Lx, self.Dinv, self.perm,
                  np.ascontiguousarray(b, dtype=np.float64), x, self.work)
        return x
