"""Plain numpy twin of :func:`continuum._cylinder_kernels.cylinder_rhs` (the dynamic stem's
right-hand side), written so that a complex state gives the complex-step derivative: the
tests check the compiled exact Jacobian against it column by column."""
from __future__ import annotations

import numpy as np

from ._cylinder_kernels import P_A, P_ASTAR, P_LAM, P_MU, P_PA, P_STRONG, P_XI


def rhs_numpy(y, s, D, w, Itail, Qm, inv2tau, P):
    """``(f, inflow)`` of the stem's DAE ``M y' = f(y)`` (see :mod:`continuum._cylinder_kernels`).

    Works on complex ``y`` (the growth ramp's branch is chosen on the real part).
    """
    n1 = s.size
    N = n1 - 1
    A, p_a, mu, lam = P[P_A], P[P_PA], P[P_MU], P[P_LAM]
    astar2, xi, strong = P[P_ASTAR] ** 2, P[P_XI], P[P_STRONG] != 0.0
    q = y[:n1]
    g = y[n1:4 * n1].reshape(3, n1)
    E = y[4 * n1]
    u = np.sqrt(q / E)
    us = D @ u
    rp = u + 2.0 * s * us
    al = np.array([rp / g[0], u / g[1], E / g[2]])
    J = al[0] * al[1] * al[2]
    t = mu * (al * al - 1.0) / J + lam * (J - 1.0)
    quot = Qm @ (t[1] - t[0])
    Tr = -(Itail @ (rp * quot / (2.0 * u)))
    p = t[0] - Tr
    ps = D @ p
    ps_N = ps[N] if strong else ps[N] + D[N, N] * (p_a - p[N])
    c = 4.0 / (A * A)
    f = np.zeros(y.size, dtype=np.result_type(y, float))
    f[:n1] = E * u * (c * ps / rp + xi * u)
    flux_N = E * u[N] * (c * ps_N / rp[N] + xi * u[N])
    f[N] = t[0, N] - p_a if strong else flux_N
    ramp = al * al - astar2
    f[n1:4 * n1] = np.where(ramp.real > 0.0, g * ramp * inv2tau, 0.0).ravel()
    f[4 * n1] = w @ ((t[2] - p) * u * rp)
    return f, np.pi * A * A * flux_N
