"""Compiled assembly of the vertex model's residual and Jacobian (see :mod:`cellnet.vertex.model`).

The state vector ``y`` of the differential-algebraic system ``M y' = F(y)`` is laid out as

====================  ==========  =======================================================
block                 size        meaning
====================  ==========  =======================================================
``x``                 ``2 nv``    vertex positions, interleaved ``(x_0, y_0, x_1, ...)``
``p``                 ``nc``      cell pressures (multipliers of the area constraints)
``mu``                ``3``       multipliers of the rigid-motion constraints (zero)
``V``                 ``nc``      cell water volumes (differential)
``L``                 ``nw``      wall rest lengths (differential)
====================  ==========  =======================================================

and ``F`` has the same layout: the net force on each vertex ``-dW/dx + sum_i p_i dA_i/dx +
C^T mu``, the area constraints ``A_i(x) - V_i``, the rigid-motion constraints ``C x - r0``,
the water fluxes ``dV_i/dt`` and the wall growth ``dL_w/dt``. The mass matrix is the identity
on ``(V, L)`` and zero on ``(x, p, mu)``.

The rigid motions are removed by three sparse linear constraints ``C x = r0`` (pinning one
vertex and the direction of a second: dense constraints such as a fixed centroid would make
the sparse LU fill in); ``C`` is given as ``cidx`` (3, 2) indices into ``x`` and ``cval`` (3, 2)
coefficients.

The Jacobian is written as COO triplets in a fixed order (:func:`jacobian_triplets` writes the
row and column indices too, so that the pattern and the values can never disagree); the caller
sums duplicates into a fixed CSC pattern once per run. The twin in plain numpy is
:mod:`cellnet.vertex._reference`.
"""
from __future__ import annotations

import numpy as np
from numba import njit

#: triplets per wall, per cell corner, per cell, per vertex and per mass entry
WALL_TRIPLETS = 41
CORNER_TRIPLETS = 8
CELL_TRIPLETS = 3
CONSTRAINT_TRIPLETS = 12


def n_triplets(nv, nc, nw, n_corners):
    """Length of the triplet arrays of :func:`jacobian_triplets` (mass entries included)."""
    return (WALL_TRIPLETS * nw + CORNER_TRIPLETS * n_corners + CELL_TRIPLETS * nc
            + CONSTRAINT_TRIPLETS + nc + nw)


@njit(cache=True)
def offsets(nv, nc):
    """Start of the blocks ``p, mu, V, L`` in the state vector."""
    oP = 2 * nv
    oM = oP + nc
    oV = oM + 3
    oL = oV + nc
    return oP, oM, oV, oL


@njit(cache=True)
def water_potential(y, nv, nc, osm, conserved, psi, dpsi_dV):
    """``psi_i = p_i - pi_i`` with ``pi_i`` fixed or ``n_i / V_i``; ``dpsi_dV`` its V-slope."""
    oP, oM, oV, oL = offsets(nv, nc)
    for i in range(nc):
        if conserved:
            V = y[oV + i]
            psi[i] = y[oP + i] - osm[i] / V
            dpsi_dV[i] = osm[i] / (V * V)
        else:
            psi[i] = y[oP + i] - osm[i]
            dpsi_dV[i] = 0.0


@njit(cache=True)
def residual(y, nv, nc, wv, wc, ptr, cyc, Yw, itau, estar, cw, psiw, kb, psistar, osm,
             conserved, cidx, cval, r0, F, psi, dpsi_dV):
    """Evaluate ``F(y)`` into ``F``; return the water taken up from outside per unit time.

    Parameters are per wall (``Yw`` modulus, ``itau`` 1/tau, ``estar`` threshold, ``cw``
    conductance per unit length, ``psiw`` outside water potential for outer walls) and per cell
    (``kb`` bulk rate, ``psistar``, ``osm`` osmotic pressure or amount).
    """
    oP, oM, oV, oL = offsets(nv, nc)
    nw = wv.shape[0]
    for k in range(F.size):
        F[k] = 0.0
    water_potential(y, nv, nc, osm, conserved, psi, dpsi_dV)
    exchange = 0.0
    for w in range(nw):
        a = wv[w, 0]
        b = wv[w, 1]
        dx = y[2 * b] - y[2 * a]
        dy = y[2 * b + 1] - y[2 * a + 1]
        lw = np.sqrt(dx * dx + dy * dy)
        ux = dx / lw
        uy = dy / lw
        L = y[oL + w]
        T = Yw[w] * (lw / L - 1.0)
        F[2 * a] += T * ux
        F[2 * a + 1] += T * uy
        F[2 * b] -= T * ux
        F[2 * b + 1] -= T * uy
        g = lw - L * (1.0 + estar[w])
        F[oL + w] = itau[w] * g if g > 0.0 else 0.0
        i = wc[w, 0]
        j = wc[w, 1]
        c = cw[w] * lw
        if i >= 0 and j >= 0:
            q = c * (psi[j] - psi[i])
            F[oV + i] += q
            F[oV + j] -= q
        else:
            ii = i if i >= 0 else j
            q = c * (psiw[w] - psi[ii])
            F[oV + ii] += q
            exchange += q
    for i in range(nc):
        start = ptr[i]
        m = ptr[i + 1] - start
        x0 = y[2 * cyc[start]]
        y0 = y[2 * cyc[start] + 1]
        s = 0.0
        pi_ = y[oP + i]
        for j in range(m):
            a = cyc[start + j]
            b = cyc[start + (j + 1) % m]
            z = cyc[start + (j - 1 + m) % m]
            # shoelace relative to the first vertex: exact under translation
            s += (y[2 * a] - x0) * (y[2 * b + 1] - y0) - (y[2 * b] - x0) * (y[2 * a + 1] - y0)
            F[2 * a] += pi_ * 0.5 * (y[2 * b + 1] - y[2 * z + 1])
            F[2 * a + 1] += pi_ * 0.5 * (y[2 * z] - y[2 * b])
        V = y[oV + i]
        F[oP + i] = 0.5 * s - V
        q = kb[i] * V * (psistar[i] - psi[i])
        F[oV + i] += q
        exchange += q
    for r in range(3):
        s = -r0[r]
        for c in range(2):
            F[cidx[r, c]] += cval[r, c] * y[oM + r]
            s += cval[r, c] * y[cidx[r, c]]
        F[oM + r] = s
    return exchange


@njit(cache=True)
def _put(rows, cols, vals, k, r, c, v):
    rows[k] = r
    cols[k] = c
    vals[k] = v
    return k + 1


@njit(cache=True)
def jacobian_triplets(y, nv, nc, wv, wc, ptr, cyc, Yw, itau, estar, cw, psiw, kb, psistar,
                      osm, conserved, cidx, cval, rows, cols, vals, mass, psi, dpsi_dV):
    """The Jacobian ``dF/dy`` as triplets ``(rows, cols, vals)``; ``mass`` the mass matrix's.

    Duplicates are meant to be summed. The order and count of triplets depend only on the
    topology (:func:`n_triplets`), never on the state: slots that a state does not use (an
    inactive growth ramp, the missing neighbour of an outer wall) hold zeros.
    """
    oP, oM, oV, oL = offsets(nv, nc)
    nw = wv.shape[0]
    water_potential(y, nv, nc, osm, conserved, psi, dpsi_dV)
    k = 0
    for w in range(nw):
        a = wv[w, 0]
        b = wv[w, 1]
        dx = y[2 * b] - y[2 * a]
        dy = y[2 * b + 1] - y[2 * a + 1]
        lw = np.sqrt(dx * dx + dy * dy)
        u0 = dx / lw
        u1 = dy / lw
        L = y[oL + w]
        Y = Yw[w]
        T = Y * (lw / L - 1.0)
        # d(T u)/dx_b = (Y/L) u u^T + (T/l)(I - u u^T)
        kxx = Y / L * u0 * u0 + T / lw * (1.0 - u0 * u0)
        kxy = Y / L * u0 * u1 - T / lw * u0 * u1
        kyy = Y / L * u1 * u1 + T / lw * (1.0 - u1 * u1)
        ia = (2 * a, 2 * a + 1)
        ib = (2 * b, 2 * b + 1)
        kk = ((kxx, kxy), (kxy, kyy))
        for r in range(2):
            for c in range(2):
                v = kk[r][c]
                k = _put(rows, cols, vals, k, ia[r], ia[c], -v)
                k = _put(rows, cols, vals, k, ia[r], ib[c], v)
                k = _put(rows, cols, vals, k, ib[r], ia[c], v)
                k = _put(rows, cols, vals, k, ib[r], ib[c], -v)
        dTdL = -Y * lw / (L * L)
        k = _put(rows, cols, vals, k, ia[0], oL + w, dTdL * u0)
        k = _put(rows, cols, vals, k, ia[1], oL + w, dTdL * u1)
        k = _put(rows, cols, vals, k, ib[0], oL + w, -dTdL * u0)
        k = _put(rows, cols, vals, k, ib[1], oL + w, -dTdL * u1)
        g = lw - L * (1.0 + estar[w])
        act = itau[w] if g > 0.0 else 0.0
        k = _put(rows, cols, vals, k, oL + w, ia[0], -act * u0)
        k = _put(rows, cols, vals, k, oL + w, ia[1], -act * u1)
        k = _put(rows, cols, vals, k, oL + w, ib[0], act * u0)
        k = _put(rows, cols, vals, k, oL + w, ib[1], act * u1)
        k = _put(rows, cols, vals, k, oL + w, oL + w, -act * (1.0 + estar[w]))
        i = wc[w, 0]
        j = wc[w, 1]
        c_w = cw[w] * lw
        if i >= 0 and j >= 0:
            dpsi = psi[j] - psi[i]
            ri, rj = oV + i, oV + j
            ci, cj = i, j
            sj = 1.0
        else:
            ii = i if i >= 0 else j
            dpsi = psiw[w] - psi[ii]
            ri, rj = oV + ii, oV + ii
            ci, cj = ii, ii
            sj = 0.0  # the outside is not a cell: no second row, no neighbour column
        gq = cw[w] * dpsi  # dq/dl
        k = _put(rows, cols, vals, k, ri, ia[0], -gq * u0)
        k = _put(rows, cols, vals, k, ri, ia[1], -gq * u1)
        k = _put(rows, cols, vals, k, ri, ib[0], gq * u0)
        k = _put(rows, cols, vals, k, ri, ib[1], gq * u1)
        k = _put(rows, cols, vals, k, rj, ia[0], sj * gq * u0)
        k = _put(rows, cols, vals, k, rj, ia[1], sj * gq * u1)
        k = _put(rows, cols, vals, k, rj, ib[0], -sj * gq * u0)
        k = _put(rows, cols, vals, k, rj, ib[1], -sj * gq * u1)
        # q = c_w (psi_j - psi_i) on row i, -q on row j; d/dp and d/dV (through pi = n/V)
        k = _put(rows, cols, vals, k, ri, oP + ci, -c_w)
        k = _put(rows, cols, vals, k, ri, oP + cj, sj * c_w)
        k = _put(rows, cols, vals, k, rj, oP + ci, sj * c_w)
        k = _put(rows, cols, vals, k, rj, oP + cj, -sj * c_w)
        k = _put(rows, cols, vals, k, ri, oV + ci, -c_w * dpsi_dV[ci])
        k = _put(rows, cols, vals, k, ri, oV + cj, sj * c_w * dpsi_dV[cj])
        k = _put(rows, cols, vals, k, rj, oV + ci, sj * c_w * dpsi_dV[ci])
        k = _put(rows, cols, vals, k, rj, oV + cj, -sj * c_w * dpsi_dV[cj])
    for i in range(nc):
        start = ptr[i]
        m = ptr[i + 1] - start
        pi_ = y[oP + i]
        for j in range(m):
            a = cyc[start + j]
            b = cyc[start + (j + 1) % m]
            z = cyc[start + (j - 1 + m) % m]
            dAx = 0.5 * (y[2 * b + 1] - y[2 * z + 1])
            dAy = 0.5 * (y[2 * z] - y[2 * b])
            k = _put(rows, cols, vals, k, oP + i, 2 * a, dAx)
            k = _put(rows, cols, vals, k, oP + i, 2 * a + 1, dAy)
            k = _put(rows, cols, vals, k, 2 * a, oP + i, dAx)
            k = _put(rows, cols, vals, k, 2 * a + 1, oP + i, dAy)
            # p d2A/dx2 for the corner pair (a, b): x_a-y_b and y_a-x_b, both ways
            k = _put(rows, cols, vals, k, 2 * a, 2 * b + 1, 0.5 * pi_)
            k = _put(rows, cols, vals, k, 2 * b + 1, 2 * a, 0.5 * pi_)
            k = _put(rows, cols, vals, k, 2 * a + 1, 2 * b, -0.5 * pi_)
            k = _put(rows, cols, vals, k, 2 * b, 2 * a + 1, -0.5 * pi_)
        V = y[oV + i]
        k = _put(rows, cols, vals, k, oP + i, oV + i, -1.0)
        k = _put(rows, cols, vals, k, oV + i, oP + i, -kb[i] * V)
        k = _put(rows, cols, vals, k, oV + i, oV + i,
                 kb[i] * (psistar[i] - psi[i]) - kb[i] * V * dpsi_dV[i])
    for r in range(3):
        for c in range(2):
            k = _put(rows, cols, vals, k, cidx[r, c], oM + r, cval[r, c])
            k = _put(rows, cols, vals, k, oM + r, cidx[r, c], cval[r, c])
    for k0 in range(k):
        mass[k0] = 0.0
    for i in range(nc + nw):
        mass[k] = 1.0
        k = _put(rows, cols, vals, k, oV + i, oV + i, 0.0)
    return k


@njit(cache=True)
def wall_strain(y, nv, nc, wv, out):
    """Elastic strain ``l_w / L_w - 1`` of every wall."""
    oP, oM, oV, oL = offsets(nv, nc)
    for w in range(wv.shape[0]):
        a = wv[w, 0]
        b = wv[w, 1]
        dx = y[2 * b] - y[2 * a]
        dy = y[2 * b + 1] - y[2 * a + 1]
        out[w] = np.sqrt(dx * dx + dy * dy) / y[oL + w] - 1.0


@njit(cache=True)
def worst_corner(y, ptr, cyc):
    """``(cell, smallest triangle area / cell area)`` over the fans from each cell's centroid.

    A cell whose polygon folds over (a vertex crossing the opposite side, an inverted corner
    triangle seen from the centre) has a negative value.
    """
    worst = np.inf
    where = -1
    for i in range(ptr.size - 1):
        start = ptr[i]
        m = ptr[i + 1] - start
        cx = 0.0
        cy = 0.0
        for j in range(m):
            cx += y[2 * cyc[start + j]]
            cy += y[2 * cyc[start + j] + 1]
        cx /= m
        cy /= m
        tri_min = np.inf
        total = 0.0
        for j in range(m):
            a = cyc[start + j]
            b = cyc[start + (j + 1) % m]
            t = 0.5 * ((y[2 * a] - cx) * (y[2 * b + 1] - cy)
                       - (y[2 * b] - cx) * (y[2 * a + 1] - cy))
            total += t
            if t < tri_min:
                tri_min = t
        r = tri_min / abs(total) if total != 0.0 else -np.inf
        if r < worst:
            worst = r
            where = i
    return where, worst
