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
See :meth:`Cylinder.simulate` (method of lines on the same material collocation grid).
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
# Method of lines on the material collocation grid s_k = (R_k/A)^2 of :func:`cheb`.
# State (differential): ln q_k (k < N), ln gamma_r, ln gamma_theta, ln gamma_z (all nodes), with
# q = u^2 l/L = r^2 e^zeta/(A^2 s), i.e. pi A^2 q(s) is the volume of the material cylinder of
# reference radius R per unit reference length.  The integrated mass balance
# (eqn integrated-balance-mass-tube), v = p_r + (xi_f - zeta_dot) r/2, gives zeta_dot-free
#
#     dq/dt = e^zeta u (4 p_s / (A^2 r') + xi_f u),      r' = dr/dR = u + 2 s u_s,
#
# regular at the axis.  Algebraic: ln q_N and zeta, from t_r(a) = p_a (eqns ptrB, fluxB2) and
# the free end caps (eqn tzintegral); they are eliminated inside the right-hand side by a 2x2
# Newton solve, so the semi-discrete system is an ODE integrated by scipy's BDF (implicit,
# adaptive).  The pressure follows from equilibrium, p = t_r - T_r with
# T_r(s) = -int_s^1 r' (t_theta - t_r)/(2 s u) ds, where at s = 0 the removable singularity
# (t_theta - t_r)/s is replaced by its limit d(t_theta - t_r)/ds (series at the axis; with
# gamma_r = gamma_theta on the axis, t_theta = t_r there).
# The radial growth law is gdot_r/g_r = (alpha_r^2 - alpha*^2)_+ / (2 tau_r) (the paper's closed
# system omits the factor 1/(2 tau_r); docs/theory/errata.rst).


@dataclasses.dataclass
class DynamicCylinder:
    """Time-dependent stem.  Arrays are time-first ``(n_t, n_R)``; nondimensional units.

    Attributes
    ----------
    t : (n_t,) times (``tau0``).
    R : (n_R,) material (reference) radii of the collocation nodes, axis to surface (``L_h``).
    r, p, t_r, t_theta, t_z, T_z : current radius, turgor, partial and total axial stress.
    alpha_r, alpha_theta, alpha_z, gamma_r, gamma_theta, gamma_z : elastic and growth stretches.
    a, zeta, zeta_dot : surface radius, ``ln(l/L)``, relative elongation rate, each (n_t,).
    mean_pressure, central_pressure : (n_t,).
    water : (n_t,) water (= tissue) volume per unit reference length, ``pi a^2 l/L``.
    influx : (n_t,) water inflow rate through the surface per unit reference length.
    stats : dict (solver statistics, grid size).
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
    stats: dict

    def water_balance_error(self):
        """Max over time of ``|W(t) - W(0) - int_0^t influx|`` relative to ``W(0)``.

        The time integral uses Simpson's rule on the output times (use a fine ``t_eval``).
        The surface inflow is computed from the pressure gradient at the surface node, where the
        volume equation is not collocated, so this measures the spatial discretisation error.
        """
        from scipy.integrate import cumulative_simpson
        flow = cumulative_simpson(self.influx, x=self.t, initial=0.0)
        return float(np.max(np.abs(self.water - self.water[0] - flow)) / self.water[0])


#: Largest number of Chebyshev intervals :meth:`Cylinder.simulate` accepts (see its ``N``).
MAX_DYNAMIC_N = 19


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


def _simulate(cyl, t_span, *, N=12, t_eval=None, rtol=1e-6, atol=1e-9, initial="steady",
              method="BDF", progress=None, callbacks=None):
    from scipy.integrate import solve_ivp

    from cellnet.numerics import trackers

    from continuum.rod import Progress

    report = Progress(progress)
    callbacks = trackers.checked_callbacks(callbacks)
    N = _v.integer("N", N, minimum=4)
    if N > MAX_DYNAMIC_N:
        raise ValueError(
            f"N must be <= {MAX_DYNAMIC_N} for Cylinder.simulate, got {N}: the right-hand "
            "side solves the two algebraic constraints (surface stress, free end caps) by a "
            "nested Newton at every call and the implicit integrator differentiates it "
            "numerically, so from N = 20 on the runs drift to wrong states (large water-"
            "balance errors) or the dense numerical Jacobian stalls (N = 100 ran past 60 s); "
            f"N = 12 is converged for the paper's runs")
    t0, t1 = _v.time_span(t_span)
    t_eval = _v.output_times(t_eval, t0, t1, default=201)
    rtol = _v.in_range("rtol", rtol, 1e-13, 1.0)
    atol = _positive("atol", atol)
    _v.choice("method", method, ("BDF", "Radau"))
    m = _DynamicModel(cyl, N)
    s = m.s
    if isinstance(initial, SteadyCylinder):
        st = initial
    elif initial == "steady":
        st = Cylinder(cyl.A, cyl.dtau, **cyl.params).steady()
    elif initial == "uniform":
        st = None
    else:
        raise ValueError("initial must be 'steady', 'uniform' or a SteadyCylinder")
    if st is not None:
        u = _C.chebval(2 * s - 1, chebyshev_coefficients(st.nodes_u))
        if abs(st.A - cyl.A) > 1e-12 * cyl.A:
            raise ValueError("initial: the steady state must have the same radius A")
        az = np.sqrt(st.params["alpha_star"] ** 2 + 2.0 * (1.0 + st.dtau * s) * st.zeta_dot)
    else:   # uniform isotropic swelling, growth stretches chosen so alpha_z = alpha_r
        e0 = cyl.p_a / (2.0 * cyl.mu + 3.0 * cyl.lam)
        u = np.full(N + 1, 1.0 + e0)
        az = np.full(N + 1, 1.0 + e0)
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
    out = {k: np.empty((nt, N + 1)) for k in ("r", "p", "t_r", "t_theta", "t_z", "T_z",
                                              "alpha_r", "alpha_theta", "alpha_z", "gamma_r",
                                              "gamma_theta", "gamma_z")}
    sc = {k: np.empty(nt) for k in ("a", "zeta", "zeta_dot", "mean_pressure",
                                    "central_pressure", "water", "influx")}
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
        fine.append((sol.t[i], sc["water"][i], sc["influx"][i]))
        report(sol.t[i])
        _notify_output(callbacks, sol, i, Rn, out, sc, N)
    if sol.status == 0:
        report(t1)
    stats = dict(N=N, nfev=sol.nfev, njev=sol.njev, nlu=sol.nlu, n_unknowns=ny,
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
        if not np.isfinite(balance) or balance > 1e-3:
            import warnings

            warnings.warn(f"Cylinder.simulate: water balance off by {balance:.3g} (relative) "
                          f"with N={N}; the run is not trustworthy (the nested algebraic "
                          "solves drifted, seen for N >= 20: use a smaller N)", RuntimeWarning,
                          stacklevel=3)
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
        stats = dict(N=N, nfev=sol.nfev, njev=sol.njev, nlu=sol.nlu,
                     message="stopped by a callback")
        partial = DynamicCylinder(t=sol.t[:i + 1], R=R, stats=stats,
                                  **{k: v[:i + 1] for k, v in out.items()},
                                  **{k: v[:i + 1] for k, v in sc.items()})
        raise trackers.stopped(exc, float(sol.t[i]), partial) from exc


def _cyl_simulate(self, t_span, *, N=12, t_eval=None, rtol=1e-6, atol=1e-9, initial="steady",
                  method="BDF", progress=None, callbacks=None):
    """Dynamic regime (Sec. 4.3.2, Fig. 7): radial, hoop and axial growth.

    Parameters
    ----------
    t_span : (t0, t1)
        Time interval (``tau0``).
    N : int
        Chebyshev intervals of the material grid ``s = (R/A)^2`` (spectral convergence).
        ``4 <= N <= 19`` (``MAX_DYNAMIC_N``); a larger ``N`` is refused with the reason: the
        nested algebraic solves inside the implicit right-hand side become unreliable from
        ``N = 20`` on (wrong end states, large water-balance errors) and the numerical
        Jacobian of that right-hand side stalls at larger ``N``. The default 12 is converged
        for the Fig. 7 runs.
    t_eval : array_like, optional
        Output times (default: 201 uniform times). The post-processing follows the algebraic
        branch through the dense output between them, so coarse output times are safe.
    rtol, atol : float
        Tolerances of the implicit BDF integrator (scipy ``solve_ivp``) on the log-variables.
    initial : 'steady' | 'uniform' | SteadyCylinder
        Initial state: the steady solution at radius ``A`` (default; ``l/L = 1``,
        ``gamma_r = gamma_theta = 1``), or a uniform isotropic swelling (not in equilibrium
        with the growth law: a transient).
    method : str
        ``solve_ivp`` implicit method (``"BDF"`` or ``"Radau"``).
    progress : callable, optional
        ``progress(t)`` with the simulated time (``tau0``), strictly increasing: ``t0``
        first, then each output time once the result's row there is computed (the
        post-processing along the algebraic branch, most of the work: measured 1.07 s of
        1.31 s for Fig. 7; none during the integration that precedes it), and
        ``t_span[1]`` at the end. The result is bit for bit the same as without it.
    callbacks : sequence of callable, optional
        Trackers (:mod:`cellnet.numerics.trackers`), each called as ``cb(t, state)`` at every output
        time once its row is computed (``state``: ``kind = "output"``, the profiles ``r, p,
        t_r, ...`` and scalars ``a, zeta, zeta_dot, ...`` there); no pauses. A callback that
        raises stops the run: :class:`cellnet.IntegrationError` with the rows so far.

    Returns
    -------
    DynamicCylinder (time-first arrays).  The growth times are ``tau_r * tau_z(R)`` and
    ``tau_theta * tau_z(R)`` (Fig. 7: ``tau_r = tau_theta = 10``); ``inf`` switches off.
    """
    return _simulate(self, t_span, N=N, t_eval=t_eval, rtol=rtol, atol=atol, initial=initial,
                     method=method, progress=progress, callbacks=callbacks)


Cylinder.simulate = _cyl_simulate
