"""Compiled pointwise laws of the poromorphoelastic field (numba).

The same laws and derivatives as the numpy reference :mod:`continuum._morpho_forms` (tested
against each other), one loop over the quadrature points with the 3x3 algebra written out:
the batched numpy version spends most of its time on temporaries of shape ``(N, 3, 3, 3, 3)``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["piola", "growth_rate", "darcy_flux"]


@njit(cache=True)
def _inv3(M, out):
    c00 = M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1]
    c01 = M[0, 2] * M[2, 1] - M[0, 1] * M[2, 2]
    c02 = M[0, 1] * M[1, 2] - M[0, 2] * M[1, 1]
    c10 = M[1, 2] * M[2, 0] - M[1, 0] * M[2, 2]
    c11 = M[0, 0] * M[2, 2] - M[0, 2] * M[2, 0]
    c12 = M[0, 2] * M[1, 0] - M[0, 0] * M[1, 2]
    c20 = M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]
    c21 = M[0, 1] * M[2, 0] - M[0, 0] * M[2, 1]
    c22 = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    d = M[0, 0] * c00 + M[0, 1] * c10 + M[0, 2] * c20
    out[0, 0] = c00 / d
    out[0, 1] = c01 / d
    out[0, 2] = c02 / d
    out[1, 0] = c10 / d
    out[1, 1] = c11 / d
    out[1, 2] = c12 / d
    out[2, 0] = c20 / d
    out[2, 1] = c21 / d
    out[2, 2] = c22 / d
    return d


@njit(cache=True)
def piola(F, G, p, mu, lam, g_comps, tangent):
    """See :func:`continuum._morpho_forms.piola`; ``g_comps`` an (m, 2) int array."""
    N = F.shape[0]
    ng = g_comps.shape[0]
    P = np.empty((N, 3, 3))
    dPdp = np.empty((N, 3, 3))
    dPdG = np.empty((N, ng, 3, 3))
    J = np.empty(N)
    dPdF = np.empty((N if tangent else 0, 3, 3, 3, 3))
    Gi = np.empty((3, 3))
    Fi = np.empty((3, 3))
    Cgi = np.empty((3, 3))
    FC = np.empty((3, 3))
    dC = np.empty((3, 3))
    for n in range(N):
        JG = _inv3(G[n], Gi)
        Jn = _inv3(F[n], Fi)
        J[n] = Jn
        for a in range(3):
            for b in range(3):
                s = 0.0
                for c in range(3):
                    s += Gi[a, c] * Gi[b, c]
                Cgi[a, b] = s
        for a in range(3):
            for b in range(3):
                s = 0.0
                for c in range(3):
                    s += F[n, a, c] * Cgi[c, b]
                FC[a, b] = s
        m_, l_ = mu[n], lam[n]
        beta = -m_ * JG + l_ * Jn * (Jn / JG - 1.0) - p[n] * Jn
        for i in range(3):
            for j in range(3):
                P[n, i, j] = m_ * JG * FC[i, j] + beta * Fi[j, i]
                dPdp[n, i, j] = -Jn * Fi[j, i]
        if tangent:
            dbeta = (l_ * (2.0 * Jn / JG - 1.0) - p[n]) * Jn
            for i in range(3):
                for j in range(3):
                    for k in range(3):
                        for L in range(3):
                            v = dbeta * Fi[j, i] * Fi[L, k] - beta * Fi[j, k] * Fi[L, i]
                            if i == k:
                                v += m_ * JG * Cgi[L, j]
                            dPdF[n, i, j, k, L] = v
        dbeta_dJG = -m_ - l_ * (Jn / JG) ** 2
        for m in range(ng):
            a, b = g_comps[m, 0], g_comps[m, 1]
            dJG = JG * Gi[b, a]
            for r in range(3):
                for c in range(3):
                    dC[r, c] = -(Gi[r, a] * Cgi[b, c] + Gi[c, a] * Cgi[b, r])
            for i in range(3):
                for j in range(3):
                    s = 0.0
                    for c in range(3):
                        s += F[n, i, c] * dC[c, j]
                    dPdG[n, m, i, j] = (m_ * dJG * FC[i, j] + m_ * JG * s
                                        + dbeta_dJG * dJG * Fi[j, i])
    return P, dPdF, dPdp, dPdG, J


@njit(cache=True)
def _mm(A, B, out):
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(3):
                s += A[i, k] * B[k, j]
            out[i, j] = s


@njit(cache=True)
def _eigh3(S, w, V):
    """Eigenvalues ``w`` and orthonormal eigenvectors (columns of ``V``) of the symmetric
    3x3 ``S`` by cyclic Jacobi rotations (quadratically convergent; a LAPACK call per point
    costs more than the whole rotation sequence)."""
    A = S.copy()
    for i in range(3):
        for j in range(3):
            V[i, j] = 1.0 if i == j else 0.0
    scale = 0.0
    for i in range(3):
        for j in range(3):
            scale = max(scale, abs(A[i, j]))
    for sweep in range(50):
        off = abs(A[0, 1]) + abs(A[0, 2]) + abs(A[1, 2])
        if off <= 1e-18 * scale or off == 0.0:
            break
        for pq in range(3):
            p = 0 if pq < 2 else 1
            q = 1 if pq == 0 else 2
            apq = A[p, q]
            if apq == 0.0:
                continue
            theta = (A[q, q] - A[p, p]) / (2.0 * apq)
            t = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
            if theta < 0.0:
                t = -t
            c = 1.0 / np.sqrt(t * t + 1.0)
            s = t * c
            for k in range(3):
                akp, akq = A[k, p], A[k, q]
                A[k, p] = c * akp - s * akq
                A[k, q] = s * akp + c * akq
            for k in range(3):
                apk, aqk = A[p, k], A[q, k]
                A[p, k] = c * apk - s * aqk
                A[q, k] = s * apk + c * aqk
            for k in range(3):
                vkp, vkq = V[k, p], V[k, q]
                V[k, p] = c * vkp - s * vkq
                V[k, q] = s * vkp + c * vkq
    for i in range(3):
        w[i] = A[i, i]


@njit(cache=True)
def growth_rate(F, G, D, Estar, f_comps, g_comps, derivatives):
    """See :func:`continuum._morpho_forms.growth_rate`."""
    N = F.shape[0]
    nf, ng = f_comps.shape[0], g_comps.shape[0]
    rate = np.empty((N, 3, 3))
    dF = np.empty((N if derivatives else 0, nf, 3, 3))
    dG = np.empty((N if derivatives else 0, ng, 3, 3))
    Gi = np.empty((3, 3))
    A = np.empty((3, 3))
    S = np.empty((3, 3))
    R = np.empty((3, 3))
    L = np.empty((3, 3))
    T1 = np.empty((3, 3))
    T2 = np.empty((3, 3))
    dA = np.empty((3, 3))
    dE = np.empty((3, 3))
    Gam = np.empty((3, 3))
    out = np.empty((3, 3))
    sv = np.empty(3)
    V = np.empty((3, 3))
    fv = np.empty(3)
    for n in range(N):
        _inv3(G[n], Gi)
        _mm(F[n], Gi, A)
        for i in range(3):
            for j in range(3):
                s = 0.0
                for k in range(3):
                    s += A[k, i] * A[k, j]
                S[i, j] = 0.5 * (s - (1.0 if i == j else 0.0)) - Estar[n, i, j]
        for i in range(3):
            for j in range(i + 1, 3):
                v = 0.5 * (S[i, j] + S[j, i])
                S[i, j] = v
                S[j, i] = v
        _eigh3(S, sv, V)
        for i in range(3):
            fv[i] = max(sv[i], 0.0)
        for i in range(3):
            for j in range(3):
                s = 0.0
                for k in range(3):
                    s += V[i, k] * fv[k] * V[j, k]
                R[i, j] = s
        _mm(D[n], R, T1)
        _mm(T1, D[n], L)
        _mm(L, G[n], out)
        rate[n] = out
        if not derivatives:
            continue
        scale = max(abs(sv[0]), abs(sv[1]), abs(sv[2]), 1e-300)
        for i in range(3):
            for j in range(3):
                ds = sv[i] - sv[j]
                if abs(ds) <= 1e-10 * scale:
                    Gam[i, j] = 0.5 * ((1.0 if sv[i] > 0 else 0.0) + (1.0 if sv[j] > 0 else 0.0))
                else:
                    Gam[i, j] = (fv[i] - fv[j]) / ds
        for m in range(nf + ng):
            if m < nf:
                k, l = f_comps[m, 0], f_comps[m, 1]
                for i in range(3):
                    for j in range(3):
                        dA[i, j] = Gi[l, j] if i == k else 0.0
            else:
                a, b = g_comps[m - nf, 0], g_comps[m - nf, 1]
                for i in range(3):
                    for j in range(3):
                        dA[i, j] = -A[i, a] * Gi[b, j]
            # dE = sym(A^T dA)
            for i in range(3):
                for j in range(3):
                    s = 0.0
                    for k in range(3):
                        s += A[k, i] * dA[k, j]
                    T1[i, j] = s
            for i in range(3):
                for j in range(3):
                    dE[i, j] = 0.5 * (T1[i, j] + T1[j, i])
            # Ht = V^T dE V, scaled by Gam, back: dR = V (Gam o Ht) V^T
            for i in range(3):
                for j in range(3):
                    s = 0.0
                    for k in range(3):
                        s += dE[i, k] * V[k, j]
                    T1[i, j] = s
            for i in range(3):
                for j in range(3):
                    s = 0.0
                    for k in range(3):
                        s += V[k, i] * T1[k, j]
                    T2[i, j] = s * Gam[i, j]
            for i in range(3):
                for j in range(3):
                    s = 0.0
                    for k in range(3):
                        s += T2[i, k] * V[j, k]
                    T1[i, j] = s
            for i in range(3):
                for j in range(3):
                    s = 0.0
                    for k in range(3):
                        s += V[i, k] * T1[k, j]
                    dE[i, j] = s                        # dR
            _mm(D[n], dE, T1)
            _mm(T1, D[n], T2)
            _mm(T2, G[n], out)
            if m < nf:
                dF[n, m] = out
            else:
                a, b = g_comps[m - nf, 0], g_comps[m - nf, 1]
                for i in range(3):
                    out[i, b] += L[i, a]
                dG[n, m - nf] = out
    return rate, dF, dG


@njit(cache=True)
def darcy_flux(F, K, grad_psi, derivatives):
    """See :func:`continuum._morpho_forms.darcy_flux`."""
    N = F.shape[0]
    q = np.empty((N, 3))
    Q = np.empty((N, 3, 3))
    dq = np.empty((N if derivatives else 0, 3, 3, 3))
    J = np.empty(N)
    Fi = np.empty((3, 3))
    T1 = np.empty((3, 3))
    h = np.empty(3)
    for n in range(N):
        Jn = _inv3(F[n], Fi)
        J[n] = Jn
        _mm(Fi, K[n], T1)
        for i in range(3):
            for j in range(3):
                s = 0.0
                for k in range(3):
                    s += T1[i, k] * Fi[j, k]
                Q[n, i, j] = Jn * s
        for i in range(3):
            s = 0.0
            t = 0.0
            for j in range(3):
                s += Q[n, i, j] * grad_psi[n, j]
                t += Fi[j, i] * grad_psi[n, j]
            q[n, i] = s
            h[i] = t
        if derivatives:
            for a in range(3):
                for k in range(3):
                    for L in range(3):
                        dq[n, a, k, L] = (Fi[L, k] * q[n, a] - Fi[a, k] * q[n, L]
                                          - Q[n, a, L] * h[k])
    return q, Q, dq, J
