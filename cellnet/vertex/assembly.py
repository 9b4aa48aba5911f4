"""The vertex model's residual and Jacobian on a tissue (:class:`_Assembly`, through the
compiled kernels of :mod:`cellnet.vertex._kernels`), the pattern of its Rodas4 stage matrix
(ordered once per topology) and the stage factorisation."""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cellnet.numerics.integrate import IndefiniteLDL
from cellnet.numerics.loop import fill_reducing_order

from . import _kernels as VK
from .topology import _align


def _corner_cross(X, ptr, cyc):
    """Shoelace terms of every corner, relative to each cell's first vertex."""
    nc = ptr.size - 1
    m = np.diff(ptr)
    cell = np.repeat(np.arange(nc), m)
    local = np.arange(cyc.size) - ptr[cell]
    nxt = cyc[ptr[cell] + (local + 1) % m[cell]]
    o = X[cyc[ptr[:-1]]][cell]
    a, b = X[cyc] - o, X[nxt] - o
    return a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]


class _SingularJacobian(Exception):
    pass


class _Assembly:
    """Residual and sparse Jacobian of one run, with the CSC pattern computed once."""

    def __init__(self, args, cidx, cval, r0, nv, nc, nw, n_corners, X_ref):
        self.args = args
        self.cidx, self.cval, self.r0 = cidx, cval, r0
        self.X_ref = X_ref
        self.length = float(np.mean(np.hypot(*(X_ref[args[2][:, 1]] - X_ref[args[2][:, 0]]).T)))
        self.nv, self.nc, self.nw = nv, nc, nw
        self.oP, self.oM, self.oV, self.oL = (int(v) for v in VK.offsets(nv, nc))
        self.N = self.oL + nw
        self.na = self.oV  # algebraic unknowns come first
        self.F = np.empty(self.N)
        self.psi = np.empty(nc)
        self.dpsi = np.empty(nc)
        nt = VK.n_triplets(nv, nc, nw, n_corners)
        self.rows = np.empty(nt, dtype=np.int64)
        self.cols = np.empty(nt, dtype=np.int64)
        self.vals = np.empty(nt)
        self.mass = np.empty(nt)
        self._map = None
        self._stages = {}

    def stages(self, reduce):
        """The :class:`_StagePattern` of this topology (built on first use)."""
        key = bool(reduce)
        if key not in self._stages:
            if self._map is None:  # the pattern only: any state with positive lengths
                self.jacobian(self.state(self.X_ref, np.zeros(self.nc), np.ones(self.nc),
                                         np.ones(self.nw)))
            self._stages[key] = _StagePattern(self, key)
        return self._stages[key]

    def state(self, X, p, V, L):
        y = np.zeros(self.N)
        y[:2 * self.nv] = X.ravel()
        y[self.oP:self.oP + self.nc] = p
        y[self.oV:self.oV + self.nc] = V
        y[self.oL:] = L
        return y

    def residual(self, y, out=None):
        """``(F, exchange rate)``; ``F`` is a fresh array unless ``out`` is given."""
        out = np.empty(self.N) if out is None else out
        ex = VK.residual(y, *self.args, self.cidx, self.cval, self.r0, out, self.psi, self.dpsi)
        return out, ex

    def jacobian(self, y):
        """``(J, M)`` in one CSC pattern (``M`` the mass matrix, data only changes in ``J``)."""
        VK.jacobian_triplets(y, *self.args, self.cidx, self.cval, self.rows, self.cols, self.vals,
                             self.mass, self.psi, self.dpsi)
        if self._map is None:
            key = self.cols * self.N + self.rows
            uniq, inv = np.unique(key, return_inverse=True)
            self._map = inv
            self._indices = (uniq % self.N).astype(np.int32)
            self._indptr = np.searchsorted(uniq // self.N, np.arange(self.N + 1)).astype(
                np.int32)
            self._nnz = uniq.size
            self._mass_data = np.bincount(inv, weights=self.mass, minlength=uniq.size)
            self._cols_csc = np.repeat(np.arange(self.N), np.diff(self._indptr))
            rows = self._indices
            self._water_entries = np.flatnonzero((rows >= self.oV) & (rows < self.oV + self.nc))
        data = np.bincount(self._map, weights=self.vals, minlength=self._nnz)
        return data

    def matrix(self, data):
        return sp.csc_matrix((data, self._indices, self._indptr), shape=(self.N, self.N))

    def scales(self, y):
        """Scales of the residual rows (force, area, rigid) for convergence tests."""
        e = np.empty(self.nw)
        VK.wall_strain(y, self.nv, self.nc, self.args[2], e)
        T = np.abs(self.args[6] * e)
        f = max(float(T.max()), 1e-300)
        V = y[self.oV:self.oV + self.nc]
        return f, V

    def scaled_residual(self, y, F=None):
        """Largest residual of the algebraic equations, forces relative to the largest tension
        and areas relative to the cell's volume (dimensionless)."""
        if F is None:
            F, _ = self.residual(y)
        f, V = self.scales(y)
        r_force = np.max(np.abs(F[:2 * self.nv])) / f
        r_area = np.max(np.abs(F[self.oP:self.oP + self.nc]) / V)
        r_rigid = np.max(np.abs(F[self.oM:self.oM + 3])) / self.length
        return float(max(r_force, r_area, r_rigid))

    def aligned(self, y):
        """Vertex positions of ``y`` moved rigidly onto the reference configuration: the
        same vertex centroid and the rotation that best fits it (Procrustes), ``(nv, 2)``."""
        return _align(y[:2 * self.nv].reshape(self.nv, 2), self.X_ref)


class _StagePattern:
    """The Rodas stage matrices ``S = sigma M - J`` of one topology, on a fixed pattern.

    Everything that depends only on the topology is done once (per tissue, so again after a
    division): the pattern of the matrix that is factorised, a fill-reducing ordering of it
    (METIS nested dissection, :func:`cellnet.numerics._ldl.fill_reducing_order`) and the maps that
    scatter the Jacobian's values into it in that order. Each step then only fills values
    and runs SuperLU's numeric factorisation with the ``NATURAL`` (given) column order.

    With ``reduce`` (fixed osmolytes: the ``(V, L)`` block of ``S`` is diagonal) that block
    is eliminated and the Schur complement ``R = S_aa - S_ad S_dd^-1 S_da`` on the algebraic
    unknowns is factorised, about 40 % fewer unknowns than ``S``; ``k_a`` is solved from it
    and ``k_d = S_dd^-1 (b_d - S_da k_a)``. Without it the whole ``S`` is factorised. The
    Newton iterations of the equilibrium use the algebraic block ``-J_aa`` on the same
    pattern (the elimination terms set to zero).
    """

    def __init__(self, asm, reduce):
        t = time.perf_counter()
        N, na = asm.N, asm.na
        self.blocks = (asm.nv, asm.nc, asm.oP, asm.oM, asm.cidx, asm.cval)
        self._symmetric = None
        indptr, indices = asm._indptr, asm._indices
        col = np.repeat(np.arange(N), np.diff(indptr))
        row = indices.astype(np.int64)
        self.N, self.reduce = N, reduce
        n = na if reduce else N
        self.n = n
        keep = (row < n) & (col < n)
        self.e_direct = np.flatnonzero(keep)
        pr, pc = [row[keep]], [col[keep]]
        if reduce:
            # the diagonal of S_dd, and the entries of S_ad (column k >= na) and S_da (row k)
            diag = np.flatnonzero((row == col) & (row >= na))
            self.e_diag = diag[np.argsort(row[diag])]
            if self.e_diag.size != N - na:
                raise RuntimeError("_StagePattern: internal error, missing (V, L) diagonal")
            ad = np.flatnonzero((row < na) & (col >= na))
            da = np.flatnonzero((row >= na) & (col < na))
            self.S_ad = (ad, row[ad], col[ad] - na)
            self.S_da = (da, row[da] - na, col[da])
            # products S_ad[r, k] S_da[k, c] for every k: all pairs of one k's column/row
            by_k_ad = np.argsort(col[ad], kind="stable")
            by_k_da = np.argsort(row[da], kind="stable")
            k_ad = col[ad][by_k_ad] - na
            k_da = row[da][by_k_da] - na
            cnt_ad = np.bincount(k_ad, minlength=N - na)
            cnt_da = np.bincount(k_da, minlength=N - na)
            st_ad = np.concatenate([[0], np.cumsum(cnt_ad)])
            st_da = np.concatenate([[0], np.cumsum(cnt_da)])
            kk = np.repeat(np.arange(N - na), cnt_ad * cnt_da)
            # within each k: index i over its ad entries, j over its da entries
            local = np.arange(kk.size) - np.repeat(np.concatenate(
                [[0], np.cumsum(cnt_ad * cnt_da)])[:-1], cnt_ad * cnt_da)
            nda = cnt_da[kk]
            i_ad = ad[by_k_ad][st_ad[kk] + local // np.maximum(nda, 1)]
            j_da = da[by_k_da][st_da[kk] + local % np.maximum(nda, 1)]
            self.prod = (i_ad, kk, j_da)
            pr.append(row[i_ad])
            pc.append(col[j_da])
        pr, pc = np.concatenate(pr), np.concatenate(pc)
        key = pc * n + pr
        uniq, inv = np.unique(key, return_inverse=True)
        pattern = sp.csc_matrix((np.ones(uniq.size), (uniq % n, uniq // n)), shape=(n, n))
        self.perm = fill_reducing_order(pattern)
        iperm = np.empty(n, dtype=np.int64)
        iperm[self.perm] = np.arange(n)
        # the same entries in the permuted matrix, CSC order
        pkey = iperm[uniq // n] * n + iperm[uniq % n]
        order = np.argsort(pkey)
        where = np.empty(uniq.size, dtype=np.int64)
        where[order] = np.arange(uniq.size)
        pk = pkey[order]
        self.indices = (pk % n).astype(np.int32)
        self.indptr = np.searchsorted(pk // n, np.arange(n + 1)).astype(np.int32)
        self.nnz = uniq.size
        pos = where[inv]
        self.pos_direct = pos[:self.e_direct.size]
        self.pos_prod = pos[self.e_direct.size:]
        self.analysis_seconds = time.perf_counter() - t

    def _lu(self, data, counters):
        t = time.perf_counter()
        M = sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))
        try:
            lu = spla.splu(M, permc_spec="NATURAL", diag_pivot_thresh=0.1)
        finally:
            if counters is not None:
                counters["factor_seconds"] += time.perf_counter() - t
        return lu

    def stage(self, S, counters=None):
        """Factorise the stage matrix with CSC values ``S`` (the assembly's pattern)."""
        data, d_inv = self._values(S, counters)
        return _StageLU(self, self._lu(data, counters), S, d_inv, counters)

    def _values(self, S, counters):
        """The factorised matrix's values on this pattern and ``1/diag(S_dd)`` (reduced)."""
        t = time.perf_counter()
        data = np.bincount(self.pos_direct, S[self.e_direct], minlength=self.nnz)
        d_inv = None
        if self.reduce:
            d = S[self.e_diag]
            if not np.all(np.abs(d) > 1e-8 * np.abs(d).max()):
                raise _NoElimination()
            d_inv = 1.0 / d
            i_ad, kk, j_da = self.prod
            data -= np.bincount(self.pos_prod, S[i_ad] * d_inv[kk] * S[j_da],
                                minlength=self.nnz)
        if counters is not None:
            counters["assembly_seconds"] += time.perf_counter() - t
        return data, d_inv

    def _symmetric_setup(self):
        """The symmetric saddle point's pattern on ``(x, p, mu)`` and its ``L D L^T``, once.

        Each pair of the reduced matrix ``R`` once: ``(x, x)``, ``(p, p)`` and the
        multipliers' entries from the upper triangle (``R`` is symmetric there), the
        ``(x, p)`` coupling from ``R``'s ``(x, p)`` block ``-B^T`` (its ``(p, x)`` block,
        ``-B + D^-1 dF_V/dx``, is not the transpose: the water flux depends on the wall
        lengths), and the rigid-motion rows ``C`` as ``rho C^T C`` on the positions (an
        augmented Lagrangian: the same solution, no rigid modes left); the multipliers are
        ordered last, which makes the matrix quasi-definite."""
        nv, nc, oP, oM, cidx, cval = self.blocks
        n = self.n
        col = np.repeat(np.arange(n), np.diff(self.indptr))
        a, b = self.perm[self.indices.astype(np.int64)], self.perm[col]  # R[a, b]

        def block(i):
            return np.where(i < 2 * nv, 0, np.where(i < oM, 1, 2))

        ba, bb = block(a), block(b)
        keep = ((ba == 0) & (bb == 1)) | (((ba == bb) | (ba == 2) | (bb == 2)) & (a <= b))
        coords = np.unique(cidx)
        Cd = np.zeros((3, coords.size))
        for r in range(3):
            for c in range(2):
                Cd[r, np.searchsorted(coords, cidx[r, c])] += cval[r, c]
        CtC = Cd.T @ Cd
        u, v = np.triu_indices(coords.size)
        q = np.flatnonzero(keep)
        self._symmetric = dict(
            q=q, a=a[q], b=b[q], aug=CtC[u, v], x_diag=q[(a[q] == b[q]) & (ba[q] == 0)],
            C=sp.csr_matrix((cval.ravel(), (np.repeat(np.arange(3), 2), cidx.ravel())),
                            shape=(3, n)),
            ldl=IndefiniteLDL(np.concatenate([a[q], coords[u]]),
                              np.concatenate([b[q], coords[v]]), n,
                              last=np.arange(oM, oM + 3)))

    def symmetric(self, S, counters=None):
        """Factorise the reduced stage matrix in the structure it has: ``L D L^T`` of its
        symmetric saddle-point part (:meth:`_symmetric_setup`, pressures scaled by
        ``sqrt(D_V)``), the rest left to iterative refinement in the solves
        (:class:`_SymmetricStage`). Raises :class:`_NoElimination` (the caller falls back to
        the LU) when a pivot is too small or ``D_V`` not positive."""
        if not self.reduce:
            raise _NoElimination()
        data, d_inv = self._values(S, counters)
        t = time.perf_counter()
        if self._symmetric is None:
            self._symmetric_setup()
        sym = self._symmetric
        nv, nc, oP, oM, cidx, cval = self.blocks
        d_V = 1.0 / d_inv[:nc]  # the V rows come first in the differential block
        if not np.all(d_V > 0.0):
            raise _NoElimination()
        scale = np.ones(self.n)
        scale[oP:oP + nc] = np.sqrt(d_V)
        rho = float(np.abs(data[sym["x_diag"]]).max())
        values = np.concatenate([data[sym["q"]] * scale[sym["a"]] * scale[sym["b"]],
                                 rho * sym["aug"]])
        bad = sym["ldl"].factor(values)
        if counters is not None:
            counters["factor_seconds"] += time.perf_counter() - t
        if bad >= 0:
            raise _NoElimination()
        return _SymmetricStage(self, data, scale, rho, S, d_inv, counters)

    def newton(self, J):
        """Factorise ``-J_aa`` (reduced pattern only) for the equilibrium's Newton step."""
        data = np.bincount(self.pos_direct, -J[self.e_direct], minlength=self.nnz)
        return _StageLU(self, self._lu(data, None), None, None, None)


class _NoElimination(Exception):
    """The (V, L) diagonal has no safe pivot: factorise the whole stage matrix instead."""


class _StageLU:
    """Solves with one factorised stage matrix (see :class:`_StagePattern`)."""

    def __init__(self, pattern, lu, S, d_inv, counters):
        self.p, self.lu, self.d_inv, self.c = pattern, lu, d_inv, counters
        if d_inv is not None:
            n, N = pattern.n, pattern.N
            e, r, k = pattern.S_ad
            self.S_ad = sp.csr_matrix((S[e], (r, k)), shape=(n, N - n))
            e, k, c = pattern.S_da
            self.S_da = sp.csr_matrix((S[e], (k, c)), shape=(N - n, n))

    def _solve_perm(self, b):
        perm = self.p.perm
        x = np.empty_like(b)
        x[perm] = self.lu.solve(b[perm])
        return x

    def solve(self, b):
        t = time.perf_counter()
        if self.d_inv is None:
            x = self._solve_perm(b)
        else:
            n = self.p.n
            b_d = b[n:]
            k_a = self._solve_perm(b[:n] - self.S_ad @ (self.d_inv * b_d))
            x = np.concatenate([k_a, self.d_inv * (b_d - self.S_da @ k_a)])
        if self.c is not None:
            self.c["solve_seconds"] += time.perf_counter() - t
        return x


class _SymmetricStage(_StageLU):
    """Solves with the ``L D L^T`` of the reduced stage matrix's symmetric part
    (:meth:`_StagePattern.symmetric`): ``R k = b`` by iterative refinement
    ``k += R_sym^-1 (b - R k)`` to a backward error of ``1e-14`` (2-4 solves: the
    unsymmetric rest is ~2e-5 of ``R``); where it does not get there in
    :data:`REFINEMENT_LIMIT` solves the step's LU is factorised and used instead."""

    REFINEMENT_LIMIT = 20

    def __init__(self, pattern, data, scale, rho, S, d_inv, counters):
        super().__init__(pattern, None, S, d_inv, counters)
        self.data, self.scale, self.rho = data, scale, rho
        self.R = sp.csc_matrix((data, pattern.indices, pattern.indptr),
                               shape=(pattern.n, pattern.n))
        self.R_max = float(np.abs(data).max())

    def _product(self, x):
        """``(R + rho C^T C) x`` in the caller's numbering."""
        perm, C = self.p.perm, self.p._symmetric["C"]
        y = np.empty_like(x)
        y[perm] = self.R @ x[perm]
        return y + self.rho * (C.T @ (C @ x))

    def _solve_perm(self, b0):
        p = self.p
        ldl, C = p._symmetric["ldl"], p._symmetric["C"]
        oM = p.blocks[3]
        s = self.scale
        # the multipliers' rows read -C k = b_mu: rho C^T (C k + b_mu) = 0 is added to the
        # force rows, which keeps the solution
        b = b0 - self.rho * (C.T @ b0[oM:oM + 3])
        x = s * ldl.solve(s * b)
        b_max = float(np.abs(b).max())
        for _ in range(self.REFINEMENT_LIMIT):
            r = b - self._product(x)
            if np.max(np.abs(r)) <= 1e-14 * (self.R_max * np.max(np.abs(x)) + b_max):
                return x
            x += s * ldl.solve(s * r)
            if self.c is not None:
                self.c["refinement_solves"] = self.c.get("refinement_solves", 0) + 1
        if self.lu is None:  # not converging: this step's LU after all
            self.lu = p._lu(self.data, self.c)
        return super()._solve_perm(b0)


def _factor(M):
    """Sparse LU of a KKT-type matrix (zero diagonal blocks): minimum-degree ordering on
    ``A^T + A`` with threshold pivoting, which keeps the fill near 60 per unknown on
    honeycombs where the default column ordering gives twice that."""
    return spla.splu(M.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1)
