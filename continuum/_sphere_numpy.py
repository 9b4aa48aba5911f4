"""Plain numpy twin of :func:`continuum._sphere_kernels.sphere_rhs` (the growing sphere's DAE
right-hand side), vectorised and written independently of the compiled loop-by-loop version,
so that the tests can check the compiled residual and its Jacobian against it (central
differences, or the complex step: a complex state gives the complex-step derivative)."""
from __future__ import annotations

import numpy as np

from ._sphere_kernels import (P_A, P_ASTAR2, P_D, P_H, P_IR, P_IT, P_KB, P_LAM, P_MU, P_PIA,
                              P_PSIA, P_PSIEV, P_RS, P_TRANSIENT, P_W0, SPLIT_EPS)


def rhs_numpy(y, Rf, Rc, Vref, P):
    """``(f, net inflow)`` of the sphere's DAE ``M y' = f(y)`` (layout: see
    :mod:`continuum._sphere_kernels`)."""
    N = Rc.size
    transient = P[P_TRANSIENT] != 0.0
    nv = 2 * N + 6
    A, h, mu, lam, D = P[P_A], P[P_H], P[P_MU], P[P_LAM], P[P_D]
    v = y[:N]
    gr, gt = y[nv:nv + N], y[nv + N:nv + 2 * N]
    a = A * y[N]
    rf = np.concatenate([[a ** 3], a ** 3 + 3.0 * np.cumsum(Vref * v)]) ** (1.0 / 3.0)
    rc = 0.5 * (rf[1:] + rf[:-1])
    ar = np.diff(rf) / (h * gr)
    at = rc / (Rc * gt)
    J = ar * at * at
    t_r = mu * (ar * ar - 1.0) / J + lam * (J - 1.0)
    d = mu * (at * at - ar * ar) / J
    Trf = np.concatenate([[0.0], np.cumsum(2.0 * d * np.log(rf[1:] / rf[:-1]))])
    p = t_r - (Trf[:-1] + 2.0 * d * np.log(rc / rf[:-1]))
    pi = (y[N + 1:2 * N + 1] - 1.0) / v if transient else y[N + 2:2 * N + 2] - 1.0
    psi = p - pi
    kap = 1.0 / -np.diff(1.0 / np.concatenate([[rf[0]], rc]))
    q = np.zeros(N + 1, dtype=np.result_type(y, float))
    q[:N] = -kap * (psi - np.concatenate([[P[P_PSIA]], psi[:-1]]))
    kb, b = P[P_KB], rf[-1]
    if kb > 0:
        res_b = 1.0 / rc[-1] - 1.0 / b + (1.0 / (b * b * kb) if np.isfinite(kb) else 0.0)
        q[N] = (psi[-1] - P[P_PSIEV]) / res_b
    Vdot = q[:-1] - q[1:]
    f = np.zeros(y.size, dtype=np.result_type(y, float))
    f[:N] = Vdot / Vref
    jd = -D * kap * (pi - np.concatenate([[P[P_PIA]], pi[:-1]]))
    for k, x in enumerate((q[0], q[N], jd[0])):
        x = x / P[P_W0]
        big = 0.5 * (np.sqrt(x * x + SPLIT_EPS ** 2) + (x if x.real >= 0 else -x))
        parts = (big, SPLIT_EPS ** 2 / (4.0 * big))
        f[nv + 2 * N + 2 * k: nv + 2 * N + 2 * k + 2] = parts if x.real >= 0 else parts[::-1]

    def ramp(al, inv):
        g = al * al - P[P_ASTAR2]
        return np.where((g.real > 0) & (inv > 0), g * inv, 0.0)

    f[nv:nv + N] = gr * ramp(ar, P[P_IR])
    f[nv + N:nv + 2 * N] = gt * ramp(at, P[P_IT])
    f[N] = Trf[-1]
    if transient:
        jj = np.concatenate([jd, [0.0]])
        f[N + 1:2 * N + 1] = (jj[:-1] - jj[1:]) / Vref
        return f, q[0] - q[N]
    # the time derivative of T_r(b) along the flow, by the chain rule through (r_f, gammas)
    adot = A * P[P_RS] * (y[N + 1] - 1.0)
    u = a * a * adot + np.concatenate([[0.0], np.cumsum(Vdot)])
    L = 2.0 * np.log(rf[1:] / rf[:-1])
    d_ar = -mu * (1.0 / ar ** 2 + 1.0 / at ** 2)
    d_at = 2.0 * mu * ar / at ** 3
    Grf = np.zeros(N + 1, dtype=f.dtype)
    Grf[1:] += L * (d_ar / (h * gr) + d_at * 0.5 / (Rc * gt)) + 2.0 * d / rf[1:]
    Grf[:-1] += L * (-d_ar / (h * gr) + d_at * 0.5 / (Rc * gt)) - 2.0 * d / rf[:-1]
    f[N + 1] = (np.sum(Grf * u / rf ** 2)
                + np.sum(L * (-ar * d_ar * ramp(ar, P[P_IR]) - at * d_at * ramp(at, P[P_IT]))))
    M = A ** 3 * P[P_RS] * (y[2 * N + 2] - 1.0)
    pt = np.concatenate([[P[P_PIA]], 0.5 * (pi[1:] + pi[:-1])])
    f[N + 2:2 * N + 2] = u[:N] * pt + jd - M
    f[2 * N + 2] = M - u[N] * pi[-1]
    return f, q[0] - q[N]
