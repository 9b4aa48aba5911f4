"""Plain numpy twins of :mod:`cellnet.vertex._kernels` (for tests; same layout and signs).

Written independently of the compiled loops: vectorised over walls and cell corners, the
Jacobian assembled as a scipy sparse matrix from the derivatives written out block by block.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def _split(y, nv, nc, nw):
    X = y[:2 * nv].reshape(nv, 2)
    p = y[2 * nv:2 * nv + nc]
    mu = y[2 * nv + nc:2 * nv + nc + 3]
    V = y[2 * nv + nc + 3:2 * nv + 2 * nc + 3]
    L = y[2 * nv + 2 * nc + 3:]
    return X, p, mu, V, L


def _corners(ptr, cyc):
    """Cell, vertex, next vertex and previous vertex of every corner."""
    nc = ptr.size - 1
    m = np.diff(ptr)
    cell = np.repeat(np.arange(nc), m)
    local = np.arange(cyc.size) - ptr[cell]
    nxt = cyc[ptr[cell] + (local + 1) % m[cell]]
    prv = cyc[ptr[cell] + (local - 1) % m[cell]]
    return cell, cyc, nxt, prv


def residual(y, nv, nc, wv, wc, ptr, cyc, Yw, itau, estar, cw, psiw, kb, psistar, osm,
             conserved, cidx, cval, r0):
    """``(F, exchange)`` as :func:`cellnet.vertex._kernels.residual`."""
    nw = wv.shape[0]
    X, p, mu, V, L = _split(y, nv, nc, nw)
    pi = osm / V if conserved else osm
    psi = p - pi
    d = X[wv[:, 1]] - X[wv[:, 0]]
    l = np.hypot(d[:, 0], d[:, 1])
    u = d / l[:, None]
    T = Yw * (l / L - 1.0)
    force = np.zeros((nv, 2))
    np.add.at(force, wv[:, 0], T[:, None] * u)
    np.add.at(force, wv[:, 1], -T[:, None] * u)
    cell, a, b, z = _corners(ptr, cyc)
    grad = 0.5 * np.stack([X[b, 1] - X[z, 1], X[z, 0] - X[b, 0]], axis=1)  # dA/dx_a
    np.add.at(force, a, p[cell, None] * grad)
    force = force.ravel()
    np.add.at(force, cidx.ravel(), (cval * mu[:, None]).ravel())
    first = X[cyc[ptr[:-1]]]
    rel_a, rel_b = X[a] - first[cell], X[b] - first[cell]
    area = 0.5 * np.bincount(cell, rel_a[:, 0] * rel_b[:, 1] - rel_b[:, 0] * rel_a[:, 1],
                             minlength=nc)
    inner = (wc[:, 0] >= 0) & (wc[:, 1] >= 0)
    own = np.where(wc[:, 0] >= 0, wc[:, 0], wc[:, 1])
    c = cw * l
    dV = np.zeros(nc)
    q_in = c[inner] * (psi[wc[inner, 1]] - psi[wc[inner, 0]])
    np.add.at(dV, wc[inner, 0], q_in)
    np.add.at(dV, wc[inner, 1], -q_in)
    q_out = c[~inner] * (psiw[~inner] - psi[own[~inner]])
    np.add.at(dV, own[~inner], q_out)
    q_bulk = kb * V * (psistar - psi)
    dV += q_bulk
    dL = itau * np.maximum(l - L * (1.0 + estar), 0.0)
    constraint = (cval * y[cidx]).sum(axis=1) - r0
    F = np.concatenate([force, area - V, constraint, dV, dL])
    return F, float(q_out.sum() + q_bulk.sum())


def jacobian(y, nv, nc, wv, wc, ptr, cyc, Yw, itau, estar, cw, psiw, kb, psistar, osm,
             conserved, cidx, cval):
    """``dF/dy`` as a scipy CSR matrix."""
    nw = wv.shape[0]
    N = y.size
    X, p, mu, V, L = _split(y, nv, nc, nw)
    oP, oM = 2 * nv, 2 * nv + nc
    oV, oL = oM + 3, oM + 3 + nc
    pi = osm / V if conserved else osm
    s = osm / V**2 if conserved else np.zeros(nc)
    psi = p - pi
    d = X[wv[:, 1]] - X[wv[:, 0]]
    l = np.hypot(d[:, 0], d[:, 1])
    u = d / l[:, None]
    T = Yw * (l / L - 1.0)
    R, C, D = [], [], []

    def add(r, c, v):
        r, c, v = np.broadcast_arrays(np.asarray(r), np.asarray(c), np.asarray(v, dtype=float))
        R.append(r.ravel())
        C.append(c.ravel())
        D.append(v.ravel())

    # elastic stiffness of each wall, 2x2 block Kw = (Y/L) u u^T + (T/l)(I - u u^T)
    uu = u[:, :, None] * u[:, None, :]
    Kw = (Yw / L)[:, None, None] * uu + (T / l)[:, None, None] * (np.eye(2) - uu)
    ia = 2 * wv[:, 0, None] + np.arange(2)  # (nw, 2) row/col indices of vertex a
    ib = 2 * wv[:, 1, None] + np.arange(2)
    for P, Q, sign in ((ia, ia, -1), (ia, ib, 1), (ib, ia, 1), (ib, ib, -1)):
        add(P[:, :, None], Q[:, None, :], sign * Kw)
    dTdL = (-Yw * l / L**2)[:, None] * u  # d(T u)/dL
    add(ia, (oL + np.arange(nw))[:, None], dTdL)
    add(ib, (oL + np.arange(nw))[:, None], -dTdL)
    active = (l - L * (1.0 + estar)) > 0
    gl = np.where(active, itau, 0.0)
    add((oL + np.arange(nw))[:, None], ib, gl[:, None] * u)
    add((oL + np.arange(nw))[:, None], ia, -gl[:, None] * u)
    add(oL + np.arange(nw), oL + np.arange(nw), -gl * (1.0 + estar))
    # water through walls
    inner = (wc[:, 0] >= 0) & (wc[:, 1] >= 0)
    own = np.where(wc[:, 0] >= 0, wc[:, 0], wc[:, 1])
    c = cw * l
    wi, wj = wc[inner, 0], wc[inner, 1]
    g = (cw[inner] * (psi[wj] - psi[wi]))[:, None] * u[inner]
    for row, sign in ((oV + wi, 1), (oV + wj, -1)):
        add(row[:, None], ib[inner], sign * g)
        add(row[:, None], ia[inner], -sign * g)
        add(row, oP + wj, sign * c[inner])
        add(row, oP + wi, -sign * c[inner])
        add(row, oV + wj, sign * c[inner] * s[wj])
        add(row, oV + wi, -sign * c[inner] * s[wi])
    wo = own[~inner]
    g = (cw[~inner] * (psiw[~inner] - psi[wo]))[:, None] * u[~inner]
    add((oV + wo)[:, None], ib[~inner], g)
    add((oV + wo)[:, None], ia[~inner], -g)
    add(oV + wo, oP + wo, -c[~inner])
    add(oV + wo, oV + wo, -c[~inner] * s[wo])
    # bulk exchange
    add(oV + np.arange(nc), oP + np.arange(nc), -kb * V)
    add(oV + np.arange(nc), oV + np.arange(nc), kb * (psistar - psi) - kb * V * s)
    # areas: B = dA/dx and p d2A/dx2
    cell, a, b, z = _corners(ptr, cyc)
    gx = 0.5 * (X[b, 1] - X[z, 1])
    gy = 0.5 * (X[z, 0] - X[b, 0])
    add(oP + cell, 2 * a, gx)
    add(oP + cell, 2 * a + 1, gy)
    add(2 * a, oP + cell, gx)
    add(2 * a + 1, oP + cell, gy)
    add(oP + np.arange(nc), oV + np.arange(nc), -np.ones(nc))
    pc = p[cell]
    add(2 * a, 2 * b + 1, 0.5 * pc)
    add(2 * b + 1, 2 * a, 0.5 * pc)
    add(2 * a + 1, 2 * b, -0.5 * pc)
    add(2 * b, 2 * a + 1, -0.5 * pc)
    # rigid-motion constraints and their multipliers
    mrow = oM + np.arange(3)[:, None]
    add(cidx, mrow, cval)
    add(mrow, cidx, cval)
    return sp.coo_matrix((np.concatenate(D), (np.concatenate(R), np.concatenate(C))),
                         shape=(N, N)).tocsr()
