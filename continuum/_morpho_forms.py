r"""Pointwise constitutive laws and their derivatives for :mod:`continuum.morphoelastic`.

Every function works on ``N`` points at once, tensors as arrays ``(N, 3, 3)`` (points first,
so that ``numpy.linalg`` acts on the last two axes). Two-dimensional modes embed their tensors
in 3x3: plane strain has ``F_33 = 1``, the axisymmetric mode ``(R, Z, theta)`` has the hoop
stretch ``F_33 = 1 + u_R/R``.

- :func:`piola`: the first Piola stress ``P = J_G dPsi_s/dA G^-T - p J F^-T`` of the
  compressible neo-Hookean solid with the turgor, its tangent ``dP/dF``, ``dP/dp`` and
  ``dP/dG``;
- :func:`growth_rate`: ``dG/dt = L_G G``, ``L_G = D ramp(E - E*) D`` (the tensor ramp on the
  eigenvalues, ``D = T^(-1/2)`` from the principal growth times), with its exact derivatives
  (Daleckii-Krein formula for the derivative of the tensor ramp);
- :func:`darcy_flux`: the pulled-back flux ``q = J F^-1 K F^-T Grad psi`` with ``dq/dF``;
- :func:`cauchy_stress`: ``T = J_A^-1 [mu (A A^T - 1) + lam J_A (J_A - 1) 1] - p 1``.

The derivatives are checked against complex-step / central differences in the tests.
"""
from __future__ import annotations

import numpy as np

__all__ = ["piola", "growth_rate", "darcy_flux", "cauchy_stress", "ramp", "det3", "inv3", "EYE"]

EYE = np.eye(3)


def _T(X):
    return np.swapaxes(X, -1, -2)


def det3(F):
    """Determinants of a stack of 3x3 matrices (N, 3, 3), by cofactors."""
    return (F[:, 0, 0] * (F[:, 1, 1] * F[:, 2, 2] - F[:, 1, 2] * F[:, 2, 1])
            - F[:, 0, 1] * (F[:, 1, 0] * F[:, 2, 2] - F[:, 1, 2] * F[:, 2, 0])
            + F[:, 0, 2] * (F[:, 1, 0] * F[:, 2, 1] - F[:, 1, 1] * F[:, 2, 0]))


def inv3(F):
    """Inverses of a stack of 3x3 matrices (N, 3, 3) by the adjugate (several times faster
    than a batched LAPACK call for 3x3), and their determinants."""
    C = np.empty_like(F)
    C[:, 0, 0] = F[:, 1, 1] * F[:, 2, 2] - F[:, 1, 2] * F[:, 2, 1]
    C[:, 0, 1] = F[:, 0, 2] * F[:, 2, 1] - F[:, 0, 1] * F[:, 2, 2]
    C[:, 0, 2] = F[:, 0, 1] * F[:, 1, 2] - F[:, 0, 2] * F[:, 1, 1]
    C[:, 1, 0] = F[:, 1, 2] * F[:, 2, 0] - F[:, 1, 0] * F[:, 2, 2]
    C[:, 1, 1] = F[:, 0, 0] * F[:, 2, 2] - F[:, 0, 2] * F[:, 2, 0]
    C[:, 1, 2] = F[:, 0, 2] * F[:, 1, 0] - F[:, 0, 0] * F[:, 1, 2]
    C[:, 2, 0] = F[:, 1, 0] * F[:, 2, 1] - F[:, 1, 1] * F[:, 2, 0]
    C[:, 2, 1] = F[:, 0, 1] * F[:, 2, 0] - F[:, 0, 0] * F[:, 2, 1]
    C[:, 2, 2] = F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0]
    d = F[:, 0, 0] * C[:, 0, 0] + F[:, 0, 1] * C[:, 1, 0] + F[:, 0, 2] * C[:, 2, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        return C / d[:, None, None], d


def piola(F, G, p, mu, lam, *, g_comps=(), tangent=True):
    """First Piola stress of the turgid neo-Hookean solid and its derivatives.

    ``P = mu J_G F C_G^-1 + beta F^-T``, ``C_G^-1 = G^-1 G^-T``,
    ``beta = -mu J_G + lam J (J/J_G - 1) - p J`` (the energy ``J_G Psi_s(F G^-1)`` per reference
    volume, ``Psi_s(A) = mu/2 (tr A^T A - 3 - 2 ln J_A) + lam/2 (J_A - 1)^2``, with the turgor
    term ``-p J F^-T``).

    Parameters
    ----------
    F, G : (N, 3, 3)
    p, mu, lam : (N,)
    g_comps : sequence of (i, j)
        The components of ``G`` for which ``dP/dG_ij`` is returned.

    Returns
    -------
    P : (N, 3, 3)
    dPdF : (N, 3, 3, 3, 3) or None, ``dP_iJ/dF_kL``
    dPdp : (N, 3, 3)
    dPdG : (N, len(g_comps), 3, 3)
    J : (N,)
    """
    Gi, JG = inv3(G)
    Cgi = Gi @ _T(Gi)
    Finv, J = inv3(F)
    FinvT = _T(Finv)
    beta = -mu * JG + lam * J * (J / JG - 1.0) - p * J
    FC = F @ Cgi
    P = (mu * JG)[:, None, None] * FC + beta[:, None, None] * FinvT
    dPdp = -J[:, None, None] * FinvT
    dPdF = None
    if tangent:
        dbeta = lam * (2.0 * J / JG - 1.0) - p   # d beta / dJ
        dPdF = np.einsum("n,ik,nLJ->niJkL", mu * JG, EYE, Cgi)
        dPdF += np.einsum("n,nJi,nLk->niJkL", dbeta * J, Finv, Finv)
        dPdF -= np.einsum("n,nJk,nLi->niJkL", beta, Finv, Finv)
    dPdG = np.empty((F.shape[0], len(g_comps), 3, 3))
    dbeta_dJG = -mu - lam * (J / JG) ** 2
    for m, (i, j) in enumerate(g_comps):
        dJG = JG * Gi[:, j, i]
        # dCgi = -Gi E Cgi - Cgi E^T Gi^T with E = e_i e_j^T
        dCgi = -np.einsum("na,nb->nab", Gi[:, :, i], Cgi[:, j, :])
        dCgi = dCgi + _T(dCgi)
        dPdG[:, m] = ((mu * dJG)[:, None, None] * FC
                      + (mu * JG)[:, None, None] * (F @ dCgi)
                      + (dbeta_dJG * dJG)[:, None, None] * FinvT)
    return P, dPdF, dPdp, dPdG, J


def cauchy_stress(F, G, p, mu, lam):
    """Total Cauchy stress ``T = T_s - p 1`` (``N, 3, 3``) and ``(J, J_A, J_G)``."""
    Gi, JG = inv3(G)
    A = F @ Gi
    JA = det3(A)
    Ts = (mu / JA)[:, None, None] * (A @ _T(A) - EYE) + (lam * (JA - 1.0))[:, None, None] * EYE
    return Ts - p[:, None, None] * EYE, det3(F), JA, JG


def ramp(S):
    """The tensor ramp ``sum_i max(s_i, 0) n_i n_i^T`` of symmetric ``S`` (N, 3, 3)."""
    s, V = np.linalg.eigh(0.5 * (S + _T(S)))
    return np.einsum("nia,na,nja->nij", V, np.maximum(s, 0.0), V)


def _ramp_and_derivative_data(S):
    s, V = np.linalg.eigh(0.5 * (S + _T(S)))
    f = np.maximum(s, 0.0)
    ds = s[:, :, None] - s[:, None, :]
    df = f[:, :, None] - f[:, None, :]
    scale = np.maximum(np.abs(s).max(axis=1), 1e-300)[:, None, None]
    close = np.abs(ds) <= 1e-10 * scale
    with np.errstate(divide="ignore", invalid="ignore"):
        Gam = np.where(close, 0.0, df / np.where(close, 1.0, ds))
    # equal eigenvalues: f'(s) = 1 for s > 0, 0 otherwise (the kink at 0 taken as off)
    fprime = (s > 0.0).astype(float)
    avg = 0.5 * (fprime[:, :, None] + fprime[:, None, :])
    Gam = np.where(close, avg, Gam)
    R = np.einsum("nia,na,nja->nij", V, f, V)
    return R, V, Gam


def growth_rate(F, G, D, Estar, *, f_comps, g_comps, derivatives=True):
    """``dG/dt = L_G G`` with ``L_G = D ramp(E - E*) D``, ``E = (A^T A - 1)/2``, ``A = F G^-1``.

    Parameters
    ----------
    F, G : (N, 3, 3)
    D : (N, 3, 3)
        Symmetric, ``sum_k tau_k^(-1/2) a_k a_k^T`` over the principal growth directions
        ``a_k`` (``1/sqrt(tau) 1`` when isotropic; ``tau_k = inf`` gives 0).
    Estar : (N, 3, 3)
        The threshold strain tensor.
    f_comps, g_comps : sequences of (i, j)
        Components of ``F`` and ``G`` that vary (the derivatives are returned for those).

    Returns
    -------
    rate : (N, 3, 3)
    dF : (N, len(f_comps), 3, 3), dG : (N, len(g_comps), 3, 3)  (None without derivatives)
    """
    Gi, _ = inv3(G)
    A = F @ Gi
    E = 0.5 * (_T(A) @ A - EYE)
    R, V, Gam = _ramp_and_derivative_data(E - Estar)
    L = D @ R @ D
    rate = L @ G
    if not derivatives:
        return rate, None, None

    def d_rate(dA, dGmat):
        AtdA = _T(A) @ dA
        dE = 0.5 * (AtdA + _T(AtdA))
        Ht = _T(V) @ dE @ V
        dR = V @ (Gam * Ht) @ _T(V)
        out = D @ dR @ D @ G
        if dGmat is not None:
            out = out + L @ dGmat
        return out

    N = F.shape[0]
    dF = np.empty((N, len(f_comps), 3, 3))
    for m, (k, l) in enumerate(f_comps):
        # dA = e_k e_l^T Gi
        dA = np.zeros((N, 3, 3))
        dA[:, k, :] = Gi[:, l, :]
        dF[:, m] = d_rate(dA, None)
    dG = np.empty((N, len(g_comps), 3, 3))
    for m, (i, j) in enumerate(g_comps):
        # dA = -A e_i e_j^T Gi
        dA = -np.einsum("na,nb->nab", A[:, :, i], Gi[:, j, :])
        dGm = np.zeros((N, 3, 3))
        dGm[:, i, j] = 1.0
        dG[:, m] = d_rate(dA, dGm)
    return rate, dF, dG


def darcy_flux(F, K, grad_psi, *, derivatives=True):
    """``q = Q Grad psi`` with ``Q = J F^-1 K F^-T`` (``K`` in the current configuration).

    Parameters
    ----------
    F, K : (N, 3, 3)
    grad_psi : (N, 3)

    Returns
    -------
    q : (N, 3), Q : (N, 3, 3), dq_dF : (N, 3, 3, 3) ``dq_a/dF_kL`` (None without derivatives),
    J : (N,)
    """
    Finv, J = inv3(F)
    Q = J[:, None, None] * (Finv @ K @ _T(Finv))
    q = np.einsum("nab,nb->na", Q, grad_psi)
    if not derivatives:
        return q, Q, None, J
    h = np.einsum("nba,nb->na", Finv, grad_psi)  # F^-T grad psi
    dq = (np.einsum("nLk,na->nakL", Finv, q) - np.einsum("nak,nL->nakL", Finv, q)
          - np.einsum("naL,nk->nakL", Q, h))
    return q, Q, dq, J
