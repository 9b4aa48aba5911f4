"""Compiled kernels of the rod (:mod:`continuum.rod`): right-hand side, exact banded
Jacobian, the Thomas factorisation of the reduced stage matrix, and the rod's stage solver
for cellnet's one Rodas4 loop (:func:`cellnet.numerics._kernels.rodas_integrate`).

Arrays and scalars only, ``@njit(cache=True)``; the plain numpy twins are in
:mod:`continuum._rod_numpy`.

Parameter rows
--------------
The rod's per-cell parameter array uses cellnet's row layout (:mod:`cellnet.numerics._kernels`,
``P_*``) for the rows both models have (stiffness, ``1/tau``, strain threshold, bulk
exchange rate and source potential) and one row of its own after them, the permeability
``R_K``; cellnet's outer-wall and osmotic rows are zero here.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit
from numba.extending import overload

from cellnet.numerics import loop as CK

# rows of the per-cell parameter array: cellnet's layout, plus the permeability
R_E = CK.P_E              # stiffness f (units E0)
R_INVTAU = CK.P_INV_TAU   # 1/tau (1 in the paper's units)
R_EPSSTAR = CK.P_EPS_STAR  # strain threshold eps* (-)
R_KB = CK.P_K             # bulk exchange rate k (1/tau)
R_PSTAR = CK.P_PSI_STAR   # bulk source potential p* (E0)
R_K = CK.N_PARAMS         # permeability K (units K0), the rod's own row
N_ROWS = CK.N_PARAMS + 1
# rows of the boundary array bc (3, 2): [resistance 1/kr, open (0/1), psi_b], column 0 = left
# rows of the Jacobian array (10, n)
J_L, J_D, J_U, G_L, G_D, G_U, GR_V, GR_G, DQ_V, DQ_G = range(10)
N_JAC = 10


# ------------------------------------------------------------------------------------------
# compiled kernels
# ------------------------------------------------------------------------------------------

@njit(cache=True)
def rod_conductances(V, P, bc, eulerian, c0, cond):
    """Face conductances ``cond`` (n+1,): face ``j`` lies between cells ``j-1`` and ``j``.

    ``eulerian``: ``c_j = 1/(l_{j-1}/(2K_{j-1}) + l_j/(2K_j))`` (boundary faces: one half cell in
    series with the Robin resistance, zero when closed); otherwise ``cond = c0`` (frozen).
    """
    n = V.size
    if not eulerian:
        for j in range(n + 1):
            cond[j] = c0[j]
        return
    for j in range(1, n):
        cond[j] = 1.0 / (0.5 * V[j - 1] / P[R_K, j - 1] + 0.5 * V[j] / P[R_K, j])
    cond[0] = bc[1, 0] / (bc[0, 0] + 0.5 * V[0] / P[R_K, 0]) if bc[1, 0] > 0 else 0.0
    cond[n] = (bc[1, 1] / (bc[0, 1] + 0.5 * V[n - 1] / P[R_K, n - 1])
               if bc[1, 1] > 0 else 0.0)


@njit(cache=True)
def rod_rhs(V, G, P, bc, eulerian, c0, green, fV, fG, psi, cond):
    """Right-hand side ``dl/dt, dg/dt`` of the rod; returns the total inflow (length/time).

    The inflow is the bulk source plus the two boundary fluxes: ``sum(fV)`` up to round-off.
    """
    n = V.size
    rod_conductances(V, P, bc, eulerian, c0, cond)
    for i in range(n):
        psi[i] = P[R_E, i] * (V[i] / G[i] - 1.0)
    inflow = 0.0
    for i in range(n):
        q = P[R_KB, i] * V[i] * (P[R_PSTAR, i] - psi[i])
        inflow += q
        fV[i] = q
        g, _ = CK.growth_rate(V[i] / G[i], P[R_EPSSTAR, i], P[R_INVTAU, i], green)
        fG[i] = G[i] * g
    for j in range(1, n):
        flow = cond[j] * (psi[j - 1] - psi[j])  # from cell j-1 into cell j
        fV[j] += flow
        fV[j - 1] -= flow
    qL = cond[0] * (bc[2, 0] - psi[0])
    qR = cond[n] * (bc[2, 1] - psi[n - 1])
    fV[0] += qL
    fV[n - 1] += qR
    return inflow + qL + qR


@njit(cache=True)
def rod_jacobian(V, G, P, bc, eulerian, c0, green, psi, cond, J):
    """Exact Jacobian of :func:`rod_rhs` in banded form, ``J`` (N_JAC, n).

    Rows: ``J_VV`` (lower, diagonal, upper), ``J_VG`` (lower, diagonal, upper), the growth
    derivatives ``d(dg/dt)/dl, d(dg/dt)/dg`` (diagonal), and the derivatives of the total
    inflow ``dq/dl, dq/dg`` (for the water ledger). ``J_VV[i, i-1]`` is stored at ``[J_L, i]``,
    ``J_VV[i, i+1]`` at ``[J_U, i]``.
    """
    n = V.size
    rod_conductances(V, P, bc, eulerian, c0, cond)
    for r in range(N_JAC):
        for i in range(n):
            J[r, i] = 0.0
    for i in range(n):
        E = P[R_E, i]
        a = V[i] / G[i]
        psi[i] = E * (a - 1.0)
    for i in range(n):
        E = P[R_E, i]
        a = V[i] / G[i]
        w = E / G[i]
        u = -E * a / G[i]
        kb = P[R_KB, i]
        dv = kb * (P[R_PSTAR, i] - psi[i]) - kb * V[i] * w
        dg_ = -kb * V[i] * u
        J[J_D, i] += dv
        J[G_D, i] += dg_
        J[DQ_V, i] += dv
        J[DQ_G, i] += dg_
        g, dg = CK.growth_rate(a, P[R_EPSSTAR, i], P[R_INVTAU, i], green)
        J[GR_V, i] = dg
        J[GR_G, i] = g - a * dg
    for j in range(1, n):
        ia = j - 1
        ib = j
        c = cond[j]
        dpsi = psi[ia] - psi[ib]
        wa = P[R_E, ia] / G[ia]
        wb = P[R_E, ib] / G[ib]
        ua = -P[R_E, ia] * V[ia] / (G[ia] * G[ia])
        ub = -P[R_E, ib] * V[ib] / (G[ib] * G[ib])
        dfa = c * wa
        dfb = -c * wb
        if eulerian:
            dfa -= 0.5 * c * c / P[R_K, ia] * dpsi
            dfb -= 0.5 * c * c / P[R_K, ib] * dpsi
        gfa = c * ua
        gfb = -c * ub
        # fV[ib] += flow ; fV[ia] -= flow
        J[J_L, ib] += dfa
        J[J_D, ib] += dfb
        J[J_D, ia] -= dfa
        J[J_U, ia] -= dfb
        J[G_L, ib] += gfa
        J[G_D, ib] += gfb
        J[G_D, ia] -= gfa
        J[G_U, ia] -= gfb
    for side in range(2):
        i = 0 if side == 0 else n - 1
        c = cond[0] if side == 0 else cond[n]
        if c == 0.0:
            continue
        w = P[R_E, i] / G[i]
        u = -P[R_E, i] * V[i] / (G[i] * G[i])
        d = -c * w
        if eulerian:
            d -= 0.5 * c * c / P[R_K, i] * (bc[2, side] - psi[i])
        J[J_D, i] += d
        J[G_D, i] += -c * u
        J[DQ_V, i] += d
        J[DQ_G, i] += -c * u


@njit(cache=True)
def rod_factor(J, sigma, inv, m, Tl, piv, cp):
    """Factorise the reduced stage matrix ``sigma - J_VV - J_VG diag(m)`` (Thomas).

    ``K_G = Q + m K_V`` with ``Q = R_G inv``, ``inv = 1/(sigma - dg/dg)``,
    ``m = (d(dg/dt)/dl) inv`` eliminates the grown lengths cell by cell. Returns False when
    a pivot or ``inv`` is not positive (step too long): the caller shortens the step.
    """
    n = J.shape[1]
    ok = True
    for i in range(n):
        den = sigma - J[GR_G, i]
        inv[i] = 1.0 / den
        m[i] = J[GR_V, i] * inv[i]
        if not (den > 0.0):
            ok = False
    prev_cp = 0.0
    for i in range(n):
        d = sigma - J[J_D, i] - J[G_D, i] * m[i]
        if i > 0:
            lo = -(J[J_L, i] + J[G_L, i] * m[i - 1])
            Tl[i] = lo
            d -= lo * prev_cp
        else:
            Tl[i] = 0.0
        if not (d > 0.0 and np.isfinite(d)):
            ok = False
        piv[i] = 1.0 / d
        if i < n - 1:
            up = -(J[J_U, i] + J[G_U, i] * m[i + 1])
            prev_cp = up * piv[i]
            cp[i] = prev_cp
        else:
            cp[i] = 0.0
    return ok


@njit(cache=True)
def rod_solve(J, inv, m, Tl, piv, cp, RV, RG, Q, x, KV, KG):
    """Solve one stage system with the factorisation of :func:`rod_factor`."""
    n = RV.size
    for i in range(n):
        Q[i] = RG[i] * inv[i]
    prev = 0.0
    for i in range(n):
        b = RV[i] + J[G_D, i] * Q[i]
        if i > 0:
            b += J[G_L, i] * Q[i - 1]
        if i < n - 1:
            b += J[G_U, i] * Q[i + 1]
        if i > 0:
            b -= Tl[i] * prev
        prev = b * piv[i]
        if abs(prev) < CK.FLUSH_TINY:  # no subnormal arithmetic (cellnet.numerics._kernels.FLUSH_TINY)
            prev = 0.0
        x[i] = prev
    nxt = 0.0
    for i in range(n - 1, -1, -1):
        xi = x[i]
        if i < n - 1:
            xi -= cp[i] * nxt
            if abs(xi) < CK.FLUSH_TINY:
                xi = 0.0
        nxt = xi
        KV[i] = xi
        KG[i] = Q[i] + m[i] * xi


#: The rod as a problem of cellnet's Rodas4 loop: parameters, boundary array, mode flags,
#: frozen conductances and the work arrays of :func:`rod_factor` / :func:`rod_solve`.
RodProblem = namedtuple("RodProblem", [
    "P", "bc", "eulerian", "c0", "green", "psi", "cond", "J", "inv", "m", "Tl", "piv", "cp",
    "RV", "RG", "Q", "x"])


@overload(CK.problem_rhs, jit_options={"cache": True})
def _rod_problem_rhs(problem, V, G, fV, fG):
    if getattr(problem, "instance_class", None) is RodProblem:
        def impl(problem, V, G, fV, fG):
            p = problem
            return rod_rhs(V, G, p.P, p.bc, p.eulerian, p.c0, p.green, fV, fG, p.psi, p.cond)
        return impl
    return None


@overload(CK.problem_setup, jit_options={"cache": True})
def _rod_problem_setup(problem, V, G, sigma):
    if getattr(problem, "instance_class", None) is RodProblem:
        def impl(problem, V, G, sigma):
            p = problem
            rod_jacobian(V, G, p.P, p.bc, p.eulerian, p.c0, p.green, p.psi, p.cond, p.J)
            return rod_factor(p.J, sigma, p.inv, p.m, p.Tl, p.piv, p.cp)
        return impl
    return None


@overload(CK.problem_stage, jit_options={"cache": True})
def _rod_problem_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
    if getattr(problem, "instance_class", None) is RodProblem:
        def impl(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
            return rod_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG)
        return impl
    return None


@njit(cache=True)
def rod_stage(p, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG):
    """One Rodas4 stage of the rod with the factorisation of :func:`rod_factor`.

    Stage value ``Y_s = y0 + sum_j A_sj K_j`` (kept in ``YV, YG``), right-hand side
    ``f(Y_s) + sum_j C_sj K_j / h`` (stage 0: ``f(y0)``), the reduced tridiagonal solve
    (:func:`rod_solve`) into ``KV[s], KG[s]``. Returns ``(ok, inflow at Y_s, inflow part of
    J K_s)``, the contract of :func:`cellnet.numerics._kernels.problem_stage`; ``ok`` is False for a
    non-positive stage length.
    """
    n = V.size
    RV = p.RV
    RG = p.RG
    flux = 0.0
    if s == 0:
        for i in range(n):
            RV[i] = fV0[i]
            RG[i] = fG0[i]
    else:
        ok = True
        for i in range(n):
            yv = V[i]
            yg = G[i]
            for j in range(s):
                yv += A[s, j] * KV[j, i]
                yg += A[s, j] * KG[j, i]
            if not (yv > 0.0 and yg > 0.0):
                ok = False
            YV[i] = yv
            YG[i] = yg
        if not ok:
            return False, 0.0, 0.0
        flux = rod_rhs(YV, YG, p.P, p.bc, p.eulerian, p.c0, p.green, RV, RG, p.psi, p.cond)
        inv_h = 1.0 / h
        for i in range(n):
            rv = RV[i]
            rg = RG[i]
            for j in range(s):
                cj = C[s, j] * inv_h
                rv += cj * KV[j, i]
                rg += cj * KG[j, i]
            RV[i] = rv
            RG[i] = rg
    rod_solve(p.J, p.inv, p.m, p.Tl, p.piv, p.cp, RV, RG, p.Q, p.x, KV[s], KG[s])
    lin = 0.0
    for i in range(n):
        lin += p.J[DQ_V, i] * KV[s, i] + p.J[DQ_G, i] * KG[s, i]
    return True, flux, lin


@njit(cache=True)
def rod_integrate(V, G, P, bc, eulerian, c0, green, t, t_end, h, rtol, atol, h_min, t_eval,
                  i_out, out_V, out_G, max_steps, counters, A, C, M, gamma, fixed_step):
    """The rod's adaptive Rodas4 time loop: cellnet's :func:`cellnet.numerics._kernels.rodas_integrate`
    with a :data:`RodProblem` (the rod's right-hand side, banded Jacobian and stage solver).

    Advances ``V, G`` in place from ``t`` to ``t_end``; writes Hermite-interpolated states at
    ``t_eval[i_out:]`` into ``out_V, out_G``. ``counters`` (6,) accumulates steps, rejected
    steps, linear solves, rhs evaluations, Jacobian evaluations and the water taken up
    (length), the latter integrated with the same Rosenbrock stages as an extra component
    ``dQ/dt = inflow`` so that ``sum(V) - Q`` is kept to round-off. ``fixed_step > 0``: steps
    of exactly that size, no error control. Returns ``(status, t, h, i_out)``.
    """
    n = V.size
    problem = RodProblem(P, bc, eulerian, c0, green, np.empty(n), np.empty(n + 1),
                         np.empty((N_JAC, n)), np.empty(n), np.empty(n), np.empty(n),
                         np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                         np.empty(n))
    return CK.rodas_integrate(problem, V, G, t, t_end, h, rtol, atol, h_min, t_eval, i_out,
                              out_V, out_G, V, False, max_steps, counters, A, C, M, gamma,
                              fixed_step, 0)
