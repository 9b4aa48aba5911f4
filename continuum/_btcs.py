"""The paper's baseline for the rod: BTCS, backward Euler in time, centred in space.

Same semi-discretisation as :mod:`continuum.rod` (the cell-centred finite volumes with
harmonic face conductances, so the two schemes converge to the same solution as the time step
goes to zero), integrated with backward Euler at a fixed step. Each step solves the nonlinear
system ``y - y_n - dt f(y) = 0`` by Newton's method with the exact Jacobian; the grown lengths
are eliminated cell by cell and the remaining tridiagonal system is solved with
:func:`scipy.linalg.solve_banded`. Plain numpy, first order in time: the benchmark baseline.

The water taken up is ledgered as ``Q_{n+1} = Q_n + dt q(y_{n+1})``; since
``sum(l_{n+1}) - sum(l_n) = dt sum(f_l(y_{n+1}))`` up to the Newton residual, the balance is
kept to the Newton tolerance.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded

from continuum import _rod_kernels as RK
from continuum import _rod_numpy as RN


def _newton_step(V0, G0, dt, P, bc, eulerian, c0, green, tol, max_iter):
    V, G = V0.copy(), G0.copy()
    n = V.size
    ab = np.zeros((3, n))
    for it in range(1, max_iter + 1):
        fV, fG, _ = RN.rhs_numpy(V, G, P, bc, eulerian, c0, green)
        rV = V - V0 - dt * fV
        rG = G - G0 - dt * fG
        J = RN.jacobian_numpy(V, G, P, bc, eulerian, c0, green)
        # (I - dt J) d = -r ; eliminate dG = (-rG + dt gV dV)/(1 - dt gG)
        den = 1.0 - dt * J[RK.GR_G]
        mm = dt * J[RK.GR_V] / den
        qg = -rG / den
        ab[1] = 1.0 - dt * (J[RK.J_D] + J[RK.G_D] * mm)
        ab[0, 1:] = -dt * (J[RK.J_U, :-1] + J[RK.G_U, :-1] * mm[1:])
        ab[2, :-1] = -dt * (J[RK.J_L, 1:] + J[RK.G_L, 1:] * mm[:-1])
        b = -rV + dt * J[RK.G_D] * qg
        b[1:] += dt * J[RK.G_L, 1:] * qg[:-1]
        b[:-1] += dt * J[RK.G_U, :-1] * qg[1:]
        dV = solve_banded((1, 1), ab, b)
        dG = qg + mm * dV
        V += dV
        G += dG
        if not (np.all(V > 0) and np.all(G > 0)):
            raise FloatingPointError("BTCS: Newton left the physical domain (non-positive "
                                     "length); reduce fixed_step")
        if max(np.max(np.abs(dV) / V), np.max(np.abs(dG) / G)) < tol:
            return V, G, it
    raise FloatingPointError(f"BTCS: Newton did not converge in {max_iter} iterations")


def integrate(V, G, P, bc, eulerian, c0, green, t0, t1, dt, t_eval, *, newton_tol=1e-10,
              max_iter=30):
    """Backward-Euler steps of size ``dt`` (the last one shortened) from ``t0`` to ``t1``.

    Outputs at ``t_eval`` by linear interpolation between steps (consistent with the first
    order of the scheme). Returns ``out_V, out_G, counters, status`` like the Rodas4 path:
    counters = steps, 0, linear solves (Newton iterations), rhs evaluations, Jacobian
    evaluations, water taken up.
    """
    V = np.array(V, dtype=float)
    G = np.array(G, dtype=float)
    nt = t_eval.size
    out_V = np.full((nt, V.size), np.nan)
    out_G = np.full((nt, V.size), np.nan)
    counters = np.zeros(6)
    i_out = 0
    t = t0
    while i_out < nt and t_eval[i_out] <= t:
        out_V[i_out], out_G[i_out] = V, G
        i_out += 1
    n_steps = int(np.ceil((t1 - t0) / dt * (1 - 1e-12)))
    status = ""
    for step in range(n_steps):
        t_new = t1 if step == n_steps - 1 else t0 + (step + 1) * dt
        h = t_new - t
        try:
            V1, G1, its = _newton_step(V, G, h, P, bc, eulerian, c0, green, newton_tol,
                                       max_iter)
        except FloatingPointError as exc:
            status = f"{exc} at t={t:.6g}"
            stretch = V / G  # the last accepted state: say whether a cell is emptying
            i = int(np.argmin(stretch))
            if stretch[i] < 0.05:
                status += (f"; cell {i} is driven towards zero volume (non-positive length "
                           f"ahead, l/g = {stretch[i]:.3g})")
            break
        _, _, q = RN.rhs_numpy(V1, G1, P, bc, eulerian, c0, green)
        counters[0] += 1
        counters[2] += its
        counters[3] += its + 1
        counters[4] += its
        counters[5] += h * q
        while i_out < nt and t_eval[i_out] <= t_new:
            th = (t_eval[i_out] - t) / h
            out_V[i_out] = (1 - th) * V + th * V1
            out_G[i_out] = (1 - th) * G + th * G1
            i_out += 1
        V, G, t = V1, G1, t_new
    return out_V, out_G, counters, status
