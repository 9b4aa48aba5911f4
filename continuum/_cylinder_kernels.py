"""Compiled kernels of the dynamic stem (:meth:`continuum.Cylinder.simulate`): the right-hand
side of its index-1 DAE, the exact dense Jacobian, a dense LU, and the stem's stage solver for
cellnet's one Rodas4 loop (:func:`cellnet.numerics._kernels.rodas_integrate`).

Arrays and scalars only, ``@njit(cache=True)``; the plain numpy twin of the right-hand side
(complex-step ready, for the Jacobian's tests) is :mod:`continuum._cylinder_numpy`.

State
-----
Chebyshev nodes ``s_k = (R_k/A)^2``, ``k = 0..N`` (``n1 = N + 1``), the state vector
``y`` (the loop's ``V`` and ``G`` arrays end to end, ``n = 2 (2 N + 3)`` entries):

=================  ===========================  =====================================
slice              unknown                      equation
=================  ===========================  =====================================
``[0, n1)``        ``q_k = u_k^2 l/L``          water (differential)
``[n1, 2 n1)``     ``gamma_r``                  radial growth (differential)
``[2 n1, 3 n1)``   ``gamma_theta``              hoop growth (differential)
``[3 n1, 4 n1)``   ``gamma_z``                  axial growth (differential)
``4 n1``           ``E = l/L = exp(zeta)``      free end caps (algebraic)
``4 n1 + 1``       pad, ``= 1``                 ``d pad/dt = 0`` (even length)
=================  ===========================  =====================================

``pi A^2 s q`` is the water (= tissue volume) inside the material radius ``R`` per unit
reference length. With ``boundary = "weak"`` (the default, ``P[P_STRONG] = 0``) every node,
the surface one included, carries its water balance ``dq_k/dt = F_k``; the surface pressure
``p_a`` enters the surface node's Darcy flux in place of the surface value of the pressure
(a penalty, consistent since the exact solution has ``p(1) = p_a``), so the water of the stem
is the differential unknown ``pi A^2 q_N`` and changes by exactly that flux: the loop's water
ledger closes. With ``boundary = "strong"`` the surface row is the algebraic constraint
``t_r(1) = p_a`` (``q_N`` algebraic) and the ledger integrates the collocated Darcy flux at
the surface, which differs from the water's rate by the spatial discretisation error.

Round-off: the surface row of the stage matrix holds the collocation's second derivative
(entries ~N^4/A^2 that cancel), so the ledger closes to ~eps N^4 of the step's water rather
than eps: the stage computes that row's residual in twice the working precision
(:func:`dot2`) and removes it along ``S^-1 e_N``, and sums the inflow's linear part the same
way (measured: 2e-15 of the water at N = 12, 7e-13 at N = 40).

Caching: numba caches :func:`cellnet.numerics._kernels.rodas_integrate`'s specialisation for
:data:`CylinderProblem` with that module's cache, keyed by that module's source. After an edit
of the stage functions here, clear it (``cellnet/numerics/__pycache__/_kernels.rodas_integrate*``)
or work with a fresh ``NUMBA_CACHE_DIR``, or the loop keeps the former stage code.

Every ``1/s`` of the axis is removed analytically except ``(t_theta - t_r)/s``, whose value at
``s = 0`` is replaced by its limit ``d(t_theta - t_r)/ds`` (``Qm``'s first row), valid while
the growth is isotropic in the plane on the axis (``gamma_r = gamma_theta`` there, as
``tau_r = tau_theta`` keeps).
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit
from numba.extending import overload

from cellnet.numerics import loop as CK

# rows of the parameter array P
P_A = 0          # reference radius A (L_h)
P_PA = 1         # surface turgor p_a (mu)
P_MU = 2         # shear modulus mu (mu)
P_LAM = 3        # Lame lambda (mu)
P_ASTAR = 4      # growth threshold stretch alpha*
P_XI = 5         # bulk water source xi_f (1/tau0)
P_STRONG = 6     # 1: surface row t_r(1) = p_a (algebraic); 0: weak (water balance, default)
N_P = 7

# rows of the field work array F (N_F, n1)
F_U, F_US, F_RP, F_AR, F_AT, F_AZ, F_J, F_TR, F_TT, F_TZ, F_QUOT, F_TRT, F_P, F_PS = range(14)
N_F = 14


@njit(cache=True)
def n_nodes(n):
    """``N + 1`` from the state length ``n = 4 (N + 1) + 2``."""
    return (n - 2) // 4


@njit(cache=True)
def cylinder_fields(y, s, D, Itail, Qm, P, F):
    """All fields at the nodes from the state ``y`` into ``F`` (rows ``F_*``).

    ``u = sqrt(q/E)``, ``r' = u + 2 s u_s``, the elastic stretches, the neo-Hookean partial
    stresses, ``T_r = -int_s^1 r' (t_theta - t_r)/(2 s u) ds`` (traction-free surface),
    ``p = t_r - T_r`` and ``p_s``. Returns False when a stretch is not positive and finite.
    """
    n1 = s.size
    mu = P[P_MU]
    lam = P[P_LAM]
    E = y[4 * n1]
    ok = True
    for k in range(n1):
        F[F_U, k] = np.sqrt(y[k] / E)
    F[F_US, :] = np.dot(D, F[F_U])
    for k in range(n1):
        u = F[F_U, k]
        rp = u + 2.0 * s[k] * F[F_US, k]
        ar = rp / y[n1 + k]
        at = u / y[2 * n1 + k]
        az = E / y[3 * n1 + k]
        J = ar * at * az
        F[F_RP, k] = rp
        F[F_AR, k] = ar
        F[F_AT, k] = at
        F[F_AZ, k] = az
        F[F_J, k] = J
        if not (ar > 0.0 and at > 0.0 and az > 0.0 and np.isfinite(J)):
            ok = False
        F[F_TR, k] = mu * (ar * ar - 1.0) / J + lam * (J - 1.0)
        F[F_TT, k] = mu * (at * at - 1.0) / J + lam * (J - 1.0)
        F[F_TZ, k] = mu * (az * az - 1.0) / J + lam * (J - 1.0)
    dlt = F[F_TT] - F[F_TR]
    F[F_QUOT, :] = np.dot(Qm, dlt)
    dtr = F[F_RP] * F[F_QUOT] / (2.0 * F[F_U])
    F[F_TRT, :] = -np.dot(Itail, dtr)
    F[F_P, :] = F[F_TR] - F[F_TRT]
    F[F_PS, :] = np.dot(D, F[F_P])
    return ok


@njit(cache=True)
def _surface_ps(D, F, P):
    """``p_s`` at the surface node used by the surface flux: with the weak boundary, the
    collocation derivative with ``p_N`` replaced by ``p_a``."""
    n1 = D.shape[0]
    N = n1 - 1
    ps = F[F_PS, N]
    if P[P_STRONG] == 0.0:
        ps += D[N, N] * (P[P_PA] - F[F_P, N])
    return ps


@njit(cache=True)
def cylinder_rhs(y, s, D, w, Itail, Qm, inv2tau, P, F, f):
    """Right-hand side ``f(y)`` of ``M y' = f(y)`` into ``f``; returns the water inflow
    ``pi A^2 dq_N/dt`` of the surface flux (the ledger's rate, per unit reference length).

    Algebraic rows hold residuals: the end caps ``int_0^1 (t_z - p) u r' ds`` (``pi A^2``
    times it is the axial force) and, with the strong boundary, ``t_r(1) - p_a``.
    Returns NaN when a stretch left the physical domain.
    """
    n1 = s.size
    N = n1 - 1
    A = P[P_A]
    xi = P[P_XI]
    astar2 = P[P_ASTAR] * P[P_ASTAR]
    E = y[4 * n1]
    if not cylinder_fields(y, s, D, Itail, Qm, P, F):
        for i in range(f.size):
            f[i] = np.nan
        return np.nan
    c = 4.0 / (A * A)
    for k in range(n1):
        u = F[F_U, k]
        f[k] = E * u * (c * F[F_PS, k] / F[F_RP, k] + xi * u)
    ps_N = _surface_ps(D, F, P)
    u = F[F_U, N]
    flux_N = E * u * (c * ps_N / F[F_RP, N] + xi * u)
    if P[P_STRONG] != 0.0:
        f[N] = F[F_TR, N] - P[P_PA]
    else:
        f[N] = flux_N
    for i in range(3):
        row = (i + 1) * n1
        for k in range(n1):
            a = F[F_AR + i, k]
            g = a * a - astar2
            f[row + k] = y[row + k] * g * inv2tau[i, k] if g > 0.0 else 0.0
    caps = 0.0
    for k in range(n1):
        caps += w[k] * (F[F_TZ, k] - F[F_P, k]) * F[F_U, k] * F[F_RP, k]
    f[4 * n1] = caps
    f[4 * n1 + 1] = 0.0
    return np.pi * A * A * flux_N


@njit(cache=True)
def cylinder_jacobian(y, s, D, w, Itail, Qm, inv2tau, P, F, Jm, dflux):
    """Exact Jacobian ``df/dy`` of :func:`cylinder_rhs` into ``Jm`` (n, n) (dense) and the
    gradient of the water inflow into ``dflux`` (n,). Returns False outside the physical
    domain. ``F`` holds the fields at ``y`` afterwards.

    Forward differentiation through the fields, each a pointwise function or one of the
    collocation operators ``D``, ``Qm``, ``Itail``; the columns are ``(q, gamma_r,
    gamma_theta, gamma_z, E)`` (the pad's column and row are zero).
    """
    n1 = s.size
    N = n1 - 1
    nc = 4 * n1 + 1
    iE = 4 * n1
    A = P[P_A]
    xi = P[P_XI]
    mu = P[P_MU]
    lam = P[P_LAM]
    astar2 = P[P_ASTAR] * P[P_ASTAR]
    E = y[iE]
    Jm[:, :] = 0.0
    dflux[:] = 0.0
    if not cylinder_fields(y, s, D, Itail, Qm, P, F):
        return False
    U = F[F_U]
    RP = F[F_RP]
    # du: q columns diagonal, E column
    Du = np.zeros((n1, nc))
    for k in range(n1):
        Du[k, k] = U[k] / (2.0 * y[k])
        Du[k, iE] = -U[k] / (2.0 * E)
    # dr' = (I + 2 S D) du
    Drp = np.zeros((n1, nc))
    dE_u = np.ascontiguousarray(Du[:, iE])
    Ds_duE = np.dot(D, dE_u)
    for k in range(n1):
        for j in range(n1):
            b = 2.0 * s[k] * D[k, j]
            if j == k:
                b += 1.0
            Drp[k, j] = b * Du[j, j]
        Drp[k, iE] = Du[k, iE] + 2.0 * s[k] * Ds_duE[k]
    # log stretches and stresses: dt_i = sum_j c_ij dln(alpha_j)
    Dtr = np.zeros((n1, nc))
    Dtt = np.zeros((n1, nc))
    Dtz = np.zeros((n1, nc))
    Dla = np.zeros((3, n1, nc))
    for k in range(n1):
        for j in range(nc):
            Dla[0, k, j] = Drp[k, j] / RP[k]
            Dla[1, k, j] = Du[k, j] / U[k]
        Dla[0, k, n1 + k] -= 1.0 / y[n1 + k]
        Dla[1, k, 2 * n1 + k] -= 1.0 / y[2 * n1 + k]
        Dla[2, k, 3 * n1 + k] = -1.0 / y[3 * n1 + k]
        Dla[2, k, iE] = 1.0 / E
        J = F[F_J, k]
        al0 = F[F_AR, k]
        al1 = F[F_AT, k]
        al2 = F[F_AZ, k]
        base = (lam * J - mu * (al0 * al0 - 1.0) / J, lam * J - mu * (al1 * al1 - 1.0) / J,
                lam * J - mu * (al2 * al2 - 1.0) / J)
        diag = (2.0 * mu * al0 * al0 / J, 2.0 * mu * al1 * al1 / J, 2.0 * mu * al2 * al2 / J)
        for j in range(nc):
            l0 = Dla[0, k, j]
            l1 = Dla[1, k, j]
            l2 = Dla[2, k, j]
            tot = l0 + l1 + l2
            Dtr[k, j] = base[0] * tot + diag[0] * l0
            Dtt[k, j] = base[1] * tot + diag[1] * l1
            Dtz[k, j] = base[2] * tot + diag[2] * l2
    Dquot = np.dot(Qm, Dtt - Dtr)
    DdTr = np.empty((n1, nc))
    for k in range(n1):
        a1 = F[F_QUOT, k] / (2.0 * U[k])
        a2 = RP[k] / (2.0 * U[k])
        a3 = RP[k] * F[F_QUOT, k] / (2.0 * U[k] * U[k])
        for j in range(nc):
            DdTr[k, j] = a1 * Drp[k, j] + a2 * Dquot[k, j] - a3 * Du[k, j]
    Dp = Dtr + np.dot(Itail, DdTr)
    Dps = np.dot(D, Dp)
    # water rows
    c = 4.0 / (A * A)
    for k in range(n1):
        u = U[k]
        ps = F[F_PS, k]
        if k == N:
            ps = _surface_ps(D, F, P)
        m = E * u * (c * ps / RP[k] + xi * u)
        b1 = E * (c * ps / RP[k] + 2.0 * xi * u)
        b2 = E * u * c / RP[k]
        b3 = E * u * c * ps / (RP[k] * RP[k])
        weak_surface = k == N and P[P_STRONG] == 0.0
        strong_surface = k == N and P[P_STRONG] != 0.0
        for j in range(nc):
            dps = Dps[k, j]
            if weak_surface:
                dps -= D[N, N] * Dp[N, j]
            v = b1 * Du[k, j] + b2 * dps - b3 * Drp[k, j]
            if j == iE:
                v += m / E
            if k == N:
                dflux[j] = np.pi * A * A * v
            if strong_surface:
                Jm[k, j] = Dtr[N, j]
            else:
                Jm[k, j] = v
    # growth rows
    for i in range(3):
        row = (i + 1) * n1
        for k in range(n1):
            a = F[F_AR + i, k]
            g = a * a - astar2
            if g > 0.0 and inv2tau[i, k] > 0.0:
                fac = 2.0 * y[row + k] * inv2tau[i, k] * a * a
                for j in range(nc):
                    Jm[row + k, j] = fac * Dla[i, k, j]
                Jm[row + k, row + k] += g * inv2tau[i, k]
    # end caps
    for k in range(n1):
        T = F[F_TZ, k] - F[F_P, k]
        wk = w[k]
        for j in range(nc):
            Jm[iE, j] += wk * ((Dtz[k, j] - Dp[k, j]) * U[k] * RP[k] + T * RP[k] * Du[k, j]
                               + T * U[k] * Drp[k, j])
    return True


# ------------------------------------------------------------------------------------------
# dense LU with partial pivoting (blocked: the trailing updates are BLAS products)
# ------------------------------------------------------------------------------------------

LU_BLOCK = 32


@njit(cache=True)
def lu_factor(Am, piv):
    """In-place LU factorisation ``P A = L U`` with partial pivoting; ``piv[j]``: the row
    swapped with ``j``. Returns False for an exactly singular or non-finite matrix."""
    n = Am.shape[0]
    nb = LU_BLOCK
    for k0 in range(0, n, nb):
        k1 = min(k0 + nb, n)
        for j in range(k0, k1):
            p = j
            best = abs(Am[j, j])
            for i in range(j + 1, n):
                v = abs(Am[i, j])
                if v > best:
                    best = v
                    p = i
            piv[j] = p
            if not (best > 0.0 and np.isfinite(best)):
                return False
            if p != j:
                for c in range(n):
                    tmp = Am[j, c]
                    Am[j, c] = Am[p, c]
                    Am[p, c] = tmp
            inv = 1.0 / Am[j, j]
            for i in range(j + 1, n):
                Am[i, j] *= inv
            for i in range(j + 1, n):
                l = Am[i, j]
                if l != 0.0:
                    for c in range(j + 1, k1):
                        Am[i, c] -= l * Am[j, c]
        if k1 < n:
            for j in range(k0, k1):
                for i in range(j + 1, k1):
                    l = Am[i, j]
                    if l != 0.0:
                        for c in range(k1, n):
                            Am[i, c] -= l * Am[j, c]
            L21 = np.ascontiguousarray(Am[k1:, k0:k1])
            U12 = np.ascontiguousarray(Am[k0:k1, k1:])
            Am[k1:, k1:] -= np.dot(L21, U12)
    return True


@njit(cache=True)
def lu_solve(LU, piv, b, x):
    """Solve ``A x = b`` with the factors of :func:`lu_factor` (``x`` may be ``b``)."""
    n = LU.shape[0]
    if x is not b:
        x[:] = b
    for j in range(n):
        p = piv[j]
        if p != j:
            tmp = x[j]
            x[j] = x[p]
            x[p] = tmp
    for i in range(n):
        acc = x[i]
        for j in range(i):
            acc -= LU[i, j] * x[j]
        x[i] = acc
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, n):
            acc -= LU[i, j] * x[j]
        x[i] = acc / LU[i, i]


@njit(cache=True)
def _two_sum(a, b):
    x = a + b
    z = x - a
    return x, (a - (x - z)) + (b - z)


@njit(cache=True)
def _split(a):
    c = 134217729.0 * a
    x = c - (c - a)
    return x, a - x


@njit(cache=True)
def _two_product(a, b):
    x = a * b
    a1, a2 = _split(a)
    b1, b2 = _split(b)
    return x, a2 * b2 - (((x - a1 * b1) - a2 * b1) - a1 * b2)


@njit(cache=True)
def dot2(x, y):
    """``x . y`` as if computed in twice the working precision, then rounded (Ogita, Rump
    and Oishi's Dot2: error-free products and sums)."""
    p, s = _two_product(x[0], y[0])
    for i in range(1, x.size):
        h, r = _two_product(x[i], y[i])
        p, q = _two_sum(p, h)
        s += q + r
    return p + s


# ------------------------------------------------------------------------------------------
# the stem as a problem of cellnet's Rodas4 loop
# ------------------------------------------------------------------------------------------

#: The stem as a problem of cellnet's Rodas4 loop: collocation operators, growth rates,
#: parameters, the mass matrix's diagonal and the work arrays.
CylinderProblem = namedtuple("CylinderProblem", [
    "s", "D", "w", "Itail", "Qm", "inv2tau", "P", "mass", "F", "y", "f", "Jm", "S", "piv",
    "dflux", "r", "z", "sigma", "cV", "cG"])


@njit(cache=True)
def join(V, G, y):
    """The state vector ``y`` (module docstring's order) from the loop's halves: ``V = (q,
    gamma_r, E)``, ``G = (gamma_theta, gamma_z, pad)``. ``G`` holds only quantities that
    never decrease (the loop keeps its grown volumes from decreasing), so ``E`` is in ``V``."""
    m = 2 * ((V.size - 1) // 2)
    y[:m] = V[:m]
    y[2 * m] = V[m]
    y[m:2 * m] = G[:m]
    y[2 * m + 1] = G[m]


@njit(cache=True)
def split(y, V, G):
    """The loop's halves ``V, G`` from the state vector ``y`` (inverse of :func:`join`)."""
    m = 2 * ((V.size - 1) // 2)
    V[:m] = y[:m]
    V[m] = y[2 * m]
    G[:m] = y[m:2 * m]
    G[m] = y[2 * m + 1]


@njit(cache=True)
def _physical(y):
    for i in range(y.size):
        if not (y[i] > 0.0 and np.isfinite(y[i])):
            return False
    return True


@overload(CK.problem_rhs, jit_options={"cache": True})
def _cylinder_problem_rhs(problem, V, G, fV, fG):
    if getattr(problem, "instance_class", None) is CylinderProblem:
        def impl(problem, V, G, fV, fG):
            p = problem
            join(V, G, p.y)
            flux = cylinder_rhs(p.y, p.s, p.D, p.w, p.Itail, p.Qm, p.inv2tau, p.P, p.F, p.f)
            split(p.f, fV, fG)
            return flux
        return impl
    return None


@overload(CK.problem_setup, jit_options={"cache": True})
def _cylinder_problem_setup(problem, V, G, sigma):
    if getattr(problem, "instance_class", None) is CylinderProblem:
        def impl(problem, V, G, sigma):
            return cylinder_setup(problem, V, G, sigma)
        return impl
    return None


@overload(CK.problem_stage, jit_options={"cache": True})
def _cylinder_problem_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
    if getattr(problem, "instance_class", None) is CylinderProblem:
        def impl(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
            return cylinder_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG)
        return impl
    return None


@njit(cache=True)
def cylinder_setup(p, V, G, sigma):
    """Exact Jacobian at ``(V, G)`` and the LU of the stage matrix ``sigma M - J``; False
    (the loop shortens the step) when the state is unphysical or the matrix singular."""
    join(V, G, p.y)
    if not cylinder_jacobian(p.y, p.s, p.D, p.w, p.Itail, p.Qm, p.inv2tau, p.P, p.F, p.Jm,
                             p.dflux):
        return False
    n = p.y.size
    for i in range(n):
        for j in range(n):
            p.S[i, j] = -p.Jm[i, j]
        p.S[i, i] += sigma * p.mass[i]
    p.sigma[0] = sigma
    if not lu_factor(p.S, p.piv):
        return False
    # z = S^-1 e_N: the correction that makes the surface row of each stage solve exact
    N = p.s.size - 1
    p.z[:] = 0.0
    p.z[N] = 1.0
    lu_solve(p.S, p.piv, p.z, p.z)
    return True


@njit(cache=True)
def surface_row_residual(p, sigma, rN, k):
    """``r_N - (sigma M_N k_N - J_N . k)`` with the products in twice the working precision."""
    N = p.s.size - 1
    a = dot2(p.Jm[N], k)
    b, e = _two_product(sigma * p.mass[N], k[N])
    return ((rN - b) - e) + a


@njit(cache=True)
def cylinder_stage(p, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG):
    """One Rodas4 stage with a singular mass matrix ``M``:
    ``(sigma M - J) K_s = f(Y_s) + M sum_j C_sj K_j / h``, ``Y_s = y0 + sum_j A_sj K_j``
    (kept in ``YV, YG``). Returns ``(ok, inflow at Y_s, inflow gradient . K_s)``, the
    contract of :func:`cellnet.numerics._kernels.problem_stage`; ``ok`` is False for a stage
    value with a non-positive entry or outside the physical domain.

    The water ledger is exact when the surface row of each stage system holds exactly. Its
    entries are ~N^4 and cancel, so the solve leaves a residual of ~eps N^4 |K| there: it is
    computed in twice the working precision and removed along ``S^-1 e_N`` (twice), and the
    inflow's linear part ``grad(inflow) . K`` is summed the same way.
    """
    nv = V.size
    n = 2 * nv
    r = p.r
    k = p.f
    flux = 0.0
    if s == 0:
        join(fV0, fG0, r)
    else:
        for i in range(nv):
            a = V[i]
            b = G[i]
            for j in range(s):
                a += A[s, j] * KV[j, i]
                b += A[s, j] * KG[j, i]
            YV[i] = a
            YG[i] = b
        y = p.y
        join(YV, YG, y)
        if not _physical(y):
            return False, 0.0, 0.0
        flux = cylinder_rhs(y, p.s, p.D, p.w, p.Itail, p.Qm, p.inv2tau, p.P, p.F, r)
        if not np.isfinite(flux):
            return False, 0.0, 0.0
        inv_h = 1.0 / h
        # M sum_j C_sj K_j / h, in the loop's halves then joined
        cV = p.cV
        cG = p.cG
        for i in range(nv):
            a = 0.0
            b = 0.0
            for j in range(s):
                a += C[s, j] * KV[j, i]
                b += C[s, j] * KG[j, i]
            cV[i] = a * inv_h
            cG[i] = b * inv_h
        join(cV, cG, k)
        for i in range(n):
            if p.mass[i] != 0.0:
                r[i] += k[i]
    N = p.s.size - 1
    rN = r[N]
    lu_solve(p.S, p.piv, r, k)
    sigma = p.sigma[0]
    for _ in range(2):
        res = surface_row_residual(p, sigma, rN, k)
        for i in range(n):
            k[i] += res * p.z[i]
    if p.P[P_STRONG] == 0.0:
        lin = np.pi * p.P[P_A] * p.P[P_A] * dot2(p.Jm[N], k)
    else:
        lin = dot2(p.dflux, k)
    split(k, KV[s], KG[s])
    return True, flux, lin


@njit(cache=True)
def cylinder_integrate(V, G, s, D, w, Itail, Qm, inv2tau, P, mass, t, t_end, h, rtol, atol,
                       h_min, max_steps, counters, A, C, M, gamma, fixed_step):
    """The stem's Rodas4 time loop: cellnet's :func:`cellnet.numerics._kernels.rodas_integrate`
    with a :data:`CylinderProblem`, from ``t`` to exactly ``t_end`` (no dense output: the
    caller stops at each output time).

    ``V, G`` (the two halves of the state, see the module docstring) are advanced in place;
    ``counters`` (6,) accumulates steps, rejected steps, linear solves, right-hand sides,
    Jacobians and the water taken up (``L_h^2`` per unit reference length), the latter
    integrated with the same Rosenbrock stages as the state. ``fixed_step > 0``: steps of
    that size without error control (convergence studies). Returns ``(status, t, h)``.
    """
    n = 2 * V.size
    n1 = s.size
    problem = CylinderProblem(s, D, w, Itail, Qm, inv2tau, P, mass, np.empty((N_F, n1)),
                              np.empty(n), np.empty(n), np.empty((n, n)), np.empty((n, n)),
                              np.empty(n, np.int64), np.empty(n), np.empty(n), np.empty(n),
                              np.zeros(1), np.empty(V.size), np.empty(V.size))
    t_eval = np.empty(0)
    out = np.empty((0, V.size))
    status, t, h, _ = CK.rodas_integrate(problem, V, G, t, t_end, h, rtol, atol, h_min, t_eval,
                                         0, out, out, V, False, max_steps, counters, A, C, M,
                                         gamma, fixed_step, 0)
    return status, t, h


@njit(cache=True)
def cylinder_rhs_jacobian(y, s, D, w, Itail, Qm, inv2tau, P):
    """``(f, inflow, J, inflow gradient, F)`` at ``y`` in one call (outputs, tests)."""
    n = y.size
    n1 = s.size
    F = np.empty((N_F, n1))
    f = np.empty(n)
    Jm = np.empty((n, n))
    dflux = np.empty(n)
    flux = cylinder_rhs(y, s, D, w, Itail, Qm, inv2tau, P, F, f)
    cylinder_jacobian(y, s, D, w, Itail, Qm, inv2tau, P, F, Jm, dflux)
    return f, flux, Jm, dflux, F
