r"""The growing hollow sphere with osmolyte transport (paper Sec. 5, eqn sphere-bc, Fig. 8).

Units
-----
Nondimensional as in the paper: length ``L_h = sqrt(K mu tau)``, time ``tau`` (growth time),
pressure and stress ``mu`` (shear modulus of the walls).  ``A, B`` (reference inner and outer
radii) and all radii are in ``L_h``; ``p, pi, psi, t_i, T_i`` in ``mu``; ``k_b`` (outer-face
conductivity) in ``1/L_h`` (``K k_b`` is the dimensional interfacial conductance divided by
``K``, see eqn sphere-bc); ``D`` (osmolyte diffusivity in the solid) in ``L_h^2/tau``; volumes
in ``L_h^3``; osmolyte amounts in ``mu L_h^3`` (van 't Hoff: ``pi`` is the osmolyte
concentration in pressure units, so ``int pi dV`` is the osmolyte amount times ``R_g theta``).

Reduced spherically symmetric system
------------------------------------
Material radius ``R in [A, B]``, current radius ``r(R, t)``, inner/outer current radii
``a(t) = r(A, t)``, ``b(t) = r(B, t)``.  ``F = diag(r', r/R, r/R) = A G`` with elastic
``diag(alpha_r, alpha_theta, alpha_theta)`` and growth ``diag(gamma_r, gamma_theta,
gamma_theta)``: ``r' = alpha_r gamma_r``, ``r/R = alpha_theta gamma_theta``.

* Walls (eqn neo-hookean with three stretches ``(alpha_r, alpha_theta, alpha_theta)``;
  ``t_i = (alpha_i/J) dPsi/dalpha_i`` where the derivative is taken with respect to *one*
  stretch, ``J = alpha_r alpha_theta^2``):

      t_r = mu (alpha_r^2 - 1)/J + lam (J - 1),   t_theta = mu (alpha_theta^2 - 1)/J + lam (J - 1).

  (The paper's ``t_theta = (1/(alpha_r alpha_theta)) dPsi/dalpha_theta`` is this only if
  ``Psi`` is differentiated with respect to one hoop stretch; differentiating the reduced
  ``Psi(alpha_r, alpha_theta)``, in which ``alpha_theta`` appears twice, would double it.)
* Momentum (total stress ``T = t - p``): ``dT_r/dr = 2 (t_theta - t_r)/r``, traction-free faces
  ``T_r(a) = T_r(b) = 0`` (``t_r = p`` on both faces, eqn sphere-bc).  So, given the geometry,
  ``T_r(r) = int_a^r 2 (t_theta - t_r)/r dr``, the turgor is ``p = t_r - T_r`` (the pore pressure
  is the Lagrange multiplier of saturation), and ``int_a^b (t_theta - t_r) dr/r = 0`` is one
  scalar constraint on the geometry.
* Water (eqn masss-final2, ``K = 1``, ``xi_f = 0``): the relative flux is ``j = -dpsi/dr``,
  ``psi = p - pi``, and ``(1/r^2) d/dr (r^2 (v - psi_r)) = 0``; with ``v(b) = db/dt`` and the
  Robin condition this integrates to eqn balance-mass-sphere,
  ``v - psi_r = (b^2/r^2)(db/dt - k_b (psi_ev - psi_b))``.
* Growth (eqn strain-based-growth with ``K = 1/tau_i``):
  ``dgamma_i/dt / gamma_i = (alpha_i^2 - alpha*^2)_+ / (2 tau_i)``, ``i = r, theta``.  The paper's
  Sec. 5 takes ``tau_r = tau_theta = 1`` (the unit of time): isotropic growth *times*; growth is
  still anisotropic through ``alpha_r != alpha_theta``.  ``tau_r``, ``tau_theta`` are parameters
  (``inf`` switches a direction off).
* Osmolytes (eqn masso-final2 with the Fickian flux relative to the solid ``-D pi_r``):
  ``d pi/dt + (1/r^2) d/dr (r^2 (pi v - D pi_r)) = 0``.  Quasi-steady (the paper):
  ``d pi/dt|_r = 0``, so ``r^2 (pi v - D pi_r) = M(t)``; ``pi_r(b) = 0`` and ``v(b) = db/dt`` give
  ``M = b^2 (db/dt) pi_b`` (eqn balance-osmolyte-mass-sphere).  Solution for a given velocity
  field: with ``Phi(r) = int_a^r v/D``,

      pi(r) = exp(Phi(r)) [pi_a - (M/D) int_a^r exp(-Phi(s)) s^-2 ds],
      pi_b  = exp(Phi_b) pi_a / (1 + exp(Phi_b) b^2 (db/dt) I_b / D),   I_b = int_a^b e^-Phi s^-2 ds;

  for a homogeneous expansion ``v = g r`` the integral is elementary (erf), see
  :func:`quasi_steady_osmolytes_homogeneous`.  ``osmolytes="transient"`` keeps ``d pi/dt`` (the
  full balance, exactly conservative); the quasi-steady model does not conserve osmolytes
  exactly: ``dN/dt = influx + int (d pi/dt)|_r dV`` (the quasi-steady defect, small when
  ``(b - a)^2/D << tau``).

Boundary conditions (eqn sphere-bc) and their signs
---------------------------------------------------
Inner face: ``T_r(a) = 0``, ``pi(a) = pi_a``, ``psi(a) = psi_a`` (so ``p(a) = pi_a + psi_a`` in
the continuum).  Outer face: ``T_r(b) = 0``, ``pi_r(b) = 0`` (no osmolyte flux through the
material face), and ``psi_r(b) = k_b (psi_ev - psi_b)``.  The outward relative water flux is
``j.n = -psi_r(b) = k_b (psi_b - psi_ev)``: water leaves (transpiration) when ``psi_b > psi_ev``.
That is the thermodynamically consistent sign.  Eqn robin as printed, ``j.n = k (psi* - psi)``,
has it reversed (it would expel water towards a *higher* outside potential); its consistent form
is ``j.n = k (psi - psi*)``, i.e. ``K grad psi . n = k (psi* - psi)``, which is eqn sphere-bc.

Initial state
-------------
``gamma = 1`` and the shell in elastic (no-growth) steady state with the water supply
(``initial="elastic"``): the steady flow-through state ``r^2 psi_r = C``,
``psi = psi_a + C (1/a - 1/r)``, ``C = k_b (psi_ev - psi_a)/(1/b^2 + k_b (1/a - 1/b))``,
``pi = pi_a``; when ``psi_ev = psi_a`` (the Fig. 8 caption, taking ``psi_a = 0``) this is the
uniform isotropic swelling ``r = alpha0 R`` with ``mu (alpha0^2 - 1)/alpha0^3 +
lam (alpha0^3 - 1) = pi_a + psi_a``.

Discretisation (finite volumes on the material grid)
----------------------------------------------------
``N`` material cells ``[R_{f}, R_{f+1}]`` (uniform in ``R``).  Why finite volumes rather than the
Chebyshev collocation of :mod:`continuum.cylinder`: (i) the state is the water volume of each
material shell, so total water changes only by the two boundary fluxes (the discrete balance is
exact, as in the cell network, :doc:`/theory/network`) and the osmolyte amounts likewise in the transient model; (ii) each
cell *is* a Lockhart shell exchanging water with its neighbours (the cellnet picture); (iii) there
is no axis here (``A > 0``), so the regularity advantage of ``s = (R/A)^2`` is moot, and a
second-order conservative scheme is robust under the non-smooth growth ramp.  Design order: 2.

* State: cell volumes ``V_i = (r_{f+1}^3 - r_f^3)/3`` (per steradian), ``ln gamma_r``,
  ``ln gamma_theta`` per cell, cumulative water in/out flows and osmolyte inflow (and the cell
  osmolyte amounts ``n_i`` in the transient model).  ``a`` is algebraic: ``r_f^3 = a^3 + 3
  sum_{j<f} V_j`` and Newton (complex-step derivative) on the traction constraint
  ``sum_i 2 (t_theta - t_r)_i ln(r_{f+1}/r_f) = 0``.
* Cell stretches ``alpha_r = (r_{f+1} - r_f)/(h gamma_r)``, ``alpha_theta = r_c/(R_c gamma_theta)``
  with ``r_c`` the mean of the face radii (homogeneous deformations are exact);
  ``p_i = t_r,i - T_r(r_c)`` with ``T_r`` integrated exactly in ``ln r`` per half cell.
* Fluxes with the exact spherical conductances ``1/(1/r_1 - 1/r_2)`` (so ``psi = c1 + c2/r`` is
  reproduced exactly): inner face to the Dirichlet value at ``a``, outer face in series with
  ``1/(b^2 k_b)``.  ``dV_i/dt = q_i - q_{i+1}``.
* Quasi-steady osmolytes: ``r_f^2 (pi~_f v_f - D dpi/dr) = M`` at every face (centred
  ``pi~``), ``M = b^2 (db/dt) pi_{N-1}``, with ``r_f^2 v_f = a^2 da/dt + sum_{j<f} dV_j/dt`` and
  ``da/dt`` from differentiating the traction constraint along the flow (exact gradient by
  complex step).  The velocity depends on ``pi`` through ``psi``: the small quadratic system is
  solved by Newton at every right-hand-side call.
* Time (``method="rodas4"``, the default): the index-1 DAE of :mod:`continuum._sphere_kernels`
  on cellnet's compiled Rodas4 loop. The constraints are algebraic unknowns instead of
  nested solves: ``a`` with the traction constraint, ``da/dt`` with that constraint
  differentiated along the flow (``sum_f dG/dr_f v_f + sum_i dG/dln gamma_i g_i = 0``,
  linear in ``da/dt`` with coefficient ``dG/da``), and the quasi-steady ``pi_i, M`` with
  their face balances; the algebraic block is regular (index 1). Jacobian by the complex
  step of the compiled right-hand side, water closed by the loop's ledger to round-off.
  The former path (``method="nested"``): scipy ``solve_ivp`` (BDF, implicit, adaptive) on
  the ODE with the Newton solves inside the right-hand side; BDF keeps the linear water
  invariant ``sum V_i - W_in + W_out`` to round-off.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from cellnet.numerics.validation import nonnegative as _nonneg
from cellnet.numerics.validation import nonnegative_or_inf as _nonneg_or_inf
from cellnet.numerics.validation import positive as _positive
from cellnet.numerics.validation import positive_or_inf as _positive_or_inf
from cellnet.numerics.validation import scalar as _finite

__all__ = ["Sphere", "SphereResult", "SphereSteady", "uniform_swelling",
           "quasi_steady_osmolytes", "quasi_steady_osmolytes_homogeneous",
           "flow_through_potential"]


# --------------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------------

def _grid_size(value):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"N must be an integer >= 4, got {value!r}")
    if value < 4:
        raise ValueError(f"N must be an integer >= 4, got {value}")
    return int(value)


# --------------------------------------------------------------------------------------------
# closed forms
# --------------------------------------------------------------------------------------------

def neo_hookean_stress(alpha_i, J, mu=1.0, lam=1.0):
    """Partial (solid) Cauchy stress ``t_i = mu (alpha_i^2 - 1)/J + lam (J - 1)`` (units ``mu``)."""
    return mu * (alpha_i * alpha_i - 1.0) / J + lam * (J - 1.0)


def uniform_swelling(p, mu=1.0, lam=1.0):
    """Stretch ``alpha0`` of a free, ungrown shell under uniform turgor ``p`` (units ``mu``).

    Uniform ``p`` with ``t_r = t_theta = p`` satisfies equilibrium and both traction conditions,
    so the deformation is the homogeneous ``r = alpha0 R`` with
    ``mu (alpha0^2 - 1)/alpha0^3 + lam (alpha0^3 - 1) = p``.
    """
    from scipy.optimize import brentq
    p = _finite("p", p)
    f = lambda x: neo_hookean_stress(x, x ** 3, mu, lam) - p   # noqa: E731
    lo, hi = 0.05, 1.0
    while f(hi) < 0:
        hi *= 2.0
        if hi > 1e6:
            raise ValueError(f"no uniform swelling for p = {p}")
    while f(lo) > 0:
        lo *= 0.5
        if lo < 1e-12:
            raise ValueError(f"no uniform swelling for p = {p}")
    return brentq(f, lo, hi, xtol=1e-15, rtol=1e-15)


def flow_through_potential(r, a, b, *, psi_a, psi_ev, k_b):
    """Steady water potential in a non-growing shell (``v = 0``): ``r^2 psi_r = C``.

    ``psi = psi_a + C (1/a - 1/r)``, ``C = k_b (psi_ev - psi_a)/(1/b^2 + k_b (1/a - 1/b))``
    (``k_b = inf``: ``psi(b) = psi_ev``).  ``a, b`` are the *current* radii.  Returns ``(psi, C)``;
    the outward relative flux is ``-r^2 psi_r = -C`` per steradian, so ``-4 pi C`` is the steady
    flow through the shell (inflow at ``a`` = outflow at ``b``).
    """
    r = np.asarray(r, dtype=float)
    if math.isinf(k_b):
        C = (psi_ev - psi_a) / (1.0 / a - 1.0 / b)
    else:
        C = k_b * (psi_ev - psi_a) / (1.0 / b ** 2 + k_b * (1.0 / a - 1.0 / b))
    return psi_a + C * (1.0 / a - 1.0 / r), C


def quasi_steady_osmolytes_homogeneous(r, a, b, *, g, D, pi_a):
    """Closed-form quasi-steady osmotic pressure for the homogeneous expansion ``v = g r``.

    Solves ``r^2 (pi v - D pi_r) = M``, ``pi(a) = pi_a``, ``pi_r(b) = 0`` (so ``M = g b^3 pi_b``):
    with ``kappa = g/(2 D)``, ``Phi = kappa (r^2 - a^2)`` and
    ``int e^{-kappa s^2} s^-2 ds = -e^{-kappa s^2}/s - sqrt(pi kappa) erf(sqrt(kappa) s)``.
    Returns ``(pi(r), M)``.  ``g > 0`` required (``g = 0`` gives ``pi = pi_a``).
    """
    from scipy.special import erf
    r = np.asarray(r, dtype=float)
    if g == 0:
        return np.full_like(r, pi_a), 0.0
    kap = g / (2.0 * D)
    sk = math.sqrt(kap)

    def H(s):
        return -np.exp(-kap * s * s) / s - math.sqrt(math.pi * kap) * erf(sk * s)

    def I(s):   # int_a^s exp(-Phi) s^-2 ds
        return np.exp(kap * a * a) * (H(s) - H(a))

    Phib = kap * (b * b - a * a)
    pib = math.exp(Phib) * pi_a / (1.0 + math.exp(Phib) * g * b ** 3 * float(I(b)) / D)
    M = g * b ** 3 * pib
    Phi = kap * (r * r - a * a)
    return np.exp(Phi) * (pi_a - M / D * I(r)), M


def _qs_matrices(rf, rc, D):
    """Diffusive conductances ``D kappa_f`` at faces 0..N-1 (face 0 to the Dirichlet value)."""
    kap = np.empty(rc.size)
    kap[0] = 1.0 / (1.0 / rf[0] - 1.0 / rc[0])
    kap[1:] = 1.0 / (1.0 / rc[:-1] - 1.0 / rc[1:])
    return D * kap


def quasi_steady_osmolytes(rf, rc, u, *, D, pi_a):
    """Discrete quasi-steady osmolytes for a *given* velocity field (finite volumes).

    Parameters
    ----------
    rf : (N+1,) current face radii ``a = rf[0] < ... < rf[N] = b``.
    rc : (N,) cell-centre radii.
    u : (N+1,) ``r_f^2 v_f`` at the faces (``v`` the solid velocity; ``u[N] = b^2 db/dt``).
    D, pi_a : diffusivity (``L_h^2/tau``) and the inner Dirichlet value (``mu``).

    Returns ``(pi (N,), M)`` solving ``u_f pi~_f - D kappa_f (pi_f - pi_{f-1}) = M`` for
    ``f < N`` (``pi~`` centred, ``pi_{-1} = pi~_0 = pi_a``) and ``M = u_N pi_{N-1}``
    (``pi_r(b) = 0``).  Second order in the cell size.
    """
    Dk = _qs_matrices(rf, rc, D)
    n = rc.size
    c = np.empty(n)
    d = np.empty(n)
    c[0] = pi_a * (1.0 + u[0] / Dk[0])
    d[0] = -1.0 / Dk[0]
    for f in range(1, n):
        den = 0.5 * u[f] - Dk[f]
        num = 0.5 * u[f] + Dk[f]
        c[f] = -num * c[f - 1] / den
        d[f] = (1.0 - num * d[f - 1]) / den
    M = u[n] * c[-1] / (1.0 - u[n] * d[-1])
    return c + d * M, M


# --------------------------------------------------------------------------------------------
# the discrete model
# --------------------------------------------------------------------------------------------

def _mechanics(a, V, lgr, lgt, Rf, Rc, h, mu, lam):
    """Geometry, stretches, stresses and the traction residual ``T_r(b)``.

    Works on batches (leading axis) and on complex input (complex-step derivatives).
    """
    a = np.asarray(a)
    a3 = (a * a * a)[..., None]
    r3 = np.concatenate([a3, a3 + 3.0 * np.cumsum(V, axis=-1)], axis=-1)
    rf = r3 ** (1.0 / 3.0)
    rc = 0.5 * (rf[..., 1:] + rf[..., :-1])
    ar = (rf[..., 1:] - rf[..., :-1]) / (h * np.exp(lgr))
    at = rc / (Rc * np.exp(lgt))
    J = ar * at * at
    tr = neo_hookean_stress(ar, J, mu, lam)
    tt = neo_hookean_stress(at, J, mu, lam)
    d = mu * (at * at - ar * ar) / J          # t_theta - t_r (lam part cancels)
    inc = 2.0 * d * np.log(rf[..., 1:] / rf[..., :-1])
    Trf = np.concatenate([np.zeros_like(a3), np.cumsum(inc, axis=-1)], axis=-1)
    Trc = Trf[..., :-1] + 2.0 * d * np.log(rc / rf[..., :-1])
    p = tr - Trc
    return dict(rf=rf, rc=rc, ar=ar, at=at, J=J, tr=tr, tt=tt, Trc=Trc, Trf=Trf, p=p,
                G=Trf[..., -1])


class _Model:
    def __init__(self, sph, N):
        self.s = sph
        self.N = N
        self.Rf = np.linspace(sph.A, sph.B, N + 1)
        self.Rc = 0.5 * (self.Rf[1:] + self.Rf[:-1])
        self.h = (sph.B - sph.A) / N
        self.a_last = None
        self.pi_last = None
        self.transient = sph.osmolytes == "transient"
        self.grow = not (math.isinf(sph.tau_r) and math.isinf(sph.tau_theta))

    # ------------------------------------------------------------ layout of the state
    def unpack(self, y):
        N = self.N
        V = y[:N]
        lgr = y[N:2 * N]
        lgt = y[2 * N:3 * N]
        n_os = y[3 * N + 3:4 * N + 3] if self.transient else None
        return V, lgr, lgt, n_os

    def mech(self, a, V, lgr, lgt):
        s = self.s
        with np.errstate(all="ignore"):
            return _mechanics(a, V, lgr, lgt, self.Rf, self.Rc, self.h, s.mu, s.lam)

    def solve_a(self, V, lgr, lgt):
        """Inner radius from the traction constraint (Newton, complex-step derivative)."""
        if self.a_last is not None:
            a, m = self._newton_a(self.a_last, V, lgr, lgt)
            if m is not None:
                return a, m
        # fallback: the first shell homogeneously stretched
        Rf = self.Rf
        al = (3.0 * V[0] / (Rf[1] ** 3 - Rf[0] ** 3)) ** (1.0 / 3.0)
        return self._newton_a(al * Rf[0] * np.exp(lgt[0]), V, lgr, lgt)

    def _newton_a(self, a, V, lgr, lgt):
        hc = 1e-30
        for _ in range(60):
            m = self.mech(a + 1j * hc * a, V, lgr, lgt)
            G = m["G"].real
            dG = m["G"].imag / (hc * a)
            if not (math.isfinite(G) and math.isfinite(dG)) or dG == 0.0:
                return np.nan, None
            da = -G / dG
            while a + da <= 0.0:
                da *= 0.5
            a = a + da
            if abs(da) <= 1e-15 * a:
                break
        else:
            return np.nan, None
        m = self.mech(a, V, lgr, lgt)
        if not (np.isfinite(m["G"]) and abs(m["G"]) < 1e-9 * max(1.0, np.max(np.abs(m["tr"])))):
            return np.nan, None
        self.a_last = a
        return a, m

    def growth_rates(self, m):
        s = self.s
        a2 = s.alpha_star ** 2
        gr = 0.0 if math.isinf(s.tau_r) else np.maximum(m["ar"] ** 2 - a2, 0.0) / (2 * s.tau_r)
        gt = (0.0 if math.isinf(s.tau_theta)
              else np.maximum(m["at"] ** 2 - a2, 0.0) / (2 * s.tau_theta))
        return np.broadcast_to(gr, (self.N,)).copy(), np.broadcast_to(gt, (self.N,)).copy()

    def water_fluxes(self, m, pi):
        """Outward water flows ``q_f`` (per steradian) at faces 0..N and their pi-Jacobian."""
        s, N = self.s, self.N
        rf, rc = m["rf"], m["rc"]
        psi = m["p"] - pi
        kap = np.empty(N + 1)
        kap[0] = 1.0 / (1.0 / rf[0] - 1.0 / rc[0])
        kap[1:N] = 1.0 / (1.0 / rc[:-1] - 1.0 / rc[1:])
        b = rf[-1]
        res_b = (1.0 / rc[-1] - 1.0 / b) + (1.0 / (b * b * s.k_b) if s.k_b > 0 else math.inf)
        kap[N] = 1.0 / res_b
        q = np.empty(N + 1)
        q[0] = -kap[0] * (psi[0] - s.psi_a)
        q[1:N] = -kap[1:N] * (psi[1:] - psi[:-1])
        q[N] = kap[N] * (psi[-1] - s.psi_ev) if s.k_b > 0 else 0.0
        return q, kap

    # ------------------------------------------------------------ right-hand side
    def evaluate(self, y, need_velocity=False):
        """All fields and rates at state ``y``.  Returns a dict (``ok`` False on failure)."""
        s, N = self.s, self.N
        V, lgr, lgt, n_os = self.unpack(y)
        a, m = self.solve_a(V, lgr, lgt)
        if m is None:
            return dict(ok=False)
        gr, gt = self.growth_rates(m)
        out = dict(ok=True, a=a, m=m, gr=gr, gt=gt)
        if self.transient:
            pi = n_os / V
            q, kap = self.water_fluxes(m, pi)
            out.update(pi=pi, q=q, Vdot=q[:-1] - q[1:])
            if need_velocity:
                out["u"] = self._velocity(a, V, lgr, lgt, out["Vdot"], gr, gt)
        else:
            self._quasi_steady(out, V, lgr, lgt)
        pi = out["pi"]
        Dk = _qs_matrices(m["rf"], m["rc"], s.D)
        j = np.zeros(N + 1)                   # diffusive osmolyte flows relative to the solid
        j[0] = -Dk[0] * (pi[0] - s.pi_a)
        j[1:N] = -Dk[1:] * (pi[1:] - pi[:-1])
        out["j"] = j
        return out

    def _grad_G(self, a, V, lgr, lgt):
        """Exact gradient of the traction residual w.r.t. (a, V, ln gamma_r, ln gamma_theta)."""
        N = self.N
        hc = 1e-30
        E = 1j * hc * np.eye(N)
        Z = np.zeros((N, N))
        aa = np.concatenate([[a + 1j * hc * a], np.full(3 * N, a)])
        VV = np.vstack([V[None, :], V + E, V + Z, V + Z])
        RR = np.vstack([lgr[None, :], lgr + Z, lgr + E, lgr + Z])
        TT = np.vstack([lgt[None, :], lgt + Z, lgt + Z, lgt + E])
        G = self.mech(aa, VV, RR, TT)["G"].imag / hc
        G[0] /= a
        return G[0], G[1:N + 1], G[N + 1:2 * N + 1], G[2 * N + 1:]

    def _velocity(self, a, V, lgr, lgt, Vdot, gr, gt):
        Ga, GV, Gr, Gt = self._grad_G(a, V, lgr, lgt)
        adot = -(GV @ Vdot + Gr @ gr + Gt @ gt) / Ga
        return a * a * adot + np.concatenate([[0.0], np.cumsum(Vdot)])

    def _quasi_steady(self, out, V, lgr, lgt):
        s, N = self.s, self.N
        a, m, gr, gt = out["a"], out["m"], out["gr"], out["gt"]
        rf, rc = m["rf"], m["rc"]
        Ga, GV, Gr, Gt = self._grad_G(a, V, lgr, lgt)
        # q = q0 + Q pi ; Vdot = Dm q ; u = a^2 adot + L Vdot, adot = -(GV Vdot + c)/Ga
        q0, kap = self.water_fluxes(m, np.zeros(N))
        Q = np.zeros((N + 1, N))
        idx = np.arange(N)
        Q[idx, idx] += kap[:N]
        Q[idx[1:], idx[:-1]] -= kap[1:N]
        if s.k_b > 0:
            Q[N, N - 1] = -kap[N]
        Vd0 = q0[:-1] - q0[1:]
        VdQ = Q[:-1] - Q[1:]
        cgrow = Gr @ gr + Gt @ gt
        L = np.tril(np.ones((N + 1, N)), -1)
        u0 = -a * a * (GV @ Vd0 + cgrow) / Ga + L @ Vd0
        U = -a * a * np.outer(np.ones(N + 1), GV @ VdQ) / Ga + L @ VdQ
        Dk = _qs_matrices(rf, rc, s.D)
        pi = self.pi_last if (self.pi_last is not None and self.pi_last.size == N) else None
        if pi is None:
            pi = np.full(N, s.pi_a)
        Mv = (u0 + U @ pi)[N] * pi[-1]
        x = np.concatenate([pi, [Mv]])
        ok = False
        for _ in range(30):
            pi, Mv = x[:N], x[N]
            u = u0 + U @ pi
            pt = np.empty(N)                   # face values pi~ at faces 0..N-1
            pt[0] = s.pi_a
            pt[1:] = 0.5 * (pi[1:] + pi[:-1])
            prev = np.concatenate([[s.pi_a], pi[:-1]])
            r = np.empty(N + 1)
            r[:N] = u[:N] * pt - Dk * (pi - prev) - Mv
            r[N] = Mv - u[N] * pi[-1]
            Jm = np.zeros((N + 1, N + 1))
            Jm[:N, :N] = U[:N] * pt[:, None]
            Jm[idx[1:], idx[1:]] += 0.5 * u[1:N]
            Jm[idx[1:], idx[:-1]] += 0.5 * u[1:N]
            Jm[idx, idx] -= Dk
            Jm[idx[1:], idx[:-1]] += Dk[1:]
            Jm[:N, N] = -1.0
            Jm[N, :N] = -U[N] * pi[-1]
            Jm[N, N - 1] -= u[N]
            Jm[N, N] = 1.0
            dx = np.linalg.solve(Jm, -r)
            x = x + dx
            if np.max(np.abs(dx[:N])) <= 1e-14 * max(abs(s.pi_a), np.max(np.abs(x[:N])), 1e-300):
                ok = True
                break
        if not ok and not np.all(np.isfinite(x)):
            out["ok"] = False
        pi = x[:N]
        self.pi_last = pi.copy()
        q = q0 + Q @ pi
        out.update(pi=pi, q=q, Vdot=q[:-1] - q[1:], u=u0 + U @ pi, M=x[N])

    def rhs(self, t, y):
        e = self.evaluate(y)
        if not e["ok"]:
            return np.full_like(y, np.nan)
        parts = [e["Vdot"], e["gr"], e["gt"], [e["q"][0], e["q"][-1], e["j"][0]]]
        if self.transient:
            parts.append(e["j"][:-1] - e["j"][1:])
        return np.concatenate(parts)


# --------------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------------

@dataclasses.dataclass
class SphereSteady:
    """Elastic (no-growth, ``gamma = 1``) steady state of the shell.  Nondimensional units.

    Attributes
    ----------
    R, r : (N,) material and current cell-centre radii; ``R_faces, r_faces`` (N+1,).
    p, pi, psi, t_r, t_theta, T_r, T_theta, alpha_r, alpha_theta : (N,) at cell centres.
    inner_radius, outer_radius : ``a, b``; volume : ``4 pi (b^3 - a^3)/3``.
    flow : steady outward water flow (``= inflow at a``), ``L_h^3/tau``.
    """

    R: np.ndarray
    R_faces: np.ndarray
    r: np.ndarray
    r_faces: np.ndarray
    p: np.ndarray
    pi: np.ndarray
    psi: np.ndarray
    t_r: np.ndarray
    t_theta: np.ndarray
    T_r: np.ndarray
    T_theta: np.ndarray
    alpha_r: np.ndarray
    alpha_theta: np.ndarray
    inner_radius: float
    outer_radius: float
    volume: float
    flow: float
    state: np.ndarray


class _StepWatch:
    """The ``solve_ivp`` event of a sphere run: the progress report and the callbacks'
    pauses at every accepted step, and the callbacks at the output times afterwards.

    The event never changes sign (so the integration is the same as without it) unless a
    callback raised: from then on it is negative after the last good time, a terminal
    event, and the integration stops there.
    """

    def __init__(self, report, callbacks):
        self.report, self.callbacks = report, callbacks
        self.failure, self.t_ok = None, -np.inf

    def __bool__(self):
        return bool(self.report) or bool(self.callbacks)

    def event(self):
        from cellnet.numerics import trackers

        def watch(t, y):
            if self.failure is not None:
                return 1.0 if t <= self.t_ok else -1.0
            self.report(t)
            exc = trackers.notify(self.callbacks, t, {"kind": "pause", "y": y})
            if exc is None:
                self.t_ok = t
                return 1.0
            self.failure = (exc, t)
            if self.t_ok == -np.inf:  # the first call: let the event change sign after it
                self.t_ok = t
                return 1.0
            return -1.0
        watch.terminal = bool(self.callbacks)
        return watch

    def outputs(self, result):
        """Call the callbacks at the output times of ``result``; raise the
        :class:`cellnet.IntegrationError` of a callback that raised (here or at a pause)."""
        from cellnet.numerics import trackers

        for i, t in enumerate(result.t if self.callbacks else ()):
            state = {"kind": "output", **{k: getattr(result, k)[i] for k in _TIME_FIRST}}
            exc = trackers.notify(self.callbacks, float(t), state)
            if exc is not None:
                raise trackers.stopped(exc, float(t), _first_rows(result, i + 1)) from exc
        if self.failure is not None:
            exc, t = self.failure
            raise trackers.stopped(exc, float(t), result) from exc
        return result


_TIME_FIRST = ("r", "r_faces", "p", "pi", "psi", "t_r", "t_theta", "T_r", "T_theta",
               "alpha_r", "alpha_theta", "gamma_r", "gamma_theta", "inner_radius",
               "outer_radius", "volume", "water_in", "water_out", "osmolytes", "osmolyte_in")


def _first_rows(result, n):
    """``result`` cut to its first ``n`` output times."""
    return dataclasses.replace(result, t=result.t[:n],
                               **{k: getattr(result, k)[:n] for k in _TIME_FIRST})


@dataclasses.dataclass
class SphereResult:
    """Time-dependent hollow sphere.  Arrays are time-first ``(n_t, N)`` at cell centres.

    Attributes
    ----------
    t : (n_t,) times (``tau``).
    R : (N,) material (reference) cell-centre radii, inner to outer (``L_h``); ``R_faces`` (N+1,).
    r : current cell-centre radii; ``r_faces`` (n_t, N+1).
    p, pi, psi : turgor, osmotic pressure, water potential (``mu``).
    t_r, t_theta : partial (solid) stresses; ``T_r, T_theta`` total stresses ``t - p`` (``mu``).
    alpha_r, alpha_theta, gamma_r, gamma_theta : elastic and growth stretches.
    inner_radius, outer_radius : ``a(t), b(t)`` (``L_h``); ``volume`` : ``4 pi (b^3 - a^3)/3``,
      the water (= tissue) volume (``L_h^3``).
    water_in, water_out : cumulative water inflow at ``a`` and outflow at ``b`` (``L_h^3``).
    osmolytes : osmolyte amount ``int pi dV`` (``mu L_h^3``); ``osmolyte_in`` its cumulative
      diffusive inflow through the inner face.
    stats : solver statistics.
    """

    t: np.ndarray
    R: np.ndarray
    R_faces: np.ndarray
    r: np.ndarray
    r_faces: np.ndarray
    p: np.ndarray
    pi: np.ndarray
    psi: np.ndarray
    t_r: np.ndarray
    t_theta: np.ndarray
    T_r: np.ndarray
    T_theta: np.ndarray
    alpha_r: np.ndarray
    alpha_theta: np.ndarray
    gamma_r: np.ndarray
    gamma_theta: np.ndarray
    inner_radius: np.ndarray
    outer_radius: np.ndarray
    volume: np.ndarray
    water_in: np.ndarray
    water_out: np.ndarray
    osmolytes: np.ndarray
    osmolyte_in: np.ndarray
    stats: dict

    @property
    def outer_pressure(self):
        """Turgor in the outermost cell (``mu``), the quantity plotted in Fig. 8(b)."""
        return self.p[:, -1]

    def water_balance_error(self):
        """``max_t |W(t) - W(0) - (W_in - W_out)| / W(0)``.

        ``W = 4 pi (b^3 - a^3)/3`` from the geometry; the face flows are integrated as part
        of the state, so this measures the conservation of the scheme (round-off with BDF on
        the former path; on the DAE path the flows' two never-decreasing parts, whose
        difference the stages keep to round-off). The DAE path also reports the loop's own
        ledger, ``stats["water_balance_error"]``.
        """
        W = self.volume
        return float(np.max(np.abs(W - W[0] - (self.water_in - self.water_out))) / W[0])

    def osmolyte_balance_error(self):
        """``max_t |N(t) - N(0) - N_in(t)| / max N``.

        Transient model: round-off (exact discrete conservation).  Quasi-steady model (the
        paper's): this is the quasi-steady defect ``int int (d pi/dt)|_r dV dt`` plus the
        O(h^2) quadrature of ``N``; it vanishes as ``(b - a)^2/D -> 0``.
        """
        N = self.osmolytes
        return float(np.max(np.abs(N - N[0] - self.osmolyte_in)) / np.max(np.abs(N)))


#: The methods of :meth:`Sphere.simulate`: the DAE on the Rodas4 loop, the former nested
#: path (= "BDF") and its other scipy integrators.
SIMULATE_METHODS = ("rodas4", "nested", "BDF", "Radau", "LSODA")


# --------------------------------------------------------------------------------------------
# public class
# --------------------------------------------------------------------------------------------

class Sphere:
    """Growing hollow sphere with osmolyte transport (paper Sec. 5), nondimensional units.

    Parameters
    ----------
    A, B : float
        Inner and outer radii of the reference (initial, ungrown) configuration, ``0 < A < B``
        (``L_h``).  Fig. 8: ``A = 0.03``, ``B = 0.1``.
    pi_a : float
        Osmotic pressure imposed at the inner face (``mu``).  Fig. 8: 0.2.
    psi_a : float
        Water potential of the inner source (``mu``); not given in the paper (we take 0), so
        ``p(a) = pi_a + psi_a``.
    k_b : float
        Outer-face conductivity in ``psi_r(b) = k_b (psi_ev - psi_b)`` (``1/L_h``); ``0``: sealed,
        ``inf``: ``psi(b) = psi_ev``.  Fig. 8: 0.5.
    psi_ev : float
        Water potential of the outside (evaporative demand) (``mu``).  Fig. 8: 0.
    alpha_star : float
        Growth threshold stretch.  Fig. 8: 1.
    mu, lam : float
        Lame coefficients of the neo-Hookean walls (``mu``; ``mu = 1`` in the paper's scaling).
        Fig. 8: ``lam = 1``.
    D : float
        Osmolyte diffusivity in the solid (``L_h^2/tau``; the caption's ``D_os v_o = 1``).
    tau_r, tau_theta : float
        Radial and hoop growth times (``tau``; the paper: 1 and 1).  ``inf`` switches off.
    osmolytes : {"quasi-steady", "transient"}
        The paper's quasi-steady osmolyte balance (default) or the full transient one.
    """

    def __init__(self, A, B, *, pi_a=0.2, psi_a=0.0, k_b=0.5, psi_ev=0.0, alpha_star=1.0,
                 mu=1.0, lam=1.0, D=1.0, tau_r=1.0, tau_theta=1.0, osmolytes="quasi-steady"):
        self.A = _positive("A", A)
        self.B = _positive("B", B)
        if not self.B > self.A:
            raise ValueError(f"B must be > A (outer radius > inner radius), got A={A}, B={B}")
        self.pi_a = _nonneg("pi_a", pi_a)
        self.psi_a = _finite("psi_a", psi_a)
        self.k_b = _nonneg_or_inf("k_b", k_b)
        self.psi_ev = _finite("psi_ev", psi_ev)
        self.alpha_star = _positive("alpha_star", alpha_star)
        self.mu = _positive("mu", mu)
        self.lam = _nonneg("lam", lam)
        self.D = _positive("D", D)
        self.tau_r = _positive_or_inf("tau_r", tau_r)
        self.tau_theta = _positive_or_inf("tau_theta", tau_theta)
        if osmolytes not in ("quasi-steady", "transient"):
            raise ValueError(f"osmolytes must be 'quasi-steady' or 'transient', got {osmolytes!r}")
        self.osmolytes = osmolytes

    @property
    def params(self):
        return dict(pi_a=self.pi_a, psi_a=self.psi_a, k_b=self.k_b, psi_ev=self.psi_ev,
                    alpha_star=self.alpha_star, mu=self.mu, lam=self.lam, D=self.D,
                    tau_r=self.tau_r, tau_theta=self.tau_theta, osmolytes=self.osmolytes)

    def __repr__(self):
        kw = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"Sphere(A={self.A}, B={self.B}, {kw})"

    # ------------------------------------------------------------------ helpers
    def _frozen(self):
        q = self.params
        # no solid motion: pi = pi_a exactly, cheapest through the transient closure
        q.update(tau_r=math.inf, tau_theta=math.inf, osmolytes="transient")
        return Sphere(self.A, self.B, **q)

    def _uniform_state(self, m):
        alpha0 = uniform_swelling(self.pi_a + self.psi_a, self.mu, self.lam)
        V = alpha0 ** 3 * (m.Rf[1:] ** 3 - m.Rf[:-1] ** 3) / 3.0
        m.a_last = alpha0 * self.A
        return self._state(m, V)

    def _state(self, m, V):
        N = m.N
        parts = [V, np.zeros(N), np.zeros(N), np.zeros(3)]
        if m.transient:
            parts.append(self.pi_a * V)
        return np.concatenate(parts)

    # ------------------------------------------------------------------ elastic steady state
    def elastic_steady(self, *, N=64):
        """Steady state of the *ungrown* shell (``gamma = 1``) with the water supply.

        Finite-volume Newton solve of ``dV_i/dt = 0`` (all face flows equal) with the traction
        constraint; ``pi = pi_a`` (no solid motion).  Returns :class:`SphereSteady`.
        """
        N = _grid_size(N)
        fr = self._frozen()
        m = _Model(fr, N)
        y = fr._uniform_state(m)
        x = np.log(y[:N])
        scale = 1e-7

        def F(lx):
            yy = y.copy()
            yy[:N] = np.exp(lx)
            yy[3 * N + 3:] = self.pi_a * yy[:N]
            e = m.evaluate(yy)
            if not e["ok"]:
                return None, None
            # residual in pressure units: dV/dt over the conductance of the cell's faces
            q, kap = m.water_fluxes(e["m"], e["pi"])
            return e["Vdot"] / (kap[:-1] + kap[1:]), e

        f, e = F(x)
        if f is None:
            raise RuntimeError(
                f"Sphere.elastic_steady: the quasi-steady osmolyte profile of the uniform "
                f"starting state (A={self.A}, B={self.B}, D={self.D}, N={N}) did not solve "
                "(non-finite); the shell is too thin or too thick for this grid: change N "
                "or the radii")
        for it in range(50):
            nf = np.max(np.abs(f))
            if nf < 1e-13 * max(1.0, abs(self.pi_a + self.psi_a), abs(self.psi_ev)):
                break
            Jm = np.empty((N, N))
            for k in range(N):
                xk = x.copy()
                xk[k] += scale
                fk, _ = F(xk)
                if fk is None:
                    raise RuntimeError(f"Sphere.elastic_steady: Newton iteration {it} left "
                                       "the states the model can evaluate (non-finite "
                                       "osmolyte profile)")
                Jm[:, k] = (fk - f) / scale
            dx = np.linalg.solve(Jm, -f)
            lam_ = 1.0
            while True:
                fn, en = F(x + lam_ * dx)
                if fn is not None and np.max(np.abs(fn)) < (1 - 1e-4 * lam_) * nf:
                    break
                lam_ *= 0.5
                if lam_ < 1e-8:
                    if nf < 1e-10:      # round-off floor
                        break
                    raise RuntimeError("elastic_steady: Newton failed")
            if lam_ < 1e-8:
                break
            x, f, e = x + lam_ * dx, fn, en
            if np.max(np.abs(lam_ * dx)) < 1e-14:
                break
        yy = y.copy()
        yy[:N] = np.exp(x)
        yy[3 * N + 3:] = self.pi_a * yy[:N]
        e = m.evaluate(yy)
        mm = e["m"]
        a, b = float(mm["rf"][0]), float(mm["rf"][-1])
        return SphereSteady(
            R=m.Rc.copy(), R_faces=m.Rf.copy(), r=mm["rc"], r_faces=mm["rf"], p=mm["p"],
            pi=e["pi"], psi=mm["p"] - e["pi"], t_r=mm["tr"], t_theta=mm["tt"],
            T_r=mm["tr"] - mm["p"], T_theta=mm["tt"] - mm["p"], alpha_r=mm["ar"],
            alpha_theta=mm["at"], inner_radius=a, outer_radius=b,
            volume=4.0 * np.pi * (b ** 3 - a ** 3) / 3.0, flow=float(4 * np.pi * e["q"][-1]),
            state=yy)

    # ------------------------------------------------------------------ dynamics
    def simulate(self, t_span, *, t_eval=None, rtol=1e-6, atol=None, N=32, initial="elastic",
                 method="rodas4", fixed_step=None, max_steps=1_000_000, progress=None,
                 callbacks=None):
        """Grow the shell (Fig. 8(b)).

        ``method="rodas4"`` (default) integrates the finite-volume model as an index-1 DAE
        ``M y' = f(y)`` on cellnet's compiled Rodas4 loop (:mod:`continuum._sphere_kernels`):
        differential unknowns the cell water volumes ``V_i``, the growth stretches and the
        face flows' accumulators; algebraic unknowns the inner radius ``a`` (equation: the
        traction constraint ``T_r(b) = 0``) and, with quasi-steady osmolytes, its rate
        ``da/dt`` (equation: ``d T_r(b)/dt = 0`` along the flow, linear in ``da/dt`` with
        the coefficient ``dT_r(b)/da != 0``), the cell osmotic pressures ``pi_i`` and the
        osmolyte flow ``M`` (the quasi-steady balance at every face and
        ``M = b^2 (db/dt) pi_b``). The algebraic block is regular, so the system has index
        1; the Jacobian is the complex-step derivative of the compiled right-hand side (exact
        to round-off), the stage systems are solved by a dense LU. The water in the shell
        changes by exactly the loop's ledger (``stats["water_balance_error"]``, round-off).
        Outputs are the states at each output time, reached by stepping to it, with the
        algebraic unknowns polished by Newton. ``method="nested"`` (= ``"BDF"``),
        ``"Radau"``, ``"LSODA"``: the former path, scipy's ``solve_ivp`` on the ODE in
        ``V`` and the growth with ``a`` and the quasi-steady profile solved by Newton inside
        every right-hand side (``da/dt`` from the complex-step gradient of the constraint).

        Parameters
        ----------
        t_span : (t0, t1)
            Time interval (``tau``).
        t_eval : array_like, optional
            Output times (default: 101 uniform times).
        rtol, atol : float
            Tolerances. ``method="rodas4"``: the loop's mixed test
            ``|e_i| <= atol + rtol |y_i|`` on the scaled unknowns (cell volumes over their
            reference volumes, growth stretches, pressures plus 1: all O(1)); ``atol``
            defaults to ``1e-9``. The former path: ``solve_ivp``'s, ``atol`` defaulting to
            ``1e-3 rtol`` times the scale of each component (cell volumes, unit for the
            log-growth stretches).
        N : int
            Number of material finite-volume cells (uniform in ``R``), ``>= 4``.
        initial : {"elastic", "uniform"}
            Ungrown shell in its elastic steady state with the supply (default), or the
            uniform swelling at ``p = pi_a + psi_a`` (the same when ``psi_ev = psi_a`` or
            ``k_b = 0``).
        method : {"rodas4", "nested", "BDF", "Radau", "LSODA"}
            The DAE on the Rodas4 loop (default) or the former nested path (``"nested"``,
            the same as ``"BDF"``, or another ``solve_ivp`` implicit method).
        fixed_step : float, optional
            ``method="rodas4"`` only: steps of this size (``tau``; the last one of each
            output interval shorter) without error control, for convergence studies.
        max_steps : int
            Budget of accepted steps (``method="rodas4"``).
        progress : callable, optional
            ``progress(t)`` with the simulated time (``tau``), strictly increasing: ``t0``,
            then at every output time and pause (``method="rodas4"``) or after every accepted
            step of the integrator (the former path: an event that never fires), ending at
            ``t_span[1]``; the result is bit for bit the same as without it.
        callbacks : sequence of callable, optional
            Trackers (:mod:`cellnet.numerics.trackers`), each called as ``cb(t, state)`` at
            pauses (``kind = "pause"``, ``y`` the integrator's state vector; ``method=
            "rodas4"``: the compiled loop pauses every ``steps`` accepted steps, the smallest
            ``steps`` attribute among the callbacks, and ``state["steps"]`` counts them; the
            former path: at every accepted step) and at every output time
            (``kind = "output"``, the profiles and radii there). A callback that raises
            stops the run: :class:`cellnet.IntegrationError` with the outputs up to the last
            one before it. The result is bit for bit the same as without them.

        Returns
        -------
        SphereResult (time-first arrays, cell-centre profiles from the inner to the outer face).
            ``method="rodas4"``: ``stats`` holds the loop's counters (``steps``,
            ``rejected_steps``, ``linear_solves``, ``rhs_evaluations`` = ``nfev``,
            ``jacobian_evaluations``), ``elapsed`` (s) and ``water_balance_error``, the
            largest ``|W(t) - W(0) - exchanged(t)|/W(0)`` with ``exchanged`` the ledger's
            net inflow.

        Raises
        ------
        ValueError
            A bad argument, by name, before any work.
        cellnet.IntegrationError
            ``method="rodas4"``: the loop stopped before an output time (step size collapse,
            step budget) or Newton on the algebraic unknowns failed; ``partial`` holds the
            outputs so far.

        Warns
        -----
        cellnet.numerics.errors.ConservationWarning
            ``method="rodas4"``: the water ledger is off by more than ``1e-9`` of the water
            (a stage solve lost accuracy).
        """
        from scipy.integrate import solve_ivp

        from cellnet.numerics import trackers

        from continuum.rod import Progress

        watch = _StepWatch(Progress(progress), trackers.checked_callbacks(callbacks))
        N = _grid_size(N)
        try:
            t0, t1 = (float(v) for v in t_span)
        except (TypeError, ValueError):
            raise ValueError(f"t_span must be a pair (t0, t1), got {t_span!r}") from None
        if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
            raise ValueError(f"t_span must be finite and increasing, got {t_span!r}")
        rtol = _positive("rtol", rtol)
        if initial not in ("elastic", "uniform"):
            raise ValueError(f"initial must be 'elastic' or 'uniform', got {initial!r}")
        if method not in SIMULATE_METHODS:
            raise ValueError(f"method must be one of {', '.join(map(repr, SIMULATE_METHODS))}"
                             f", got {method!r}")
        if fixed_step is not None and method != "rodas4":
            raise ValueError(f"fixed_step: only with method='rodas4', not {method!r}")
        if fixed_step is not None:
            fixed_step = _positive("fixed_step", fixed_step)
        if isinstance(max_steps, (bool, np.bool_)) or not isinstance(
                max_steps, (int, np.integer)) or max_steps < 1:
            raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")
        if t_eval is None:
            t_eval = np.linspace(t0, t1, 101)
        else:
            t_eval = np.asarray(t_eval, dtype=float)
            if t_eval.ndim != 1 or np.any(np.diff(t_eval) <= 0) or t_eval[0] < t0 or \
                    t_eval[-1] > t1:
                raise ValueError("t_eval must be increasing and within t_span")
        if method == "rodas4":
            atol = 1e-9 if atol is None else _positive("atol", atol)
            return _simulate_rodas(self, t0, t1, t_eval, N=N, rtol=rtol, atol=atol,
                                   initial=initial, fixed_step=fixed_step,
                                   max_steps=int(max_steps), watch=watch)
        if method == "nested":
            method = "BDF"
        m = _Model(self, N)
        if initial == "elastic":
            st = self.elastic_steady(N=N)
            y0 = self._state(m, st.state[:N])
            m.a_last = st.inner_radius
        else:
            y0 = self._uniform_state(m)
        m.a0 = m.a_last
        if atol is None:
            sc = np.concatenate([np.abs(y0[:N]), np.ones(2 * N),
                                 np.full(2, y0[:N].sum()), [self.pi_a * y0[:N].sum() + 1e-300]]
                                + ([self.pi_a * np.abs(y0[:N]) + 1e-300] if m.transient else []))
            atol = 1e-3 * rtol * sc
        import time as _time
        tic = _time.perf_counter()
        sol = solve_ivp(m.rhs, (t0, t1), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol,
                        **({"events": watch.event()} if watch else {}))
        elapsed = _time.perf_counter() - tic
        if sol.status < 0:
            raise RuntimeError(f"sphere: integration failed: {sol.message}")
        return watch.outputs(self._package(m, sol, elapsed))

    def _package(self, m, sol, elapsed):
        N = m.N
        nt = sol.t.size
        keys = ("r", "p", "pi", "psi", "t_r", "t_theta", "T_r", "T_theta", "alpha_r",
                "alpha_theta", "gamma_r", "gamma_theta")
        out = {k: np.empty((nt, N)) for k in keys}
        rfs = np.empty((nt, N + 1))
        sc = {k: np.empty(nt) for k in ("inner_radius", "outer_radius", "volume", "water_in",
                                        "water_out", "osmolytes", "osmolyte_in")}
        m.pi_last = None
        m.a_last = m.a0
        for i in range(nt):
            y = sol.y[:, i]
            e = m.evaluate(y)
            if not e["ok"]:
                raise RuntimeError(f"sphere: state at t={sol.t[i]} could not be evaluated")
            mm = e["m"]
            V = y[:N]
            out["r"][i] = mm["rc"]
            rfs[i] = mm["rf"]
            out["p"][i] = mm["p"]
            out["pi"][i] = e["pi"]
            out["psi"][i] = mm["p"] - e["pi"]
            out["t_r"][i], out["t_theta"][i] = mm["tr"], mm["tt"]
            out["T_r"][i], out["T_theta"][i] = mm["tr"] - mm["p"], mm["tt"] - mm["p"]
            out["alpha_r"][i], out["alpha_theta"][i] = mm["ar"], mm["at"]
            out["gamma_r"][i], out["gamma_theta"][i] = np.exp(y[N:2 * N]), np.exp(y[2 * N:3 * N])
            a, b = mm["rf"][0], mm["rf"][-1]
            sc["inner_radius"][i], sc["outer_radius"][i] = a, b
            sc["volume"][i] = 4.0 * np.pi * (b ** 3 - a ** 3) / 3.0
            sc["water_in"][i] = 4.0 * np.pi * y[3 * N]
            sc["water_out"][i] = 4.0 * np.pi * y[3 * N + 1]
            sc["osmolyte_in"][i] = 4.0 * np.pi * y[3 * N + 2]
            sc["osmolytes"][i] = 4.0 * np.pi * float(np.sum(e["pi"] * V))
        stats = dict(N=N, nfev=sol.nfev, njev=sol.njev, nlu=sol.nlu, n_unknowns=sol.y.shape[0],
                     message=sol.message, elapsed=elapsed, osmolytes=self.osmolytes)
        return SphereResult(t=sol.t, R=m.Rc.copy(), R_faces=m.Rf.copy(), r_faces=rfs,
                            stats=stats, **out, **sc)


# --------------------------------------------------------------------------------------------
# method="rodas4": the index-1 DAE of continuum._sphere_kernels on cellnet's Rodas4 loop
# --------------------------------------------------------------------------------------------

#: Warn when the loop's water ledger is off by more than this fraction of the water.
WATER_BALANCE_WARN = 1e-9

_LOOP_STATUS = {2: "the step size fell below its floor (the stage matrix kept failing or the "
                   "error test could not be met)",
                3: "the step budget max_steps was spent",
                5: "the state left the finite floats"}


#: Scale of the rate unknowns ``da/dt`` (in ``A/tau``) and ``M`` (in ``A^3 mu/tau``), which
#: takes them out of the loop's error test (see :mod:`continuum._sphere_kernels`): measured on
#: Fig. 8(b)'s shell, N = 12, t in [0, 80], rtol 1e-8: 14 515 steps with 1e3, 5 743 with 1e4,
#: 3 785 with 1e5 at the same error; 1e4 keeps the unknowns' resolution at ~1e-11 of M.
_RATE_SCALE = 1e4


class _SphereDAE:
    """The shell's DAE on ``N`` material cells (:mod:`continuum._sphere_kernels`): grid,
    parameters, the mass matrix, the consistent algebraic state and the outputs."""

    def __init__(self, sph, N):
        from . import _sphere_kernels as SK

        self.K, self.s, self.N = SK, sph, N
        self.transient = sph.osmolytes == "transient"
        Rf = np.linspace(sph.A, sph.B, N + 1)
        Rc = 0.5 * (Rf[1:] + Rf[:-1])
        Vref = (Rf[1:] ** 3 - Rf[:-1] ** 3) / 3.0
        P = np.zeros(SK.N_P)
        inv = [0.0 if math.isinf(tau) else 1.0 / (2.0 * tau) for tau in (sph.tau_r,
                                                                            sph.tau_theta)]
        P[[SK.P_A, SK.P_H, SK.P_MU, SK.P_LAM, SK.P_ASTAR2, SK.P_D, SK.P_PIA, SK.P_PSIA,
           SK.P_PSIEV, SK.P_KB, SK.P_IR, SK.P_IT, SK.P_TRANSIENT, SK.P_W0, SK.P_RS]] = (
            sph.A, (sph.B - sph.A) / N, sph.mu, sph.lam, sph.alpha_star ** 2, sph.D,
            sph.pi_a, sph.psi_a, sph.psi_ev, sph.k_b, inv[0], inv[1], float(self.transient),
            Vref.sum(), _RATE_SCALE)
        self.Rf, self.Rc, self.Vref, self.P = Rf, Rc, Vref, P
        self.ops = (Rf, Rc, Vref, P)
        self.nv = SK.half_size(N, self.transient)
        self.n = 2 * self.nv
        self.ia = N
        self.alg = (np.array([self.ia]) if self.transient
                    else np.arange(N, 2 * N + 3))
        self.mass = np.ones(self.n)
        self.mass[self.alg] = 0.0

    def state(self, V, a):
        """The state of cell volumes ``V`` (per steradian), inner radius ``a``, ``gamma = 1``,
        no flow yet, ``pi = pi_a`` (the algebraic ones still to be made consistent)."""
        N = self.N
        y = np.ones(self.n)
        y[:N] = V / self.Vref
        y[self.ia] = a / self.s.A
        if self.transient:
            y[N + 1:2 * N + 1] = 1.0 + self.s.pi_a * y[:N]
        else:
            y[N + 2:2 * N + 2] = 1.0 + self.s.pi_a
        return y

    def rhs(self, y):
        f = np.empty(self.n)
        flux = self.K.sphere_rhs(y, *self.ops, f)
        return f, flux

    def consistent(self, y, t, where):
        """Put ``y``'s algebraic unknowns on their equations (Newton with the exact algebraic
        block, in place); returns ``(f, inflow, Jacobian)`` there."""
        a = self.alg
        y0 = y.copy()
        step = np.inf
        for _ in range(30):
            f, flux, Jm, _ = self.K.sphere_rhs_jacobian(y, *self.ops)
            r = f[a]
            Jaa = Jm[np.ix_(a, a)]
            if not (np.all(np.isfinite(r)) and np.all(np.isfinite(Jaa))):
                break
            try:
                dy = np.linalg.solve(Jaa, r)
            except np.linalg.LinAlgError:
                break
            y[a] -= dy
            prev, step = step, np.max(np.abs(dy) / np.maximum(np.abs(y[a]), 1e-300))
            # converged, or stagnating at the round-off of the rate equation (a sum of
            # terms ~ (t_theta - t_r)/r that cancel: its last steps sit at ~1e-11)
            if step < 1e-15 or (step < 1e-9 and step > 0.25 * prev):
                break
        f, flux, Jm, _ = self.K.sphere_rhs_jacobian(y, *self.ops)
        if not (np.all(np.isfinite(f)) and step < 1e-9 and np.all(y[a] > 0)):
            y[:] = y0
            raise _sphere_integration_error(
                f"Sphere.simulate: {where} at t={t:.6g}: Newton on the algebraic unknowns "
                f"(inner radius{'' if self.transient else ', its rate, the osmolytes'}) did "
                f"not converge (last relative step {step:.3g})")
        return f, flux, Jm

    def row(self, y, t, where):
        """The output fields at the state ``y`` (algebraic unknowns polished on a copy)."""
        s, N, nv = self.s, self.N, self.nv
        z = y.copy()
        self.consistent(z, t, where)
        V = z[:N] * self.Vref
        lgr, lgt = np.log(z[nv:nv + N]), np.log(z[nv + N:nv + 2 * N])
        a = s.A * z[self.ia]
        with np.errstate(all="ignore"):
            mm = _mechanics(a, V, lgr, lgt, self.Rf, self.Rc, (s.B - s.A) / N, s.mu, s.lam)
        pi = ((z[N + 1:2 * N + 1] - 1.0) / z[:N] if self.transient
              else z[N + 2:2 * N + 2] - 1.0)
        W0 = self.P[self.K.P_W0]
        acc = nv + 2 * N
        flow = [(z[acc + k] - z[acc + k + 1]) * W0 for k in (0, 2, 4)]
        return dict(mm=mm, pi=pi, V=V, gamma_r=z[nv:nv + N].copy(),
                    gamma_theta=z[nv + N:nv + 2 * N].copy(),
                    water_in=flow[0], water_out=flow[1], osmolyte_in=flow[2])


def _sphere_integration_error(message, partial=None):
    from cellnet.numerics.errors import IntegrationError

    return IntegrationError(message, partial=partial)


def _simulate_rodas(sph, t0, t1, t_eval, *, N, rtol, atol, initial, fixed_step, max_steps,
                    watch):
    """The index-1 DAE on cellnet's compiled Rodas4 loop (see :meth:`Sphere.simulate`)."""
    import time as _time

    from cellnet.numerics import loop as RK
    from cellnet.numerics import trackers
    from cellnet.numerics.integrate import COUNTER_NAMES, initial_step

    from . import _sphere_kernels as SK

    tic = _time.perf_counter()
    dae = _SphereDAE(sph, N)
    if initial == "elastic":
        st = sph.elastic_steady(N=N)
        V0, a0 = st.state[:N], st.inner_radius
    else:
        alpha0 = uniform_swelling(sph.pi_a + sph.psi_a, sph.mu, sph.lam)
        V0, a0 = alpha0 ** 3 * dae.Vref, alpha0 * sph.A
    y = dae.state(V0, a0)
    dae.consistent(y, t0, "consistent initial state")
    nv = dae.nv
    V, G = y[:nv].copy(), y[nv:].copy()
    f, _ = dae.rhs(y)
    span = t1 - t0
    h = (float(fixed_step) if fixed_step else
         initial_step(V, G, f[:nv].copy(), f[nv:].copy(), rtol, atol, span))
    h_min = min(1e-13 * max(span, abs(t1)), 0.5 * h)
    counters = np.zeros(RK.N_COUNTERS)
    nt = t_eval.size
    keys = ("r", "p", "pi", "psi", "t_r", "t_theta", "T_r", "T_theta", "alpha_r",
            "alpha_theta", "gamma_r", "gamma_theta")
    out = {k: np.full((nt, N), np.nan) for k in keys}
    rfs = np.full((nt, N + 1), np.nan)
    sc = {k: np.full(nt, np.nan) for k in ("inner_radius", "outer_radius", "volume",
                                           "water_in", "water_out", "osmolytes",
                                           "osmolyte_in", "exchanged")}
    water0 = 4.0 * np.pi * float(np.sum(V0))
    stats = dict(N=N, method="Rodas4 (cellnet's compiled loop), index-1 DAE, complex-step "
                 "Jacobian", n_unknowns=dae.n, rtol=rtol, atol=atol, osmolytes=sph.osmolytes)

    def result(k, message):
        st_ = dict(stats, message=message, elapsed=_time.perf_counter() - tic)
        st_.update({name: int(counters[i]) for i, name in enumerate(COUNTER_NAMES)})
        st_["nfev"] = st_["rhs_evaluations"]
        ex = sc["exchanged"][:k]
        st_["water_balance_error"] = (float(np.max(np.abs(sc["volume"][:k] - water0 - ex)))
                                      / water0 if k else 0.0)
        return SphereResult(t=t_eval[:k].copy(), R=dae.Rc.copy(), R_faces=dae.Rf.copy(),
                            r_faces=rfs[:k], stats=st_,
                            **{name: v[:k] for name, v in out.items()},
                            **{name: v[:k] for name, v in sc.items() if name != "exchanged"})

    t = t0
    watch.report(t0)
    every = trackers.pause_steps(watch.callbacks) if watch.callbacks else 0
    for i, te in enumerate(t_eval):
        while te > t:
            status, t, h = SK.sphere_integrate(
                V, G, *dae.ops, dae.mass, t, float(te), h, rtol, atol, h_min,
                max_steps - int(counters[RK.C_STEPS]), counters, RK.RODAS_A, RK.RODAS_C,
                RK.RODAS_M, RK.RODAS_GAMMA, float(fixed_step or 0.0), every)
            if status == RK.STATUS_CHECKPOINT:
                watch.report(float(t))
                exc = trackers.notify(watch.callbacks, float(t), {
                    "kind": "pause", "y": np.concatenate([V, G]),
                    "steps": int(counters[RK.C_STEPS])})
                if exc is not None:
                    raise trackers.stopped(exc, float(t), result(i, "stopped by a callback")
                                           ) from exc
                continue
            if status != RK.STATUS_DONE:
                why = _LOOP_STATUS.get(status, f"loop status {status}")
                raise _sphere_integration_error(
                    f"Sphere.simulate: stopped at t={t:.6g} before the output time {te:.6g}: "
                    f"{why} (N={N}, rtol={rtol:g})", partial=result(i, why))
        y = np.concatenate([V, G])
        row = dae.row(y, float(te), "output")
        mm = row["mm"]
        out["r"][i] = mm["rc"]
        rfs[i] = mm["rf"]
        out["p"][i], out["pi"][i], out["psi"][i] = mm["p"], row["pi"], mm["p"] - row["pi"]
        out["t_r"][i], out["t_theta"][i] = mm["tr"], mm["tt"]
        out["T_r"][i], out["T_theta"][i] = mm["tr"] - mm["p"], mm["tt"] - mm["p"]
        out["alpha_r"][i], out["alpha_theta"][i] = mm["ar"], mm["at"]
        out["gamma_r"][i], out["gamma_theta"][i] = row["gamma_r"], row["gamma_theta"]
        a, b = mm["rf"][0], mm["rf"][-1]
        sc["inner_radius"][i], sc["outer_radius"][i] = a, b
        sc["volume"][i] = 4.0 * np.pi * float(np.sum(row["V"]))
        sc["water_in"][i] = 4.0 * np.pi * row["water_in"]
        sc["water_out"][i] = 4.0 * np.pi * row["water_out"]
        sc["osmolyte_in"][i] = 4.0 * np.pi * row["osmolyte_in"]
        sc["osmolytes"][i] = 4.0 * np.pi * float(np.sum(row["pi"] * row["V"]))
        sc["exchanged"][i] = 4.0 * np.pi * counters[RK.C_EXCHANGED]
        watch.report(float(te))
        if watch.callbacks:
            state = {"kind": "output", **{k: out[k][i] for k in keys}, "r_faces": rfs[i],
                     **{k: sc[k][i] for k in sc if k != "exchanged"}}
            exc = trackers.notify(watch.callbacks, float(te), state)
            if exc is not None:
                raise trackers.stopped(exc, float(te), result(i + 1, "stopped by a callback")
                                       ) from exc
    res = result(nt, "reached the end of t_span")
    wb = res.stats["water_balance_error"]
    if not wb <= WATER_BALANCE_WARN:
        import warnings

        from cellnet.numerics.errors import ConservationWarning

        warnings.warn(f"Sphere.simulate: the water ledger is off by {wb:.3g} of the water "
                      f"(N={N}): more than its round-off ({WATER_BALANCE_WARN:g}); the stage "
                      "solves lost accuracy", ConservationWarning, stacklevel=3)
    watch.report(t1)
    return res
