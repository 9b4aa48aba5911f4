"""Sparse Cholesky / LDL^T of a symmetric positive-definite matrix with a fixed pattern,
compiled.

The network model's Rosenbrock stage matrix ``diag(s) - L`` (``L`` the conductance
Laplacian) keeps its sparsity pattern for as long as the topology does; only its diagonal
follows the step size. So the work splits in three, done at different rates:

1. **ordering** (once per topology): a fill-reducing symmetric permutation, nested dissection
   from METIS (:func:`fill_reducing_order`, through ``pymetis``);
2. **symbolic analysis** (once per topology): the elimination tree and the column counts of
   the factor (:func:`ldl_symbolic`), its pattern (:func:`ldl_structure`), the supernodes
   (:func:`supernode_partition`) and the block layout (:func:`supernodal_symbolic`), and
   where each cell's diagonal sits (:class:`StageMatrix`);
3. **numeric factorisation** (every step) and the triangular solves (every stage).

Two numeric kernels share the ordering and the symbolic analysis:

* the **supernodal Cholesky** ``L L^T`` (:func:`supernodal_cholesky`,
  :func:`supernodal_solve`): columns whose factor patterns nest are grouped into
  supernodes, each a dense ``(rows, columns)`` block, and the factorisation is left-looking
  over supernodes, as CHOLMOD's: the updates from earlier supernodes are dense matrix
  products (BLAS through ``np.dot``) scattered once into the block, and the block itself is
  factorised by a blocked dense Cholesky. Nested dissection puts most of the work in the
  dense separator blocks, so this is the fast kernel for large 2D and for 3D networks;
* the **up-looking LDL^T** (:func:`ldl_refactor`, :func:`ldl_solve`), QDLDL's algorithm
  (Stellato, Banjac, Goulart et al., the OSQP project, Apache 2.0; the ``qdldl`` Python
  package wraps the C code) written again in numba, one row of the factor at a time with
  scalar updates: less bookkeeping, faster for small or thin patterns, and the reference
  for the tests (:func:`ldl_numeric` is its form with the tree traversal at every
  factorisation).

:class:`StageMatrix` picks one by a single rule (:data:`SUPERNODAL_MIN_FILL`). Both are
compiled so that the network time loop calls them without going through Python. No
pivoting: the matrix is symmetric positive definite whenever the stage is accepted (the
caller checks ``s > 0``), and a non-positive pivot is reported by its permuted column.
Their dense twins in :mod:`cellnet.numerics._reference` (:func:`cellnet.numerics._reference.ldl_factor_dense`)
are used by the tests.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

#: Slots of :attr:`StageMatrix.ticks`, the processor cycles the compiled network loop
#: spends per phase (accumulated over every run on this topology): the numeric
#: factorisation, the rest of a step's setup (Jacobian diagonals, stage coefficients), the
#: triangular solves, the stage right-hand sides, the rest of the stage work (stage values,
#: reduction, the Laplacian product, back substitution), and the whole loop; what the loop
#: spends outside these (error control, the accepted state's right-hand side, dense
#: output) is the last minus the others.
TICK_FACTOR, TICK_SETUP, TICK_SOLVE, TICK_RHS, TICK_STAGE, TICK_LOOP = range(6)
N_TICKS = 6


@intrinsic
def cycle_counter(typingctx):
    """The processor's cycle counter (``llvm.readcyclecounter``; 0 where there is none)."""
    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = builder.module.declare_intrinsic("llvm.readcyclecounter", fnty=fnty)
        return builder.call(fn, [])
    return types.uint64(), codegen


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
def ldl_refactor(n, Ap, Ai, Ax, Lp, Li, Lx, Rp, Rc, Rpos, D, Dinv, fwork, tiny=-1.0):
    """Numeric factorisation ``A = L D L^T`` on the pattern of :func:`ldl_structure`.

    The fixed-pattern counterpart of :func:`ldl_numeric`: the same operations without the
    elimination-tree traversal (the updates of a row are applied in increasing column order,
    so results agree with :func:`ldl_numeric` to round-off, not bit for bit). ``fwork`` (n) must hold zeros on entry
    and does on exit. With ``tiny >= 0`` pivots of either sign are accepted (no pivoting:
    for quasi-definite matrices, :class:`IndefiniteLDL`) as long as ``|d| > tiny``.

    Returns
    -------
    int
        ``-1`` on success, otherwise the (permuted) column whose pivot was not positive
        (``|d| <= tiny`` with ``tiny >= 0``).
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
        if not (d > 0.0 if tiny < 0.0 else abs(d) > tiny):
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


# ------------------------------------------------------------------------------------------
# Supernodal Cholesky
# ------------------------------------------------------------------------------------------

@njit(cache=True)
def supernode_partition(n, etree, Lnz, relax=True):
    """Supernodes: runs of consecutive columns stored as one dense block.

    Fundamental supernodes first: column ``j + 1`` joins the run of column ``j`` when it is
    ``j``'s parent in the elimination tree and ``Lnz[j] == Lnz[j + 1] + 1``, so that the
    pattern of column ``j`` below the diagonal is ``{j + 1}`` plus that of column ``j + 1``
    and the run is a dense lower trapezoid of ``L``. With ``relax`` a run is then merged
    with the next one when that is its parent and the explicit zeros this adds stay below a
    share that falls with the width (CHOLMOD's defaults: any width up to 4, 80 % up to 16,
    10 % up to 48, 5 % beyond): wider blocks spend more time in BLAS and less in loop
    overhead, for a few more multiply-adds. A run of columns ``f ... l - 1`` always has the
    rows ``f ... l - 1`` and then the pattern of column ``l - 1`` below it.

    Returns
    -------
    (nsuper + 1,) int array
        First column of each supernode, then ``n``.
    """
    start = np.empty(n + 1, dtype=np.int64)
    ns = 0
    for j in range(n):
        if j == 0 or not (etree[j - 1] == j and Lnz[j - 1] == Lnz[j] + 1):
            start[ns] = j
            ns += 1
    start[ns] = n
    if not relax or ns <= 1:
        return start[:ns + 1].copy()
    out = np.empty(ns + 1, dtype=np.int64)
    m = 0
    out[0] = 0
    f = 0
    true_nz = 0  # entries of L (diagonal included) in the current run
    for s in range(ns):
        a = start[s]
        b = start[s + 1]
        block = 0
        for j in range(a, b):
            block += Lnz[j] + 1
        if s > 0 and etree[a - 1] == a:
            nc = b - f
            nr = nc + Lnz[b - 1]
            entries = nc * nr - nc * (nc - 1) // 2
            z = (entries - true_nz - block) / entries
            if nc <= 4 or (nc <= 16 and z < 0.8) or (nc <= 48 and z < 0.1) or z < 0.05:
                true_nz += block
                continue
        if s > 0:
            m += 1
            out[m] = a
        f = a
        true_nz = block
    m += 1
    out[m] = n
    return out[:m + 1].copy()


@njit(cache=True)
def supernodal_symbolic(n, Ap, Ai, Lp, Li, sup_ptr):
    """The block layout of the supernodal factor and where each entry of ``A`` goes.

    Supernode ``s`` holds columns ``f = sup_ptr[s] ... l - 1`` and the rows
    ``rows[rows_ptr[s]:rows_ptr[s + 1]]``: its own columns first, then the pattern of column
    ``f`` of ``L`` below ``l - 1`` (increasing). Its values are a dense row-major block
    ``(nrows, ncols)`` at ``vals_ptr[s]`` of the value array: block row ``r`` is row
    ``rows[r]`` of ``L`` restricted to the supernode's columns. ``amap[p]`` is the value
    index of the upper-triangle entry ``(Ai[p], j)`` of ``A``, stored as ``L[j, Ai[p]]``.

    Returns
    -------
    rows_ptr, rows, vals_ptr, col_super, amap : int arrays
    """
    nsuper = sup_ptr.size - 1
    rows_ptr = np.empty(nsuper + 1, dtype=np.int64)
    vals_ptr = np.empty(nsuper + 1, dtype=np.int64)
    col_super = np.empty(n, dtype=np.int64)
    rows_ptr[0] = 0
    vals_ptr[0] = 0
    for s in range(nsuper):
        f = sup_ptr[s]
        nc = sup_ptr[s + 1] - f
        nr = nc + Lp[f + nc] - Lp[f + nc - 1]  # own columns, then column l - 1's pattern
        rows_ptr[s + 1] = rows_ptr[s] + nr
        vals_ptr[s + 1] = vals_ptr[s] + nr * nc
        for j in range(f, f + nc):
            col_super[j] = s
    rows = np.empty(rows_ptr[nsuper], dtype=np.int64)
    amap = np.empty(Ai.size, dtype=np.int64)
    for s in range(nsuper):
        f = sup_ptr[s]
        nc = sup_ptr[s + 1] - f
        rp = rows_ptr[s]
        for c in range(nc):
            rows[rp + c] = f + c
        last = f + nc - 1
        for q in range(Lp[last], Lp[last + 1]):
            rows[rp + nc + q - Lp[last]] = Li[q]
    for j in range(n):
        # column j of the upper triangle is row j of L: entry (i, j), i <= j, is L[j, i]
        for p in range(Ap[j], Ap[j + 1]):
            i = Ai[p]
            s = col_super[i]
            rp = rows_ptr[s]
            nr = rows_ptr[s + 1] - rp
            lo = 0
            hi = nr
            while lo < hi:  # the rows are increasing: bisection
                mid = (lo + hi) // 2
                if rows[rp + mid] < j:
                    lo = mid + 1
                else:
                    hi = mid
            nc = sup_ptr[s + 1] - sup_ptr[s]
            amap[p] = vals_ptr[s] + lo * nc + (i - sup_ptr[s])
    return rows_ptr, rows, vals_ptr, col_super, amap


#: Below this many multiply-adds a dense block product is written out in loops; above it
#: goes to BLAS (``np.dot``), whose call overhead would dominate tiny products.
BLAS_MIN_FLOPS = 4096
#: Panel width of the blocked dense Cholesky of a supernode's diagonal block.
PANEL = 32
#: Entries of the Cholesky factor below this fraction of their column's diagonal are
#: stored as zeros: far fill decays geometrically when ``s`` is large (a stiff step) and
#: would reach subnormal numbers, whose products cost a slow microcode assist each; their
#: contribution to a solve is 10^-150 relative, far below round-off, and products of the
#: kept entries stay normal numbers.
FLUSH = 1e-150


@njit(cache=True)
def dense_trapezoid_cholesky(B, nr, nc, buf1, buf2):
    """Factor a supernode's dense block in place: ``B[:nc] = chol``, ``B[nc:] L11^{-T}``.

    ``B`` is the row-major ``(nr, nc)`` block of the columns of one supernode with all
    updates from earlier supernodes applied. Left-looking by panels of :data:`PANEL`
    columns: a panel is first updated from the columns to its left with one BLAS product
    (the copies into ``buf1``/``buf2`` make the operands contiguous), then factorised column
    by column; entries below :data:`FLUSH` times their diagonal are set to zero. Returns
    ``-1`` or the local column whose pivot was not positive.
    """
    for k0 in range(0, nc, PANEL):
        k1 = min(k0 + PANEL, nc)
        w = k1 - k0
        m = nr - k0
        if k0 > 0:
            if m * w * k0 >= BLAS_MIN_FLOPS:
                X = buf1[:m * k0].reshape(m, k0)
                for i in range(m):
                    for q in range(k0):
                        X[i, q] = B[k0 + i, q]
                R = buf2[:m * w].reshape(m, w)
                np.dot(X, X[:w].T, R)
                for i in range(m):
                    for c in range(w):
                        B[k0 + i, k0 + c] -= R[i, c]
            else:
                for i in range(k0, nr):
                    for c in range(k0, min(i + 1, k1)):
                        acc = 0.0
                        for q in range(k0):
                            acc += B[i, q] * B[c, q]
                        B[i, c] -= acc
        for j in range(k0, k1):
            for i in range(j, nr):
                acc = B[i, j]
                for q in range(k0, j):
                    acc -= B[i, q] * B[j, q]
                B[i, j] = acc
            d = B[j, j]
            if not d > 0.0:
                return j
            d = np.sqrt(d)
            B[j, j] = d
            inv = 1.0 / d
            tiny = FLUSH * d
            for i in range(j + 1, nr):
                v = B[i, j] * inv
                # far fill of a stiff step decays to subnormal numbers, each slow to use
                B[i, j] = v if abs(v) >= tiny else 0.0
    return -1


@njit(cache=True)
def supernodal_cholesky(n, Ax, amap, sup_ptr, rows_ptr, rows, vals_ptr, col_super, X,
                        imap, head, nxt, lpos, buf1, buf2, buf3):
    """Numeric supernodal Cholesky ``P A P^T = L L^T`` on the layout of
    :func:`supernodal_symbolic` (left-looking, as CHOLMOD's supernodal factorisation).

    For each supernode ``s`` in turn: its block of ``X`` is set to the entries of ``A``
    (``amap``); every earlier supernode ``d`` whose rows reach into ``s``'s columns subtracts
    its contribution ``L_d[p1:] L_d[p1:p2]^T`` (rows ``p1:p2`` of ``d`` are columns of ``s``),
    a BLAS product scattered through ``imap`` (local row of each row index in ``s``), or
    loops when small; then :func:`dense_trapezoid_cholesky` factors the block. The supernodes
    still to update a later one are kept in linked lists (``head``, ``nxt``, with ``lpos``
    the next row of ``d`` to use), so no search is needed. ``imap`` (n), ``head``, ``nxt``,
    ``lpos`` (nsuper) and ``buf1..3`` (sized by :class:`StageMatrix`) are scratch.

    Returns
    -------
    int
        ``-1`` on success, otherwise the (permuted) column whose pivot was not positive.
    """
    nsuper = sup_ptr.size - 1
    for q in range(X.size):
        X[q] = 0.0
    for p in range(Ax.size):
        X[amap[p]] = Ax[p]
    for s in range(nsuper):
        head[s] = -1
    for s in range(nsuper):
        f = sup_ptr[s]
        l = sup_ptr[s + 1]
        nc = l - f
        rp = rows_ptr[s]
        nr = rows_ptr[s + 1] - rp
        off = vals_ptr[s]
        B = X[off:off + nr * nc].reshape(nr, nc)
        for r in range(nr):
            imap[rows[rp + r]] = r
        d = head[s]
        while d != -1:
            dnext = nxt[d]
            rpd = rows_ptr[d]
            nrd = rows_ptr[d + 1] - rpd
            ncd = sup_ptr[d + 1] - sup_ptr[d]
            offd = vals_ptr[d]
            p1 = lpos[d]
            p2 = p1
            while p2 < nrd and rows[rpd + p2] < l:
                p2 += 1
            n1 = p2 - p1
            n2 = nrd - p1
            Ld = X[offd + p1 * ncd:offd + nrd * ncd].reshape(n2, ncd)
            if n1 * n2 * ncd >= BLAS_MIN_FLOPS:
                Cm = buf3[:n2 * n1].reshape(n2, n1)
                np.dot(Ld, Ld[:n1].T, Cm)
                for jj in range(n1):
                    cj = rows[rpd + p1 + jj] - f
                    for ii in range(jj, n2):
                        B[imap[rows[rpd + p1 + ii]], cj] -= Cm[ii, jj]
            else:
                for jj in range(n1):
                    cj = rows[rpd + p1 + jj] - f
                    for ii in range(jj, n2):
                        acc = 0.0
                        for q in range(ncd):
                            acc += Ld[ii, q] * Ld[jj, q]
                        B[imap[rows[rpd + p1 + ii]], cj] -= acc
            if p2 < nrd:
                lpos[d] = p2
                t = col_super[rows[rpd + p2]]
                nxt[d] = head[t]
                head[t] = d
            d = dnext
        bad = dense_trapezoid_cholesky(B, nr, nc, buf1, buf2)
        if bad >= 0:
            return f + bad
        if nr > nc:
            lpos[s] = nc
            t = col_super[rows[rp + nc]]
            nxt[s] = head[t]
            head[t] = s
    return -1


@njit(cache=True)
def supernodal_solve(n, sup_ptr, rows_ptr, rows, vals_ptr, X, perm, b, x, work, buf1, buf2):
    """Solve ``A x = b`` with the supernodal factor of ``A[perm][:, perm]``.

    Forward ``L y = P b`` and backward ``L^T z = y`` supernode by supernode: the dense
    triangle in loops, the rows below it as one matrix-vector product (BLAS ``np.dot``
    where it is large enough, through the scratch ``buf1`` (rows) and ``buf2`` (columns),
    each as large as the largest block). ``work`` (n) is scratch, ``b`` is not modified.
    """
    nsuper = sup_ptr.size - 1
    for i in range(n):
        work[i] = b[perm[i]]
    for s in range(nsuper):
        f = sup_ptr[s]
        nc = sup_ptr[s + 1] - f
        rp = rows_ptr[s]
        nr = rows_ptr[s + 1] - rp
        off = vals_ptr[s]
        for c in range(nc):
            acc = work[f + c]
            row = off + c * nc
            for m in range(c):
                acc -= X[row + m] * work[f + m]
            work[f + c] = acc / X[row + c]
        nb = nr - nc
        if nb * nc >= BLAS_MIN_FLOPS:
            below = X[off + nc * nc:off + nr * nc].reshape(nb, nc)
            y = buf1[:nb]
            np.dot(below, work[f:f + nc], y)
            for r in range(nb):
                work[rows[rp + nc + r]] -= y[r]
        else:
            for r in range(nc, nr):
                acc = 0.0
                row = off + r * nc
                for m in range(nc):
                    acc += X[row + m] * work[f + m]
                work[rows[rp + r]] -= acc
    for s in range(nsuper - 1, -1, -1):
        f = sup_ptr[s]
        nc = sup_ptr[s + 1] - f
        rp = rows_ptr[s]
        nr = rows_ptr[s + 1] - rp
        off = vals_ptr[s]
        nb = nr - nc
        if nb * nc >= BLAS_MIN_FLOPS:
            below = X[off + nc * nc:off + nr * nc].reshape(nb, nc)
            g = buf1[:nb]
            for r in range(nb):
                g[r] = work[rows[rp + nc + r]]
            z = buf2[:nc]
            np.dot(below.T, g, z)
            for m in range(nc):
                work[f + m] -= z[m]
        else:
            for r in range(nc, nr):
                xr = work[rows[rp + r]]
                row = off + r * nc
                for m in range(nc):
                    work[f + m] -= X[row + m] * xr
        for c in range(nc - 1, -1, -1):
            row = off + c * nc
            xc = work[f + c] / X[row + c]
            work[f + c] = xc
            for m in range(c):
                work[f + m] -= X[row + m] * xc
    for i in range(n):
        x[perm[i]] = work[i]


@njit(cache=True)
def stage_factor(n, Ap, Ai, Ax, Lp, Li, Lx, Rp, Rc, Rpos, D, Dinv, fwork, work, sup_ptr,
                 rows_ptr, rows, vals_ptr, col_super, amap, X, imap, head, nxt, lpos, buf1,
                 buf2, buf3):
    """The numeric factorisation of :class:`StageMatrix` with the kernel it chose.

    Supernodal (:func:`supernodal_cholesky`) when ``sup_ptr`` has more than one entry,
    up-looking (:func:`ldl_refactor`) otherwise. Returns ``-1`` or the failing permuted
    column.
    """
    if sup_ptr.size > 1:
        return supernodal_cholesky(n, Ax, amap, sup_ptr, rows_ptr, rows, vals_ptr, col_super,
                                   X, imap, head, nxt, lpos, buf1, buf2, buf3)
    return ldl_refactor(n, Ap, Ai, Ax, Lp, Li, Lx, Rp, Rc, Rpos, D, Dinv, fwork)


@njit(cache=True)
def stage_solve(n, perm, Lp, Li, Lx, Dinv, sup_ptr, rows_ptr, rows, vals_ptr, X, b, x, work,
                buf1, buf2):
    """The solve of :class:`StageMatrix` with the factors of :func:`stage_factor`."""
    if sup_ptr.size > 1:
        supernodal_solve(n, sup_ptr, rows_ptr, rows, vals_ptr, X, perm, b, x, work, buf1,
                         buf2)
    else:
        ldl_solve(n, Lp, Li, Lx, Dinv, perm, b, x, work)


def _conductance_graph(edges, cond, n):
    """``(edges, off)``: the walls as an int64 ``(m, 2)`` array and the symmetric matrix of
    their conductances (CSR, duplicates summed): the off-diagonal part of ``-L``."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    cond = np.asarray(cond, dtype=np.float64)
    i, j = edges[:, 0], edges[:, 1]
    off = sp.coo_matrix((np.concatenate([cond, cond]), (np.concatenate([i, j]),
                                                        np.concatenate([j, i]))),
                        shape=(n, n)).tocsr()
    off.sum_duplicates()
    return edges, off


def factor_counts(edges, cond, n, ordering="nested_dissection"):
    """What the symbolic analysis of ``diag(s) - L`` knows before any factorisation.

    The fill-reducing order of the network's graph (:func:`fill_reducing_order`) and the
    column counts of its Cholesky factor (:func:`ldl_symbolic`), in O(nnz(L)) time and O(n)
    memory: the stage-solver rule (:func:`cellnet.numerics.integrate.stage_costs`) reads
    the factor's nonzeros and flops from them, and :class:`StageMatrix` takes the order
    (``perm``) so that it is computed once.

    Returns
    -------
    perm : (n,) int64 array
    counts : (n,) int64 array
        Nonzeros of each column of the factor, diagonal included.
    """
    edges, off = _conductance_graph(edges, cond, n)
    i, j = edges[:, 0], edges[:, 1]
    perm = fill_reducing_order(off, ordering)  # as StageMatrix orders it
    inv = np.empty(n, dtype=np.int64)
    inv[perm] = np.arange(n)
    r, c = inv[np.concatenate([i, np.arange(n)])], inv[np.concatenate([j, np.arange(n)])]
    lo, hi = np.minimum(r, c), np.maximum(r, c)
    upper = sp.csc_matrix((np.ones(lo.size), (lo, hi)), shape=(n, n))
    upper.sum_duplicates()
    upper.sort_indices()
    Lnz = np.empty(n, dtype=np.int64)
    ldl_symbolic(n, upper.indptr.astype(np.int64), upper.indices.astype(np.int64), Lnz,
                 np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64))
    return perm, Lnz + 1


class IndefiniteLDL:
    """``L D L^T`` without pivoting of a symmetric matrix on a fixed pattern, pivots of either
    sign: ordered (METIS, with the unknowns ``last`` at the end) and analysed once, refactorised
    numerically by :func:`ldl_refactor` (``tiny >= 0``) whenever the values change.

    Meant for quasi-definite matrices ``[[A, B^T], [B, -C]]`` (``A``, ``C`` positive
    definite), whose factorisation exists in every symmetric order, such as a saddle point
    with its zero-diagonal multipliers ordered last after an augmented Lagrangian has made the
    rest definite (the vertex model's stage system). A pivot of magnitude at most ``tiny``
    times the largest diagonal is reported, not divided by.

    Parameters
    ----------
    rows, cols : int arrays
        The entries the caller will give values for, one per symmetric pair (either
        triangle); the diagonal is stored whether listed or not.
    n : int
    last : int array
        Unknowns ordered after all others (in the given order).
    """

    def __init__(self, rows, cols, n, last=()):
        rows = np.asarray(rows, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        last = np.asarray(last, dtype=np.int64)
        graph = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n))
        perm = fill_reducing_order(graph + graph.T)
        perm = np.concatenate([perm[~np.isin(perm, last)], last])
        inv = np.empty(n, dtype=np.int64)
        inv[perm] = np.arange(n)
        r, c = inv[rows], inv[cols]
        lo, hi = np.minimum(r, c), np.maximum(r, c)
        d = np.arange(n)
        key = np.concatenate([hi * n + lo, d * n + d])   # CSC of the upper triangle: col, row
        uniq, where = np.unique(key, return_inverse=True)
        self.n, self.perm = n, perm
        self.pos = where[:rows.size]                      # entry k's slot in Ax
        self.Ap = np.searchsorted(uniq // n, np.arange(n + 1)).astype(np.int64)
        self.Ai = (uniq % n).astype(np.int64)
        self.Ax = np.zeros(uniq.size)
        Lnz, etree = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
        total = ldl_symbolic(n, self.Ap, self.Ai, Lnz, etree, np.empty(n, dtype=np.int64))
        if total < 0:
            raise RuntimeError("IndefiniteLDL: internal error, the pattern is not upper")
        self.fill = (total + n) / max(n, 1)
        size = max(total, 1)
        self.Lp = np.empty(n + 1, dtype=np.int64)
        self.Li = np.empty(size, dtype=np.int64)
        self.Lx = np.zeros(size)
        self.Rp = np.empty(n + 1, dtype=np.int64)
        self.Rc = np.empty(size, dtype=np.int64)
        self.Rpos = np.empty(size, dtype=np.int64)
        ldl_structure(n, self.Ap, self.Ai, Lnz, etree, self.Lp, self.Li, self.Rp, self.Rc,
                      self.Rpos, np.zeros(n, dtype=np.bool_), np.empty(2 * n, dtype=np.int64))
        self.D, self.Dinv = np.empty(n), np.empty(n)
        self.fwork, self.work = np.zeros(n), np.empty(n)

    def factor(self, values, tiny=1e-13):
        """Factorise the matrix with ``values`` on the entries given at construction (pairs
        listed twice are summed); ``-1`` or the failing permuted column."""
        self.Ax[:] = np.bincount(self.pos, values, minlength=self.Ax.size)
        scale = float(np.abs(self.Ax).max()) if self.Ax.size else 1.0
        return ldl_refactor(self.n, self.Ap, self.Ai, self.Ax, self.Lp, self.Li, self.Lx,
                            self.Rp, self.Rc, self.Rpos, self.D, self.Dinv, self.fwork,
                            tiny * scale)

    def solve(self, b):
        """``x`` with ``A x = b`` for the last factorised values."""
        x = np.empty(self.n)
        ldl_solve(self.n, self.Lp, self.Li, self.Lx, self.Dinv, self.perm,
                  np.ascontiguousarray(b, dtype=np.float64), x, self.work)
        return x

    @property
    def negative_pivots(self):
        """Pivots below zero of the last factorisation (the inertia's negative count)."""
        return int(np.sum(self.D < 0.0))


#: The kernels :class:`StageMatrix` can use (see its ``kernel`` parameter).
KERNELS = ("auto", "supernodal", "uplooking")
#: ``kernel="auto"`` takes the supernodal factorisation from this many nonzeros of ``L``
#: per cell on (measured: at fill ~30 per cell, 2D tissues of 10^4 cells, the two kernels
#: cost about the same; the supernodal one wins 4-7x at 10^5 2D cells and at 10^4 3D ones).
SUPERNODAL_MIN_FILL = 20.0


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
    perm : (n,) int array, optional
        A fill-reducing order computed before (:func:`factor_counts`'s); ``ordering`` is
        then not used.
    kernel : {"auto", "supernodal", "uplooking"}
        The numeric factorisation: the supernodal Cholesky ``L L^T``
        (:func:`supernodal_cholesky`, dense blocks through BLAS) or the up-looking
        ``L D L^T`` (:func:`ldl_refactor`, the reference). ``"auto"`` applies the one rule
        (:data:`SUPERNODAL_MIN_FILL`).

    Attributes
    ----------
    arrays : tuple
        The arrays the compiled network loop takes (see :attr:`arrays`).
    fill : float
        Nonzeros of ``L`` (diagonal included) per cell.
    kernel : str
        The kernel in use, ``"supernodal"`` or ``"uplooking"``.
    ticks : (N_TICKS,) float array
        Processor cycles the compiled loop spent per phase on this matrix (slots
        :data:`TICK_FACTOR` ...): the per-step cost split of a run, measured inside it.
    D, Lp, Li, Lx : arrays
        With the up-looking kernel, the last factors: ``P A P^T = (I + L) D (I + L)^T``,
        ``L`` strictly lower in CSC.
    """

    def __init__(self, edges, cond, n, ordering="nested_dissection", kernel="auto",
                 perm=None):
        if kernel not in KERNELS:
            raise ValueError(f"kernel: expected one of {KERNELS}, got {kernel!r}")
        edges, off = _conductance_graph(edges, cond, n)
        self.degree = np.asarray(off.sum(axis=1)).ravel()   # sum_j c_ij: -L's diagonal
        self.perm = (fill_reducing_order(off, ordering) if perm is None
                     else np.asarray(perm, dtype=np.int64))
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
        # position in Ax of each cell's diagonal (cell i sits at permuted column inv[i]): the
        # last entry of its column, since the rows of an upper triangle's column are <= it
        last = self.Ap[1:] - 1
        if n and not np.array_equal(self.Ai[last], np.arange(n)):
            raise RuntimeError("StageMatrix: internal error, a column has no diagonal entry")
        self.diag_pos = np.empty(n, dtype=np.int64)
        self.diag_pos[self.perm] = last
        self.Lnz = np.empty(n, dtype=np.int64)
        self.etree = np.empty(n, dtype=np.int64)
        total = ldl_symbolic(n, self.Ap, self.Ai, self.Lnz, self.etree,
                             np.empty(n, dtype=np.int64))
        if total < 0:
            raise RuntimeError("StageMatrix: internal error, the permuted matrix is not upper")
        self.n = n
        self.fill = (total + n) / max(n, 1)
        if kernel == "auto":
            kernel = "supernodal" if self.fill >= SUPERNODAL_MIN_FILL else "uplooking"
        self.kernel = kernel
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
        self.work = np.empty(n)
        one_i, one_f = np.zeros(1, dtype=np.int64), np.zeros(1)
        if kernel == "supernodal":
            self.sup_ptr = supernode_partition(n, self.etree, self.Lnz)
            (self.rows_ptr, self.rows, self.vals_ptr, self.col_super,
             self.amap) = supernodal_symbolic(n, self.Ap, self.Ai, self.Lp, self.Li,
                                              self.sup_ptr)
            nsuper = self.sup_ptr.size - 1
            nr = np.diff(self.rows_ptr)
            block = int((nr * np.diff(self.sup_ptr)).max()) if n else 1
            self.X = np.zeros(max(int(self.vals_ptr[-1]), 1))
            self.imap = np.empty(max(n, 1), dtype=np.int64)
            self.head = np.empty(max(nsuper, 1), dtype=np.int64)
            self.nxt = np.empty(max(nsuper, 1), dtype=np.int64)
            self.lpos = np.empty(max(nsuper, 1), dtype=np.int64)
            self.buf1 = np.empty(max(block, 1))
            self.buf2 = np.empty(max(int(nr.max()) if n else 1, 1) * PANEL)
            self.buf3 = np.empty(max(block, 1))
            # the column-by-column factors are not needed: free them (memory ~ 3 nnz(L))
            self.Lp, self.Li, self.Lx, self.Rp, self.Rc, self.Rpos = (
                one_i, one_i, one_f, one_i, one_i, one_i)
            self.D = self.Dinv = self.fwork = one_f
        else:
            self.sup_ptr = one_i  # one entry: no supernodes (the loop's switch)
            self.rows_ptr = self.rows = self.vals_ptr = self.col_super = one_i
            self.amap = self.imap = self.head = self.nxt = self.lpos = one_i
            self.X = self.buf1 = self.buf2 = self.buf3 = one_f
            self.D = np.empty(n)
            self.Dinv = np.empty(n)
            self.fwork = np.zeros(n)
        self.ticks = np.zeros(N_TICKS)

    @property
    def arrays(self):
        """What the compiled loop needs, in :func:`cellnet.numerics._kernels.network_integrate`'s
        order: ``(perm, Ap, Ai, Ax, diag_pos, degree, Lp, Li, Lx, Rp, Rc, Rpos, D, Dinv,
        fwork, work, sup_ptr, rows_ptr, rows, vals_ptr, col_super, amap, X, imap, head, nxt,
        lpos, buf1, buf2, buf3, ticks)``; the arrays of the kernel not in use have one entry
        (``sup_ptr`` has one entry exactly when the up-looking kernel is used); ``ticks``
        accumulates the loop's cycles per phase (:data:`TICK_FACTOR` ...)."""
        return (self.perm, self.Ap, self.Ai, self.Ax, self.diag_pos, self.degree, self.Lp,
                self.Li, self.Lx, self.Rp, self.Rc, self.Rpos, self.D, self.Dinv,
                self.fwork, self.work, self.sup_ptr, self.rows_ptr, self.rows,
                self.vals_ptr, self.col_super, self.amap, self.X, self.imap, self.head,
                self.nxt, self.lpos, self.buf1, self.buf2, self.buf3, self.ticks)

    def factor(self, s):
        """Factorise ``diag(s) - L``; return ``-1`` or the failing permuted column."""
        self.Ax[self.diag_pos] = s + self.degree
        return stage_factor(self.n, *self.arrays[1:4], *self.arrays[6:16],
                            *self.arrays[16:30])

    def solve(self, b):
        """``x`` with ``(diag(s) - L) x = b`` for the last factorised ``s``."""
        x = np.empty(self.n)
        stage_solve(self.n, self.perm, self.Lp, self.Li, self.Lx, self.Dinv, self.sup_ptr,
                    self.rows_ptr, self.rows, self.vals_ptr, self.X,
                    np.ascontiguousarray(b, dtype=np.float64), x, self.work, self.buf1,
                    self.buf3)
        return x
