r"""Validity studies: one scene run by ``cellnet`` and by the continuum closed forms
(see :doc:`/theory/homogenisation`).

Scene ``"competition"`` (paper Sec. 3.2), nondimensional: lengths in ``L_h = sqrt(K E0 tau)``,
time in ``tau``, pressures in ``E0``; ``K = 1``, ``E0 = 1``, ``tau = 1``.

* A rod ``[-L, L]`` with stiffness ``f(s) = 1`` (``s < 0``) and ``1 - eta`` (``s > 0``),
  bulk exchange ``k (p* - p)``, no-flux ends, linear growth law ``(eps - eps*)/tau`` with
  the threshold ignored (as in the paper's competition solution; ``p* >= eps*``).
* The discrete scene is a :func:`cellnet.chain` of ``N = 2L/h`` cells of grown length ``h``
  (``h = l/L_h``), ``cellnet.Tissue(chain, E=f(x_i), tau=1, eps_star, kappa=K/h, k, psi_star=p*)``
  (1D walls have unit area, so ``kappa = K/h`` is the finite-volume transmissibility).
  **Interface placement**: the step sits on a cell *face* (``s = 0`` is the wall between
  cells ``N/2 - 1`` and ``N/2``). Each cell then has one constant stiffness and the
  cell-centred scheme is a second-order finite-volume discretisation of the piecewise-smooth
  problem (``p`` and the flux continuous at the face): errors ``O(h^2)``. Putting the step
  at a cell *centre* (``interface="centre"``: that cell takes ``f(0) = 1 - eta``) shifts the
  effective interface by ``h/2`` and degrades the pressure error to ``O(h)``; the study
  reports both.

Two regimes, each solved directly (no time stepping):

* **Growing regime, instantaneous problem** (no advection, grown lengths frozen): every
  cell's strain is stationary, ``(dV/dt)/V = (dG/dt)/G``, i.e.
  ``sum_j c_ij (p_j - p_i) + k G_i (p* - p_i) = G_i (p_i/f_i - eps*)``. This is the cellnet
  model linearised about ``V = G`` (small strains: the volume factor ``1 + eps`` of the
  exchange and growth terms is dropped, consistently with the linearised continuum). The
  continuum problem ``p'' - (k + 1/f) p = -(k p* + eps*)``, ``p'(+-L) = 0``, ``p``, ``p'``
  continuous at 0, has the exact solution (:func:`instantaneous_continuum`)::

      p = P_- + B_- cosh(q_-(s + L))/cosh(q_- L)   (s < 0),
      p = P_+ + B_+ cosh(q_+(L - s))/cosh(q_+ L)   (s > 0),
      P_+- = (k p* + eps*)/(k + 1/f_+-),  q_+- = sqrt(m_+-),  m = k + 1/f,
      B_+ = (P_- - P_+) T_-/(T_- + T_+),  B_- = -B_+ T_+/T_-,   T = q tanh(q L).

  Its first-order expansion in ``eta`` is the ``a = 0`` branch of
  :func:`continuum.asymptotics.competition_asymptotic` (``p* = eps*``, the default here):
  ``Delta p = eta p0/(1 + k)``, ``L_c = 1/sqrt(1 + k)``, growth-rate jump ``eta p0`` and
  amplification ``1 + 1/k``. With ``p* > eps*`` the asymptotics describe the self-similar
  problem with advection ``a s p'`` (Hermite functions), which the instantaneous problem
  omits; the table still lists them, labelled ``asym``.
* **Purely elastic regime** (``tau = inf``): a stiffness step alone leaves ``p = p*``
  uniform (checked with :meth:`cellnet.Tissue.steady_state`); a perturbation imposed at one
  end (the end cell held at ``p* + delta`` by a strong outer exchange) decays with
  ``m = k``. It is run with the nonlinear ``Tissue.steady_state`` (which agrees with the
  linearised chain to ``O(delta/E)``) and with the linearised chain.

Measured quantities and definitions
-----------------------------------
* Pressure error: ``max_i |p_i - p(s_i)| / Delta p`` (cell values against the continuum at
  the cell centres, relative to the drop ``Delta p = P_- - P_+``) and the RMS over cells.
* Decay rate per cell: ``q_meas = -log(delta_{i+1}/delta_i)/h`` with ``delta_i = p_i -
  P`` taken on the two cells next to the interface (soft side: going right; stiff side:
  going left) or next to the held end (elastic). Exact discrete value
  ``q_h = arccosh(1 + m h^2/2)/h`` (the ratio ``r`` of ``r + 1/r = 2 + m h^2`` of the
  homogeneous recurrence); continuum ``sqrt(m)``; ``q_h = sqrt(m) (1 - m h^2/24 + O(h^4))``.
* Transition length ``L_c = -Delta p/(2 p'(0))`` (the length form, :doc:`/theory/errata`; see
  :func:`continuum.asymptotics.transition_length`); discrete ``p'(0) = (p_+ - p_-)/h``,
  the interface flux divided by ``K`` (second-order accurate: it is the midpoint sum of
  the source over the soft half).
* Growth-rate jump at the interface ``[v'] = p(0) (1/f_+ - 1/f_-)``; discrete ``p(0)`` is the
  face value ``(p_- + p_+)/2``. Without longitudinal flux (``K = 0``) each cell is its own
  Lockhart cell, ``[v']_0 = P_+/f_+ - P_-/f_-``; the amplification ``[v']/[v']_0`` tends to
  ``1 + 1/k`` as ``eta -> 0``.
* Fitted order: least-squares slope of ``log(error)`` against ``log(h)`` over the three
  finest ``h`` (``order``) and over all ``h`` (``order_all``). The max-norm pressure error
  sits on the two cells beside the interface and has a sizeable ``h^3`` term there (the
  interface flux ``(p_+ - p_-)/h`` is only ``O(h)`` accurate pointwise, because ``p''``
  jumps, and it acts as an ``O(h)`` dipole: an ``O(h^2)`` pressure error): successive
  ratios for ``h = 1 .. 1/64`` are 2.0, 2.9, 3.5, 3.8, 3.9, 3.94 (eta = 0.3), so the
  default resolutions go down to ``h = 1/32`` (1024 cells) to fit the asymptotic order.
* Threshold: ignored, so with the default ``p* = eps*`` the stiff half has a negative
  instantaneous growth rate (it shrinks), as in the first-order solution;
  ``min_growth_excess`` reports ``min(p/f - eps*)``.
"""
from __future__ import annotations

import csv
import math
import os

import numpy as np

__all__ = ["CompetitionScene", "instantaneous_continuum", "discrete_decay_rate",
           "competition_chain", "elastic_decay", "competition_study", "run_validity_study",
           "fitted_order", "SCENES", "tip_chain", "tip_study", "disc_network", "disc_cells",
           "disc_study", "tissue_study", "column_meanings", "summary_lines", "STUDY_HELP"]


class CompetitionScene:
    """Parameters of the competition scene (nondimensional, see the module docstring).

    Parameters
    ----------
    eta : float
        Softening of the ``s > 0`` half, ``0 <= eta < 1``.
    k : float
        Bulk exchange rate (units ``1/tau``), ``> 0``.
    p_star, eps_star : float
        Source pressure (units ``E0``) and growth threshold, ``p* >= eps* >= 0``.
    half_length : float
        ``L`` (units ``L_h``): the rod is ``[-L, L]``.
    """

    def __init__(self, eta=0.05, k=1.0, p_star=0.1, eps_star=0.1, half_length=16.0):
        if not 0.0 <= eta < 1.0:
            raise ValueError(f"eta: must satisfy 0 <= eta < 1, got {eta}")
        if not k > 0:
            raise ValueError(f"k: must be > 0, got {k}")
        if p_star < eps_star or eps_star < 0:
            raise ValueError("p_star, eps_star: need p_star >= eps_star >= 0")
        self.eta, self.k, self.p_star, self.eps_star = float(eta), float(k), float(p_star), \
            float(eps_star)
        self.L = float(half_length)

    @property
    def f(self):
        """Stiffness of the (stiff, soft) halves."""
        return 1.0, 1.0 - self.eta

    @property
    def m(self):
        """Decay constants ``m = k + 1/f`` of the (stiff, soft) halves (growing regime)."""
        return tuple(self.k + 1.0 / f for f in self.f)

    @property
    def far_pressure(self):
        """Uniform (Lockhart) pressures ``P = (k p* + eps*)/(k + 1/f)`` of the two halves."""
        return tuple((self.k * self.p_star + self.eps_star) / mm for mm in self.m)


def instantaneous_continuum(s, scene):
    """Exact continuum solution of the instantaneous competition problem.

    Returns
    -------
    dict
        ``p`` (at ``s``), ``dp0`` (``p'(0)``), ``p0`` (``p(0)``), ``Delta_p`` (``P_- - P_+``),
        ``L_c`` (``-Delta p/(2 p'(0))``), ``jump`` (``p(0) (1/f_+ - 1/f_-)``), ``jump_no_flux``
        (``P_+/f_+ - P_-/f_-``), ``amplification``, ``q`` (``sqrt(m)`` of both halves).
    """
    s = np.asarray(s, dtype=float)
    L = scene.L
    Pm, Pp = scene.far_pressure
    qm, qp = (math.sqrt(mm) for mm in scene.m)
    Tm, Tp = qm * math.tanh(qm * L), qp * math.tanh(qp * L)
    Bp = (Pm - Pp) * Tm / (Tm + Tp)
    Bm = -Bp * Tp / Tm

    def ratio(q, x):  # cosh(q x)/cosh(q L), x in [0, L], without overflow
        return np.exp(q * (x - L)) * (1.0 + np.exp(-2.0 * q * x)) / (1.0 + math.exp(-2.0 * q * L))

    left = s < 0
    p = np.where(left, Pm + Bm * ratio(qm, np.clip(s + L, 0, L)),
                 Pp + Bp * ratio(qp, np.clip(L - s, 0, L)))
    dp0 = Bm * Tm  # = -Bp Tp
    p0 = Pm + Bm
    fm, fp = scene.f
    dP = Pm - Pp
    jump = p0 * (1.0 / fp - 1.0 / fm)
    jump0 = Pp / fp - Pm / fm
    return dict(p=p, dp0=dp0, p0=p0, Delta_p=dP, L_c=-dP / (2.0 * dp0) if dp0 else math.inf,
                jump=jump, jump_no_flux=jump0,
                amplification=jump / jump0 if jump0 else math.inf, q=(qm, qp))


def discrete_decay_rate(m, h):
    """Exact per-cell decay rate of a uniform chain: ``arccosh(1 + m h^2/2)/h``."""
    return math.acosh(1.0 + 0.5 * m * h * h) / h


def _tissue(scene, h, interface, growing=True, **extra):
    import cellnet
    from cellnet.tissues.sources import build_tissue

    n = int(round(2.0 * scene.L / h))
    if abs(n * h - 2.0 * scene.L) > 1e-9 * scene.L:
        raise ValueError(f"h: 2L/h must be an integer (L = {scene.L}, h = {h})")
    net = build_tissue({"kind": "chain", "n": n, "spacing": h})
    x = net.position[:, 0] - scene.L
    if interface == "face":
        soft = x > 0
    elif interface == "centre":
        x = x + 0.5 * h  # shift so that a cell centre sits on s = 0
        soft = x >= 0
    else:
        raise ValueError(f"interface: expected 'face' or 'centre', got {interface!r}")
    fm, fp = scene.f
    E = np.where(soft, fp, fm)
    tissue = cellnet.Tissue(net, E=E, tau=1.0 if growing else np.inf,
                            eps_star=scene.eps_star, kappa=1.0 / h, k=scene.k,
                            psi_star=scene.p_star, **extra)
    return tissue, x


def competition_chain(scene, h, *, interface="face"):
    """Discrete instantaneous competition problem on a chain (the linearised cellnet model).

    Builds the :class:`cellnet.Tissue` of the scene and solves
    ``sum_j c_ij (p_j - p_i) + k_i G_i (psi*_i - p_i) - G_i (p_i/E_i - eps*_i)/tau_i = 0``
    (``pi = 0`` so ``psi = p``) with the tissue's own conductances and parameters.

    Returns
    -------
    dict
        ``x`` (cell centres, units ``L_h``), ``p``, ``tissue``, ``i_minus``/``i_plus`` (the
        two cells beside the interface face; for ``interface="centre"`` the cell on it and
        its left neighbour), ``growth_rate`` (``p/f - eps*``), ``min_growth_excess``.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    tissue, x = _tissue(scene, h, interface)
    net = tissue.network
    G = np.asarray(net.volume, dtype=float)
    lap = net.laplacian(tissue.conductance)
    diag = G * (tissue.k + 1.0 / (tissue.E * tissue.tau))
    rhs = -G * (tissue.k * tissue.psi_star + tissue.eps_star / tissue.tau)
    A = (lap - sp.diags(diag)).tocsc()
    p = spla.spsolve(A, rhs)
    ip = int(np.argmax(x >= 0)) if interface == "centre" else int(np.argmax(x > 0))
    growth = p / tissue.E - tissue.eps_star
    return dict(x=x, p=p, tissue=tissue, i_minus=ip - 1, i_plus=ip, growth_rate=growth,
                min_growth_excess=float(growth.min()))


def elastic_decay(scene, h, *, delta=1e-6, length=None, hold=1e6):
    """Elastic-regime decay of an end perturbation on a uniform chain (``m = k``).

    The chain ``[0, length]`` (default ``L``) of cells of length ``h`` with ``E = 1``,
    ``tau = inf``, bulk exchange ``k`` to ``psi* = 0`` (``pi = 0``) has its first cell held
    at ``delta`` by an outer exchange of conductance ``hold`` (per unit area). Returns the
    per-cell decay rate measured from cells 1 and 2 of (a) ``Tissue.steady_state`` (the
    nonlinear cellnet model: it differs from the linear recurrence by ``O(delta)``) and (b)
    the linearised chain, with ``discrete_decay_rate(k, h)`` and ``sqrt(k)``.

    Also returns ``step_uniformity``: ``max |p - p*|`` of ``Tissue.steady_state`` for the
    scene's stiffness step with ``k`` and no end exchange (0 up to round-off: in the purely
    elastic regime a stiffness step alone leaves the pressure uniform).
    """
    import cellnet
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    length = scene.L if length is None else float(length)
    n = int(round(length / h))
    net = cellnet.chain(n, h)
    ko = np.zeros(n)
    ko[0] = hold
    tissue = cellnet.Tissue(net, E=1.0, tau=np.inf, kappa=1.0 / h, k=scene.k, psi_star=0.0,
                            kappa_outer=ko, psi_outer=delta)
    ss = tissue.steady_state()
    p_nl = ss.pressure
    # linearised: L p - k G p + c_e (1 - p) = 0 with a unit end conductance (the ratio of
    # cells 1 and 2 does not depend on it, and a moderate value keeps the solve well
    # conditioned), unit amplitude (linear)
    G = np.asarray(net.volume, float)
    ce = np.zeros(n)
    ce[0] = 1.0
    A = (net.laplacian(tissue.conductance) - sp.diags(scene.k * G + ce)).tocsc()
    p_lin = spla.spsolve(A, -ce)
    q_nl = -math.log(p_nl[2] / p_nl[1]) / h
    q_lin = -math.log(p_lin[2] / p_lin[1]) / h
    # stiffness step in the elastic regime: uniform pressure
    t_step, _ = _tissue(scene, h, "face", growing=False)
    ss_step = t_step.steady_state()
    return dict(q_tissue=q_nl, q_linear=q_lin, q_exact=discrete_decay_rate(scene.k, h),
                q_continuum=math.sqrt(scene.k),
                step_uniformity=float(np.max(np.abs(ss_step.pressure - scene.p_star))))


def fitted_order(h, err, last=3):
    """Least-squares slope of ``log err`` against ``log h`` over the ``last`` finest ``h``."""
    h = np.asarray(h, float)
    err = np.asarray(err, float)
    order = np.argsort(h)[:last] if last else np.arange(h.size)
    ok = order[err[order] > 0]
    if ok.size < 2:
        return float("nan")
    return float(np.polyfit(np.log(h[ok]), np.log(err[ok]), 1)[0])


def _measure(scene, h, interface):
    res = competition_chain(scene, h, interface=interface)
    x, p = res["x"], res["p"]
    cont = instantaneous_continuum(x, scene)
    dP = cont["Delta_p"]
    err = np.abs(p - cont["p"]) / dP
    im, ip = res["i_minus"], res["i_plus"]
    Pm, Pp = scene.far_pressure
    fm, fp = scene.f
    row = dict(err_max=float(err.max()), err_rms=float(np.sqrt(np.mean(err ** 2))))
    if interface == "face":
        q_minus = -math.log((p[im - 1] - Pm) / (p[im] - Pm)) / h
        q_plus = -math.log((p[ip + 1] - Pp) / (p[ip] - Pp)) / h
        dp0 = (p[ip] - p[im]) / h
        p_face = 0.5 * (p[im] + p[ip])
        jump = p_face * (1.0 / fp - 1.0 / fm)
        row.update(q_minus=q_minus, q_plus=q_plus, L_c=-dP / (2.0 * dp0), jump=jump,
                   jump_cells=float(res["growth_rate"][ip] - res["growth_rate"][im]),
                   amplification=jump / cont["jump_no_flux"],
                   min_growth_excess=res["min_growth_excess"])
    return row


def competition_study(etas=(0.05, 0.3), hs=(2.0, 1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125), *, k=1.0,
                      p_star=0.1, eps_star=0.1, half_length=16.0, centre=True):
    """Discrete-vs-continuum table of the competition scene.

    Returns
    -------
    (rows, orders) : (list of dict, list of dict)
        ``rows``: one per ``(eta, h)`` with the scene, ``h``, ``cells_per_L_h = 1/h``,
        ``n_cells``, the errors (``err_max``, ``err_rms``; ``err_max_centre`` with the step
        on a cell centre), the decay rates (``q_minus``/``q_plus`` measured,
        ``q_minus_exact``/``q_plus_exact`` discrete formula, ``q_minus_cont``/``q_plus_cont``
        = ``sqrt(m)``; elastic ``q_el_tissue``, ``q_el_linear``, ``q_el_exact``,
        ``q_el_cont``), ``L_c`` (discrete) / ``L_c_cont`` / ``L_c_asym``, ``Delta_p_cont`` /
        ``Delta_p_asym``, the growth-rate jump and amplification (discrete, continuum,
        ``amplification_asym = 1 + 1/k``), ``max_p_asym_err`` (continuum vs first-order
        asymptotics, relative to ``Delta p``) and ``step_uniformity``.
        ``orders``: one per ``eta`` with the fitted orders of ``err_max``, ``err_rms``,
        ``err_max_centre``, ``|q - sqrt(m)|``, ``|L_c - L_c_cont|``, ``|jump - jump_cont|``.
    """
    from continuum import asymptotics as asy

    rows, orders = [], []
    for eta in etas:
        scene = CompetitionScene(eta, k, p_star, eps_star, half_length)
        sgrid = np.linspace(-scene.L, scene.L, 2001)
        cont = instantaneous_continuum(sgrid, scene)
        par = dict(eta=eta, k=k, p_star=p_star, eps_star=eps_star)
        p_asym = asy.competition_asymptotic(sgrid, **par)
        base = dict(L_c_cont=cont["L_c"],
                    L_c_asym=asy.transition_length(k=k, p_star=p_star, eps_star=eps_star),
                    Delta_p_cont=cont["Delta_p"], Delta_p_asym=asy.pressure_drop(**par),
                    jump_cont=cont["jump"], jump_asym=asy.velocity_gradient_jump(**par),
                    amplification_cont=cont["amplification"],
                    amplification_asym=asy.jump_amplification(k),
                    max_p_asym_err=float(np.max(np.abs(cont["p"] - p_asym)) / cont["Delta_p"]),
                    q_minus_cont=cont["q"][0], q_plus_cont=cont["q"][1])
        for h in hs:
            row = dict(scene="competition", eta=eta, k=k, p_star=p_star, eps_star=eps_star,
                       half_length=half_length, h=h, cells_per_L_h=1.0 / h,
                       n_cells=int(round(2 * half_length / h)))
            row.update(_measure(scene, h, "face"))
            if centre:
                row["err_max_centre"] = _measure(scene, h, "centre")["err_max"]
            row.update(base)
            row["q_minus_exact"] = discrete_decay_rate(scene.m[0], h)
            row["q_plus_exact"] = discrete_decay_rate(scene.m[1], h)
            el = elastic_decay(scene, h)
            row.update(q_el_tissue=el["q_tissue"], q_el_linear=el["q_linear"],
                       q_el_exact=el["q_exact"], q_el_cont=el["q_continuum"],
                       step_uniformity=el["step_uniformity"])
            rows.append(row)
        sub = [r for r in rows if r["eta"] == eta]
        hh = [r["h"] for r in sub]

        def both(key_err):
            e = [key_err(r) for r in sub]
            return fitted_order(hh, e), fitted_order(hh, e, last=None)

        o = dict(eta=eta)
        for name, fn in [
            ("err_max", lambda r: r["err_max"]),
            ("err_rms", lambda r: r["err_rms"]),
            ("q_plus_vs_continuum", lambda r: abs(r["q_plus"] - r["q_plus_cont"])),
            ("q_minus_vs_continuum", lambda r: abs(r["q_minus"] - r["q_minus_cont"])),
            ("q_elastic_vs_continuum", lambda r: abs(r["q_el_linear"] - r["q_el_cont"])),
            ("L_c", lambda r: abs(r["L_c"] - r["L_c_cont"])),
            ("jump", lambda r: abs(r["jump"] - r["jump_cont"])),
        ] + ([("err_max_centre", lambda r: r["err_max_centre"])] if centre else []):
            o[f"order_{name}"], o[f"order_all_{name}"] = both(fn)
        orders.append(o)
    return rows, orders


# ==============================================================================================
# Scene "tip": apical growth zone (paper Sec. 3.3) on chains of decreasing h = l/L_h
# ==============================================================================================

TIP_DOC = r"""
Scene ``"tip"`` (paper Sec. 3.3), nondimensional as above. Continuum:
:func:`continuum.tip_growth` ``(method="full")`` solves, in the apex frame on ``s >= 0``,

    v' = p'' + k (p* - p),      v' = (eps - eps*)_+ + v eps',   eps = p/f,
    f = 1 - eta exp(-s/sigma),  p'(0) = 0,  v(0) = 0,

with the growth zone ``[0, Sigma)`` (``eps > eps*``) and ``v_inf = v(Sigma)``.

Discrete steady tip problem (how it is posed)
---------------------------------------------
Running ``cellnet`` to a steady co-moving state would need cells born at the apex and
advected through the zone. Instead the *same steady equations* are solved directly on a chain
of ``N`` cells of length ``h`` at rest in the apex frame (control volumes ``[i h, (i+1) h]``,
centres ``s_i = (i + 1/2) h``, each with the constant stiffness ``f_i = f(s_i)`` evaluated at
its centre and strain ``eps_i = p_i/f_i``). Unknowns: the cell pressures ``p_i`` and the face
fluxes of grown material ``u_{i+1/2}``. Using ``(v e^{-eps})' = (eps - eps*)_+ e^{-eps}``
(equivalent to the growth equation of the linear kinematics; ``v e^{-eps}`` is the flux of
grown material, continuous across stiffness jumps exactly as in ``continuum.steady``)::

    water, cell i:   v_{i+1/2} - v_{i-1/2} = F_{i+1/2} - F_{i-1/2} + h k (p* - p_i),
                     F_{i+1/2} = (p_{i+1} - p_i)/h  (the cellnet wall flux, kappa = K/h, A = 1),
    growth, cell i:  u_{i+1/2} - u_{i-1/2} = h e^{-eps_i} (eps_i - eps*)_+,
    face velocity:   v_{i+1/2} = u_{i+1/2} exp((eps_i + eps_{i+1})/2),

with ``F_{-1/2} = v_{-1/2} = u_{-1/2} = 0`` (no flux, apex frame) and a no-flux far end at
``s = N h`` (the continuum is solved with the same ``s_max = N h``; the decaying tail
``exp(-sqrt(k) s)`` makes the two far-end conditions differ by ``~exp(-sqrt(k)(s_max -
Sigma))``, below 1e-10 by default). The 2N equations are solved by semi-smooth Newton with
the exact sparse Jacobian, started from the continuum solution. It is a cell-centred
finite-volume scheme, second order in ``h`` for smooth data: the ramp kink at ``Sigma``
falls inside one cell, where the midpoint rule has an ``O(h^2)`` local error whose constant
depends on where ``Sigma`` sits in that cell (between 0 and ``h^2/8`` times the slope of
the strain excess), so the error curve is ``O(h^2)`` but not exactly smooth in ``h``.

Measured quantities
-------------------
* ``err_p``: ``max_i |p_i - p(s_i)| / max_s |p - p*|``; ``err_p_rms`` the RMS over the cells
  with ``s_i <= Sigma + 5 max(sigma, 1/sqrt(k))``.
* ``Sigma_h``: the zero of the strain excess ``eps_i - eps*`` linearly interpolated between
  the two cell centres that straddle it; ``err_Sigma = |Sigma_h - Sigma| / Sigma``.
* ``v_inf_h``: the face velocities ``v_{i+1/2}`` linearly interpolated to ``Sigma_h``;
  ``err_v_inf = |v_inf_h - v_inf| / v_inf``. ``v_far_h = v_{N-1/2} exp(p* - eps_{N-1})``
  (the grown-material flux at the base, as ``TipGrowthFull.v_far``).
* Fitted orders as in the competition study (``order``: three finest ``h``; ``order_all``).
"""


def tip_chain(h, *, k=1.0, eta=0.3, sigma=1.0, eps_star=0.105, p_star=0.1, s_max=None,
              guess=None, tol=1e-13, max_iterations=50):
    """Discrete steady tip problem on a chain of cells of length ``h`` (see ``TIP_DOC``).

    Parameters
    ----------
    h : float
        Cell length in units of ``L_h`` (``h = l/L_h``); ``s_max/h`` must be an integer.
    k, eta, sigma, eps_star, p_star : float
        As :func:`continuum.tip_growth` (``p*/(1 - eta) > eps* > p*``).
    s_max : float, optional
        Chain length (default: ``40 max(sigma, 1/sqrt(k))`` rounded up to a multiple of 1).
    guess : callable, optional
        ``guess(s) -> (p, u)`` at cell centres / faces (default: uniform ``p*``, ``u = 0``).

    Returns
    -------
    dict
        ``s`` (centres), ``p``, ``eps``, ``faces``, ``v`` (face velocities), ``u``,
        ``Sigma``, ``v_inf``, ``v_far``, ``iterations``, ``residual``.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    if s_max is None:
        s_max = float(math.ceil(40.0 * max(sigma, 1.0 / math.sqrt(k))))
    n = int(round(s_max / h))
    if n < 4 or abs(n * h - s_max) > 1e-9 * s_max:
        raise ValueError(f"h: s_max/h must be an integer >= 4 (s_max = {s_max}, h = {h})")
    s = (np.arange(n) + 0.5) * h
    faces = (np.arange(n) + 1.0) * h
    f = 1.0 - eta * np.exp(-s / sigma)
    if guess is None:
        p = np.full(n, p_star)
        u = np.zeros(n)
    else:
        p, u = (np.asarray(a, float).copy() for a in guess(s, faces))
    i = np.arange(n)
    # Darcy + exchange part of the water residual: -(F_{i+1/2} - F_{i-1/2}) + h k p_i (linear)
    lap = sp.diags([np.r_[1.0, 2.0 * np.ones(n - 2), 1.0] / h, -np.ones(n - 1) / h,
                    -np.ones(n - 1) / h], [0, 1, -1], format="csr")
    D0 = (lap + sp.identity(n) * (h * k)).tocsr()
    shift = sp.diags([np.ones(n - 1)], [-1], shape=(n, n), format="csr")  # (S x)_i = x_{i-1}
    Idn = sp.identity(n, format="csr")

    def parts(p, u):
        eps = p / f
        ebar = np.r_[0.5 * (eps[:-1] + eps[1:]), eps[-1]]
        E = np.exp(ebar)
        v = u * E
        x = eps - eps_star
        on = x > 0
        gro = np.where(on, np.exp(-eps) * x, 0.0)
        water = v - np.r_[0.0, v[:-1]] + D0 @ p - h * k * p_star
        growth = u - np.r_[0.0, u[:-1]] - h * gro
        return eps, ebar, E, v, on, water, growth

    it = 0
    for it in range(1, max_iterations + 1):
        eps, ebar, E, v, on, water, growth = parts(p, u)
        # d v_i / d p_i and d v_i / d p_{i+1}
        wl = np.where(i < n - 1, 0.5, 1.0) * v / f
        wr = 0.5 * v[:-1] / f[1:]
        dvdp = sp.diags([wl, wr], [0, 1], shape=(n, n), format="csr")
        Mp = D0 + dvdp - shift @ dvdp
        Mu = sp.diags(E) - shift @ sp.diags(E)
        dg = np.where(on, np.exp(-eps) * (1.0 - (eps - eps_star)), 0.0) / f
        Qp = sp.diags(-h * dg)
        Qu = Idn - shift
        J = sp.bmat([[Mp, Mu], [Qp, Qu]], format="csc")
        dz = spla.spsolve(J, -np.r_[water, growth])
        p += dz[:n]
        u += dz[n:]
        if np.max(np.abs(dz)) < tol:
            break
    eps, ebar, E, v, on, water, growth = parts(p, u)
    res = float(max(np.max(np.abs(water)), np.max(np.abs(growth))) / h)
    x = eps - eps_star
    below = np.flatnonzero(x <= 0)
    if below.size == 0 or below[0] == 0:
        Sigma, v_inf = (math.nan, math.nan) if below.size == 0 else (0.0, 0.0)
    else:
        j = int(below[0])
        Sigma = s[j - 1] + h * x[j - 1] / (x[j - 1] - x[j])
        v_inf = float(np.interp(Sigma, np.r_[0.0, faces], np.r_[0.0, v]))
    v_far = float(v[-1] * math.exp(p_star - eps[-1]))
    return dict(s=s, p=p, eps=eps, faces=faces, v=v, u=u, Sigma=float(Sigma),
                v_inf=float(v_inf), v_far=v_far, iterations=it, residual=res, s_max=s_max)


def tip_study(hs=(1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125), *, k=1.0, eta=0.3, sigma=1.0,
              eps_star=0.105, p_star=0.1, s_max=None, tol=1e-10):
    """Discrete-vs-continuum table of the tip scene (see ``TIP_DOC``).

    Returns
    -------
    (rows, orders) : (list of dict, list of dict)
        ``rows``: one per ``h`` with the parameters, ``h``, ``cells_per_L_h``, ``n_cells``,
        ``err_p``, ``err_p_rms``, ``Sigma``/``Sigma_cont``/``err_Sigma``,
        ``v_inf``/``v_inf_cont``/``err_v_inf``, ``v_far``/``v_far_cont``/``err_v_far``,
        ``newton_iterations``, ``residual``. ``orders``: one row (with ``eta``) with
        ``order_*``/``order_all_*`` of ``err_p``, ``err_p_rms``, ``err_Sigma``, ``err_v_inf``,
        ``err_v_far``.
    """
    from continuum import tip_growth

    if s_max is None:
        s_max = float(math.ceil(40.0 * max(sigma, 1.0 / math.sqrt(k))))
    cont = tip_growth(k=k, eta=eta, sigma=sigma, eps_star=eps_star, p_star=p_star,
                      method="full", s_max=s_max, tol=tol)
    if not cont.success:
        raise RuntimeError(f"tip_study: continuum solve failed: {cont.message}")
    sol = cont.solution
    s_fine = np.linspace(0.0, s_max, 20001)
    scale = float(np.max(np.abs(sol.pressure(s_fine) - p_star)))
    window = cont.Sigma + 5.0 * max(sigma, 1.0 / math.sqrt(k))

    def guess(s, faces):
        return (sol.pressure(s), sol.velocity(faces) * np.exp(-sol.strain(faces)))

    rows = []
    par = dict(scene="tip", k=k, eta=eta, sigma=sigma, eps_star=eps_star, p_star=p_star,
               s_max=s_max)
    for h in hs:
        d = tip_chain(h, k=k, eta=eta, sigma=sigma, eps_star=eps_star, p_star=p_star,
                      s_max=s_max, guess=guess)
        e = np.abs(d["p"] - sol.pressure(d["s"])) / scale
        sel = d["s"] <= window
        rows.append(dict(par, h=h, cells_per_L_h=1.0 / h, n_cells=d["s"].size,
                         err_p=float(e.max()), err_p_rms=float(np.sqrt(np.mean(e[sel] ** 2))),
                         Sigma=d["Sigma"], Sigma_cont=cont.Sigma,
                         err_Sigma=abs(d["Sigma"] - cont.Sigma) / cont.Sigma,
                         v_inf=d["v_inf"], v_inf_cont=cont.v_inf,
                         err_v_inf=abs(d["v_inf"] - cont.v_inf) / cont.v_inf,
                         v_far=d["v_far"], v_far_cont=cont.v_far,
                         err_v_far=abs(d["v_far"] - cont.v_far) / cont.v_far,
                         newton_iterations=d["iterations"], residual=d["residual"]))
    hh = [r["h"] for r in rows]
    o = dict(scene="tip", eta=eta)
    for key in ("err_p", "err_p_rms", "err_Sigma", "err_v_inf", "err_v_far"):
        e = [r[key] for r in rows]
        o[f"order_{key}"] = fitted_order(hh, e)
        o[f"order_all_{key}"] = fitted_order(hh, e, last=None)
    return rows, [o]


# ==============================================================================================
# Scene "disc": a 2D disc of cells fed at its rim against the stem's parabola (paper Sec. 4)
# ==============================================================================================

DISC_DOC = r"""
Scene ``"disc"``: the cross-section of the growing stem (:class:`continuum.cylinder.Cylinder`,
steady regime) as a disc of cells. Nondimensional as the cylinder: lengths ``L_h``, the
tissue permeability ``K = 1``.

Continuum limit
---------------
In the steady stem (no radial motion) each unit volume takes up water at the rate ``q =
zeta_dot - xi_f`` to elongate axially; water enters only through the surface ``r = a`` where
``p = p_a``. Mass: ``div(K grad p) = q`` in the disc, so
``p(r) = p_a - q (a^2 - r^2)/(4 K)`` (the cylinder's eqn steady-sol-stress, with ``K = 1``).

Discrete problem
----------------
Regular hexagonal cells (centre distance ``l``, wall length ``l/sqrt(3)``, area
``sqrt(3)/2 l^2``), one centred on the axis, keeping every cell whose centre lies in
``r < a``. Wall conductance ``c = kappa l/sqrt(3)`` with ``kappa = K_eff/l``, where
``K_eff = kappa l`` is :func:`homogenisation.effective_permeability` of the periodic hexagonal
lattice (prefactor 1, ``l`` = centre distance), so the homogenised tissue has ``K = 1``.
Each cell is a purely elastic ``cellnet`` cell (``tau = inf``) whose volume source is the
steady axial growth demand ``q V_i``; its steady balance is

    sum_j c (p_j - p_i) + C_i (p_a - p_i) = q V_i,       C_i = kappa_outer_i * outer_area_i,

with ``outer_area_i = (6 - neighbours) l/sqrt(3)`` and the rim exchange ``kappa_outer`` given
by the *rim treatment*:

* ``rim="cut"`` (default): each missing neighbour ``j`` (centre outside the disc) is replaced
  by the boundary point ``x_i + theta (x_j - x_i)`` on the circle ``|x| = a`` where ``p =
  p_a``: that arm contributes ``c/theta`` (the Shortley-Weller arm), so ``kappa_outer_i =
  kappa mean(1/theta)`` over the cell's cut arms. On a quadratic ``p`` the lattice stencil is
  exact in the interior (``sum_j c (p_j - p_i) = V K_eff lap p`` because ``sum_k e_k e_k^T
  = 3 I`` over the six directions); a cut arm changes it by ``(theta - 1) l^2/2 e.H e``, an
  ``O(1)`` truncation error per unit volume confined to the rim cells. The discrete Green's
  function of an M-matrix with Dirichlet data vanishes linearly at the boundary, ``G = O(l)``
  on the rim cells, so the ``O(a/l)`` rim cells of area ``O(l^2)`` give a pressure error
  ``O(a/l * l * l^2 / a^2) = O((l/a)^2)`` relative to ``q a^2/(4K)``: second order (the 1D
  analogue is exact up to an ``O(h^2)`` constant). The error still fluctuates with how the
  circle cuts the lattice, so the fitted order is ``2`` only on average over resolutions.
* ``rim="wall"``: the ambient sits on the missing walls (``kappa_outer = 2 kappa``, ``theta =
  1/2`` for every cut arm): the effective boundary is the jagged union of the hexagons, up
  to ``O(l)`` inside or outside the circle, which shifts ``p`` by ``O(q a l / K)``:
  first order, ``O(l/a)``.

Measured: ``err_p = max_i |p_i - p(r_i)| / (q a^2/(4 K))`` (the central drop), ``err_rms``
(RMS over cells), ``err_centre`` (the cell on the axis), and ``flux_balance``: total rim
inflow ``sum_i C_i (p_a - p_i)`` over ``q`` times the area of the cells, which is ``1`` up
to round-off (each cell's balance holds exactly). With ``cylinder=dict(A=..., dtau=...,
...)`` ``q``, ``a`` and ``p_a`` come from :meth:`continuum.cylinder.Cylinder.steady` (``a``
the current radius) and ``stem_parabola_err`` checks the collocated cylinder pressure
against the parabola.
"""


def disc_network(radius, spacing, *, rim="cut", kappa=None):
    """Hexagonal cells with centres in ``|x| < radius`` and the rim conductances of ``rim``.

    Returns
    -------
    dict
        ``network`` (:class:`cellnet.CellNetwork`, non-periodic, ``outer_area`` on the rim),
        ``kappa`` (wall permeability, default ``1/spacing`` so that ``K_eff = 1``),
        ``kappa_outer`` (per cell), ``rim_conductance`` ``C_i``, ``theta`` (list of the cut
        fractions).
    """
    import cellnet

    a, d = float(radius), float(spacing)
    if not (a > 0 and d > 0):
        raise ValueError("radius, spacing: must be > 0")
    if rim not in ("cut", "wall"):
        raise ValueError(f"rim: expected 'cut' or 'wall', got {rim!r}")
    kappa = 1.0 / d if kappa is None else float(kappa)
    r3 = math.sqrt(3.0)
    nb = int(math.ceil(a / (0.5 * r3 * d))) + 2
    J, I = np.meshgrid(np.arange(-nb, nb + 1), np.arange(-2 * nb, 2 * nb + 1), indexing="ij")
    J, I = J.ravel(), I.ravel()
    pos = np.stack([d * (I + 0.5 * J), d * 0.5 * r3 * J], axis=1)
    inside = np.hypot(pos[:, 0], pos[:, 1]) < a
    index = -np.ones(I.size, dtype=np.int64)
    index[inside] = np.arange(int(inside.sum()))
    key = {(int(i), int(j)): t for t, (i, j) in enumerate(zip(I, J))}
    pos_in = pos[inside]
    n = pos_in.shape[0]
    dirs = [(1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1)]
    side = d / r3
    g = kappa * side
    edges, C, ncut = [], np.zeros(n), np.zeros(n, dtype=np.int64)
    thetas = []
    for t in np.flatnonzero(inside):
        ci = index[t]
        xi = pos[t]
        for di, dj in dirs:
            tj = key.get((int(I[t]) + di, int(J[t]) + dj))
            if tj is not None and inside[tj]:
                cj = index[tj]
                if ci < cj:
                    edges.append((ci, cj))
                continue
            xj = xi + d * np.array([di + 0.5 * dj, 0.5 * r3 * dj])
            ncut[ci] += 1
            if rim == "wall":
                C[ci] += 2.0 * g
                continue
            # |xi + th (xj - xi)| = a, th in (0, 1]
            e = xj - xi
            A2, B2, C2 = e @ e, 2.0 * xi @ e, xi @ xi - a * a
            th = (-B2 + math.sqrt(B2 * B2 - 4.0 * A2 * C2)) / (2.0 * A2)
            th = min(max(th, 1e-12), 1.0)
            thetas.append(th)
            C[ci] += g / th
    outer = ncut * side
    kout = np.where(ncut > 0, C / np.where(outer > 0, outer, 1.0), 0.0)
    edges = np.array(edges, dtype=np.int64)
    net = cellnet.CellNetwork(np.full(n, 0.5 * r3 * d * d), pos_in, edges,
                              np.full(len(edges), side), np.full(len(edges), d),
                              outer_area=outer)
    return dict(network=net, kappa=kappa, kappa_outer=kout, rim_conductance=C,
                theta=np.array(thetas))


def disc_cells(radius, spacing, *, q=1.0, p_a=0.0, rim="cut"):
    """Steady pressures of the disc of cells (see ``DISC_DOC``), solved with the ``cellnet``
    tissue's conductances. Returns a dict with ``r``, ``p``, ``tissue``, ``flux_balance``."""
    import cellnet
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    geo = disc_network(radius, spacing, rim=rim)
    net = geo["network"]
    tissue = cellnet.Tissue(net, E=1.0, tau=np.inf, kappa=geo["kappa"],
                            kappa_outer=geo["kappa_outer"], psi_outer=p_a)
    C = tissue.kappa_outer * net.outer_area
    V = np.asarray(net.volume, float)
    A = (net.laplacian(tissue.conductance) - sp.diags(C)).tocsc()
    p = spla.spsolve(A, q * V - C * p_a)
    inflow = float(np.sum(C * (p_a - p)))
    return dict(r=np.hypot(net.position[:, 0], net.position[:, 1]), p=p, tissue=tissue,
                flux_balance=inflow / (q * V.sum()), n_cells=net.n_cells)


def disc_study(ratios=(1 / 4, 1 / 8, 1 / 16, 1 / 32, 1 / 64), *, radius=None, q=None, p_a=None,
               cylinder=None, rims=("cut", "wall")):
    """Discrete disc vs the stem's parabola, for cell sizes ``l = ratio * a``.

    ``radius``/``q``/``p_a`` default to the steady :class:`continuum.cylinder.Cylinder` of
    ``cylinder`` (default ``dict(A=1.0, dtau=0.5)``): ``a`` its current radius, ``q =
    zeta_dot - xi_f``; giving all three skips the cylinder.

    Returns
    -------
    (rows, orders)
        ``rows``: one per ``(rim, ratio)`` with ``l_over_a``, ``l`` (units ``L_h``),
        ``n_cells``, ``K_eff`` (the periodic hexagonal lattice's ``K_xx`` at that ``kappa``),
        ``err_p``, ``err_rms``, ``err_centre``, ``flux_balance``; ``orders``: one per rim with
        ``order_*``/``order_all_*`` against ``l/a`` (``eta`` is ``None``: no softening here).
    """
    from cellnet.tissues.sources import build_tissue
    from homogenisation.permeability import effective_permeability

    stem_err = None
    if radius is None or q is None or p_a is None:
        from continuum.cylinder import Cylinder

        cyl = dict(A=1.0, dtau=0.5) if cylinder is None else dict(cylinder)
        st = Cylinder(**cyl).steady()
        q0 = st.zeta_dot - st.params["xi_f"]
        radius = st.a if radius is None else radius
        q = q0 if q is None else q
        p_a = st.params["p_a"] if p_a is None else p_a
        stem_err = float(np.max(np.abs(st.p - (st.params["p_a"] - q0 * (st.a ** 2 - st.r ** 2)
                                                / 4.0))))
    a = float(radius)
    drop = q * a * a / 4.0
    rows, orders = [], []
    for rim in rims:
        for ratio in ratios:
            l = ratio * a
            K_eff = effective_permeability(
                build_tissue({"kind": "hex", "nx": 1, "ny": 2, "spacing": l, "periodic": True}),
                kappa=1.0 / l)[0, 0]
            res = disc_cells(a, l, q=q, p_a=p_a, rim=rim)
            exact = p_a - q * (a * a - res["r"] ** 2) / (4.0 * K_eff)
            e = np.abs(res["p"] - exact) / drop
            rows.append(dict(scene="disc", rim=rim, radius=a, q=q, p_a=p_a, l_over_a=ratio, l=l,
                             n_cells=res["n_cells"], K_eff=K_eff, err_p=float(e.max()),
                             err_rms=float(np.sqrt(np.mean(e ** 2))),
                             err_centre=float(e[np.argmin(res["r"])]),
                             flux_balance=res["flux_balance"], stem_parabola_err=stem_err))
        sub = [r for r in rows if r["rim"] == rim]
        hh = [r["l_over_a"] for r in sub]
        o = dict(scene="disc", rim=rim, eta=None)
        for key in ("err_p", "err_rms", "err_centre"):
            o[f"order_{key}"] = fitted_order(hh, [r[key] for r in sub])
            o[f"order_all_{key}"] = fitted_order(hh, [r[key] for r in sub], last=None)
        orders.append(o)
    return rows, orders


# ==============================================================================================
# Scene "tissue": the user's own tissue and stiffness field against the 1D continuum
# ==============================================================================================

TISSUE_DOC = r"""
Scene ``"tissue"``: any :class:`cellnet.Tissue` (the user's network, stiffness field and
parameters) against the continuum along one axis.

* **Discrete**: the instantaneous growing-regime problem of the competition scene on the
  user's tissue, with its own conductances: ``sum_j c_ij (p_j - p_i) + k_i G_i (psi*_i -
  p_i) - G_i (p_i/E_i - eps*_i)/tau_i = 0`` (``pi = 0``, so ``psi = p``; grown volumes
  ``G = network.volume``).
* **Continuum**: ``K p'' + k (p* - p) - (p/E(s) - eps*)/tau = 0`` on the tissue's extent
  along ``axis`` with no-flux ends, ``K`` the tissue's permeability along the axis (default:
  :func:`homogenisation.measure_permeability`'s ``K_interior`` of the same network and
  walls), ``E(s)`` the user's field (``stiffness``, a callable of the axis coordinate;
  default: the cells' values, each cell's ``E`` on the slab of the axis nearest its centre,
  so a step that follows cell walls stays on the walls). ``k``, ``psi*``, ``eps*`` and
  ``tau`` must be uniform. It is solved numerically on a fine cell-centred grid
  (``n_continuum`` points, second order) and checked against a grid twice as coarse:
  ``continuum_resolution_error`` is reported beside the error it is a reference for.
* **Error**: ``err_max = max_i |p_i - p(s_i)| / Delta p`` with ``Delta p = max p - min p``
  of the continuum (the pressure drop across the tissue), and the RMS over the cells.
  ``L_h = sqrt(K E tau)`` is reported with the *mean* of the cells' ``E`` (``L_h_E_min``,
  ``L_h_E_max`` with the extremes), in units of the cell size ``l = (mean cell
  volume)^(1/dim)``: ``cells_per_L_h = L_h / l``.
"""


def _continuum_profile(a, b, n, K, k, p_star, eps_star, tau, stiffness):
    """Cell-centred finite-volume solution of ``K p'' + k(p* - p) - (p/E - eps*)/tau = 0``."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    dx = (b - a) / n
    s = a + (np.arange(n) + 0.5) * dx
    E = np.asarray(stiffness(s), dtype=float) * np.ones(n)
    c = K / dx ** 2
    main = np.full(n, 2.0 * c)
    main[0] = main[-1] = c  # no flux at both ends
    A = sp.diags([main + k + 1.0 / (E * tau), -c * np.ones(n - 1), -c * np.ones(n - 1)],
                 [0, 1, -1], format="csc")
    return s, spla.spsolve(A, np.full(n, k * p_star + eps_star / tau))


def tissue_study(tissue, *, axis=0, K=None, stiffness=None, n_continuum=8000):
    """The user's tissue against the 1D continuum (see ``TISSUE_DOC``).

    Parameters
    ----------
    tissue : cellnet.Tissue
        Any bounded network and parameters; ``k``, ``psi_star``, ``eps_star``, ``tau``
        uniform, ``tau`` finite, ``pi = 0``, no outer-wall exchange (the continuum has
        no-flux ends).
    axis : int
        Direction along which the stiffness varies (the continuum coordinate ``s``).
    K : float, optional
        Permeability along ``axis`` ([L]^2/([T][P])); default: measured on the tissue.
    stiffness : callable, optional
        ``E(s)`` of the continuum; default: each cell's ``E`` on its slab of the axis.
    n_continuum : int
        Points of the continuum grid (>= 100).

    Returns
    -------
    dict
        ``err_max``, ``err_rms`` (relative to ``Delta_p``), ``Delta_p``, ``K``,
        ``K_source``, ``L_h`` (with the mean ``E``), ``L_h_E_min``, ``L_h_E_max``, ``l``,
        ``cells_per_L_h``, ``n_cells``, ``continuum_resolution_error``, ``s``, ``p``,
        ``p_continuum`` (at the cell centres), ``definitions``.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from cellnet import Tissue
    from cellnet.numerics import validation

    from homogenisation.lengths import CELL_SIZE_DEFINITION, cell_size

    if not isinstance(tissue, Tissue):
        raise ValueError(f"tissue: expected a cellnet.Tissue, got {type(tissue).__name__}")
    net = tissue.network
    axis = validation.integer("axis", axis, minimum=0, maximum=net.dim - 1)
    n_continuum = validation.integer("n_continuum", n_continuum, minimum=100)
    if net.periodic:
        raise ValueError("tissue: the network must be bounded (the continuum has no-flux ends)")
    uniform = {}
    for name in ("k", "psi_star", "eps_star", "tau"):
        v = getattr(tissue, name)
        if not np.allclose(v, v[0], rtol=1e-12, atol=0.0):
            raise ValueError(f"tissue: {name} must be uniform for the 1D continuum")
        uniform[name] = float(v[0])
    if not np.isfinite(uniform["tau"]):
        raise ValueError("tissue: tau must be finite (the growing regime is compared)")
    if np.any(tissue.pi != 0):
        raise ValueError("tissue: pi must be 0 (psi = p in the compared problem)")
    if np.any(tissue.kappa_outer * net.outer_area > 0):
        raise ValueError("tissue: kappa_outer must be 0 (the continuum has no-flux ends)")
    if uniform["k"] <= 0:
        raise ValueError("tissue: k must be > 0 (the bulk supply sets the pressure)")
    x = net.position[:, axis]
    l = cell_size(net)
    a, b = float(x.min() - 0.5 * l), float(x.max() + 0.5 * l)
    if K is None:
        from homogenisation.measured import measure_permeability

        try:
            K = measure_permeability(net, kappa=tissue.kappa, direction=axis)["K_interior"]
        except ValueError:  # a sample a few cells thin: measure over the whole width
            try:
                K = measure_permeability(net, kappa=tissue.kappa, direction=axis,
                                         band=1.0)["K_interior"]
            except ValueError as exc:
                raise ValueError(f"K: cannot be measured on this tissue ({exc}); give K") \
                    from exc
        K_source = "measured on the tissue (measure_permeability, K_interior)"
    else:
        K = validation.positive("K", K)
        K_source = "given"
    if stiffness is None:
        order = np.argsort(x)
        xs, Es = x[order], tissue.E[order]

        def stiffness(s):
            idx = np.clip(np.searchsorted(xs, s), 1, xs.size - 1)
            nearer_left = (s - xs[idx - 1]) <= (xs[idx] - s)
            return np.where(nearer_left, Es[idx - 1], Es[idx])
    elif not callable(stiffness):
        raise ValueError(f"stiffness: expected a callable E(s), got {stiffness!r}")
    k, p_star, eps_star, tau = (uniform[n] for n in ("k", "psi_star", "eps_star", "tau"))
    # discrete instantaneous problem with the tissue's own conductances
    G = np.asarray(net.volume, dtype=float)
    A = (net.laplacian(tissue.conductance)
         - sp.diags(G * (tissue.k + 1.0 / (tissue.E * tissue.tau)))).tocsc()
    p = spla.spsolve(A, -G * (tissue.k * tissue.psi_star + tissue.eps_star / tissue.tau))
    s_fine, p_fine = _continuum_profile(a, b, n_continuum, K, k, p_star, eps_star, tau,
                                        stiffness)
    s_half, p_half = _continuum_profile(a, b, n_continuum // 2, K, k, p_star, eps_star, tau,
                                        stiffness)
    pc = np.interp(x, s_fine, p_fine)
    drop = float(p_fine.max() - p_fine.min())
    if drop <= 0:
        raise ValueError("tissue: the continuum pressure is uniform (no stiffness variation "
                         "along the axis): there is no pressure drop to measure errors by")
    err = np.abs(p - pc) / drop
    resolution = float(np.max(np.abs(np.interp(x, s_half, p_half) - pc)) / drop)
    E_mean = float(np.mean(tissue.E))
    L_h = math.sqrt(K * E_mean * tau)
    return dict(scene="tissue", n_cells=int(net.n_cells), dim=int(net.dim), axis=axis,
                err_max=float(err.max()), err_rms=float(np.sqrt(np.mean(err ** 2))),
                Delta_p=drop, K=float(K), K_source=K_source, L_h=L_h,
                L_h_E_min=math.sqrt(K * float(tissue.E.min()) * tau),
                L_h_E_max=math.sqrt(K * float(tissue.E.max()) * tau), l=l,
                cells_per_L_h=L_h / l, continuum_resolution_error=resolution,
                s=x, p=p, p_continuum=pc,
                definitions=dict(l=CELL_SIZE_DEFINITION,
                                 L_h="sqrt(K E tau) with the mean of the cells' E and K "
                                     + K_source))


# ==============================================================================================
# What the stored columns mean, and the answer in words
# ==============================================================================================

_COMMON_COLUMNS = {
    "scene": "validity study the row belongs to",
    "eta": "softening of the soft side: E = E0 (1 - eta) there (-)",
    "k": "bulk exchange rate (1/tau)",
    "p_star": "water potential of the bulk source (E0)",
    "eps_star": "strain threshold of growth (-)",
    "half_length": "half length L of the rod [-L, L] (L_h)",
    "h": "cell length l in units of L_h (h = l/L_h)",
    "cells_per_L_h": "cells per hydromechanical length, L_h/l = 1/h (-)",
    "n_cells": "number of cells of the discrete tissue",
}

COMPETITION_COLUMNS = dict(_COMMON_COLUMNS, **{
    "err_max": "max over cells of |p_i - p(s_i)|, relative to the pressure drop Delta p "
               "(continuum, exact), step on a cell wall (-)",
    "err_rms": "RMS over cells of |p_i - p(s_i)| / Delta p, step on a cell wall (-)",
    "err_max_centre": "err_max with the step through a cell centre (-)",
    "q_minus": "decay rate of the pressure disturbance on the stiff side, cells (1/L_h)",
    "q_plus": "decay rate on the soft side, cells (1/L_h)",
    "q_minus_exact": "exact discrete decay rate arccosh(1 + m h^2/2)/h, stiff side (1/L_h)",
    "q_plus_exact": "exact discrete decay rate, soft side (1/L_h)",
    "q_minus_cont": "continuum decay rate sqrt(m), stiff side (1/L_h)",
    "q_plus_cont": "continuum decay rate sqrt(m), soft side (1/L_h)",
    "q_el_tissue": "elastic regime: decay rate of Tissue.steady_state (1/L_h)",
    "q_el_linear": "elastic regime: decay rate of the linearised chain (1/L_h)",
    "q_el_exact": "elastic regime: exact discrete decay rate (1/L_h)",
    "q_el_cont": "elastic regime: continuum decay rate sqrt(k) (1/L_h)",
    "L_c": "transition length -Delta p/(2 p'(0)), cells (L_h)",
    "L_c_cont": "transition length, continuum (L_h)",
    "L_c_asym": "transition length, first-order asymptotics (L_h)",
    "Delta_p_cont": "pressure drop P- - P+ across the step, continuum (E0)",
    "Delta_p_asym": "pressure drop, first-order asymptotics (E0)",
    "jump": "growth-rate jump at the step, cells (1/tau)",
    "jump_cells": "difference of the growth rates of the two cells beside the step (1/tau)",
    "jump_cont": "growth-rate jump, continuum (1/tau)",
    "jump_asym": "growth-rate jump, first-order asymptotics (1/tau)",
    "amplification": "growth-rate jump over its value without water flux, cells (-)",
    "amplification_cont": "the same, continuum (-)",
    "amplification_asym": "the same, asymptotics 1 + 1/k (-)",
    "max_p_asym_err": "max |p_continuum - p_asymptotic| / Delta p (-)",
    "min_growth_excess": "min over cells of p/E - eps* (negative: that cell shrinks) (-)",
    "step_uniformity": "elastic regime: max |p - p*| of a stiffness step alone (E0)",
})

TIP_COLUMNS = dict(_COMMON_COLUMNS, **{
    "eta": "softening at the apex: E = E0 (1 - eta exp(-s/sigma)) (-)",
    "sigma": "decay length of the softening (L_h)",
    "s_max": "length of the chain and of the continuum domain (L_h)",
    "err_p": "max over cells of |p_i - p(s_i)| / max |p - p*| (continuum) (-)",
    "err_p_rms": "RMS of the same over the growth zone and five decay lengths (-)",
    "Sigma": "length of the growth zone, cells (L_h)",
    "Sigma_cont": "length of the growth zone, continuum (L_h)",
    "err_Sigma": "|Sigma - Sigma_cont| / Sigma_cont (-)",
    "v_inf": "velocity at the end of the growth zone, cells (L_h/tau)",
    "v_inf_cont": "the same, continuum (L_h/tau)",
    "err_v_inf": "|v_inf - v_inf_cont| / v_inf_cont (-)",
    "v_far": "flux of grown material at the base, cells (L_h/tau)",
    "v_far_cont": "the same, continuum (L_h/tau)",
    "err_v_far": "|v_far - v_far_cont| / v_far_cont (-)",
    "newton_iterations": "Newton iterations of the discrete solve",
    "residual": "final residual of the discrete solve",
})

DISC_COLUMNS = {
    "scene": "validity study the row belongs to",
    "rim": "how the rim is cut: 'cut' (walls cut by the circle) or 'wall' (whole cells)",
    "radius": "disc radius a (L_h)",
    "q": "uniform sink zeta_dot - xi_f of the stem (1/tau)",
    "p_a": "pressure at the rim (mu)",
    "l_over_a": "cell size over the disc radius, l/a (-)",
    "l": "cell spacing (L_h)",
    "n_cells": "number of cells of the disc",
    "K_eff": "permeability of the periodic hexagonal lattice at that spacing (L_h^2/(tau mu))",
    "err_p": "max over cells of |p_i - p(r_i)| relative to the pressure drop q a^2/(4 K) (-)",
    "err_rms": "RMS of the same (-)",
    "err_centre": "the same at the centre cell (-)",
    "flux_balance": "water taken up at the rim over the water consumed inside (1: balanced)",
    "stem_parabola_err": "max |p - parabola| of the steady stem itself (mu)",
}

TISSUE_COLUMNS = {
    "scene": "validity study the row belongs to",
    "n_cells": "number of cells of the tissue", "dim": "dimension of the tissue",
    "axis": "axis along which the stiffness varies",
    "err_max": "max over cells of |p_i - p(s_i)| / Delta p (continuum) (-)",
    "err_rms": "RMS of the same (-)",
    "Delta_p": "pressure drop max p - min p of the continuum (pressure)",
    "K": "permeability along the axis used by the continuum ([L]^2/([T][P]))",
    "K_source": "where K came from", "L_h": "sqrt(K E tau) with the mean E ([L])",
    "L_h_E_min": "sqrt(K E tau) with the smallest E ([L])",
    "L_h_E_max": "sqrt(K E tau) with the largest E ([L])",
    "l": "cell size (mean cell volume)^(1/dim) ([L])",
    "cells_per_L_h": "L_h / l (-)",
    "continuum_resolution_error": "change of the continuum reference on a grid twice as "
                                  "coarse, relative to Delta p (-)",
}

_STUDY_COLUMNS = {"competition": COMPETITION_COLUMNS, "tip": TIP_COLUMNS,
                  "disc": DISC_COLUMNS, "tissue": TISSUE_COLUMNS}


def column_meanings(name, keys):
    """What each stored column of study ``name`` means, with its unit, for the given keys.

    ``order_X`` is the fitted order of ``X`` against ``h`` (least-squares slope of ``log X``
    against ``log h`` over the three finest resolutions), ``order_all_X`` over all of them.
    """
    table = _STUDY_COLUMNS.get(name, {})
    out = {}
    for key in keys:
        if key.startswith("order_all_"):
            base = key[len("order_all_"):]
            out[key] = f"fitted order of {base} against the cell size, all resolutions (-)"
        elif key.startswith("order_"):
            base = key[len("order_"):]
            out[key] = f"fitted order of {base} against the cell size, three finest (-)"
        else:
            out[key] = table.get(key, _COMMON_COLUMNS.get(key, f"see help(homogenisation."
                                                                f"compare), study {name!r}"))
    return out


def _percent(x):
    return f"{100.0 * x:.2g} %" if x >= 1e-4 else f"{100.0 * x:.1e} %"


def summary_lines(report):
    """The answer of a validity study in plain words and units, one line per cell size.

    E.g. ``"eta = 0.3, L_h/l = 4 (128 cells): max error 1.1 % of the pressure drop (RMS
    0.3 %); step through cell centres: 12 %"``, then the fitted order per series.
    """
    name, rows, orders = report["name"], report["rows"], report["orders"]
    lines = []
    if name == "competition":
        for r in rows:
            line = (f"eta = {r['eta']:g}, L_h/l = {r['cells_per_L_h']:.3g} ({r['n_cells']} "
                    f"cells): max error {_percent(r['err_max'])} of the pressure drop "
                    f"(RMS {_percent(r['err_rms'])})")
            if "err_max_centre" in r:
                line += f"; step through cell centres: {_percent(r['err_max_centre'])}"
            lines.append(line)
        for o in orders:
            lines.append(f"eta = {o['eta']:g}: the max error falls like (l/L_h)^"
                         f"{o['order_err_max']:.2f} (three finest cell sizes)")
    elif name == "tip":
        for r in rows:
            lines.append(f"L_h/l = {r['cells_per_L_h']:.3g} ({r['n_cells']} cells): max "
                         f"pressure error {_percent(r['err_p'])} of max|p - p*|, growth-zone "
                         f"length off by {_percent(r['err_Sigma'])}, v_inf by "
                         f"{_percent(r['err_v_inf'])}")
        for o in orders:
            lines.append(f"the pressure error falls like (l/L_h)^{o['order_err_p']:.2f}")
    elif name == "disc":
        for r in rows:
            lines.append(f"rim {r['rim']}, a/l = {1.0 / r['l_over_a']:.3g} ({r['n_cells']} "
                         f"cells): max error {_percent(r['err_p'])} of the pressure drop "
                         f"q a^2/4K (centre {_percent(r['err_centre'])})")
        for o in orders:
            lines.append(f"rim {o['rim']}: the max error falls like (l/a)^"
                         f"{o['order_err_p']:.2f}")
    elif name == "tissue":
        for r in rows:
            lines.append(f"L_h/l = {r['cells_per_L_h']:.3g} ({r['n_cells']} cells, L_h with "
                         f"the mean E and K {r['K_source']}): max error "
                         f"{_percent(r['err_max'])} of the pressure drop (RMS "
                         f"{_percent(r['err_rms'])}; continuum reference resolved to "
                         f"{_percent(r['continuum_resolution_error'])})")
    return lines


def _write_csv(path, rows):
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})
    os.replace(tmp, path)


def _figures(out_dir, rows, orders, etas, hs, params):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from continuum import asymptotics as asy

    files = []
    eta = max(etas)
    scene = CompetitionScene(eta, params["k"], params["p_star"], params["eps_star"],
                             params["half_length"])
    fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    s = np.linspace(-4, 4, 801)
    ax.plot(s, instantaneous_continuum(s, scene)["p"], "k-", lw=1.5, zorder=5,
            label="continuum (exact)")
    ax.plot(s, asy.competition_asymptotic(s, eta=eta, k=params["k"], p_star=params["p_star"],
                                          eps_star=params["eps_star"]),
            "k:", label="first order in eta (asymptotics)")
    for h in [h for h in hs if h >= 0.25] or hs[:1]:  # finer chains hide the curve
        res = competition_chain(scene, h)
        sel = np.abs(res["x"]) <= 4
        ax.plot(res["x"][sel], res["p"][sel], "o-", ms=3, lw=0.8, label=f"cells, h = {h:g} L_h")
    ax.set_xlabel("s / L_h")
    ax.set_ylabel("p / E0")
    ax.set_title(f"competition, instantaneous problem: eta = {eta:g}, k = {params['k']:g}")
    ax.legend(fontsize=7)
    path = os.path.join(out_dir, "competition_profiles.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    files.append(path)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for eta_, o in zip(etas, orders):
        sub = [r for r in rows if r["eta"] == eta_]
        h = np.array([r["h"] for r in sub])
        axes[0].loglog(h, [r["err_max"] for r in sub], "o-",
                       label=f"eta={eta_:g}, step on face (order {o['order_err_max']:.2f})")
        if "err_max_centre" in sub[0]:
            axes[0].loglog(h, [r["err_max_centre"] for r in sub], "s--",
                           label=f"eta={eta_:g}, step on centre "
                                 f"(order {o['order_err_max_centre']:.2f})")
        axes[1].loglog(h, [abs(r["q_plus"] - r["q_plus_cont"]) for r in sub], "o-",
                       label=f"|q+ - sqrt(m+)|, eta={eta_:g}")
        axes[1].loglog(h, [abs(r["q_plus"] - r["q_plus_exact"]) + 1e-17 for r in sub], "x:",
                       label=f"|q+ - q_h (exact discrete)|, eta={eta_:g}")
    sub = [r for r in rows if r["eta"] == etas[0]]
    h = np.array([r["h"] for r in sub])
    axes[1].loglog(h, [abs(r["q_el_linear"] - r["q_el_cont"]) for r in sub], "d-",
                   label="elastic |q - sqrt(k)|")
    axes[1].loglog(h, [abs(r["q_el_tissue"] - r["q_el_exact"]) for r in sub], "d:",
                   label="elastic, Tissue.steady_state vs q_h")
    axes[0].set_xlabel("h = l / L_h")
    axes[0].set_ylabel("max |p_i - p(s_i)| / Delta p")
    axes[1].set_xlabel("h = l / L_h")
    axes[1].set_ylabel("decay rate error (1/L_h)")
    for a in axes:
        a.legend(fontsize=7)
        a.grid(True, which="both", alpha=0.3)
    path = os.path.join(out_dir, "competition_convergence.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    files.append(path)
    return files


from .studies import STUDIES as _STUDIES  # noqa: E402  (the table of studies)

#: The study names (:data:`homogenisation.studies.STUDIES`, the one table of studies).
SCENES = tuple(_STUDIES)

#: One line per study: what it compares and the knobs ``run_validity_study`` takes.
STUDY_HELP = {name: s.line for name, s in _STUDIES.items()}


def _extra_figures(out_dir, name, rows, orders):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    if name == "tip":
        h = [r["h"] for r in rows]
        o = orders[0]
        for key, lab in (("err_p", "max |p_i - p(s_i)| / max|p - p*|"),
                         ("err_Sigma", "|Sigma_h - Sigma| / Sigma"),
                         ("err_v_inf", "|v_inf,h - v_inf| / v_inf")):
            ax.loglog(h, [r[key] for r in rows], "o-", label=f"{lab} (order {o['order_' + key]:.2f})")
        ax.set_xlabel("h = l / L_h")
        ax.set_title("tip growth: cells vs continuum.tip_growth(method='full')")
    else:
        for o in orders:
            sub = [r for r in rows if r["rim"] == o["rim"]]
            ax.loglog([r["l_over_a"] for r in sub], [r["err_p"] for r in sub], "o-",
                      label=f"rim = {o['rim']} (order {o['order_err_p']:.2f})")
        ax.set_xlabel("l / a")
        ax.set_title("disc of cells vs the stem parabola with K_eff")
    ax.set_ylabel("relative error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    path = os.path.join(out_dir, f"{name}_convergence.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return [path]


def tip_report(out_dir, quick, **p):
    """The ``tip`` study (:func:`tip_study`) with its tables and figure in ``out_dir``."""
    return _run_extra("tip", out_dir, p)


def disc_report(out_dir, quick, **p):
    """The ``disc`` study (:func:`disc_study`) with its tables and figure in ``out_dir``."""
    return _run_extra("disc", out_dir, p)


def _run_extra(name, out_dir, p):
    p = dict(p)
    if name == "tip":
        hs = tuple(p.pop("hs"))
        rows, orders = tip_study(hs, **p)
        p["hs"] = hs
    else:
        ratios = tuple(p.pop("ratios"))
        rows, orders = disc_study(ratios, **p)
        p["ratios"] = ratios
    os.makedirs(out_dir, exist_ok=True)
    files = [os.path.join(out_dir, f"{name}_table.csv"), os.path.join(out_dir, f"{name}_orders.csv")]
    _write_csv(files[0], rows)
    _write_csv(files[1], orders)
    files += _extra_figures(out_dir, name, rows, orders)
    return _finish_report(out_dir, dict(name=name, parameters={
        k: (list(v) if isinstance(v, tuple) else v) for k, v in p.items()},
        rows=rows, orders=orders, files=files))


def _finish_report(out_dir, report):
    """Add the column meanings and the plain-words summary, and write them beside the tables."""
    keys = []
    for r in report["rows"] + report["orders"]:
        keys += [k for k in r if k not in keys]
    report["columns"] = column_meanings(report["name"], keys)
    report["summary"] = summary_lines(report)
    name = report["name"]
    path = os.path.join(out_dir, f"{name}_columns.csv")
    _write_csv(path, [dict(column=k, meaning=v) for k, v in report["columns"].items()])
    text = os.path.join(out_dir, f"{name}_summary.txt")
    with open(text + ".tmp", "w") as fh:
        fh.write("\n".join(report["summary"]) + "\n")
    os.replace(text + ".tmp", text)
    report["files"] += [path, text]
    return report


def tissue_report(out_dir, quick, **params):
    """The ``tissue`` study (:func:`tissue_study`) with its tables in ``out_dir``."""
    params = {k: v for k, v in params.items() if v is not None}
    res = tissue_study(**params)
    row = {k: v for k, v in res.items() if np.ndim(v) == 0 and not isinstance(v, dict)}
    os.makedirs(out_dir, exist_ok=True)
    files = [os.path.join(out_dir, "tissue_table.csv"),
             os.path.join(out_dir, "tissue_profile.csv")]
    _write_csv(files[0], [row])
    _write_csv(files[1], [dict(s=a, p_cells=b, p_continuum=c)
                          for a, b, c in zip(res["s"], res["p"], res["p_continuum"])])
    parameters = {k: v for k, v in params.items() if k in ("axis", "K", "n_continuum")}
    return _finish_report(out_dir, dict(name="tissue", parameters=parameters, rows=[row],
                                        orders=[], files=files, profile=res))


def run_validity_study(name="competition", out_dir=".", quick=False, **params):
    """Run a validity study, write its CSV tables and PNG figures into ``out_dir``.

    Parameters
    ----------
    name : str
        A study of :data:`homogenisation.studies.STUDIES` (its function, knobs and their
        defaults; one line each in ``STUDY_HELP``): ``"competition"``, ``"tip"``,
        ``"disc"``, ``"tissue"``, ``"vertex"``
        (:func:`homogenisation.vertex_comparison.validity_report`) or ``"field"``
        (:func:`homogenisation.field_validity.run_field_study`, whose report holds
        ``answers`` rather than ``orders``). ``"tissue"`` (:func:`tissue_study`,
        see ``TISSUE_DOC``; ``**params``: ``tissue`` (required), ``axis, K, stiffness,
        n_continuum``) writes ``tissue_table.csv`` and ``tissue_profile.csv``. ``"tip"`` (:func:`tip_study`, see ``TIP_DOC``; ``**params``: ``hs, k,
        eta, sigma, eps_star, p_star, s_max``; quick: ``h = 1, 0.5, 0.25``) and ``"disc"``
        (:func:`disc_study`, see ``DISC_DOC``; ``**params``: ``ratios, radius, q, p_a,
        cylinder, rims``; quick: ``l/a = 1/4, 1/8, 1/16``) write ``<name>_table.csv``,
        ``<name>_orders.csv`` and ``<name>_convergence.png``; the rest of this docstring
        describes ``"competition"``.
    out_dir : str or path
        Created if missing. Files: ``<name>_table.csv`` (one row per ``(eta, h)``),
        ``<name>_orders.csv`` (fitted orders per ``eta``), ``<name>_profiles.png``,
        ``<name>_convergence.png``.
    quick : bool
        Fewer resolutions (``h = 1, 0.5, 0.25``), one softening (``eta = 0.3``), no
        centre-placement runs.
    **params
        ``etas``, ``hs``, ``k``, ``p_star``, ``eps_star``, ``half_length`` overriding the
        defaults of :func:`competition_study` (``k = 1``, ``p* = eps* = 0.1``, ``L = 16``).

    Every study also writes ``<name>_columns.csv`` (each stored column's meaning and unit)
    and ``<name>_summary.txt`` (the answer in words, :func:`summary_lines`).

    Returns
    -------
    dict
        ``name``, ``parameters``, ``rows`` (the table), ``orders``, ``files``, ``columns``
        (column -> meaning), ``summary`` (lines in plain words).
    """
    from .studies import study

    return study(name).run(out_dir, quick, **params)


def competition_report(out_dir, quick, **p):
    """The ``competition`` study (:func:`competition_study`) with its tables and figures in
    ``out_dir`` (``quick``: no centre-placement runs)."""
    name = "competition"
    rows, orders = competition_study(tuple(p["etas"]), tuple(p["hs"]), k=p["k"],
                                     p_star=p["p_star"], eps_star=p["eps_star"],
                                     half_length=p["half_length"], centre=not quick)
    os.makedirs(out_dir, exist_ok=True)
    files = [os.path.join(out_dir, f"{name}_table.csv"), os.path.join(out_dir, f"{name}_orders.csv")]
    _write_csv(files[0], rows)
    _write_csv(files[1], orders)
    files += _figures(out_dir, rows, orders, tuple(p["etas"]), tuple(p["hs"]), p)
    return _finish_report(out_dir, dict(name=name, parameters={
        k: (list(v) if isinstance(v, tuple) else v) for k, v in p.items()},
        rows=rows, orders=orders, files=files))


if __doc__ is not None:  # the tip and disc scenes are documented in the module docstring too
    __doc__ += TIP_DOC + DISC_DOC + TISSUE_DOC
