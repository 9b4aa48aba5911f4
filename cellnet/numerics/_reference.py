"""Plain-numpy twins of the kernels in :mod:`cellnet.numerics._kernels`, for testing only.

Each function computes the same quantity as its compiled namesake, written the obvious
vectorised way (dense or scipy linear algebra, no loops where numpy has an operation), so
that the tests can check the compiled kernels against an independent implementation.
"""
import numpy as np
import scipy.linalg
import scipy.sparse as sp

from . import _kernels as K


def growth_rate(a, eps_star, inv_tau, green):
    """Vectorised ``g(a)`` and ``dg/da``."""
    a = np.asarray(a, dtype=float)
    if green:
        a_star = 1.0 + eps_star
        active = a * a > a_star * a_star
        return (np.where(active, 0.5 * (a * a - a_star * a_star) * inv_tau, 0.0),
                np.where(active, a * inv_tau, 0.0))
    active = a - 1.0 > eps_star
    return (np.where(active, (a - 1.0 - eps_star) * inv_tau, 0.0),
            np.where(active, inv_tau * np.ones_like(a), 0.0))


def water_potential(V, G, P, osm_conserved):
    p = P[K.P_E] * (V / G - 1.0)
    return p - (P[K.P_OSM] / V if osm_conserved else P[K.P_OSM])


def laplacian(edges, cond, n):
    """Dense-free sparse Laplacian ``L`` (rows sum to zero, ``L_ij = c_ij``)."""
    i, j = edges[:, 0], edges[:, 1]
    A = sp.coo_matrix((np.r_[cond, cond], (np.r_[i, j], np.r_[j, i])), shape=(n, n)).tocsr()
    return A - sp.diags(np.asarray(A.sum(axis=1)).ravel())


def network_rhs(V, G, edges, cond, P, osm_conserved, green):
    """Returns ``(fV, fG, psi, exchange)`` like :func:`cellnet.numerics._kernels.network_rhs`."""
    psi = water_potential(V, G, P, osm_conserved)
    q = P[K.P_K] * V * (P[K.P_PSI_STAR] - psi) + P[K.P_CE] * (P[K.P_PSI_E] - psi)
    fV = laplacian(edges, cond, V.size) @ psi + q
    g, _ = growth_rate(V / G, P[K.P_EPS_STAR], P[K.P_INV_TAU], green)
    return fV, G * g, psi, q.sum()


def chain_edges(n):
    return np.column_stack([np.arange(n - 1), np.arange(1, n)])


def jacobian(V, G, edges, cond, P, osm_conserved, green):
    """Full dense Jacobian of ``(fV, fG)`` with respect to ``(V, G)``, assembled by hand."""
    n = V.size
    L = laplacian(edges, cond, n).toarray()
    E, osm = P[K.P_E], P[K.P_OSM]
    a = V / G
    wV = E / G + (osm / V**2 if osm_conserved else 0.0)
    wG = -E * a / G
    psi = water_potential(V, G, P, osm_conserved)
    out = P[K.P_K] * V + P[K.P_CE]
    dV = P[K.P_K] * (P[K.P_PSI_STAR] - psi) - out * wV
    dG = -out * wG
    g, dg = growth_rate(a, P[K.P_EPS_STAR], P[K.P_INV_TAU], green)
    J = np.zeros((2 * n, 2 * n))
    J[:n, :n] = L * wV[None, :] + np.diag(dV)
    J[:n, n:] = L * wG[None, :] + np.diag(dG)
    J[n:, :n] = np.diag(dg)
    J[n:, n:] = np.diag(g - a * dg)
    return J


def stage_solve(V, G, edges, cond, P, osm_conserved, green, sigma, RV, RG):
    """Solve ``(sigma I - J) K = R`` densely; returns ``(KV, KG)``."""
    n = V.size
    J = jacobian(V, G, edges, cond, P, osm_conserved, green)
    k = np.linalg.solve(sigma * np.eye(2 * n) - J, np.r_[RV, RG])
    return k[:n], k[n:]


def error_norm(err_V, err_G, V0, G0, V1, G1, rtol, atol):
    sV = atol + rtol * np.maximum(np.abs(V0), np.abs(V1))
    sG = atol + rtol * np.maximum(np.abs(G0), np.abs(G1))
    return max(np.max(np.abs(err_V) / sV), np.max(np.abs(err_G) / sG))


def hermite(t0, t1, y0, f0, y1, f1, t):
    """Cubic Hermite interpolant through ``(t0, y0, f0)`` and ``(t1, y1, f1)`` via scipy."""
    from scipy.interpolate import CubicHermiteSpline

    return CubicHermiteSpline([t0, t1], np.vstack([y0, y1]), np.vstack([f0, f1]))(t)


def ldl_factor_dense(A):
    """Unit lower ``L`` and ``D`` with ``A = L diag(D) L^T`` from scipy's Cholesky factor.

    ``A`` dense symmetric positive definite; ``L = C / diag(C)`` and ``D = diag(C)^2`` for
    ``A = C C^T``: the twin of :func:`cellnet.numerics._ldl.ldl_refactor` (which stores ``L``'s
    strictly lower part in CSC).
    """
    C = scipy.linalg.cholesky(np.asarray(A, dtype=float), lower=True)
    d = np.diag(C)
    return C / d, d * d
