"""Compiled kernels of the growing hollow sphere (:meth:`continuum.Sphere.simulate`,
``method="rodas4"``): the right-hand side of its index-1 DAE, its Jacobian by the complex
step, and the sphere's stage solver for cellnet's one Rodas4 loop
(:func:`cellnet.numerics.loop.rodas_integrate`).

Arrays and scalars only, ``@njit(cache=True)``. The right-hand side :func:`sphere_rhs` is
written once for real and complex states; the Jacobian is its complex-step derivative, column
by column (``J e_j = Im f(y + i h e_j)/h`` with ``h = 1e-30``: no difference is taken, so it
is exact to round-off, and it costs ``n`` evaluations of an ``O(N)`` function). The plain
numpy twin of the right-hand side, for the tests, is :mod:`continuum._sphere_numpy`.

State
-----
``N`` material finite-volume cells. The loop advances two halves ``V`` and ``G`` of equal
length ``nv = 2 N + 6``; the state vector ``y`` is ``V`` followed by ``G``. Every entry must
stay positive (the loop's physical check) and the ``G`` half must never decrease (the loop
keeps it monotone), so signed quantities carry an offset of 1, the cumulative face flows are
split into their inflow and outflow parts (each never decreasing), and ``G`` holds only the
growth stretches and those parts. Quasi-steady osmolytes (``P[P_TRANSIENT] = 0``):

==================  ===========================================  ==========================
entry               unknown                                      equation
==================  ===========================================  ==========================
``[0, N)``          ``v_i = V_i / V_i^ref`` (water of cell i)    water (differential)
``N``               ``a/A`` (inner radius)                       ``T_r(b) = 0`` (algebraic)
``N+1``             ``1 + (da/dt)/(S A)``                        ``dT_r(b)/dt = 0`` (alg.)
``[N+2, 2N+2)``     ``1 + pi_i``                                 quasi-steady osmolytes
``2N+2``            ``1 + M/(S A^3)`` (osmolyte flow)            ``M = b^2 (db/dt) pi_b``
``[2N+3, nv)``      pads ``= 1``                                 ``d pad/dt = 0``
``[nv, nv+N)``      ``gamma_r``                                  radial growth (diff.)
``[nv+N, nv+2N)``   ``gamma_theta``                              hoop growth (diff.)
``nv+2N+{0,1}``     ``1 + W_in^{+,-}/W_0`` (inner face)          face flows (differential)
``nv+2N+{2,3}``     ``1 + W_out^{+,-}/W_0`` (outer face)
``nv+2N+{4,5}``     ``1 + N_in^{+,-}/W_0`` (osmolyte inflow)
==================  ===========================================  ==========================

Transient osmolytes: entries ``N+1 ... 2N`` are ``1 + n_i/V_i^ref`` (osmolyte amount of cell
``i``, differential) and there is no ``da/dt``, ``pi`` or ``M`` unknown (pads from ``2N+1``).
``V_i^ref = (R_{i+1}^3 - R_i^3)/3`` and ``W_0 = sum V_i^ref`` (per steradian); ``W^+`` and
``W^-`` integrate the smooth parts ``(sqrt(q^2 + eps^2) +- q)/2`` of a flow ``q``
(:func:`_parts`), so ``W = W^+ - W^-``.

The rate unknowns ``da/dt`` and ``M`` are scaled by ``S = P[P_RS]`` (``1e4``): they are
rates of the water's stiff relaxation (through ``dV/dt``), whose stage values carry the stiff
modes' errors amplified by the stiffness (a derivative of a fast variable, index 2 in the
stiff limit), so their local error is not asked to meet the tolerance itself; it is controlled
through the differential unknowns they drive (``V``, ``gamma`` and, through ``pi``, the
water). Unscaled, the error test on them took 24 times the steps (Fig. 8(b)'s shell, N = 12,
t in [0, 10], rtol 1e-6: 1 564 steps against 65 with ``S = 1e3``) for the same accuracy.

Why ``da/dt`` is an unknown: the quasi-steady profile needs the solid velocity
``r_f^2 v_f = a^2 da/dt + sum_{j<f} dV_j/dt``, and ``a`` is algebraic. Its equation is the
traction constraint differentiated along the flow,
``sum_f (dG/dr_f) v_f + sum_i (dG/dln gamma_r,i) g_r,i + (dG/dln gamma_theta,i) g_theta,i
= 0`` (``G = T_r(b)``, ``g`` the growth rates), linear in ``da/dt`` with the coefficient
``dG/da != 0``, so the algebraic block stays regular: index 1.

The water ledger's rate (the loop's exchange flux) is the net inflow ``q_0 - q_N`` per
steradian; ``sum_i V_i^ref v_i`` changes by exactly that, a linear invariant the Rosenbrock
stages keep to round-off.

Caching: numba caches :func:`cellnet.numerics.loop.rodas_integrate`'s specialisation for
:data:`SphereProblem` with that module's cache, keyed by that module's source: after an edit
of the stage functions here, clear ``cellnet/numerics/__pycache__/_kernels.rodas_integrate*``
or work with a fresh ``NUMBA_CACHE_DIR``.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit
from numba.extending import overload

from cellnet.numerics import loop as CK

from ._cylinder_kernels import lu_factor, lu_solve

# rows of the parameter array P
P_A = 0           # reference inner radius A (L_h)
P_H = 1           # reference cell width (B - A)/N (L_h)
P_MU = 2
P_LAM = 3
P_ASTAR2 = 4      # alpha*^2
P_D = 5           # osmolyte diffusivity (L_h^2/tau)
P_PIA = 6         # pi_a (mu)
P_PSIA = 7        # psi_a (mu)
P_PSIEV = 8       # psi_ev (mu)
P_KB = 9          # k_b (1/L_h); inf allowed
P_IR = 10         # 1/(2 tau_r) (0: off)
P_IT = 11         # 1/(2 tau_theta)
P_TRANSIENT = 12  # 1: transient osmolytes
P_W0 = 13         # sum V_ref (L_h^3 per steradian)
P_RS = 14         # scale of the rate unknowns da/dt and M (see RATE_SCALE)
N_P = 15

HC = 1e-30        # complex step


@njit(cache=True)
def half_size(N, transient):
    """``nv``, the length of each of the loop's halves."""
    return 2 * N + 6


@njit(cache=True)
def _ramp(al, astar2, inv2tau):
    g = al * al - astar2
    if inv2tau > 0.0 and g.real > 0.0:
        return g * inv2tau
    return g * 0.0


#: Smoothing rate of the split of a face flow into its two never-decreasing parts (1/tau, in
#: units of W_0): far above it the parts are the flow's positive and negative parts.
SPLIT_EPS = 1e-3


@njit(cache=True)
def _parts(x, f, k):
    """``f[k] = (s + x)/2``, ``f[k + 1] = (s - x)/2`` with ``s = sqrt(x^2 + eps^2)``: both
    positive and smooth (a kink at ``x = 0`` would spoil the Rosenbrock steps where a flow
    changes sign), and ``f[k] - f[k + 1] = x``, so the difference of the two accumulated parts
    is the accumulated flow, a linear invariant the stages keep to round-off."""
    e2 = 0.25 * SPLIT_EPS * SPLIT_EPS
    ax = x if x.real >= 0.0 else -x
    big = 0.5 * (np.sqrt(x * x + SPLIT_EPS * SPLIT_EPS) + ax)
    # the smaller part as e^2/(4 big) (their product), free of the cancellation
    if x.real >= 0.0:
        f[k] = big
        f[k + 1] = e2 / big
    else:
        f[k] = e2 / big
        f[k + 1] = big


@njit(cache=True)
def sphere_rhs(y, Rf, Rc, Vref, P, f):
    """Right-hand side ``f(y)`` of ``M y' = f(y)`` into ``f`` (real or complex); returns the
    net water inflow ``q_0 - q_N`` (``L_h^3/tau`` per steradian), the ledger's rate.

    Algebraic rows hold residuals (module docstring). Returns NaN (and fills ``f`` with NaN)
    when a stretch or a radius is not positive and finite.
    """
    N = Rc.size
    transient = P[P_TRANSIENT] != 0.0
    nv = half_size(N, transient)
    A = P[P_A]
    h = P[P_H]
    mu = P[P_MU]
    lam = P[P_LAM]
    D = P[P_D]
    pi_a = P[P_PIA]
    kb = P[P_KB]
    W0 = P[P_W0]
    z = y[0] * 0.0
    a = A * y[N]
    rf = np.empty(N + 1, dtype=y.dtype)
    r3 = a * a * a
    rf[0] = a
    bad = not (a.real > 0.0)
    for i in range(N):
        r3 = r3 + 3.0 * Vref[i] * y[i]
        if not (r3.real > 0.0):
            bad = True
            r3 = r3 * 0.0 + 1.0
        rf[i + 1] = np.exp(np.log(r3) / 3.0)
    rc = np.empty(N, dtype=y.dtype)
    ar = np.empty(N, dtype=y.dtype)
    at = np.empty(N, dtype=y.dtype)
    p = np.empty(N, dtype=y.dtype)
    dd = np.empty(N, dtype=y.dtype)
    lnr = np.empty(N, dtype=y.dtype)
    Tr = z
    for i in range(N):
        rc[i] = 0.5 * (rf[i] + rf[i + 1])
        ar[i] = (rf[i + 1] - rf[i]) / (h * y[nv + i])
        at[i] = rc[i] / (Rc[i] * y[nv + N + i])
        J = ar[i] * at[i] * at[i]
        if not (ar[i].real > 0.0 and np.isfinite(J.real)):
            bad = True
        t_r = mu * (ar[i] * ar[i] - 1.0) / J + lam * (J - 1.0)
        d = mu * (at[i] * at[i] - ar[i] * ar[i]) / J
        dd[i] = d
        lnr[i] = np.log(rf[i + 1] / rf[i])
        p[i] = t_r - (Tr + 2.0 * d * np.log(rc[i] / rf[i]))
        Tr = Tr + 2.0 * d * lnr[i]
    if bad:
        for i in range(f.size):
            f[i] = np.nan
        return np.nan
    # osmotic pressure
    pi = np.empty(N, dtype=y.dtype)
    for i in range(N):
        if transient:
            pi[i] = (y[N + 1 + i] - 1.0) / y[i]
        else:
            pi[i] = y[N + 2 + i] - 1.0
    # water flows q_f (outward, faces 0..N) with the exact spherical conductances
    kap = np.empty(N + 1, dtype=y.dtype)
    kap[0] = 1.0 / (1.0 / rf[0] - 1.0 / rc[0])
    for k in range(1, N):
        kap[k] = 1.0 / (1.0 / rc[k - 1] - 1.0 / rc[k])
    b = rf[N]
    q = np.empty(N + 1, dtype=y.dtype)
    q[0] = -kap[0] * (p[0] - pi[0] - P[P_PSIA])
    for k in range(1, N):
        q[k] = -kap[k] * ((p[k] - pi[k]) - (p[k - 1] - pi[k - 1]))
    if kb > 0.0:
        res_b = 1.0 / rc[N - 1] - 1.0 / b
        if np.isfinite(kb):
            res_b = res_b + 1.0 / (b * b * kb)
        q[N] = (p[N - 1] - pi[N - 1] - P[P_PSIEV]) / res_b
    else:
        q[N] = z
    for i in range(N):
        f[i] = (q[i] - q[i + 1]) / Vref[i]
    # diffusive osmolyte flows relative to the solid (faces 0..N-1; none through b)
    j0 = -D * kap[0] * (pi[0] - pi_a)
    # the cumulative face flows, each as its inflow and outflow parts (never decreasing)
    acc = nv + 2 * N
    _parts(q[0] / W0, f, acc)
    _parts(q[N] / W0, f, acc + 2)
    _parts(j0 / W0, f, acc + 4)
    # growth
    for i in range(N):
        f[nv + i] = y[nv + i] * _ramp(ar[i], P[P_ASTAR2], P[P_IR])
        f[nv + N + i] = y[nv + N + i] * _ramp(at[i], P[P_ASTAR2], P[P_IT])
    for k in range(N + 1 + N if transient else 2 * N + 3, nv):
        f[k] = z           # pads
    # traction constraint T_r(b) = 0
    f[N] = Tr
    if transient:
        jprev = j0
        for i in range(N):
            jn = -D * kap[i + 1] * (pi[i + 1] - pi[i]) if i < N - 1 else z
            f[N + 1 + i] = (jprev - jn) / Vref[i]
            jprev = jn
        return q[0] - q[N]
    # d T_r(b)/dt = 0 along the flow: sum_f G_rf v_f + sum_i G_lgr g_r + G_lgt g_t
    adot = A * P[P_RS] * (y[N + 1] - 1.0)
    u = a * a * adot                      # r_f^2 v_f at face 0
    dG = z
    Grf = np.zeros(N + 1, dtype=y.dtype)
    for i in range(N):
        ir = 1.0 / (h * y[nv + i])
        it = 0.5 / (Rc[i] * y[nv + N + i])
        d_ar = mu * (-1.0 / (ar[i] * ar[i]) - 1.0 / (at[i] * at[i]))
        d_at = mu * 2.0 * ar[i] / (at[i] * at[i] * at[i])
        L = 2.0 * lnr[i]
        Grf[i + 1] += L * (d_ar * ir + d_at * it) + 2.0 * dd[i] / rf[i + 1]
        Grf[i] += L * (-d_ar * ir + d_at * it) - 2.0 * dd[i] / rf[i]
        dG = dG + L * (-ar[i] * d_ar * f[nv + i] / y[nv + i]
                       - at[i] * d_at * f[nv + N + i] / y[nv + N + i])
    for k in range(N + 1):
        dG = dG + Grf[k] * u / (rf[k] * rf[k])
        if k < N:
            u = u + (q[k] - q[k + 1])
    f[N + 1] = dG
    # quasi-steady osmolytes: u_f pi~_f - D kap_f (pi_f - pi_{f-1}) = M (f < N), M = u_N pi_b
    M = A * A * A * P[P_RS] * (y[2 * N + 2] - 1.0)
    u = a * a * adot
    prev = pi_a * (z + 1.0)
    for k in range(N):
        pt = prev if k == 0 else 0.5 * (pi[k] + prev)
        f[N + 2 + k] = u * pt - D * kap[k] * (pi[k] - prev) - M
        u = u + (q[k] - q[k + 1])
        prev = pi[k]
    f[2 * N + 2] = M - u * pi[N - 1]
    return q[0] - q[N]


@njit(cache=True)
def sphere_jacobian(y, Rf, Rc, Vref, P, Jm, dflux, yc, fc):
    """Jacobian ``df/dy`` of :func:`sphere_rhs` into ``Jm`` (n, n) and the gradient of the
    inflow into ``dflux`` (n,), by the complex step (exact to round-off); ``yc, fc`` complex
    work arrays (n,). Returns False outside the physical domain."""
    n = y.size
    for i in range(n):
        yc[i] = y[i]
    Jm[:, :] = 0.0
    dflux[:] = 0.0
    for j in range(n):
        yc[j] = y[j] + 1j * HC
        fl = sphere_rhs(yc, Rf, Rc, Vref, P, fc)
        yc[j] = y[j]
        if not np.isfinite(fl.real):
            return False
        for i in range(n):
            Jm[i, j] = fc[i].imag / HC
        dflux[j] = fl.imag / HC
    return True


SphereProblem = namedtuple("SphereProblem", [
    "Rf", "Rc", "Vref", "P", "mass", "y", "f", "Jm", "S", "piv", "dflux", "r", "yc", "fc",
    "sigma", "cV", "cG"])


@njit(cache=True)
def _join(V, G, y):
    nv = V.size
    y[:nv] = V
    y[nv:] = G


@njit(cache=True)
def _split(y, V, G):
    nv = V.size
    V[:] = y[:nv]
    G[:] = y[nv:]


@overload(CK.problem_rhs, jit_options={"cache": True})
def _sphere_problem_rhs(problem, V, G, fV, fG):
    if getattr(problem, "instance_class", None) is SphereProblem:
        def impl(problem, V, G, fV, fG):
            p = problem
            _join(V, G, p.y)
            flux = sphere_rhs(p.y, p.Rf, p.Rc, p.Vref, p.P, p.f)
            _split(p.f, fV, fG)
            return flux
        return impl
    return None


@overload(CK.problem_setup, jit_options={"cache": True})
def _sphere_problem_setup(problem, V, G, sigma):
    if getattr(problem, "instance_class", None) is SphereProblem:
        def impl(problem, V, G, sigma):
            return sphere_setup(problem, V, G, sigma)
        return impl
    return None


@overload(CK.problem_stage, jit_options={"cache": True})
def _sphere_problem_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
    if getattr(problem, "instance_class", None) is SphereProblem:
        def impl(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
            return sphere_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG)
        return impl
    return None


@njit(cache=True)
def sphere_setup(p, V, G, sigma):
    """Jacobian at ``(V, G)`` and the LU of ``sigma M - J``; False (the loop shortens the
    step) when the state is unphysical or the matrix singular."""
    _join(V, G, p.y)
    if not sphere_jacobian(p.y, p.Rf, p.Rc, p.Vref, p.P, p.Jm, p.dflux, p.yc, p.fc):
        return False
    n = p.y.size
    for i in range(n):
        for j in range(n):
            p.S[i, j] = -p.Jm[i, j]
        p.S[i, i] += sigma * p.mass[i]
    p.sigma[0] = sigma
    return lu_factor(p.S, p.piv)


@njit(cache=True)
def sphere_stage(p, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG):
    """One Rodas4 stage with the singular mass matrix:
    ``(sigma M - J) K_s = f(Y_s) + M sum_j C_sj K_j / h``, ``Y_s = y0 + sum_j A_sj K_j``.
    Returns ``(ok, inflow at Y_s, inflow gradient . K_s)``."""
    nv = V.size
    n = 2 * nv
    r = p.r
    k = p.f
    flux = 0.0
    if s == 0:
        _join(fV0, fG0, r)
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
        _join(YV, YG, y)
        for i in range(n):
            if not (y[i] > 0.0 and np.isfinite(y[i])):
                return False, 0.0, 0.0
        flux = sphere_rhs(y, p.Rf, p.Rc, p.Vref, p.P, r)
        if not np.isfinite(flux):
            return False, 0.0, 0.0
        inv_h = 1.0 / h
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
        _join(cV, cG, k)
        for i in range(n):
            if p.mass[i] != 0.0:
                r[i] += k[i]
    lu_solve(p.S, p.piv, r, k)
    lin = 0.0
    for i in range(n):
        lin += p.dflux[i] * k[i]
    _split(k, KV[s], KG[s])
    return True, flux, lin


@njit(cache=True)
def sphere_integrate(V, G, Rf, Rc, Vref, P, mass, t, t_end, h, rtol, atol, h_min, max_steps,
                     counters, A, C, M, gamma, fixed_step, checkpoint_steps):
    """The sphere's Rodas4 time loop: :func:`cellnet.numerics.loop.rodas_integrate` with a
    :data:`SphereProblem`, from ``t`` to exactly ``t_end`` (the caller stops at each output
    time). ``V, G`` advanced in place; ``counters`` accumulates the loop's counts and the net
    water taken up (``L_h^3`` per steradian); ``checkpoint_steps > 0``: return
    ``STATUS_CHECKPOINT`` after every that many accepted steps (a pause; continuing from
    there is bit for bit the same run). Returns ``(status, t, h)``."""
    nv = V.size
    n = 2 * nv
    problem = SphereProblem(Rf, Rc, Vref, P, mass, np.empty(n), np.empty(n), np.empty((n, n)),
                            np.empty((n, n)), np.empty(n, np.int64), np.empty(n), np.empty(n),
                            np.empty(n, np.complex128), np.empty(n, np.complex128),
                            np.zeros(1), np.empty(nv), np.empty(nv))
    t_eval = np.empty(0)
    out = np.empty((0, nv))
    status, t, h, _ = CK.rodas_integrate(problem, V, G, t, t_end, h, rtol, atol, h_min, t_eval,
                                         0, out, out, V, False, max_steps, counters, A, C, M,
                                         gamma, fixed_step, checkpoint_steps)
    return status, t, h


@njit(cache=True)
def sphere_rhs_jacobian(y, Rf, Rc, Vref, P):
    """``(f, inflow, J, inflow gradient)`` at ``y`` in one call (outputs, tests)."""
    n = y.size
    f = np.empty(n)
    Jm = np.empty((n, n))
    dflux = np.empty(n)
    flux = sphere_rhs(y, Rf, Rc, Vref, P, f)
    sphere_jacobian(y, Rf, Rc, Vref, P, Jm, dflux, np.empty(n, np.complex128),
                    np.empty(n, np.complex128))
    return f, flux, Jm, dflux
