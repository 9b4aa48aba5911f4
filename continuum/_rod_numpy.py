"""Plain numpy twins of the rod's compiled kernels (:mod:`continuum._rod_kernels`).

Used by the tests (against the compiled kernels), the BTCS baseline
(:mod:`continuum._btcs`) and the method of lines (scipy's implicit integrators).
"""
from __future__ import annotations

import numpy as np

from continuum._rod_kernels import (DQ_G, DQ_V, G_D, G_L, G_U, GR_G, GR_V, J_D, J_L, J_U, N_JAC, R_E,
                           R_EPSSTAR, R_INVTAU, R_K, R_KB, R_PSTAR)

# ------------------------------------------------------------------------------------------
# plain numpy twins (reference kernels; used by the BTCS baseline and the method of lines)
# ------------------------------------------------------------------------------------------

def conductances_numpy(V, P, bc, eulerian, c0):
    """Numpy twin of :func:`rod_conductances`; returns ``cond`` (n+1,)."""
    if not eulerian:
        return np.array(c0, dtype=float)
    half = 0.5 * V / P[R_K]
    cond = np.empty(V.size + 1)
    cond[1:-1] = 1.0 / (half[:-1] + half[1:])
    cond[0] = bc[1, 0] / (bc[0, 0] + half[0]) if bc[1, 0] > 0 else 0.0
    cond[-1] = bc[1, 1] / (bc[0, 1] + half[-1]) if bc[1, 1] > 0 else 0.0
    return cond


def growth_numpy(a, eps_star, inv_tau, green):
    """Numpy twin of :func:`cellnet.numerics._kernels.growth_rate` (vectorised): ``g, dg/da``."""
    if green:
        a_star = 1.0 + eps_star
        x = a * a - a_star * a_star
        on = x > 0
        return np.where(on, 0.5 * x * inv_tau, 0.0), np.where(on, a * inv_tau, 0.0)
    x = a - 1.0 - eps_star
    on = x > 0
    return np.where(on, x * inv_tau, 0.0), np.where(on, inv_tau, 0.0)


def _water_numpy(V, G, psi, P, bc, eulerian, c0, green):
    """The water part of the rod's right-hand side for water potentials ``psi``.

    Returns ``fV, fG, flow`` (the face fluxes between cells), the end inflows ``qL, qR`` and
    the total water inflow.
    """
    cond = conductances_numpy(V, P, bc, eulerian, c0)
    bulk = P[R_KB] * V * (P[R_PSTAR] - psi)
    flow = cond[1:-1] * (psi[:-1] - psi[1:])
    fV = bulk.copy()
    fV[1:] += flow
    fV[:-1] -= flow
    qL = cond[0] * (bc[2, 0] - psi[0])
    qR = cond[-1] * (bc[2, 1] - psi[-1])
    fV[0] += qL
    fV[-1] += qR
    g, _ = growth_numpy(V / G, P[R_EPSSTAR], P[R_INVTAU], green)
    return fV, G * g, flow, qL, qR, float(bulk.sum() + qL + qR)


def rhs_numpy(V, G, P, bc, eulerian, c0, green):
    """Numpy twin of :func:`rod_rhs`: returns ``fV, fG, inflow``."""
    psi = P[R_E] * (V / G - 1.0)
    fV, fG, _, _, _, inflow = _water_numpy(V, G, psi, P, bc, eulerian, c0, green)
    return fV, fG, inflow


def jacobian_numpy(V, G, P, bc, eulerian, c0, green):
    """Numpy twin of :func:`rod_jacobian`: the (N_JAC, n) banded array."""
    n = V.size
    cond = conductances_numpy(V, P, bc, eulerian, c0)
    E, Kc = P[R_E], P[R_K]
    a = V / G
    psi = E * (a - 1.0)
    w = E / G
    u = -E * a / G
    J = np.zeros((N_JAC, n))
    kb = P[R_KB]
    J[J_D] = kb * (P[R_PSTAR] - psi) - kb * V * w
    J[G_D] = -kb * V * u
    J[DQ_V] = J[J_D]
    J[DQ_G] = J[G_D]
    g, dg = growth_numpy(a, P[R_EPSSTAR], P[R_INVTAU], green)
    J[GR_V] = dg
    J[GR_G] = g - a * dg
    c = cond[1:-1]
    dpsi = psi[:-1] - psi[1:]
    dfa = c * w[:-1]
    dfb = -c * w[1:]
    if eulerian:
        dfa = dfa - 0.5 * c * c / Kc[:-1] * dpsi
        dfb = dfb - 0.5 * c * c / Kc[1:] * dpsi
    gfa = c * u[:-1]
    gfb = -c * u[1:]
    J[J_L, 1:] += dfa
    J[J_D, 1:] += dfb
    J[J_D, :-1] -= dfa
    J[J_U, :-1] -= dfb
    J[G_L, 1:] += gfa
    J[G_D, 1:] += gfb
    J[G_D, :-1] -= gfa
    J[G_U, :-1] -= gfb
    for side, i, cc in ((0, 0, cond[0]), (1, n - 1, cond[-1])):
        if cc == 0.0:
            continue
        d = -cc * w[i]
        if eulerian:
            d -= 0.5 * cc * cc / Kc[i] * (bc[2, side] - psi[i])
        J[J_D, i] += d
        J[G_D, i] += -cc * u[i]
        J[DQ_V, i] += d
        J[DQ_G, i] += -cc * u[i]
    return J


def jacobian_sparse(J):
    """Assemble the full ``(2n, 2n)`` sparse Jacobian (state ``[l, g]``) from the bands."""
    import scipy.sparse as sp

    n = J.shape[1]
    JVV = sp.diags([J[J_L, 1:], J[J_D], J[J_U, :-1]], [-1, 0, 1], shape=(n, n))
    JVG = sp.diags([J[G_L, 1:], J[G_D], J[G_U, :-1]], [-1, 0, 1], shape=(n, n))
    JGV = sp.diags(J[GR_V])
    JGG = sp.diags(J[GR_G])
    return sp.bmat([[JVV, JVG], [JGV, JGG]], format="csc")
