r"""The growing stem: an axisymmetric poro-morphoelastic cylinder (paper Sec. 4).

Units
-----
Everything is nondimensional as in the paper: length ``L_h = sqrt(K mu tau0)``, time ``tau0``
(the axial growth time on the axis), pressure and stress ``mu`` (the shear modulus of the
walls).  So ``A`` (reference radius) is in units of ``L_h``, ``zeta_dot`` (relative elongation
rate) in ``1/tau0``, ``p``, ``t_i``, ``T_i`` in units of ``mu``, ``M_z`` (a force per unit
axial strain) in ``mu L_h^2``.  ``dtau`` is in units of ``tau0``, ``xi_f`` in ``1/tau0``.

Model (eqn nonhollow-tube-complete-system)
------------------------------------------
Reference radius ``R in [0, A]``, current radius ``r(R, t)``, stretches
``r' = alpha_r gamma_r``, ``r/R = alpha_theta gamma_theta``, ``l/L = alpha_z gamma_z``.
Compressible neo-Hookean walls (eqn neo-hookean) give the partial (solid) stresses

    t_i = (alpha_i/J) dPsi/dalpha_i = mu (alpha_i^2 - 1)/J + lam (J - 1),   J = a_r a_th a_z,

so that ``t_theta - t_r = mu (alpha_theta^2 - alpha_r^2)/J`` exactly (the ``lam`` part is
isotropic).  Total stress ``T_i = t_i - p``.  Water: Darcy with ``K = 1``, Dirichlet
``p(a) = p_a`` at the surface, a uniform bulk source ``xi_f``; growth
``gdot_i/g_i = (alpha_i^2 - alpha*^2)_+ / (2 tau_i)`` with ``tau_z(R) = 1 + dtau (R/A)^2``.
Mechanics: ``dT_r/dr = (t_theta - t_r)/r``, ``T_r(a) = 0`` (eqn ptrB), free end caps
``int_0^a T_z r dr = 0`` (eqn tzintegral), enforced by the unknown ``zeta_dot``.

Steady regime: derivation
-------------------------
Set ``V = 0`` (no radial motion), ``gamma_r = gamma_theta = 1`` and all ``alpha`` steady.

1. Axial growth law at each ``R``: ``zeta_dot = (alpha_z^2 - alpha*^2)/(2 tau_z(R))`` with
   ``zeta_dot > 0``, so ``alpha_z(R) = sqrt(alpha*^2 + 2 tau_z(R) zeta_dot)`` (explicit).
2. Mass (eqn integrated-balance-mass-tube, ``v = 0``): ``dp/dr = (zeta_dot - xi_f) r / 2``,
   hence the parabola ``p - p_a = (zeta_dot - xi_f)(r^2 - a^2)/4`` (eqn steady-sol-stress), and
   ``p(0) >= 0`` iff ``a^2 <= 4 p_a/(zeta_dot - xi_f)`` (eqn cylindre-inequality).  The mean
   pressure over the current cross-section is then ``p_a - (zeta_dot - xi_f) a^2 / 8``.
3. The radial map ``r(R)`` solves equilibrium with ``alpha_r = r'``, ``alpha_theta = r/R``.

The axis ``R = 0`` is a removable singularity.  We remove it exactly rather than by an offset:
write ``s = (R/A)^2 in [0, 1]`` and ``u(s) = r/R = alpha_theta`` (an even, smooth function of
``R``, so a smooth function of ``s``).  Then ``alpha_r = u + 2 s u_s`` and

    alpha_theta^2 - alpha_r^2 = -(2 s u_s)(u + alpha_r),   dr/r = alpha_r ds / (2 s u),

so every ``1/s`` cancels analytically:

    d(t_r - p)/ds = -mu u_s (u + alpha_r) / (u^2 alpha_z)          (momentum)
    dp/ds         = A^2 (zeta_dot - xi_f) u alpha_r / 4               (mass: r dr = A^2 u a_r ds/2)
    t_r(1) = p(1) = p_a,    int_0^1 (t_z - p) u alpha_r ds = 0        (BCs, end caps)

No condition is imposed at ``s = 0``: the equations are regular there and collocating them at
``s = 0`` *is* the regularity condition (``r(0) = 0`` is built into ``r = A sqrt(s) u``).
We solve for ``(u, p, zeta_dot)`` by Chebyshev collocation on ``s`` (spectral accuracy), Newton
with an exact (complex-step) Jacobian, and double the number of nodes until the trailing
Chebyshev coefficients of ``u`` and ``p`` are below ``tol`` (the tolerance control).  The
pressure is an unknown of the collocation (not the closed form), so the parabola is a check.

Apparent axial modulus (eqn effective-stiffness, corrected)
-----------------------------------------------------------
The paper's incremental moduli lack the stretch factors (see :doc:`/theory/errata`).
For an incremental incompressible axial stretch ``hat alpha_z``, ``hat alpha_r = hat
alpha_theta = hat alpha_z^(-1/2)``, so the incremental moduli carry the stretch factors

    cal T_i = alpha_z dt_i/dalpha_z - (alpha_r dt_i/dalpha_r + alpha_theta dt_i/dalpha_theta)/2,

which for neo-Hookean walls reduce to ``cal T_z = 2 mu a_z^2/J``, ``cal T_r = -mu a_r^2/J``,
``cal T_theta = -mu a_theta^2/J`` (``lam`` drops out), and

    M_z = 2 pi int_0^a (cal T_z - cal T_r - int_r^a (cal T_theta - cal T_r)/r' dr') r dr
        = 2 pi int_0^a (cal T_z - (cal T_r + cal T_theta)/2) r dr     (by parts, T_r(a) = 0),

``M_z^0 = 3 pi mu a^2`` for unit stretches (the paper writes ``B`` for ``a``).  The geometric
term of ``dF`` vanishes because the base state carries no axial force.  ``M_z`` is checked in the
tests against a central finite difference of the exact nonlinear axial force
``F(delta) = 2 pi/(1 + delta) int [t_z - (t_r + t_theta)/2](hat alpha) r dr``.

Dynamic regime
--------------
See :meth:`Cylinder.simulate`: the method of lines on the same material collocation grid, an
index-1 DAE (water contents and growth stretches differential; ``l/L`` algebraic, enforcing
the free end caps) on cellnet's compiled Rodas4 loop with the exact Jacobian
(:mod:`continuum._cylinder_kernels`); the former nested-Newton ODE path stays available as
``method="nested"``.
"""

from __future__ import annotations

import concurrent.futures as _cf
import dataclasses
import functools
import time as _time

import numpy as np

from cellnet.numerics import validation as _v
from cellnet.numerics.validation import nonnegative as _nonneg
from cellnet.numerics.validation import positive as _positive
from cellnet.numerics.validation import positive_or_inf as _positive_or_inf
from cellnet.numerics.validation import scalar as _scalar
from numpy.polynomial import chebyshev as _C

__all__ = ["Cylinder", "SteadyCylinder", "CylinderMap", "steady_map", "neo_hookean_stress",
           "incremental_moduli", "cheb", "chebyshev_coefficients"]


# --------------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------------

# --------------------------------------------------------------------------------------------
# Chebyshev collocation on [0, 1]
# --------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=64)
def cheb(N):
    """Chebyshev collocation on ``[0, 1]`` with ``N + 1`` nodes.

    Returns
    -------
    s : (N+1,) nodes ``(1 - cos(pi k/N))/2``, increasing from 0 to 1.
    D : (N+1, N+1) differentiation matrix ``d/ds`` of the interpolant.
    w : (N+1,) Clenshaw-Curtis weights, ``w @ f = int_0^1 f ds``.
    Itail : (N+1, N+1) ``(Itail @ f)_k = int_{s_k}^1 f ds`` of the interpolant.
    V : (N+1, N+1) Chebyshev-Vandermonde matrix ``T_n(2 s_k - 1)``.
    """
    N = int(N)
    if N < 2:
        raise ValueError(f"N must be >= 2, got {N}")
    k = np.arange(N + 1)
    x = -np.cos(np.pi * k / N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** k
    dX = x[:, None] - x[None, :]
    Dx = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    Dx -= np.diag(Dx.sum(axis=1))
    D = 2.0 * Dx
    V = _C.chebvander(x, N)
    Iint = np.empty((N + 1, N + 1))
    for n in range(N + 1):
        e = np.zeros(N + 1)
        e[n] = 1.0
        P = _C.chebint(e)
        Iint[:, n] = 0.5 * (_C.chebval(1.0, P) - _C.chebval(x, P))
    Itail = np.linalg.solve(V.T, Iint.T).T
    w = Itail[0].copy()
    s = 0.5 * (1.0 + x)
    for arr in (s, D, w, Itail, V):
        arr.setflags(write=False)
    return s, D, w, Itail, V


def chebyshev_coefficients(f):
    """Chebyshev coefficients of the interpolant through nodal values ``f``.

    Parameters
    ----------
    f : (N + 1,) array_like
        Values at the ``N + 1`` nodes of :func:`cheb` (``s`` from 0 to 1).

    Returns
    -------
    (N + 1,) ndarray
        Coefficients ``c`` in ``x = 2 s - 1``: evaluate the interpolant with
        ``numpy.polynomial.chebyshev.chebval(2 * s - 1, c)``.
    """
    N = np.shape(f)[0] - 1
    return np.linalg.solve(cheb(N)[4], f)


def _tail(f):
    a = np.abs(chebyshev_coefficients(np.asarray(f, dtype=float)))
    return float(max(a[-1], a[-2]) / max(a.max(), 1e-300))


# --------------------------------------------------------------------------------------------
# constitutive law (eqn neo-hookean, tube-constitutive-elastic)
# --------------------------------------------------------------------------------------------

def neo_hookean_stress(alpha_i, J, mu=1.0, lam=1.0):
    """Partial (solid) Cauchy stress ``t_i = mu (alpha_i^2 - 1)/J + lam (J - 1)``.

    ``(alpha_i/J) dPsi/dalpha_i`` of eqn neo-hookean; units of ``mu``.
    """
    return mu * (alpha_i * alpha_i - 1.0) / J + lam * (J - 1.0)


def incremental_moduli(alpha_r, alpha_theta, alpha_z, mu=1.0, lam=1.0):
    """Corrected incremental moduli ``(cal T_r, cal T_theta, cal T_z)`` (see :doc:`/theory/errata`).

    ``cal T_i = alpha_z dt_i/dalpha_z - (alpha_r dt_i/dalpha_r + alpha_theta dt_i/dalpha_theta)/2``
    evaluated from the general derivative
    ``alpha_j dt_i/dalpha_j = 2 mu alpha_i^2 delta_ij/J - mu (alpha_i^2 - 1)/J + lam J``.
    Units of ``mu``.
    """
    al = (np.asarray(alpha_r), np.asarray(alpha_theta), np.asarray(alpha_z))
    J = al[0] * al[1] * al[2]
    wts = (-0.5, -0.5, 1.0)
    out = []
    for i in range(3):
        tot = 0.0
        for j in range(3):
            d = -mu * (al[i] ** 2 - 1.0) / J + lam * J
            if i == j:
                d = d + 2.0 * mu * al[i] ** 2 / J
            tot = tot + wts[j] * d
        out.append(tot)
    return tuple(out)


# --------------------------------------------------------------------------------------------
# steady problem
# --------------------------------------------------------------------------------------------

def _steady_residual(X, N, A, dtau, p_a, mu, lam, astar, xi_f):
    """Collocation residual for a batch ``X`` of shape (2N+3, m): rows u (N+1), p (N+1), zd."""
    s, D, w, _, _ = cheb(N)
    S = s[:, None]
    U = X[: N + 1]
    P = X[N + 1: 2 * N + 2]
    Z = X[2 * N + 2]
    az = np.sqrt(astar * astar + 2.0 * (1.0 + dtau * S) * Z)
    Us = D @ U
    ar = U + 2.0 * S * Us
    J = ar * U * az
    tr = neo_hookean_stress(ar, J, mu, lam)
    tz = neo_hookean_stress(az, J, mu, lam)
    g = Z - xi_f
    res = np.empty_like(X)
    res[:N] = (D @ (tr - P) + mu * Us * (U + ar) / (U * U * az))[:N]
    res[N] = tr[-1] - p_a
    res[N + 1: 2 * N + 1] = (D @ P - 0.25 * A * A * g * U * ar)[:N]
    res[2 * N + 1] = P[-1] - p_a
    res[2 * N + 2] = w @ ((tz - P) * U * ar)
    return res


def _newton(fun, x0, tol, maxiter=50):
    """Damped Newton with a complex-step Jacobian (``fun`` takes batches (n, m))."""
    x = np.array(x0, dtype=float)
    n = x.size
    h = 1e-30
    f = fun(x[:, None])[:, 0]
    nf = np.linalg.norm(f)
    for it in range(maxiter):
        Xc = x[:, None] + 1j * h * np.eye(n)
        Jm = fun(Xc).imag / h
        try:
            dx = np.linalg.solve(Jm, -f)
        except np.linalg.LinAlgError:
            return x, False, it, nf
        lam = 1.0
        while True:
            xn = x + lam * dx
            with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
                # a trial point outside the domain (e.g. a negative stretch under a root)
                # gives NaN; the line search rejects it and halves the step
                fn = fun(xn[:, None])[:, 0]
            nfn = np.linalg.norm(fn)
            if np.all(np.isfinite(fn)) and (nfn < (1 - 1e-4 * lam) * nf or nfn < 1e-13):
                break
            lam *= 0.5
            if lam < 1e-6:
                # no further decrease: converged if we are at the round-off floor
                small = np.max(np.abs(dx)) < 1e-8 * max(1.0, np.max(np.abs(x)))
                return x, bool(small and nf < 1e-8), it, nf
        x, f, nf = xn, fn, nfn
        step = np.max(np.abs(lam * dx)) / max(1.0, np.max(np.abs(x)))
        if (step < tol and nf < 1e3 * tol) or (step < 1e-8 and nf < 1e-13):
            return x, True, it + 1, nf
    return x, False, maxiter, nf


@dataclasses.dataclass
class SteadyCylinder:
    """Steady solution of the stem (no radial growth).  Nondimensional (see module docstring).

    Attributes
    ----------
    A, dtau : reference radius (``L_h``) and axial growth-time increment (``tau0``).
    zeta_dot : relative elongation rate (``1/tau0``).
    a : current radius (``L_h``).
    R, r : material and current radii of the output profile, from the axis to the surface.
    p, t_r, t_theta, t_z : turgor and partial solid stresses (``mu``).
    T_r, T_theta, T_z : total stresses ``t_i - p`` (``mu``).
    alpha_r, alpha_theta, alpha_z : elastic stretches.
    mean_pressure : pressure averaged over the current cross-section (``mu``).
    central_pressure : ``p(0)`` (``mu``).
    M_z, M_z0 : apparent axial modulus and its unstressed value ``3 pi mu a^2`` (``mu L_h^2``).
    N : number of Chebyshev intervals used; tail : trailing-coefficient size reached.
    """

    A: float
    dtau: float
    params: dict
    zeta_dot: float
    a: float
    R: np.ndarray
    r: np.ndarray
    p: np.ndarray
    t_r: np.ndarray
    t_theta: np.ndarray
    t_z: np.ndarray
    T_r: np.ndarray
    T_theta: np.ndarray
    T_z: np.ndarray
    alpha_r: np.ndarray
    alpha_theta: np.ndarray
    alpha_z: np.ndarray
    mean_pressure: float
    central_pressure: float
    M_z: float
    M_z0: float
    N: int
    tail: float
    nodes_u: np.ndarray
    nodes_p: np.ndarray

    @property
    def delta_T_z(self):
        """``T_z(A) - T_z(0)`` (``mu``)."""
        return float(self.T_z[-1] - self.T_z[0])

    def profile(self, R):
        """Profiles at material radii ``R`` (``L_h``), by spectral interpolation.

        Returns a dict with ``R, r, p, t_r, t_theta, t_z, T_r, T_theta, T_z, alpha_r,
        alpha_theta, alpha_z``.
        """
        R = np.asarray(R, dtype=float)
        if np.any(R < 0) or np.any(R > self.A * (1 + 1e-12)):
            raise ValueError("R must lie in [0, A]")
        q = self.params
        s = np.clip((R / self.A) ** 2, 0.0, 1.0)
        x = 2.0 * s - 1.0
        cu = chebyshev_coefficients(self.nodes_u)
        cp = chebyshev_coefficients(self.nodes_p)
        u = _C.chebval(x, cu)
        us = 2.0 * _C.chebval(x, _C.chebder(cu))
        p = _C.chebval(x, cp)
        ar = u + 2.0 * s * us
        az = np.sqrt(q["alpha_star"] ** 2 + 2.0 * (1.0 + self.dtau * s) * self.zeta_dot)
        J = ar * u * az
        mu, lam = q["mu"], q["lam"]
        tr = neo_hookean_stress(ar, J, mu, lam)
        tt = neo_hookean_stress(u, J, mu, lam)
        tz = neo_hookean_stress(az, J, mu, lam)
        return dict(R=R, r=R * u, p=p, t_r=tr, t_theta=tt, t_z=tz, T_r=tr - p, T_theta=tt - p,
                    T_z=tz - p, alpha_r=ar, alpha_theta=u, alpha_z=az)

    def axial_force(self, delta=0.0, n_quad=96):
        """Exact axial force after a superimposed incompressible axial stretch ``1 + delta``.

        ``F = 2 pi/(1 + delta) int_0^a [t_z - (t_r + t_theta)/2](hat alpha) r dr`` with
        ``hat alpha_z = 1 + delta``, ``hat alpha_r = hat alpha_theta = (1 + delta)^(-1/2)``
        (water trapped, ``hat p`` eliminated by integrating equilibrium by parts).  Gauss-Legendre
        quadrature on the spectral interpolant.  Units ``mu L_h^2``.  ``F(0) = 0`` (free caps).
        """
        xg, wg = np.polynomial.legendre.leggauss(n_quad)
        s = 0.5 * (xg + 1.0)
        q = self.profile(self.A * np.sqrt(s))
        c = (1.0 + delta) ** -0.5
        ar, at, az = q["alpha_r"] * c, q["alpha_theta"] * c, q["alpha_z"] * (1.0 + delta)
        J = ar * at * az
        mu, lam = self.params["mu"], self.params["lam"]
        f = neo_hookean_stress(az, J, mu, lam) - 0.5 * (neo_hookean_stress(ar, J, mu, lam)
                                                        + neo_hookean_stress(at, J, mu, lam))
        rdr = 0.5 * self.A ** 2 * q["alpha_theta"] * q["alpha_r"]   # r dr = A^2 u a_r ds / 2
        return float(2.0 * np.pi / (1.0 + delta) * 0.5 * np.sum(wg * f * rdr))


class Cylinder:
    """Axisymmetric growing stem (paper Sec. 4), nondimensional units of the paper.

    Parameters
    ----------
    A : float
        Reference (initial) radius, in units of ``L_h = sqrt(K mu tau0)``.
    dtau : float
        Increment of the axial growth time between axis and surface,
        ``tau_z(R) = 1 + dtau (R/A)^2`` (units of ``tau0``); ``>= 0`` expected, ``> -1`` required.
    p_a : float
        Turgor at the surface ``p(a)`` (Dirichlet water supply), units of ``mu``.
    mu, lam : float
        Lame coefficients of the neo-Hookean walls (eqn neo-hookean), units of ``mu``
        (so ``mu = 1`` in the paper's scaling; the paper takes ``lam = mu``).
    alpha_star : float
        Growth threshold stretch (``alpha* >= 1`` typically), dimensionless.
    xi_f : float
        Uniform bulk water source (``1/tau0``).
    tau_r, tau_theta : float
        Radial and hoop growth times relative to ``tau_z`` (dynamic regime only): the actual
        times are ``tau_r * tau_z(R)`` and ``tau_theta * tau_z(R)``; ``inf`` switches that
        growth off.  The steady regime ignores them (``gamma_r = gamma_theta = 1``).
    """

    def __init__(self, A, dtau, *, p_a=0.3, mu=1.0, lam=1.0, alpha_star=1.0, xi_f=0.0,
                 tau_r=10.0, tau_theta=10.0):
        self.A = _positive("A", A)
        self.dtau = _scalar("dtau", dtau)
        if self.dtau <= -1.0:
            raise ValueError(f"dtau must be > -1 (tau_z > 0 everywhere), got {self.dtau}")
        self.p_a = _scalar("p_a", p_a)
        self.mu = _positive("mu", mu)
        self.lam = _nonneg("lam", lam)
        self.alpha_star = _positive("alpha_star", alpha_star)
        self.xi_f = _scalar("xi_f", xi_f)
        self.tau_r = _positive_or_inf("tau_r", tau_r)
        self.tau_theta = _positive_or_inf("tau_theta", tau_theta)

    @property
    def params(self):
        return dict(p_a=self.p_a, mu=self.mu, lam=self.lam, alpha_star=self.alpha_star,
                    xi_f=self.xi_f)

    def __repr__(self):
        return (f"Cylinder(A={self.A}, dtau={self.dtau}, p_a={self.p_a}, mu={self.mu}, "
                f"lam={self.lam}, alpha_star={self.alpha_star}, xi_f={self.xi_f})")

    # ---------------------------------------------------------------- steady
    def _initial_guess(self, N):
        e0 = self.p_a / (2.0 * self.mu + 3.0 * self.lam)
        u0 = 1.0 + e0
        zd = ((1.0 + e0) ** 2 - self.alpha_star ** 2) / (2.0 * (1.0 + 0.5 * self.dtau))
        zd = max(zd, 1e-3) + max(self.xi_f, 0.0)
        s = cheb(N)[0]
        g = zd - self.xi_f
        p = self.p_a + 0.25 * g * self.A ** 2 * u0 ** 2 * (s - 1.0)
        return np.concatenate([np.full(N + 1, u0), p, [zd]])

    def _solve_N(self, N, x0, tol):
        fun = functools.partial(_steady_residual, N=N, A=self.A, dtau=self.dtau, p_a=self.p_a,
                                mu=self.mu, lam=self.lam, astar=self.alpha_star, xi_f=self.xi_f)
        return _newton(fun, x0, tol=tol)

    @staticmethod
    def _resample(x, N_old, N_new):
        s_new = cheb(N_new)[0]
        xx = 2 * s_new - 1
        u = _C.chebval(xx, chebyshev_coefficients(x[: N_old + 1]))
        p = _C.chebval(xx, chebyshev_coefficients(x[N_old + 1: 2 * N_old + 2]))
        return np.concatenate([u, p, [x[-1]]])

    def steady(self, *, tol=1e-10, N=None, n_points=101, guess=None, max_N=256):
        """Steady elongation without radial growth (Sec. 4.3.1), solved as a BVP.

        Parameters
        ----------
        tol : float
            Target relative size of the trailing Chebyshev coefficients of ``u = r/R`` and
            ``p`` (and Newton tolerance); the number of nodes is doubled until reached.
        N : int, optional
            Fix the number of Chebyshev intervals (no adaptivity).
        n_points : int
            Number of output points, uniform in ``R`` from 0 to ``A`` (``>= 2``).
        guess : SteadyCylinder, optional
            A neighbouring solution used as initial guess (continuation).

        Returns
        -------
        SteadyCylinder

        Raises
        ------
        RuntimeError if Newton fails (also after continuation in ``A``) or ``zeta_dot <= 0``
        (no steady elongation exists: the walls are below the growth threshold).
        """
        tol = _positive("tol", tol)
        N = None if N is None else _v.integer("N", N, minimum=2)
        n_points = _v.integer("n_points", n_points, minimum=2)
        max_N = _v.integer("max_N", max_N, minimum=2)
        if guess is not None and not isinstance(guess, SteadyCylinder):
            raise ValueError(f"guess: expected a SteadyCylinder, got {type(guess).__name__}")
        N0 = 16 if N is None else N
        if guess is not None:
            x0 = self._resample(np.concatenate([guess.nodes_u, guess.nodes_p, [guess.zeta_dot]]),
                                guess.N, N0)
            # rescale the pressure to the new radius
            x0[N0 + 1: 2 * N0 + 2] = self.p_a + (x0[N0 + 1: 2 * N0 + 2] - self.p_a) * (
                self.A / guess.A) ** 2
        else:
            x0 = self._initial_guess(N0)
        x, ok, _, _ = self._solve_N(N0, x0, tol)
        if not ok and guess is None:
            x, ok = self._continuation(N0, tol)
        if not ok:
            raise RuntimeError(f"steady cylinder: Newton failed (A={self.A}, dtau={self.dtau})")
        Ncur = N0
        tl = max(_tail(x[: Ncur + 1]), _tail(x[Ncur + 1: 2 * Ncur + 2]))
        while N is None and tl > tol and Ncur < max_N:
            Nn = 2 * Ncur
            x, ok, _, _ = self._solve_N(Nn, self._resample(x, Ncur, Nn), tol)
            if not ok:
                raise RuntimeError(f"steady cylinder: Newton failed at N={Nn}")
            Ncur = Nn
            tl = max(_tail(x[: Ncur + 1]), _tail(x[Ncur + 1: 2 * Ncur + 2]))
        zd = float(x[-1])
        if zd <= 0:
            raise RuntimeError(f"steady cylinder: zeta_dot = {zd} <= 0, no steady elongation")
        return self._package(x, Ncur, tl, n_points)

    def _continuation(self, N, tol):
        """Continuation in ``A`` from a thin stem when a direct Newton solve fails."""
        A_target = self.A
        As = np.geomspace(min(0.2, A_target), A_target, 12)
        x = None
        ok = False
        Aprev = As[0]
        try:
            for Ak in As:
                sub = Cylinder(Ak, self.dtau, **self.params)
                if x is None:
                    x0 = sub._initial_guess(N)
                else:
                    x0 = x.copy()
                    x0[N + 1: 2 * N + 2] = self.p_a + (x0[N + 1: 2 * N + 2] - self.p_a) * (
                        Ak / Aprev) ** 2
                x, ok, _, _ = sub._solve_N(N, x0, tol)
                Aprev = Ak
                if not ok:
                    return x, False
        finally:
            self.A = A_target
        return x, ok

    def _package(self, x, N, tl, n_points):
        s, D, w, Itail, _ = cheb(N)
        u = x[: N + 1]
        P = x[N + 1: 2 * N + 2]
        zd = float(x[-1])
        mu, lam, A = self.mu, self.lam, self.A
        us = D @ u
        ar = u + 2 * s * us
        az = np.sqrt(self.alpha_star ** 2 + 2.0 * (1.0 + self.dtau * s) * zd)
        a = A * u[-1]
        # mean pressure over the current cross-section: int p r dr / (a^2/2)
        mean_p = float(w @ (P * u * ar) * 0.5 * A * A / (0.5 * a * a))
        # M_z, eqn effective-stiffness with the corrected moduli (double-integral form)
        Tr_, Tt_, Tz_ = incremental_moduli(ar, u, az, mu, lam)
        inner = Itail @ (mu * us * (ar + u) / (u * u * az))   # int_r^a (T_th - T_r)/r' dr'
        M_z = float(2 * np.pi * 0.5 * A * A * (w @ ((Tz_ - Tr_ - inner) * u * ar)))
        res = SteadyCylinder(
            A=A, dtau=self.dtau, params=self.params, zeta_dot=zd, a=float(a),
            R=np.zeros(0), r=np.zeros(0), p=np.zeros(0), t_r=np.zeros(0),
            t_theta=np.zeros(0), t_z=np.zeros(0), T_r=np.zeros(0), T_theta=np.zeros(0),
            T_z=np.zeros(0), alpha_r=np.zeros(0), alpha_theta=np.zeros(0),
            alpha_z=np.zeros(0), mean_pressure=mean_p, central_pressure=float(P[0]),
            M_z=M_z, M_z0=float(3 * np.pi * mu * a * a), N=N, tail=tl,
            nodes_u=u.copy(), nodes_p=P.copy())
        prof = res.profile(np.linspace(0.0, A, int(n_points)))
        for k, v in prof.items():
            setattr(res, k, v)
        return res


# --------------------------------------------------------------------------------------------
# maps over (A, dtau)  (Figs 5 and 6)
# --------------------------------------------------------------------------------------------

@dataclasses.dataclass
class CylinderMap:
    """Steady quantities over a grid; arrays have shape ``(len(dtau_values), len(A_values))``.

    ``delta_T_z = T_z(A) - T_z(0)``, ``zeta_dot``, ``mean_pressure``, ``central_pressure``,
    ``M_z_ratio = M_z / (3 pi mu a^2)``, ``a`` (current radius), ``inequality`` =
    ``a^2 - 4 p_a / (zeta_dot - xi_f)`` (``> 0``: eqn cylindre-inequality violated, negative
    central pressure predicted).  Failed points are NaN with a message in ``messages``
    (``{(i_dtau, i_A): text}``).  ``elapsed`` is the wall time in seconds.
    """

    A_values: np.ndarray
    dtau_values: np.ndarray
    params: dict
    delta_T_z: np.ndarray
    zeta_dot: np.ndarray
    mean_pressure: np.ndarray
    central_pressure: np.ndarray
    M_z_ratio: np.ndarray
    a: np.ndarray
    inequality: np.ndarray
    messages: dict
    elapsed: float


_MAP_FIELDS = ("delta_T_z", "zeta_dot", "mean_pressure", "central_pressure", "M_z_ratio", "a",
               "inequality")


def _map_row(args):
    """One row of the map (fixed dtau), swept in A with continuation."""
    i, dtau, A_values, params, tol = args
    out = {k: np.full(len(A_values), np.nan) for k in _MAP_FIELDS}
    msgs = {}
    guess = None
    order = np.argsort(A_values)
    for j in order:
        try:
            cyl = Cylinder(A_values[j], dtau, **params)
            try:
                sol = cyl.steady(tol=tol, guess=guess, n_points=2)
            except RuntimeError:
                sol = cyl.steady(tol=tol, guess=None, n_points=2)
            guess = sol
            out["delta_T_z"][j] = sol.delta_T_z
            out["zeta_dot"][j] = sol.zeta_dot
            out["mean_pressure"][j] = sol.mean_pressure
            out["central_pressure"][j] = sol.central_pressure
            out["M_z_ratio"][j] = sol.M_z / sol.M_z0
            out["a"][j] = sol.a
            out["inequality"][j] = sol.a ** 2 - 4 * params.get("p_a", 0.3) / (
                sol.zeta_dot - params.get("xi_f", 0.0))
        except Exception as exc:  # a failed point is NaN plus a message, never fatal
            msgs[(i, int(j))] = f"{type(exc).__name__}: {exc}"
            guess = None
    return i, out, msgs


def steady_map(A_values, dtau_values, *, processes=None, tol=1e-8, **params):
    """Steady solutions over the grid ``A_values x dtau_values`` (Figs 5, 6), in parallel.

    Parameters
    ----------
    A_values, dtau_values : array_like
        Reference radii (``L_h``) and axial growth-time increments (``tau0``).
    processes : int, optional
        Worker processes (``concurrent.futures.ProcessPoolExecutor``); default 2.  ``1`` runs in
        this process.  Each task is one row (fixed ``dtau``) swept in ``A`` with continuation.
    tol : float
        Spectral tolerance of each steady solve (see :meth:`Cylinder.steady`).
    **params
        Keyword parameters of :class:`Cylinder` (``p_a, mu, lam, alpha_star, xi_f``).

    Returns
    -------
    CylinderMap
    """
    A_values = np.atleast_1d(np.asarray(A_values, dtype=float))
    dtau_values = np.atleast_1d(np.asarray(dtau_values, dtype=float))
    if A_values.ndim != 1 or A_values.size == 0 or np.any(~np.isfinite(A_values)) or np.any(
            A_values <= 0):
        raise ValueError("A_values must be a non-empty 1-D array of positive numbers")
    if dtau_values.ndim != 1 or dtau_values.size == 0 or np.any(~np.isfinite(dtau_values)):
        raise ValueError("dtau_values must be a non-empty 1-D array of finite numbers")
    processes = 2 if processes is None else int(processes)
    if processes < 1:
        raise ValueError(f"processes must be >= 1, got {processes}")
    Cylinder(1.0, 0.0, **params)   # validates params
    params = {k: v for k, v in params.items() if k in ("p_a", "mu", "lam", "alpha_star", "xi_f")}
    t0 = _time.perf_counter()
    tasks = [(i, float(d), A_values, params, tol) for i, d in enumerate(dtau_values)]
    fields = {k: np.full((dtau_values.size, A_values.size), np.nan) for k in _MAP_FIELDS}
    messages = {}
    if processes == 1:
        results = map(_map_row, tasks)
        for i, out, msgs in results:
            for k in _MAP_FIELDS:
                fields[k][i] = out[k]
            messages.update(msgs)
    else:
        with _cf.ProcessPoolExecutor(max_workers=processes) as ex:
            for i, out, msgs in ex.map(_map_row, tasks):
                for k in _MAP_FIELDS:
                    fields[k][i] = out[k]
                messages.update(msgs)
    full = dict(p_a=0.3, mu=1.0, lam=1.0, alpha_star=1.0, xi_f=0.0)
    full.update(params)
    return CylinderMap(A_values=A_values, dtau_values=dtau_values, params=full,
                       messages=messages, elapsed=_time.perf_counter() - t0, **fields)


# --------------------------------------------------------------------------------------------
# dynamic regime (Sec. 4.3.2, Fig. 7)
# --------------------------------------------------------------------------------------------
#
# Method of lines on the material collocation grid s_k = (R_k/A)^2 of :func:`cheb`, with
# q = u^2 l/L = r^2 e^zeta/(A^2 s): pi A^2 s q(s) is the water (= tissue) volume inside the
# material radius R per unit reference length.  The integrated mass balance
# (eqn integrated-balance-mass-tube), v = p_r + (xi_f - zeta_dot) r/2, gives the zeta_dot-free
#
#     dq/dt = e^zeta u (4 p_s / (A^2 r') + xi_f u),      r' = dr/dR = u + 2 s u_s,
#
# regular at the axis.  The pressure follows from equilibrium, p = t_r - T_r with
# T_r(s) = -int_s^1 r' (t_theta - t_r)/(2 s u) ds (traction-free surface), where at s = 0 the
# removable singularity (t_theta - t_r)/s is replaced by its limit d(t_theta - t_r)/ds (with
# gamma_r = gamma_theta on the axis, t_theta = t_r there).  The radial growth law is
# gdot_r/g_r = (alpha_r^2 - alpha*^2)_+ / (2 tau_r) (the paper's closed system omits the
# factor 1/(2 tau_r); docs/theory/errata.rst).
#
# method="rodas4" (default): the index-1 DAE M y' = f(y) of :mod:`continuum._cylinder_kernels`
# (differential q_k, gamma_r, gamma_theta, gamma_z; algebraic l/L = e^zeta for the end caps and,
# with boundary="strong", q_N for t_r(1) = p_a) on cellnet's compiled Rodas4 loop with the
# exact dense Jacobian.  method="nested" (or "BDF"/"Radau"): the former path, ln q_N and zeta
# eliminated by a nested Newton inside the right-hand side of an ODE for scipy's solve_ivp.


@dataclasses.dataclass
class DynamicCylinder:
    """Time-dependent stem (:meth:`Cylinder.simulate`). Nondimensional units (module docstring:
    lengths ``L_h``, time ``tau0``, stresses ``mu``).

    Profiles are time-first arrays ``(n_t, N + 1)`` on the collocation nodes, ordered from the
    axis (``R[0] = 0``) to the surface (``R[-1] = A``); they are the values of a polynomial of
    degree ``N`` in ``s = (R/A)^2``, to be interpolated in ``s`` (not in ``R``): with
    ``c = chebyshev_coefficients(profile[i])``, ``numpy.polynomial.chebyshev.chebval(2 (R/A)^2
    - 1, c)`` is the profile at any ``R`` in ``[0, A]``.

    Attributes
    ----------
    t : (n_t,)
        Output times (``tau0``).
    R : (N + 1,)
        Material (reference) radii of the nodes, axis to surface (``L_h``).
    r : (n_t, N + 1)
        Current radii of the material points (``L_h``).
    p : (n_t, N + 1)
        Turgor pressure (``mu``).
    t_r, t_theta, t_z : (n_t, N + 1)
        Partial (solid) Cauchy stresses (``mu``).
    T_r, T_theta, T_z : (n_t, N + 1)
        Total stresses ``t_i - p`` (``mu``); ``T_r(A) = 0`` (traction-free surface).
    alpha_r, alpha_theta, alpha_z, gamma_r, gamma_theta, gamma_z : (n_t, N + 1)
        Elastic and growth stretches (``r' = alpha_r gamma_r``, ``r/R = alpha_theta
        gamma_theta``, ``l/L = alpha_z gamma_z``).
    a : (n_t,)
        Surface radius ``r(A)`` (``L_h``).
    zeta, zeta_dot : (n_t,)
        ``ln(l/L)`` and the relative elongation rate ``d zeta/dt`` (``1/tau0``).
    mean_pressure, central_pressure : (n_t,)
        Turgor averaged over the current cross-section, and on the axis (``mu``).
    water : (n_t,)
        Water (= tissue) volume per unit reference length, ``pi a^2 l/L`` (``L_h^2``).
    influx : (n_t,)
        Water inflow rate per unit reference length (``L_h^2/tau0``): the surface Darcy flux
        plus the bulk source ``xi_f`` times the water.
    exchanged : (n_t,)
        Water taken up since ``t[0]`` (``L_h^2``): ``method="rodas4"``, the loop's ledger (the
        inflow integrated by the same Rosenbrock stages as the state); the former path,
        Simpson's rule on the output times.
    axial_force : (n_t,)
        Axial force on a cross-section, ``2 pi int_0^a T_z r dr`` (``mu L_h^2``); zero by the
        free end caps (the residual of that constraint).
    surface_pressure : (n_t,)
        ``p`` at the surface node (``mu``); ``p_a`` up to the discretisation error with the weak
        boundary (``boundary="weak"``), to round-off with the strong one.
    M_z, M_z0 : (n_t,)
        Apparent axial modulus of the state (its instantaneous response to an incompressible
        axial stretch, water trapped; the corrected incremental moduli of the steady stem's
        :attr:`SteadyCylinder.M_z`) and its unstressed value ``3 pi mu a^2`` (``mu L_h^2``).
    stats : dict
        Solver statistics: ``N``, ``method``, ``boundary``, step and evaluation counts,
        ``water_balance_error`` (largest over the outputs of ``(W - W(0) - exchanged)/(W(0)
        + |exchanged|)``, :func:`cellnet.numerics.integrate.water_balance`),
        ``axial_force_error`` (largest ``|axial_force|/(pi a^2 max(|t_z| + |p|))``) and
        ``surface_pressure_error`` (largest ``|p(a) - p_a|``).

    Properties ``delta_T_z`` (``T_z(A) - T_z(0)`` over time) and the method
    :meth:`water_balance_error`.
    """

    t: np.ndarray
    R: np.ndarray
    r: np.ndarray
    p: np.ndarray
    t_r: np.ndarray
    t_theta: np.ndarray
    t_z: np.ndarray
    T_z: np.ndarray
    alpha_r: np.ndarray
    alpha_theta: np.ndarray
    alpha_z: np.ndarray
    gamma_r: np.ndarray
    gamma_theta: np.ndarray
    gamma_z: np.ndarray
    a: np.ndarray
    zeta: np.ndarray
    zeta_dot: np.ndarray
    mean_pressure: np.ndarray
    central_pressure: np.ndarray
    water: np.ndarray
    influx: np.ndarray
    T_r: np.ndarray
    T_theta: np.ndarray
    exchanged: np.ndarray
    axial_force: np.ndarray
    surface_pressure: np.ndarray
    M_z: np.ndarray
    M_z0: np.ndarray
    stats: dict

    @property
    def delta_T_z(self):
        """``T_z(A) - T_z(0)`` at each output time (``mu``), (n_t,)."""
        return self.T_z[:, -1] - self.T_z[:, 0]

    def water_balance_error(self):
        """Largest over the output times of ``|W(t) - W(t0) - exchanged(t)| / (W(t0) +
        |exchanged(t)|)`` (:func:`cellnet.numerics.integrate.water_balance`).

        With ``method="rodas4"`` and the weak boundary this is round-off (the water is a
        differential unknown that changes by exactly the ledger's inflow); with the strong
        boundary it is the spatial discretisation error of the surface flux; on the former
        path it also holds the error of Simpson's rule on the output times.
        """
        from cellnet.numerics.integrate import water_balance

        if self.t.size == 0:
            return 0.0
        errs = [abs(water_balance(self.water[0], w, q)[0])
                for w, q in zip(self.water, self.exchanged)]
        return float(max(errs))


#: Largest number of Chebyshev intervals of the former path (``method="nested"``).
MAX_DYNAMIC_N = 19

#: With the weak surface the water ledger closes to round-off (~eps N^4 / A^2 of the water);
#: a run past this relative defect warns (:class:`cellnet.ConservationWarning`).
WATER_BALANCE_WARN = 1e-8


class _DynamicModel:
    def __init__(self, cyl, N):
        self.c = cyl
        self.N = N
        s, D, w, Itail, _ = cheb(N)
        self.s, self.D, self.w, self.Itail = s, D, w, Itail
        tz = 1.0 + cyl.dtau * s
        self.tau_z = tz
        self.tau_r = cyl.tau_r * tz
        self.tau_t = cyl.tau_theta * tz
        self.z_last = None

    def fields(self, lq, lg, zeta):
        """All fields from ln q (N+1), ln gamma (3, N+1), zeta."""
        c, s, D = self.c, self.s, self.D
        u = np.exp(0.5 * (lq - zeta))
        us = D @ u
        rp = u + 2.0 * s * us
        ar = rp * np.exp(-lg[0])
        at = u * np.exp(-lg[1])
        az = np.exp(zeta - lg[2])
        J = ar * at * az
        tr = neo_hookean_stress(ar, J, c.mu, c.lam)
        tt = neo_hookean_stress(at, J, c.mu, c.lam)
        tz = neo_hookean_stress(az, J, c.mu, c.lam)
        dlt = tt - tr
        quot = np.empty_like(dlt)
        quot[1:] = dlt[1:] / s[1:]
        quot[0] = (D @ dlt)[0]
        dTr = rp * quot / (2.0 * u)
        Tr = -(self.Itail @ dTr)
        p = tr - Tr
        return dict(u=u, us=us, rp=rp, ar=ar, at=at, az=az, J=J, tr=tr, tt=tt, tz=tz, p=p)

    def constraints(self, lq, lg, zeta):
        f = self.fields(lq, lg, zeta)
        g1 = f["tr"][-1] - self.c.p_a
        g2 = self.w @ ((f["tz"] - f["p"]) * f["u"] * f["rp"])
        return np.array([g1, g2]), f

    def solve_algebraic(self, y, z0=None):
        N = self.N
        lq = np.empty(N + 1)
        lq[:N] = y[:N]
        lg = y[N:].reshape(3, N + 1)
        z = np.array(self.z_last if z0 is None else z0, dtype=float)
        for it in range(30):
            lq[N] = z[0]
            g, f = self.constraints(lq, lg, z[1])
            if not np.all(np.isfinite(g)):
                break
            # converged to round-off, not to 1e-12: the right-hand side divides the pressure's
            # derivative by A^2, so a looser solve is noise the implicit integrator's
            # difference Jacobian and step control see (A = 0.05 at the default atol 1e-9:
            # 'step size less than spacing between numbers'); Newton is quadratic, so this
            # costs about one more iteration
            if np.max(np.abs(g)) < 1e-15:
                break
            Jm = np.empty((2, 2))
            for k in range(2):
                dz = z.copy()
                h = 1e-7 * max(1.0, abs(z[k]))
                dz[k] += h
                lq[N] = dz[0]
                Jm[:, k] = (self.constraints(lq, lg, dz[1])[0] - g) / h
            try:
                step = np.linalg.solve(Jm, -g)
            except np.linalg.LinAlgError:
                break
            z = z + step
            if np.max(np.abs(step)) < 1e-13:
                lq[N] = z[0]
                g, f = self.constraints(lq, lg, z[1])
                break
        if not (np.all(np.isfinite(g)) and np.max(np.abs(g)) < 1e-9):
            # signal failure to the integrator (it then reduces the step)
            f = {k: np.full_like(v, np.nan) for k, v in f.items()}
            return lq, lg, z, f
        self.z_last = z
        return lq, lg, z, f

    def rhs_from(self, lq, lg, zeta, f):
        c, A = self.c, self.c.A
        ps = self.D @ f["p"]
        dq_over_q = np.exp(zeta) * f["u"] * (4.0 * ps / (A * A * f["rp"]) + c.xi_f * f["u"])
        dq_over_q = dq_over_q / np.exp(lq)
        a2 = c.alpha_star ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            gr = np.where(np.isinf(self.tau_r), 0.0,
                          np.maximum(f["ar"] ** 2 - a2, 0.0) / (2.0 * self.tau_r))
            gt = np.where(np.isinf(self.tau_t), 0.0,
                          np.maximum(f["at"] ** 2 - a2, 0.0) / (2.0 * self.tau_t))
        gz = np.maximum(f["az"] ** 2 - a2, 0.0) / (2.0 * self.tau_z)
        return dq_over_q, np.concatenate([gr, gt, gz])

    def rhs(self, t, y):
        lq, lg, z, f = self.solve_algebraic(y)
        dq, dg = self.rhs_from(lq, lg, z[1], f)
        return np.concatenate([dq[: self.N], dg])


def _initial_nodes(cyl, s, initial):
    """``(u, alpha_z)`` at the nodes ``s`` of the initial state (``l/L = 1``,
    ``gamma_r = gamma_theta = 1``, ``gamma_z = 1/alpha_z``)."""
    if isinstance(initial, SteadyCylinder):
        st = initial
    elif isinstance(initial, str) and initial == "steady":
        st = Cylinder(cyl.A, cyl.dtau, **cyl.params).steady()
    elif isinstance(initial, str) and initial == "uniform":
        st = None
    else:
        raise ValueError(f"initial must be 'steady', 'uniform' or a SteadyCylinder, got "
                         f"{initial!r}")
    if st is not None:
        if abs(st.A - cyl.A) > 1e-12 * cyl.A:
            raise ValueError(f"initial: the steady state must have the same radius A "
                             f"({st.A} != {cyl.A})")
        u = _C.chebval(2 * s - 1, chebyshev_coefficients(st.nodes_u))
        az = np.sqrt(st.params["alpha_star"] ** 2 + 2.0 * (1.0 + st.dtau * s) * st.zeta_dot)
    else:   # uniform isotropic swelling, growth stretches chosen so alpha_z = alpha_r
        e0 = cyl.p_a / (2.0 * cyl.mu + 3.0 * cyl.lam)
        u = np.full(s.size, 1.0 + e0)
        az = np.full(s.size, 1.0 + e0)
    return u, az


#: Largest ``N`` of the former path (``method="nested"``); the default path has no limit.
MAX_NESTED_N = MAX_DYNAMIC_N

#: The methods of :meth:`Cylinder.simulate`: the DAE on the Rodas4 loop, and the former
#: nested path (``"nested"`` is ``"BDF"``).
DYNAMIC_METHODS = ("rodas4", "nested", "BDF", "Radau")
BOUNDARIES = ("weak", "strong")


def _simulate_nested(cyl, t0, t1, t_eval, *, N, rtol, atol, initial, method, report,
                     callbacks):
    """The former path: the algebraic unknowns eliminated by a nested Newton inside the
    right-hand side of an ODE integrated by scipy's ``solve_ivp`` (``method``)."""
    from scipy.integrate import solve_ivp

    if N > MAX_NESTED_N:
        raise ValueError(
            f"N must be <= {MAX_NESTED_N} with method={method!r} (the former nested path), got "
            f"{N}: its right-hand side solves the two algebraic constraints (surface stress, "
            "free end caps) by a nested Newton at every call and the implicit integrator "
            "differentiates it numerically, so from N = 20 on the runs drift to wrong states "
            "(large water-balance errors) or the dense numerical Jacobian stalls; "
            "method='rodas4' (the default) takes any N")
    if method == "nested":
        method = "BDF"
    m = _DynamicModel(cyl, N)
    s = m.s
    u, az = _initial_nodes(cyl, s, initial)
    lq0 = 2.0 * np.log(u)                    # zeta(0) = 0
    lg0 = np.concatenate([np.zeros(N + 1), np.zeros(N + 1), -np.log(az)])
    m.z_last = np.array([lq0[-1], 0.0])
    y0 = np.concatenate([lq0[:N], lg0])
    ny = y0.size
    report(t0)
    sol = solve_ivp(m.rhs, (t0, t1), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol,
                    dense_output=True)
    if sol.status < 0:
        raise RuntimeError(f"dynamic cylinder: integration failed: {sol.message}")
    nt = sol.t.size
    out = {k: np.empty((nt, N + 1)) for k in _PROFILES}
    sc = {k: np.empty(nt) for k in _SCALARS}
    sc["exchanged"][:] = np.nan   # filled at the end (Simpson's rule on the marching grid)
    A = cyl.A
    Rn = A * np.sqrt(s)
    m.z_last = np.array([lq0[-1], 0.0])     # follow the algebraic branch from t0
    # The algebraic unknowns are found by Newton from the previous solution; across a long gap
    # between output times Newton can land on another root (measured: zeta_dot 22 instead of
    # 0.041 with the solver's steps as outputs). March the branch through the dense output so
    # that consecutive warm starts are never more than max_gap apart.
    max_gap = (t1 - t0) / 400.0
    t_prev = t0
    fine = []  # (t, water, influx) on the marching grid, for the water-balance check

    def water_influx(lq, lg, z, f):
        dq_, _ = m.rhs_from(lq, lg, z[1], f)
        water_ = np.pi * cyl.A ** 2 * np.exp(lq[-1])
        return water_, water_ * dq_[-1]

    for i in range(nt):
        n_sub = int(np.ceil((sol.t[i] - t_prev) / max_gap))
        for tj in np.linspace(t_prev, sol.t[i], n_sub + 1)[1:-1]:
            fine.append((tj, *water_influx(*m.solve_algebraic(sol.sol(tj)))))
        t_prev = sol.t[i]
        y = sol.y[:, i]
        lq, lg, z, f = m.solve_algebraic(y)
        dq, dg = m.rhs_from(lq, lg, z[1], f)
        # zeta_dot from differentiating the constraints along the flow: dz/dt = -G_z^-1 G_y ydot
        ydot = np.concatenate([dq[:N], dg])
        eps = 1e-5 / max(1.0, np.max(np.abs(ydot)))

        def G_at(dy, dzv):
            lq2 = lq.copy()
            lq2[:N] = lq[:N] + dy[:N]
            lq2[N] = z[0] + dzv[0]
            return m.constraints(lq2, lg + dy[N:].reshape(3, N + 1), z[1] + dzv[1])[0]

        zero2 = np.zeros(2)
        Gy = (G_at(eps * ydot, zero2) - G_at(-eps * ydot, zero2)) / (2 * eps)
        Gz = np.empty((2, 2))
        for k in range(2):
            e = np.zeros(2)
            e[k] = 1e-6
            Gz[:, k] = (G_at(0 * ydot, e) - G_at(0 * ydot, -e)) / 2e-6
        zdot = np.linalg.solve(Gz, -Gy)
        u = f["u"]
        out["r"][i] = Rn * u
        out["p"][i] = f["p"]
        out["t_r"][i], out["t_theta"][i], out["t_z"][i] = f["tr"], f["tt"], f["tz"]
        out["T_z"][i] = f["tz"] - f["p"]
        out["T_r"][i] = f["tr"] - f["p"]
        out["T_theta"][i] = f["tt"] - f["p"]
        out["alpha_r"][i], out["alpha_theta"][i], out["alpha_z"][i] = f["ar"], f["at"], f["az"]
        out["gamma_r"][i], out["gamma_theta"][i], out["gamma_z"][i] = np.exp(lg)
        a = A * u[-1]
        sc["a"][i] = a
        sc["zeta"][i] = z[1]
        sc["zeta_dot"][i] = zdot[1]
        sc["central_pressure"][i] = f["p"][0]
        sc["mean_pressure"][i] = (m.w @ (f["p"] * u * f["rp"])) * A * A / (a * a)
        sc["water"][i] = np.pi * A * A * np.exp(lq[-1])
        sc["influx"][i] = np.pi * A * A * np.exp(lq[-1]) * dq[-1]
        sc["axial_force"][i] = np.pi * A * A * (m.w @ ((f["tz"] - f["p"]) * u * f["rp"]))
        sc["surface_pressure"][i] = f["p"][-1]
        sc["M_z"][i], sc["M_z0"][i] = _apparent_modulus(m.w, A, u, f["rp"], f["ar"], f["at"],
                                                        f["az"], cyl.mu, cyl.lam)
        fine.append((sol.t[i], sc["water"][i], sc["influx"][i]))
        report(sol.t[i])
        _notify_output(callbacks, sol, i, Rn, out, sc, N)
    stats = dict(N=N, method=f"nested Newton in the right-hand side, scipy {method}",
                 boundary="strong", p_a=cyl.p_a, nfev=sol.nfev, njev=sol.njev, nlu=sol.nlu, n_unknowns=ny,
                 message=sol.message)
    result = DynamicCylinder(t=sol.t, R=Rn, stats=stats, **out, **sc)
    # Report, never hide: the nested algebraic solves can drift to a wrong state at large N,
    # which shows up first as a broken water balance.
    fine = np.array(sorted(fine))
    if fine.shape[0] >= 3:
        from scipy.integrate import cumulative_simpson

        # on the marching grid (spacing <= span/400), not only on the output times
        inflow = cumulative_simpson(fine[:, 2], x=fine[:, 0], initial=0.0)
        balance = float(np.max(np.abs(fine[:, 1] - fine[0, 1] - inflow)) / fine[0, 1])
        stats["water_balance_error"] = balance
        result.exchanged[:] = np.interp(result.t, fine[:, 0], inflow)
        if not np.isfinite(balance) or balance > 1e-3:
            import warnings

            warnings.warn(f"Cylinder.simulate: water balance off by {balance:.3g} (relative) "
                          f"with N={N}; the run is not trustworthy (the nested algebraic "
                          "solves drifted, seen for N >= 20: use a smaller N)", RuntimeWarning,
                          stacklevel=4)
    _balance_stats(result)
    if sol.status == 0:
        report(t1)
    return result


def _notify_output(callbacks, sol, i, R, out, sc, N):
    """Call the callbacks at output ``i`` (its profiles and scalars as ``state``); a callback
    that raises stops the run with the rows up to ``i`` (:class:`cellnet.IntegrationError`)."""
    from cellnet.numerics import trackers

    if not callbacks:
        return
    state = {"kind": "output", **{k: v[i] for k, v in out.items()},
             **{k: v[i] for k, v in sc.items()}}
    exc = trackers.notify(callbacks, float(sol.t[i]), state)
    if exc is not None:
        stats = dict(N=N, method="nested", nfev=sol.nfev, njev=sol.njev, nlu=sol.nlu,
                     message="stopped by a callback")
        partial = DynamicCylinder(t=sol.t[:i + 1], R=R, stats=stats,
                                  **{k: v[:i + 1] for k, v in out.items()},
                                  **{k: v[:i + 1] for k, v in sc.items()})
        raise trackers.stopped(exc, float(sol.t[i]), partial) from exc


_PROFILES = ("r", "p", "t_r", "t_theta", "t_z", "T_r", "T_theta", "T_z", "alpha_r",
             "alpha_theta", "alpha_z", "gamma_r", "gamma_theta", "gamma_z")
_SCALARS = ("a", "zeta", "zeta_dot", "mean_pressure", "central_pressure", "water", "influx",
            "exchanged", "axial_force", "surface_pressure", "M_z", "M_z0")


def _apparent_modulus(w, A, u, rp, ar, at, az, mu, lam):
    """``(M_z, 3 pi mu a^2)`` of a state on the collocation nodes (``r dr = A^2 u r' ds/2``;
    see the module docstring: the free end caps make the geometric term vanish)."""
    Tr_, Tt_, Tz_ = incremental_moduli(ar, at, az, mu, lam)
    M_z = 2.0 * np.pi * 0.5 * A * A * (w @ ((Tz_ - 0.5 * (Tr_ + Tt_)) * u * rp))
    a = A * u[-1]
    return float(M_z), float(3.0 * np.pi * mu * a * a)


def _balance_stats(result):
    """The water, axial-force and surface-pressure checks of a run into its ``stats``."""
    from cellnet.numerics.integrate import WATER_BALANCE_DEFINITION

    st = result.stats
    if result.t.size == 0:
        return
    if np.all(np.isfinite(result.exchanged)):
        st.setdefault("water_balance_error", result.water_balance_error())
        st.setdefault("water_balance_definition", WATER_BALANCE_DEFINITION + ", largest over "
                      "the output times")
    # relative to the terms the end-cap integral sums (t_z and p cancel in T_z = t_z - p)
    scale = np.pi * result.a ** 2 * np.max(np.abs(result.t_z) + np.abs(result.p), axis=1)
    st["axial_force_error"] = float(np.max(np.abs(result.axial_force) / scale))
    p_a = st.get("p_a")
    if p_a is not None:
        st["surface_pressure_error"] = float(np.max(np.abs(result.surface_pressure - p_a)))


class _StemDAE:
    """The stem's DAE on ``N`` Chebyshev intervals (:mod:`continuum._cylinder_kernels`):
    operators, parameters, the mass matrix, the consistent algebraic state and the outputs."""

    def __init__(self, cyl, N, boundary):
        from . import _cylinder_kernels as CK

        self.K = CK
        self.cyl, self.N, self.n1 = cyl, N, N + 1
        s, D, w, Itail, _ = cheb(N)
        Qm = np.zeros((N + 1, N + 1))
        Qm[0] = D[0]                       # (t_theta - t_r)/s at the axis: its s-derivative
        Qm[np.arange(1, N + 1), np.arange(1, N + 1)] = 1.0 / s[1:]
        tz = 1.0 + cyl.dtau * s
        inv2tau = np.zeros((3, N + 1))
        for i, rel in enumerate((cyl.tau_r, cyl.tau_theta, 1.0)):
            if np.isfinite(rel):
                inv2tau[i] = 1.0 / (2.0 * rel * tz)
        strong = boundary == "strong"
        P = np.zeros(CK.N_P)
        P[[CK.P_A, CK.P_PA, CK.P_MU, CK.P_LAM, CK.P_ASTAR, CK.P_XI, CK.P_STRONG]] = (
            cyl.A, cyl.p_a, cyl.mu, cyl.lam, cyl.alpha_star, cyl.xi_f, float(strong))
        self.ops = tuple(np.ascontiguousarray(a, dtype=float)
                         for a in (s, D, w, Itail, Qm, inv2tau)) + (P,)
        self.s, self.w = s, w
        self.n = 4 * (N + 1) + 2
        self.iE = 4 * (N + 1)
        self.alg = np.array([self.iE] + ([N] if strong else []))
        self.diff = np.setdiff1d(np.arange(self.n), self.alg)
        self.mass = np.ones(self.n)
        self.mass[self.alg] = 0.0

    def state(self, u, az):
        """The state with ``l/L = 1``, ``gamma_r = gamma_theta = 1``, ``gamma_z = 1/alpha_z``."""
        n1 = self.n1
        y = np.empty(self.n)
        y[:n1] = u * u
        y[n1:3 * n1] = 1.0
        y[3 * n1:4 * n1] = 1.0 / az
        y[self.iE] = 1.0
        y[self.iE + 1] = 1.0
        return y

    def rhs(self, y):
        f = np.empty(self.n)
        F = np.empty((self.K.N_F, self.n1))
        flux = self.K.cylinder_rhs(y, *self.ops, F, f)
        return f, flux, F

    def consistent(self, y, t, where):
        """Put ``y``'s algebraic unknowns on the constraints (Newton, in place); returns
        ``(f, inflow, fields, Jacobian)`` there (the Jacobian at the state before)."""
        f, _, Jm, _, _ = self.K.cylinder_rhs_jacobian(y, *self.ops)
        a = self.alg
        Jaa = Jm[np.ix_(a, a)]
        if not (np.all(np.isfinite(Jaa)) and abs(np.linalg.det(Jaa)) > 0):
            raise _integration_error(f"Cylinder.simulate: {where} at t={t:.6g}: the "
                                     "algebraic Jacobian (end caps, surface) is singular or "
                                     "not finite")
        y0 = y.copy()
        step = np.inf
        for _ in range(25):
            r = f[a]
            if not np.all(np.isfinite(r)):
                break
            dy = np.linalg.solve(Jaa, r)
            y[a] -= dy
            f, flux, F = self.rhs(y)
            step = np.max(np.abs(dy) / np.maximum(np.abs(y[a]), 1e-300))
            if step < 4e-16:
                break
        r = f[a]
        # converged: Newton's last step at round-off (the residual itself sits at the
        # round-off of the collocation derivatives inside it, growing with N)
        scale = np.max(np.abs(F[self.K.F_TZ] - F[self.K.F_P])) + abs(self.cyl.p_a)
        if not (np.all(np.isfinite(r)) and step < 1e-12 and np.all(y[a] > 0)
                and np.max(np.abs(r)) < 1e-8 * max(scale, 1e-300)):
            y[:] = y0
            raise _integration_error(f"Cylinder.simulate: {where} at t={t:.6g}: Newton on "
                                     f"the algebraic constraints did not converge (residual "
                                     f"{np.max(np.abs(r)):.3g}, last relative step "
                                     f"{step:.3g})")
        return f, flux, F, Jm

    def row(self, y, t, exchanged, where):
        """The output row at the state ``y`` (algebraic unknowns polished on a copy)."""
        K, cyl, n1 = self.K, self.cyl, self.n1
        z = y.copy()
        f, flux, F, Jm = self.consistent(z, t, where)
        a, d = self.alg, self.diff
        # d(y_a)/dt from the constraints along the flow: J_aa y_a' + J_ad f_d = 0
        ya_dot = -np.linalg.solve(Jm[np.ix_(a, a)], Jm[np.ix_(a, d)] @ f[d])
        A = cyl.A
        u, rp, p = F[K.F_U], F[K.F_RP], F[K.F_P]
        E = z[self.iE]
        prof = dict(r=A * np.sqrt(self.s) * u, p=p.copy(), t_r=F[K.F_TR].copy(),
                    t_theta=F[K.F_TT].copy(), t_z=F[K.F_TZ].copy(), T_r=F[K.F_TRT].copy(),
                    T_theta=F[K.F_TT] - p, T_z=F[K.F_TZ] - p, alpha_r=F[K.F_AR].copy(),
                    alpha_theta=F[K.F_AT].copy(), alpha_z=F[K.F_AZ].copy(),
                    gamma_r=z[n1:2 * n1].copy(), gamma_theta=z[2 * n1:3 * n1].copy(),
                    gamma_z=z[3 * n1:4 * n1].copy())
        a_s = A * u[-1]
        sc = dict(a=a_s, zeta=float(np.log(E)), zeta_dot=float(ya_dot[0] / E),
                  mean_pressure=float(self.w @ (p * u * rp) * A * A / (a_s * a_s)),
                  central_pressure=float(p[0]), water=float(np.pi * A * A * z[self.N]),
                  influx=float(flux), exchanged=float(exchanged),
                  axial_force=float(np.pi * A * A * f[self.iE]),
                  surface_pressure=float(p[-1]))
        sc["M_z"], sc["M_z0"] = _apparent_modulus(self.w, A, u, rp, prof["alpha_r"],
                                                  prof["alpha_theta"], prof["alpha_z"],
                                                  cyl.mu, cyl.lam)
        return prof, sc


def _integration_error(message, partial=None):
    from cellnet.numerics.errors import IntegrationError

    return IntegrationError(message, partial=partial)


_LOOP_STATUS = {2: "the step size fell below its floor (the stage matrix kept failing or the "
                   "error test could not be met)",
                3: "the step budget max_steps was spent",
                5: "the state left the finite floats"}


def _simulate_rodas(cyl, t0, t1, t_eval, *, N, rtol, atol, initial, boundary, fixed_step,
                    max_steps, report, callbacks):
    """The index-1 DAE on cellnet's compiled Rodas4 loop (see :meth:`Cylinder.simulate`)."""
    from cellnet.numerics import loop as RK
    from cellnet.numerics import trackers
    from cellnet.numerics.integrate import COUNTER_NAMES, initial_step

    from . import _cylinder_kernels as CK

    dae = _StemDAE(cyl, N, boundary)
    y = dae.state(*_initial_nodes(cyl, dae.s, initial))
    dae.consistent(y, t0, "consistent initial state")
    nv = dae.n // 2
    V, G, fV, fG = (np.empty(nv) for _ in range(4))
    CK.split(y, V, G)
    f, _, _ = dae.rhs(y)
    CK.split(f, fV, fG)
    span = t1 - t0
    h = float(fixed_step) if fixed_step else initial_step(V, G, fV, fG, rtol, atol, span)
    h_min = min(1e-13 * max(span, abs(t1)), 0.5 * h)
    counters = np.zeros(RK.N_COUNTERS)
    nt = t_eval.size
    R = cyl.A * np.sqrt(dae.s)
    out = {k: np.full((nt, N + 1), np.nan) for k in _PROFILES}
    sc = {k: np.full(nt, np.nan) for k in _SCALARS}
    stats = dict(N=N, method=f"Rodas4 (cellnet's compiled loop), index-1 DAE, {boundary} "
                 "surface condition, exact dense Jacobian", boundary=boundary, p_a=cyl.p_a,
                 n_unknowns=dae.n, rtol=rtol, atol=atol)

    def result(k, message):
        st = dict(stats, message=message)
        st.update({name: int(counters[i]) for i, name in enumerate(COUNTER_NAMES)})
        res = DynamicCylinder(t=t_eval[:k].copy(), R=R, stats=st,
                              **{name: v[:k] for name, v in out.items()},
                              **{name: v[:k] for name, v in sc.items()})
        _balance_stats(res)
        return res

    t = t0
    report(t0)
    for i, te in enumerate(t_eval):
        if te > t:
            status, t, h = CK.cylinder_integrate(
                V, G, *dae.ops, dae.mass, t, float(te), h, rtol, atol, h_min,
                max_steps - int(counters[RK.C_STEPS]), counters, RK.RODAS_A, RK.RODAS_C,
                RK.RODAS_M, RK.RODAS_GAMMA, float(fixed_step or 0.0))
            if status != RK.STATUS_DONE:
                why = _LOOP_STATUS.get(status, f"loop status {status}")
                raise _integration_error(
                    f"Cylinder.simulate: stopped at t={t:.6g} before the output time "
                    f"{te:.6g}: {why} (N={N}, rtol={rtol:g})", partial=result(i, why))
        CK.join(V, G, y)
        prof, row = dae.row(y, float(te), counters[RK.C_EXCHANGED], "output")
        for k, v in prof.items():
            out[k][i] = v
        for k, v in row.items():
            sc[k][i] = v
        report(float(te))
        if callbacks:
            state = {"kind": "output", **prof, **row}
            exc = trackers.notify(callbacks, float(te), state)
            if exc is not None:
                raise trackers.stopped(exc, float(te), result(i + 1, "stopped by a callback")
                                       ) from exc
    res = result(nt, "reached the end of t_span")
    wb = res.stats.get("water_balance_error", 0.0)
    if boundary == "weak" and not wb <= WATER_BALANCE_WARN:
        import warnings

        from cellnet.numerics.errors import ConservationWarning

        warnings.warn(f"Cylinder.simulate: the water balance is off by {wb:.3g} of the water "
                      f"(N={N}, A={cyl.A}): more than the round-off of the ledger "
                      f"({WATER_BALANCE_WARN:g}); the stage solves lost accuracy",
                      ConservationWarning, stacklevel=4)
    report(t1)
    return res


def _simulate(cyl, t_span, *, N=12, t_eval=None, rtol=1e-6, atol=1e-9, initial="steady",
              method="rodas4", boundary="weak", fixed_step=None, max_steps=1_000_000,
              progress=None, callbacks=None):
    from cellnet.numerics import trackers

    from continuum.rod import Progress

    report = Progress(progress)
    callbacks = trackers.checked_callbacks(callbacks)
    N = _v.integer("N", N, minimum=4)
    t0, t1 = _v.time_span(t_span)
    t_eval = _v.output_times(t_eval, t0, t1, default=201)
    rtol = _v.in_range("rtol", rtol, 1e-13, 1.0)
    atol = _positive("atol", atol)
    _v.choice("method", method, DYNAMIC_METHODS)
    _v.choice("boundary", boundary, BOUNDARIES)
    max_steps = _v.integer("max_steps", max_steps, minimum=1)
    if fixed_step is not None:
        fixed_step = _positive("fixed_step", fixed_step)
    if cyl.tau_r != cyl.tau_theta:
        import warnings

        warnings.warn(f"Cylinder.simulate: tau_r = {cyl.tau_r} != tau_theta = {cyl.tau_theta}: "
                      "the growth is anisotropic in the plane on the axis, where the radial and "
                      "hoop directions coincide, so t_theta - t_r does not vanish at R = 0 and "
                      "the stress has a logarithmic singularity there that the collocation "
                      "does not represent (its axis row takes the regular limit); the result "
                      "is not the solution near the axis", RuntimeWarning, stacklevel=3)
    if method == "rodas4":
        return _simulate_rodas(cyl, t0, t1, t_eval, N=N, rtol=rtol, atol=atol, initial=initial,
                               boundary=boundary, fixed_step=fixed_step, max_steps=max_steps,
                               report=report, callbacks=callbacks)
    if fixed_step is not None:
        raise ValueError(f"fixed_step: only with method='rodas4', not {method!r}")
    return _simulate_nested(cyl, t0, t1, t_eval, N=N, rtol=rtol, atol=atol, initial=initial,
                            method=method, report=report, callbacks=callbacks)


def _cyl_simulate(self, t_span, *, N=12, t_eval=None, rtol=1e-6, atol=1e-9, initial="steady",
                  method="rodas4", boundary="weak", fixed_step=None, max_steps=1_000_000,
                  progress=None, callbacks=None):
    """Dynamic regime (Sec. 4.3.2, Fig. 7): radial, hoop and axial growth.

    The method of lines on the material Chebyshev grid ``s = (R/A)^2`` gives an index-1
    differential-algebraic system: differential the water content ``q = u^2 l/L`` and the three
    growth stretches at every node, algebraic the axial stretch ``l/L`` (free end caps) and,
    with ``boundary="strong"``, the surface water (``t_r(a) = p_a``). It is integrated by
    cellnet's compiled adaptive Rodas4 loop (L-stable, order 4, embedded order 3 for the error
    control) with the singular mass matrix and the exact dense Jacobian; no Newton iteration
    sits inside a step. Newton on the algebraic unknowns gives the consistent initial state
    and puts every output exactly on the constraints (:doc:`/theory/cylinder`).

    Parameters
    ----------
    t_span : (t0, t1)
        Time interval (``tau0``).
    N : int
        Chebyshev intervals of the material grid (``N + 1`` nodes, spectral convergence),
        ``>= 4``; limited only by memory and time (the Jacobian is dense: ``(4 N + 6)^2``
        entries, one LU of that size per step). The default 12 is converged to ~1e-9 for the
        Fig. 7 runs (:doc:`/theory/cylinder` has the convergence study).
    t_eval : array_like, optional
        Output times in ``t_span`` (default: 201 uniform times). The loop steps to each
        output time exactly (no interpolation), so outputs cap the step size.
    rtol, atol : float
        Tolerances of the error control (max norm of the scaled embedded error estimate, on
        every unknown: water contents, growth stretches, ``l/L``).
    initial : 'steady' | 'uniform' | SteadyCylinder
        Initial state: the steady solution at radius ``A`` (default; ``l/L = 1``,
        ``gamma_r = gamma_theta = 1``), or a uniform isotropic swelling (not in equilibrium
        with the growth law: a transient).
    method : {"rodas4", "nested", "BDF", "Radau"}
        ``"rodas4"`` (default): the DAE above. ``"nested"`` (= ``"BDF"``) or ``"Radau"``: the
        former path kept for comparison, an ODE for scipy's ``solve_ivp`` whose right-hand
        side solves the two constraints by a nested Newton, with a numerical Jacobian;
        ``N <= 19`` there (from 20 on it drifts to wrong states), the surface condition
        strong, and its water balance only as good as its quadrature (~1e-4).
    boundary : {"weak", "strong"}
        How ``method="rodas4"`` imposes the surface turgor ``p(a) = p_a``. ``"weak"``
        (default): every node keeps its water balance and ``p_a`` enters the surface node's
        Darcy flux in place of the surface pressure, so the stem's water changes by exactly
        the surface inflow (the water ledger closes to round-off) and ``p(a) - p_a`` is a
        spatial discretisation error (``stats["surface_pressure_error"]``: 1.6e-12 at the
        Fig. 7 default ``N = 12``). ``"strong"``: ``t_r(a) = p_a`` is an algebraic row, exact,
        and the water balance carries the spatial error of the surface flux instead (3e-8 at
        ``N = 12``). Both converge spectrally to the same solution.
    fixed_step : float, optional
        ``method="rodas4"``: steps of this size (``tau0``, the last one of each output
        interval shortened) without error control, for convergence studies.
    max_steps : int
        Budget of accepted steps (``method="rodas4"``).
    progress : callable, optional
        ``progress(t)`` with the simulated time (``tau0``), strictly increasing: ``t0``
        first, then each output time once the result's row there is computed, and
        ``t_span[1]`` at the end. The result is bit for bit the same as without it.
    callbacks : sequence of callable, optional
        Trackers (:mod:`cellnet.numerics.trackers`), each called as ``cb(t, state)`` at every
        output time once its row is computed (``state``: ``kind = "output"``, the profiles
        ``r, p, t_r, ...`` and scalars ``a, zeta, zeta_dot, ...`` there); no pauses. A
        callback that raises stops the run: :class:`cellnet.IntegrationError` with the rows
        so far.

    Warns
    -----
    RuntimeWarning
        ``tau_r != tau_theta``: growth anisotropic in the plane on the axis makes the stress
        singular there (``dT_r/dr = (T_theta - T_r)/r`` with ``T_theta != T_r`` at
        ``r = 0``), which the regular collocation does not represent.
    cellnet.ConservationWarning
        The weak surface's water ledger off by more than ``WATER_BALANCE_WARN``.

    Returns
    -------
    DynamicCylinder
        Profiles from the axis to the surface at every output time, ``zeta_dot(t)``, the
        mean pressure, ``T_z``, the water and its ledger (see its attributes). The growth
        times are ``tau_r * tau_z(R)`` and ``tau_theta * tau_z(R)`` (Fig. 7:
        ``tau_r = tau_theta = 10``); ``inf`` switches that growth off.

    Raises
    ------
    ValueError
        A bad argument, named, before any work.
    cellnet.IntegrationError
        The loop stopped (step-size collapse, step budget, non-finite state) or the
        constraints had no solution at an output; ``.partial`` holds the rows before.
    """
    return _simulate(self, t_span, N=N, t_eval=t_eval, rtol=rtol, atol=atol, initial=initial,
                     method=method, boundary=boundary, fixed_step=fixed_step,
                     max_steps=max_steps, progress=progress, callbacks=callbacks)


Cylinder.simulate = _cyl_simulate
