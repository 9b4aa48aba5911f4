"""Rodas4 on the vertex model's index-1 DAE (singular mass matrix), Newton for consistent
states, and the diagnosis of a tissue that loses its stability (which wall, which cell)."""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse.linalg as spla

from cellnet.numerics import loop as RK
from cellnet.numerics.integrate import vertex_stage_solver

from . import _kernels as VK
from .assembly import _NoElimination, _SingularJacobian
from .result import LossOfStability


def _pressure_guess(asm, y):
    """Least-squares pressures balancing the wall tensions at the given positions."""
    F, _ = asm.residual(y)
    data = asm.jacobian(y)
    J = asm.matrix(data).tocsr()
    B_T = J[:2 * asm.nv, asm.oP:asm.oP + asm.nc]
    # forces = elastic + B^T p: choose p minimising |elastic + B^T p|, from the normal
    # equations (B B^T is a small SPD matrix; B has full row rank, one row per cell)
    elastic = F[:2 * asm.nv] - B_T @ y[asm.oP:asm.oP + asm.nc]
    normal = (B_T.T @ B_T).tocsc()
    return spla.splu(normal, permc_spec="MMD_AT_PLUS_A").solve(-(B_T.T @ elastic))


def _newton(asm, y, *, tol, max_iterations, t, where):
    """Solve the algebraic equations for ``(x, p, mu)`` at fixed ``(V, L)``, in place.

    Damped Newton (halving until the scaled residual decreases). Returns the iterations.
    """
    na = asm.na
    r = asm.scaled_residual(y)
    when = "" if t is None else f" at t={t:.6g}"
    for it in range(1, max_iterations + 1):
        if r < tol:
            return it - 1
        F, _ = asm.residual(y)
        try:
            dz = asm.stages(True).newton(asm.jacobian(y)).solve(F[:na])
        except RuntimeError:
            raise LossOfStability(f"{where}{when}: singular equilibrium Jacobian; "
                                  f"{_diagnose(asm, y)}") from None
        if not np.all(np.isfinite(dz)):
            raise LossOfStability(f"{where}{when}: singular equilibrium Jacobian; "
                                  f"{_diagnose(asm, y)}")
        step = 1.0
        while True:
            z = y.copy()
            z[:na] += step * dz
            rz = asm.scaled_residual(z) if _geometry_ok(asm, z) else np.inf
            if rz < r or step < 1e-3:
                break
            step *= 0.5
        if not np.isfinite(rz):
            raise LossOfStability(f"{where}{when}: Newton left the admissible shapes; "
                                  f"{_diagnose(asm, y)}")
        y[:na] = z[:na]
        r = rz
    if r < tol:
        return max_iterations
    raise LossOfStability(f"{where}{when}: Newton did not converge in {max_iterations} "
                          f"iterations (scaled residual {r:.3e}); {_diagnose(asm, y)}")


def _geometry_ok(asm, y):
    X = y[:2 * asm.nv]
    if not np.all(np.isfinite(X)):
        return False
    wv = asm.args[2]
    d = X.reshape(-1, 2)[wv[:, 1]] - X.reshape(-1, 2)[wv[:, 0]]
    return bool(np.all(np.hypot(d[:, 0], d[:, 1]) > 0))


def _wall_text(asm, w):
    wv, wc = asm.args[2], asm.args[3]
    cells = [int(c) for c in wc[w] if c >= 0]
    between = (f"between cells {cells[0]} and {cells[1]}" if len(cells) == 2
               else f"outer wall of cell {cells[0]}")
    return f"wall {w} (vertices {wv[w, 0]}-{wv[w, 1]}, {between})"


def _instability(asm, y):
    """A sentence naming what makes ``y`` unstable (a slack wall, a folded cell), or None."""
    e = np.empty(asm.nw)
    VK.wall_strain(y, asm.nv, asm.nc, asm.args[2], e)
    w = int(np.argmin(e))
    if not e[w] > 0:
        return (f"{_wall_text(asm, w)} lost its tension (strain {e[w]:.3g}): the walls "
                "of this model bear no compression")
    cell, worst = VK.worst_corner(y, asm.args[4], asm.args[5])
    if not worst > 0:
        return f"cell {cell} folded over (a corner triangle of signed area {worst:.3g} " \
               "relative to the cell)"
    return None


def _diagnose(asm, y):
    """What the state looks like where a run or a solve stopped."""
    problem = _instability(asm, y)
    if problem is not None:
        return problem
    e = np.empty(asm.nw)
    VK.wall_strain(y, asm.nv, asm.nc, asm.args[2], e)
    w = int(np.argmin(e))
    return (f"every wall is in tension (least strained: {_wall_text(asm, w)}, strain "
            f"{e[w]:.3g}); the equilibrium is near a bifurcation")


class _Rodas:
    """Rodas4 steps of ``M y' = F(y)`` with the full sparse Jacobian (one LU per step)."""

    def __init__(self, asm, y, *, rtol, atol, counters, solver="auto"):
        self.asm = asm
        self.y = y.copy()
        self.rtol, self.atol = rtol, atol
        self.c = counters
        self.F0, self.ex0 = asm.residual(self.y)
        self.c["rhs_evaluations"] += 1
        self.data = None  # Jacobian at self.y, reused after a rejection
        self.exchanged = 0.0
        nc, nw = asm.nc, asm.nw
        V, L = y[asm.oV:asm.oV + nc], y[asm.oL:]
        self.length = float(np.mean(L))
        # floors of the error scale: volumes atol, lengths the matching length, pressures
        # 1e-3 rtol of the initial pressure scale, positions rtol of the mean wall length
        self.atol_L = atol * self.length / float(np.mean(V))
        self.atol_p = None
        self.diff = np.zeros(asm.N, dtype=bool)
        self.diff[asm.oV:] = True
        self.step_residual = 0.0
        # with fixed osmolytes the (V, L) block of the stage matrix is diagonal: it is
        # eliminated before the LU (about 40 % fewer unknowns, 1.7x faster at 4e3 cells)
        self.solver = vertex_stage_solver(solver, bool(asm.args[14]))
        self.reduce = self.solver in ("superlu", "ldl")

    def _factor_stage(self, S):
        a = self.asm
        if self.solver == "ldl":
            try:
                return a.stages(True).symmetric(S, self.c)
            except _NoElimination:
                pass
        if self.reduce:
            try:
                return a.stages(True).stage(S, self.c)
            except _NoElimination:
                pass
        return a.stages(False).stage(S, self.c)

    def initial_step(self, span):
        a = self.asm
        d = self.diff
        scale = self._scale(self.y, self.y)
        d0 = np.max(np.abs(self.y[d]) / scale[d])
        d1 = np.max(np.abs(self.F0[d]) / scale[d])
        if d1 <= 1e-300:
            return 0.1 * span
        return float(min(0.1 * span, 0.01 * d0 / d1))

    def _scale(self, y0, y1):
        a = self.asm
        s = np.empty(a.N)
        nc = a.nc
        p0 = np.abs(y0[a.oP:a.oP + nc])
        if self.atol_p is None:
            self.atol_p = 1e-3 * max(float(p0.max()), 1e-300)
        s[:2 * a.nv] = self.rtol * self.length + self.atol_L
        s[a.oP:a.oP + nc] = self.atol_p + self.rtol * np.maximum(p0, np.abs(y1[a.oP:a.oP + nc]))
        s[a.oM:a.oM + 3] = np.inf  # multipliers of the rigid constraints: zero, not controlled
        s[a.oV:a.oV + nc] = self.atol + self.rtol * np.maximum(
            np.abs(y0[a.oV:a.oV + nc]), np.abs(y1[a.oV:a.oV + nc]))
        s[a.oL:] = self.atol_L + self.rtol * np.maximum(np.abs(y0[a.oL:]), np.abs(y1[a.oL:]))
        return s

    def try_step(self, h):
        """One Rodas4 step of size ``h`` from ``self.y``: ``(physical, err, y1)``."""
        a = self.asm
        A, C, Mw, gamma = RK.RODAS_A, RK.RODAS_C, RK.RODAS_M, RK.RODAS_GAMMA
        ns = Mw.size
        y0 = self.y
        if self.data is None:
            t = time.perf_counter()
            self.data = a.jacobian(y0)
            self.c["jacobian_evaluations"] += 1
            # gradient of the exchange rate: the column sums of the water rows
            self.grad_ex = np.bincount(a._cols_csc[a._water_entries],
                                       self.data[a._water_entries], minlength=a.N)
            self.c["assembly_seconds"] += time.perf_counter() - t
        sigma = 1.0 / (h * gamma)
        try:
            lu = self._factor_stage(sigma * a._mass_data - self.data)
        except RuntimeError:
            raise _SingularJacobian() from None
        self.c["factorisations"] += 1
        K = np.empty((ns, a.N))
        ex = np.empty(ns)
        d = self.diff
        for s in range(ns):
            if s == 0:
                R = self.F0.copy()
                ex[0] = self.ex0
            else:
                Y = y0 + A[s, :s] @ K[:s]
                if not _admissible(a, Y):
                    return False, np.inf, None
                R, ex[s] = a.residual(Y)
                self.c["rhs_evaluations"] += 1
                R[d] += ((C[s, :s] / h) @ K[:s])[d]
            K[s] = lu.solve(R)
            self.c["linear_solves"] += 1
        if not np.all(np.isfinite(K)):
            return False, np.inf, None
        y1 = y0 + Mw @ K
        if not _admissible(a, y1):
            return False, np.inf, None
        scaled = np.abs(K[ns - 1]) / self._scale(y0, y1)
        # positions: the length of each vertex's error vector, so that the control does not
        # depend on the orientation of the tissue
        ex_v = K[ns - 1, :2 * a.nv].reshape(a.nv, 2)
        scaled[:2 * a.nv] = np.repeat(np.hypot(ex_v[:, 0], ex_v[:, 1]), 2) / (
            self.rtol * self.length + self.atol_L)
        err = float(np.max(scaled))
        # water exchanged in this step, from the stage recursion of the summed water rows:
        # sigma sum(K_V,s) = E(Y_s) + grad E . K_s + sum_j C_sj sum(K_V,j) / h
        sums = np.empty(ns)
        for s in range(ns):
            sums[s] = (ex[s] + self.grad_ex @ K[s] + (C[s, :s] / h) @ sums[:s]) / sigma
        self._pending_exchange = float(Mw @ sums)
        self.h = h
        return True, err, y1

    def accept(self, y1):
        a = self.asm
        self.y_prev, self.F_prev = self.y, self.F0
        self.y = y1
        self.F0, self.ex0 = a.residual(y1)
        self.c["rhs_evaluations"] += 1
        self.step_residual = max(self.step_residual, a.scaled_residual(y1, self.F0))
        self.data = None
        self.exchanged += self._pending_exchange

    def balance(self, total0):
        a = self.asm
        total = float(self.y[a.oV:a.oV + a.nc].sum())
        return dict(exchanged_volume=self.exchanged, step_residual=self.step_residual,
                    water_balance_error=(total - total0 - self.exchanged) / total0)


def _admissible(asm, y):
    """Positive volumes and rest lengths, finite values."""
    if not np.all(np.isfinite(y[asm.oV:])):
        return False
    return bool(np.all(y[asm.oV:] > 0.0) and _geometry_ok(asm, y))
