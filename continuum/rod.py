r"""The dynamic growing rod of the paper, Sec. 3 (eqs 1d-eulerian, 1d-eulerian-nondim).

Units (nondimensional, as in the paper): time ``tau``, pressure ``E0``, length
``L_h = sqrt(K0 E0 tau)``, velocity ``L_h/tau``; the permeability ``K`` is in units of ``K0``
(``K = 1`` is the paper's case), the bulk rate ``k`` in ``1/tau`` (``xi_f = k (p* - p)``).

Model
-----
The rod is discretised on the *material* (Lagrangian) grid: finite volume ``i`` is the
material segment ``[S0_{i-1/2}, S0_{i+1/2}]`` of the initial configuration. Its state is its
current length ``l_i`` (volume per unit cross-section) and its grown length ``g_i``; the
elastic stretch is ``alpha_i = l_i/g_i``, the strain ``eps_i = alpha_i - 1``, the pressure
``p_i = f_i eps_i`` (Hooke, ``f_i = f(S0_i)`` at the cell centre) and, with a uniform osmotic
pressure, ``psi_i = p_i`` (every water potential below is measured in pressure units relative
to that uniform osmotic offset). The equations are::

    dl_i/dt = F_{i-1/2} - F_{i+1/2} + k_i l_i (p*_i - psi_i)       (mass, eqn balance-1d-mass)
    dg_i/dt = g_i (eps_i - eps*)_+           (growth="linear")
            = g_i (alpha_i^2 - alpha*^2)_+ / 2 (growth="green", the finite-strain law)

with the Darcy flux through face ``j``, ``F_j = -K dpsi/ds`` (positive towards increasing
``s``), discretised as ``F_j = c_j (psi_left - psi_right)`` with the conductance of the two
half cells in series, ``c_j = 1/(l_left/(2 K_left) + l_right/(2 K_right))``: the
cell-centred finite-volume scheme with harmonic face permeabilities, second order on smooth
non-uniform grids, exact at material interfaces placed on faces. Because the *current* lengths
enter, ``K`` is a permeability of the current configuration as in the paper (the conductances
change as the rod grows; ``hydraulics="cellular"`` freezes them instead, see below). Summing the
mass equation over the cells gives ``dL/dt = (boundary inflow) + integral of xi_f ds``
exactly: this is the water balance the result reports. Integrating ``dl/dt`` per cell is the
Lagrangian form of eqn balance-1d-mass; ``(dl/dt)/l = (d alpha/dt)/alpha + (dg/dt)/g`` is eqn
continuum-ortega with exact kinematics (the paper's nondimensional form is its ``O(eps)``
linearisation ``(d alpha/dt)/alpha ~ d eps/dt``).

Boundary conditions (each end): no flux; Dirichlet ``psi = psi_b``, imposed through the
half-cell conductance ``2 K/l`` between the end cell centre and the boundary; Robin with
inward flux ``kr (psi_e - psi)``, imposed through the series conductance
``1/(1/kr + l/(2 K))``. (Paper erratum: eqn robin reads ``-K grad psi . n = k (psi* - psi)``
with ``n`` the outer normal, which would make water leave when the outside is wetter; the
physical condition, used here, is ``-K grad psi . n = kr (psi - psi_e)``. Its ``kr -> inf``
limit is eqn dirichlet either way.)

Relation with cellnet
---------------------
A cell-centred finite-volume rod of spacing ``h`` *is* a chain of Lockhart cells of length
``h`` (see :doc:`/theory/rod`): ``E_i = f_i``, ``tau = 1``, ``eps*``, bulk ``k``, ``psi* = p*``, wall
conductance ``kappa_j = c_j`` (``= K/h`` on a uniform grid), end-cell outer conductance
``c^e = c_0, c_n`` (the boundary faces above) towards ``psi^e = psi_b``. With
``hydraulics="cellular"`` the conductances keep their initial values (the permeability
scales with the local stretch, the Lockhart chain without division) and :meth:`Rod.simulate`
builds that :class:`cellnet.Tissue` and runs cellnet's compiled Rodas4 chain loop verbatim.
The paper's continuum (``hydraulics="eulerian"``, default) has state-dependent conductances,
so its Jacobian has extra tridiagonal terms ``dc_j/dl = -c_j^2/(2K)``; it runs the compiled
loop :func:`rod_integrate` below, a line-by-line sibling of
:func:`cellnet.numerics._kernels.chain_integrate` that calls cellnet's kernels (Rodas4 tableau, growth
law, error norm, step controller, Hermite output) and differs only in the stage solve
(general tridiagonal Thomas instead of the symmetric one) and the face conductances.

Osmolyte transport (``osmolytes=dict(...)``)
--------------------------------------------
Only when the scene asks for it (non-uniform or time-varying osmotic pressure); with
``osmolytes=None`` nothing above changes, not one operation. Each cell then also carries its
osmolyte amount ``n_i`` (per unit cross-section, in pressure units times length: the van 't
Hoff ``pi = R_g theta phi_o/v_o`` in units of ``E0``, eqn 1d-osmotic-potential), with
``pi_i = n_i/l_i`` and ``psi_i = p_i - pi_i + pi_ref`` (``pi_ref``: the osmotic offset the
scene's potentials ``p*``, ``psi_b`` are measured from; the two-variable model is
``pi = pi_ref``). The water equations are unchanged with that ``psi`` (so water moves towards
high ``pi``), and eqn balance-1d-osmolyte-mass in material cells reads

    dn_i/dt = Phi_{i-1/2} - Phi_{i+1/2} + l_i xi_o,i
    Phi_j   = chi F_j pi_upwind(F_j) + d_j (pi_left - pi_right)

with ``F_j`` the very face water fluxes of the mass equation, ``pi_upwind`` the osmotic
pressure of the cell the water comes from, and ``d_j = 1/(l_left/(2 D_left) +
l_right/(2 D_right))`` the diffusive conductance of the two half cells (the Fickian
``j_o = -D d pi/ds`` of the paper's sphere example, same face geometry as ``c_j``; frozen at
the material lengths with ``hydraulics="cellular"``). ``chi = advection`` in [0, 1] is the
fraction of the water's flux relative to the solid that drags the osmolytes: in the Onsager
relations of the general theory (Sec. 2, "Transport") ``w_o`` contains
``L_of w_f/(L_os + L_of)``; ``chi = 1`` (default) moves them with the water, ``chi = 0`` is the
paper's high-drag limit eqn high-drag-w (confined to the solid up to diffusion). The bulk
water source ``xi_f`` is pure water (osmolytes enter only through ``xi_o``). Ends: no osmolyte
flux (default; water leaving there leaves its osmolytes behind), or Dirichlet ``pi = pi_b``:
``Phi = chi q pi_up + (2 D/l)(pi_b - pi_end)`` with ``q`` the water inflow of that end and
``pi_up = pi_b`` for inflow. The scheme is conservative (face fluxes telescope: ``sum n``
changes only by sources and the two ends) and positivity preserving (upwinding: every outflow
of cell ``i`` is proportional to ``n_i``, so ``n >= 0`` for ``xi_o >= 0``). With ``chi = 1``
a uniform ``pi`` stays uniform exactly when no pure water enters (``k = 0``, water ends closed
or carrying that ``pi``) and there is no source: the rod is then the two-variable one.

Integration: the method of lines with :func:`scipy.integrate.solve_ivp` (``"BDF"`` default,
or ``"Radau"``) on the interleaved state ``[l_i, g_i, n_i]`` plus the water and osmolyte
ledgers, with a block-tridiagonal Jacobian by grouped finite differences (9 right-hand-side
evaluations whatever ``n``; the ledger rows are its column sums, their exact derivative, so
both balances hold to round-off). The compiled Rodas4 loop stays the two-variable path only.

Output frame: positions ``s`` are measured so that the material point ``S0 = reference``
stays at ``s = reference`` (the paper's observer on the interface, ``s(0) = v(0) = 0``); the
Eulerian velocity ``v`` is relative to that point.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
from cellnet.numerics import loop as CK
from cellnet.numerics import trackers
from cellnet.numerics import validation
from cellnet.numerics.integrate import WATER_BALANCE_DEFINITION, water_balance
from cellnet.numerics.errors import IntegrationError
from cellnet.numerics.results import RunResult

# the rod by concern: compiled kernels, their numpy twins, stiffness fields and boundary
# conditions; every name stays importable from continuum.rod
from continuum._rod_kernels import (DQ_G, DQ_V, G_D, G_L, G_U, GR_G, GR_V, J_D, J_L, J_U, N_JAC,
    N_ROWS, R_E, R_EPSSTAR, R_INVTAU, R_K, R_KB, R_PSTAR, rod_conductances, rod_factor,
    rod_integrate, rod_jacobian, rod_rhs, rod_solve)  # noqa: F401
from continuum._rod_numpy import (_water_numpy, conductances_numpy, growth_numpy, jacobian_numpy,
    jacobian_sparse, rhs_numpy)  # noqa: F401
from continuum._rod_fields import (_check_eta, _Field, _parse_bc, dirichlet, exponential_stiffness,
    hormone_concentration, hormone_stiffness, no_flux, robin, step_stiffness)  # noqa: F401

GROWTH_LAWS = ("linear", "green")
HYDRAULICS = ("eulerian", "cellular")
METHODS = ("rodas4", "btcs", "BDF", "Radau", "LSODA")
PROGRESS_STEPS = 100  # accepted steps between progress reports of the compiled loops

class Progress:
    """A ``progress(t)`` callable that forwards only strictly increasing times.

    The simulate methods report each time they reach (the start, the pieces of work between,
    the end); a repeated time is dropped. ``Progress(None)`` reports nothing.

    Parameters
    ----------
    progress : callable or None
        ``progress(t)`` with the simulated time (the model's time unit).
    """

    def __init__(self, progress):
        if progress is not None and not callable(progress):
            raise ValueError(f"progress: expected a callable progress(t) or None, got "
                             f"{progress!r}")
        self.progress, self.last = progress, -np.inf

    def __bool__(self):
        return self.progress is not None

    def __call__(self, t):
        t = float(t)
        if self.progress is not None and t > self.last:
            self.last = t
            self.progress(t)

    def event(self):
        """A :func:`scipy.integrate.solve_ivp` event function reporting the time of the
        start and of every accepted step; it never changes sign, so the integration is
        the same as without it."""
        def report(t, y):
            self(t)
            return 1.0
        return report


#: The rod's integration stopped; ``.partial`` holds the result up to there. The same class
#: as :class:`cellnet.IntegrationError` (one error for every model; the name is kept).
RodIntegrationError = IntegrationError


class _Trackers:
    """The rod's side of the tracker interface (:mod:`cellnet.numerics.trackers`).

    Outputs are reported in order once their rows are computed, with ``state`` holding
    ``length``/``grown_length`` (also as ``volume``/``grown_volume``, the names every model
    shares) and ``steps``; the compiled loop's pauses (every ``steps`` accepted steps asked
    for by the callbacks) are reported as ``kind == "pause"``. The first exception a
    callback raises is kept in :attr:`failure` with the number of rows reported before it.
    """

    def __init__(self, callbacks, t_eval):
        self.callbacks = trackers.checked_callbacks(callbacks)
        self.t_eval = t_eval
        self.done = 0
        self.failure = None

    def __bool__(self):
        return bool(self.callbacks)

    @property
    def steps(self):
        return trackers.pause_steps(self.callbacks)

    def outputs(self, out_V, out_G, upto, steps):
        while self.callbacks and self.failure is None and self.done < upto:
            r = self.done
            exc = trackers.notify(self.callbacks, float(self.t_eval[r]), {
                "kind": "output", "length": out_V[r], "grown_length": out_G[r],
                "volume": out_V[r], "grown_volume": out_G[r], "steps": steps})
            if exc is not None:
                self.failure = (exc, r)
            self.done += 1

    def pause(self, t, V, G, steps):
        if self.callbacks and self.failure is None:
            exc = trackers.notify(self.callbacks, float(t), {
                "kind": "pause", "length": V, "grown_length": G, "volume": V,
                "grown_volume": G, "steps": steps})
            if exc is not None:
                self.failure = (exc, self.done)


# ------------------------------------------------------------------------------------------
# osmolyte transport (three fields per cell; method of lines, see the module docstring)
# ------------------------------------------------------------------------------------------

class _Osmolytes:
    """Parsed ``osmolytes=`` of :class:`Rod` (per-cell arrays, boundary data)."""

    KEYS = ("pi0", "D", "source", "advection", "left", "right", "pi_ref")

    def __init__(self, spec, S0):
        if not isinstance(spec, dict):
            raise ValueError(f"osmolytes: expected None or a dict with keys {self.KEYS}, got "
                             f"{spec!r}")
        unknown = sorted(set(spec) - set(self.KEYS))
        if unknown:
            raise ValueError(f"osmolytes: unknown key(s) {unknown}; expected {self.KEYS}")
        self.pi0 = _per_cell("osmolytes['pi0']", spec.get("pi0", 0.0), S0, lower=0.0)
        self.D = _per_cell("osmolytes['D']", spec.get("D", 0.0), S0, lower=0.0)
        src = spec.get("source", 0.0)
        if callable(src):
            try:
                val = np.asarray(src(0.0, S0), dtype=float)
            except Exception as exc:
                raise ValueError(f"osmolytes['source']: the callable source(t, S0) raised "
                                 f"{exc!r}") from exc
            if val.ndim == 0:
                val = np.full(S0.size, float(val))
            if val.shape != S0.shape or not np.all(np.isfinite(val)):
                raise ValueError(f"osmolytes['source']: source(t, S0) must return finite "
                                 f"values of shape ({S0.size},), got shape {val.shape}")
            self.source_fn = src
            self.source = None
        else:
            self.source_fn = None
            self.source = _per_cell("osmolytes['source']", src, S0)
        try:
            adv = float(spec.get("advection", 1.0))
        except (TypeError, ValueError):
            adv = float("nan")
        if not (0.0 <= adv <= 1.0):
            raise ValueError(f"osmolytes['advection']: must lie in [0, 1], got "
                             f"{spec.get('advection')!r}")
        self.advection = adv
        try:
            pi_ref = float(spec.get("pi_ref", 0.0))
        except (TypeError, ValueError):
            pi_ref = float("nan")
        if not np.isfinite(pi_ref):
            raise ValueError(f"osmolytes['pi_ref']: expected a finite number, got "
                             f"{spec.get('pi_ref')!r}")
        self.pi_ref = pi_ref
        # boundary data: open (0/1) and pi_b per end
        self.obc = np.zeros((2, 2))
        for col, side in enumerate(("left", "right")):
            b = spec.get(side, "no-flux")
            ok = False
            if b is None or (isinstance(b, str) and b.lower() in ("no-flux", "noflux")):
                ok = True
            elif isinstance(b, (tuple, list)) and len(b) == 2 and str(b[0]).lower() == \
                    "dirichlet":
                try:
                    pib = float(b[1])
                except (TypeError, ValueError):
                    pib = float("nan")
                if np.isfinite(pib) and pib >= 0:
                    self.obc[:, col] = (1.0, pib)
                    ok = True
            elif isinstance(b, (tuple, list)) and len(b) == 1 and str(b[0]).lower() in (
                    "no-flux", "noflux"):
                ok = True
            if not ok:
                raise ValueError(f"osmolytes['{side}']: expected 'no-flux' or ('dirichlet', "
                                 f"pi_b) with pi_b >= 0, got {b!r}")

    def xi(self, t, S0):
        """The source ``xi_o`` per unit current length at time ``t`` (units E0/tau)."""
        if self.source_fn is None:
            return self.source
        return np.asarray(self.source_fn(t, S0), dtype=float) * np.ones(S0.size)


def osmolyte_rhs_numpy(V, G, N, xi, P, bc, eulerian, c0, green, D, adv, obc, pi_ref, h):
    """Right-hand side of the rod with osmolyte transport (plain numpy, vectorised).

    ``N`` are the osmolyte amounts per cell (``pi l``, units E0 L_h), ``xi`` the source per
    unit current length. Returns ``fV, fG, fN, water inflow, osmolyte inflow``; the inflows are
    ``sum(fV)`` and ``sum(fN)`` up to round-off. ``h``: the material cell lengths (frozen
    diffusive geometry when ``eulerian`` is False).
    """
    pi = N / V
    psi = P[R_E] * (V / G - 1.0) - pi + pi_ref
    fV, fG, flow, qL, qR, water_in = _water_numpy(V, G, psi, P, bc, eulerian, c0, green)
    # osmolytes: upwind advection with the face water flux, diffusion through the half cells
    geo = V if eulerian else h
    with np.errstate(divide="ignore"):
        half = np.where(D > 0, 0.5 * geo / np.where(D > 0, D, 1.0), np.inf)
    dcond = 1.0 / (half[:-1] + half[1:])
    up = np.where(flow > 0, pi[:-1], pi[1:])
    phi = adv * flow * up + dcond * (pi[:-1] - pi[1:])
    src = xi * V
    fN = src.copy()
    fN[1:] += phi
    fN[:-1] -= phi
    ends = [0.0, 0.0]
    for side, i, q in ((0, 0, qL), (1, -1, qR)):
        if obc[0, side] > 0:
            pib = obc[1, side]
            ph = adv * q * (pib if q > 0 else pi[i]) + (pib - pi[i]) / half[i]
            fN[i] += ph
            ends[side] = ph
    return fV, fG, fN, water_in, float(src.sum() + ends[0] + ends[1])


def _osmolyte_pack(fV, fG, fN, qw, qo):
    n = fV.size
    f = np.empty(3 * n + 2)
    f[0:3 * n:3], f[1:3 * n:3], f[2:3 * n:3] = fV, fG, fN
    f[-2], f[-1] = qw, qo
    return f


def osmolyte_jacobian_fd(fun, y, f0, scale):
    """Sparse Jacobian of the interleaved system ``y = [l_0, g_0, n_0, l_1, ..., Q_w, Q_o]``.

    Block-tridiagonal (3 variables per cell) by grouped forward differences: 9 evaluations of
    ``fun`` whatever ``n`` (columns of cells ``i = r mod 3`` perturbed together). The two
    ledger rows are the column sums of the ``l`` and ``n`` rows, which is their exact
    derivative (the inflows are the sums of the rates), so ``sum(l) - Q_w`` and
    ``sum(n) - Q_o`` have identically zero Jacobian rows: the implicit solver keeps the
    balances to round-off. The ledger columns are zero (nothing depends on them).
    """
    import scipy.sparse as sp

    m = y.size
    n = (m - 2) // 3
    rows, cols, vals = [], [], []
    cells = np.arange(n)
    for r in range(3):
        sel = cells[cells % 3 == r]
        for k in range(3):
            c = 3 * sel + k
            d = 1.49e-8 * np.maximum(np.abs(y[c]), scale[c])
            yp = y.copy()
            yp[c] += d
            d = yp[c] - y[c]
            df = fun(yp) - f0
            for off in (-1, 0, 1):
                nb = sel + off
                ok = (nb >= 0) & (nb < n)
                for kk in range(3):
                    rr = 3 * nb[ok] + kk
                    rows.append(rr)
                    cols.append(c[ok])
                    vals.append(df[rr] / d[ok])
    rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    J = sp.csr_matrix((vals, (rows, cols)), shape=(m, m))
    colsum_l = np.asarray(J[0:3 * n:3].sum(axis=0)).ravel()
    colsum_n = np.asarray(J[2:3 * n:3].sum(axis=0)).ravel()
    ledger = sp.csr_matrix(np.vstack([colsum_l, colsum_n]))
    J = sp.vstack([J[:3 * n], ledger], format="csc")
    return J


# ------------------------------------------------------------------------------------------
# the model
# ------------------------------------------------------------------------------------------

@dataclass
class RodResult(RunResult):
    """Trajectory of :meth:`Rod.simulate` (time-first arrays, ``n`` material cells).

    Attributes
    ----------
    t : (n_t,)
        Output times (``tau``).
    S0 : (n,)
        Material cell centres (initial configuration, ``L_h``); ``faces0`` (n+1,) the faces.
    s : (n_t, n)
        Current positions of the material cell centres (``L_h``), with the material point
        ``S0 = reference`` held at ``s = reference``; ``s_faces`` (n_t, n+1) the faces.
    p, eps : (n_t, n)
        Pressure (``E0``) and elastic strain ``l/g - 1`` per cell; ``psi`` the water
        potential (``= p``).
    v : (n_t, n)
        Eulerian velocity of the cell centres relative to the reference point (``L_h/tau``);
        ``v_faces`` (n_t, n+1) at the faces.
    cell_length, grown_length : (n_t, n)
        Current and grown cell lengths (``L_h``).
    length : (n_t,)
        Current rod length (``L_h``).
    inflow : (n_t,)
        Total water uptake rate (bulk + boundaries, ``L_h/tau``) at the output times.
    stats : dict
        Counters, ``exchanged_volume`` (water taken up, the ledger), ``water_balance_error``
        (relative to ``water_balance_scale``, the initial rod length plus the absolute
        exchanged volume, as :class:`cellnet.Tissue` reports it; the formula in
        ``water_balance_definition``), ``method``, ``compile_seconds``, ``run_seconds``. With osmolytes also
        ``exchanged_osmolyte`` (osmolytes taken up through sources and ends, ``E0 L_h``) and
        ``osmolyte_balance_error`` (relative to the initial total amount).
    pi, osmolyte : (n_t, n) or None
        With ``osmolytes``: the osmotic pressure ``pi = n/l`` (``E0``) and the osmolyte amount
        ``n`` (``E0 L_h``, per unit cross-section) per cell; ``psi = p - pi + pi_ref``.
        ``None`` without osmolytes.
    """

    t: np.ndarray
    S0: np.ndarray
    faces0: np.ndarray
    s: np.ndarray
    s_faces: np.ndarray
    p: np.ndarray
    eps: np.ndarray
    psi: np.ndarray
    v: np.ndarray
    v_faces: np.ndarray
    cell_length: np.ndarray
    grown_length: np.ndarray
    length: np.ndarray
    inflow: np.ndarray
    pi: np.ndarray | None = None
    osmolyte: np.ndarray | None = None


def _warm_up():
    """Compile (or load from cache) the rod kernels once; returns the seconds it took
    (:func:`cellnet.numerics.loop.warm_up`)."""
    return CK.warm_up("rod", _compile_rod)


def _compile_rod():
    """One short rod run: compiles the rod's kernels."""
    n = 3
    V = np.full(n, 1.1)
    G = np.ones(n)
    P = np.ones((N_ROWS, n))
    bc = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    out = np.empty((1, n))
    rod_integrate(V, G, P, bc, True, np.zeros(n + 1), False, 0.0, 1e-3, 1e-3, 1e-6, 1e-9,
                  1e-12, np.array([1e-3]), 0, out, out.copy(), 10, np.zeros(6), CK.RODAS_A,
                  CK.RODAS_C, CK.RODAS_M, CK.RODAS_GAMMA, 0.0)


def uniform_faces(domain, n_cells, interfaces=()):
    """Piecewise-uniform material faces on ``domain`` with a face on every interface.

    The ``n_cells`` cells are shared between the segments cut by the interfaces in proportion
    to their lengths (at least one per segment), so a uniform grid results whenever the
    interfaces fall on it.
    """
    a, b = (float(x) for x in domain)
    cuts = sorted(x for x in set(interfaces) if a < x < b)
    pts = [a, *cuts, b]
    L = b - a
    counts = [max(1, int(round(n_cells * (q - p) / L))) for p, q in zip(pts[:-1], pts[1:])]
    faces = [np.linspace(p, q, c + 1)[:-1] for p, q, c in zip(pts[:-1], pts[1:], counts)]
    return np.concatenate([*faces, [b]])


def _per_cell(name, value, S0, *, lower=None, strict=False):
    """A per-cell rod parameter: scalar, ``(n,)`` array or callable of ``S0``."""
    return validation.per_item(name, value, S0.size, S0, lower=lower, strict=strict)


class Rod:
    r"""The growing poro-morphoelastic rod of Sec. 3 on a material grid (nondimensional).

    Parameters
    ----------
    faces : (n+1,) array, optional
        Material face coordinates ``S0`` (units ``L_h``), strictly increasing; any
        non-uniform grid. Default: :func:`uniform_faces` on ``domain`` with ``n_cells``.
    domain : (float, float)
        Material extent of the rod when ``faces`` is not given (``L_h``).
    n_cells : int
        Number of finite volumes when ``faces`` is not given.
    stiffness : float, (n,) array or callable of ``S0``
        ``f`` (units ``E0``), ``> 0``, evaluated at the material cell centres; helpers
        :func:`step_stiffness`, :func:`exponential_stiffness`, :func:`hormone_stiffness`.
        A callable with an ``interfaces`` attribute gets a face at each interface (with
        explicit ``faces`` they must already be faces).
    permeability : float, array or callable of ``S0``
        ``K`` (units ``K0``, 1 in the paper), ``> 0``; harmonic (series) face values.
    k : float, array or callable
        Bulk exchange rate (``1/tau``), ``>= 0``: ``xi_f = k (p* - p)``.
    p_star : float, array or callable
        Bulk source potential ``p*`` (``E0``).
    eps_star : float, array or callable
        Growth threshold strain (``>= 0``).
    growth : {"linear", "green"}
        ``(eps - eps*)_+`` (linearised) or the finite-strain Green law
        ``(alpha^2 - alpha*^2)_+/2`` (time unit ``tau``).
    left, right : boundary condition
        ``"no-flux"`` (default), ``("dirichlet", psi_b)``, ``("robin", kr, psi_e)``
        (helpers :func:`no_flux`, :func:`dirichlet`, :func:`robin`).
    hydraulics : {"eulerian", "cellular"}
        ``"eulerian"``: ``K`` per unit *current* length (the paper); ``"cellular"``: face
        conductances frozen at their initial values (a chain of Lockhart cells, run by
        :class:`cellnet.Tissue`).
    reference : float
        Material coordinate held fixed in the output frame (``v = 0`` there); default 0, or the
        left end when 0 is outside the rod.
    osmolytes : None or dict
        ``None`` (default): uniform, constant osmotic pressure, the two-variable model above.
        A dict switches on osmolyte transport (eqn balance-1d-osmolyte-mass, see the module
        docstring), with keys

        ``pi0`` : float, (n,) array or callable of ``S0``
            Initial osmotic pressure ``pi = R_g theta phi_o/v_o`` (``E0``), ``>= 0``.
        ``D`` : float, array or callable
            Osmolyte diffusivity (``L_h^2/tau``), ``>= 0``; harmonic face values. Default 0.
        ``source`` : float, array, or callable ``source(t, S0)``
            ``xi_o`` in pressure units per unit current length (``E0/tau``). Default 0.
        ``advection`` : float in [0, 1]
            Fraction of the water's relative flux that carries the osmolytes (the Onsager
            drag ratio ``L_of/(L_os + L_of)``); 1 (default): they move with the water; 0: the
            paper's high-drag limit (eqn high-drag-w), diffusion only.
        ``left``, ``right`` : ``"no-flux"`` (default) or ``("dirichlet", pi_b)``
            Osmolyte condition at each end; Dirichlet water inflow carries ``pi_b``.
        ``pi_ref`` : float
            Osmotic offset of the scene's water potentials (``p_star`` and the boundary
            ``psi``): ``psi = p - pi + pi_ref``. Default 0 (absolute potentials); the
            two-variable model is the case ``pi = pi_ref`` everywhere.
    """

    def __init__(self, faces=None, *, domain=(-20.0, 20.0), n_cells=400, stiffness=1.0,
                 permeability=1.0, k=0.0, p_star=0.0, eps_star=0.0, growth="linear",
                 left="no-flux", right="no-flux", hydraulics="eulerian", reference=None,
                 osmolytes=None):
        if growth not in GROWTH_LAWS:
            raise ValueError(f"growth: expected one of {GROWTH_LAWS}, got {growth!r}")
        if hydraulics not in HYDRAULICS:
            raise ValueError(f"hydraulics: expected one of {HYDRAULICS}, got {hydraulics!r}")
        interfaces = tuple(getattr(stiffness, "interfaces", ()))
        if faces is None:
            try:
                a, b = (float(x) for x in domain)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"domain: expected (S0_min, S0_max), got {domain!r}") from exc
            if not (np.isfinite(a) and np.isfinite(b) and b > a):
                raise ValueError(f"domain: need finite S0_min < S0_max, got {domain!r}")
            if isinstance(n_cells, bool) or int(n_cells) != n_cells or int(n_cells) < 1:
                raise ValueError(f"n_cells: must be a positive integer, got {n_cells!r}")
            faces = uniform_faces((a, b), int(n_cells), interfaces)
        else:
            faces = np.asarray(faces, dtype=float)
            if faces.ndim != 1 or faces.size < 2:
                raise ValueError(f"faces: expected a 1D array of >= 2 coordinates, got shape "
                                 f"{faces.shape}")
            if not np.all(np.isfinite(faces)) or np.any(np.diff(faces) <= 0):
                raise ValueError("faces: must be finite and strictly increasing")
            for x in interfaces:
                if faces[0] < x < faces[-1] and np.min(np.abs(faces - x)) > 1e-12 * (
                        1 + abs(x)):
                    raise ValueError(f"faces: the stiffness interface at S0={x} is not on a "
                                     "cell face")
        self.faces0 = np.ascontiguousarray(faces)
        self.S0 = 0.5 * (faces[1:] + faces[:-1])
        self.h = np.diff(faces)
        n = self.S0.size
        self.n_cells = n
        self.growth = growth
        self.hydraulics = hydraulics
        self.f = _per_cell("stiffness", stiffness, self.S0, lower=0.0, strict=True)
        self.K = _per_cell("permeability", permeability, self.S0, lower=0.0, strict=True)
        self.k = _per_cell("k", k, self.S0, lower=0.0)
        self.p_star = _per_cell("p_star", p_star, self.S0)
        self.eps_star = _per_cell("eps_star", eps_star, self.S0, lower=0.0)
        self.left = _parse_bc("left", left)
        self.right = _parse_bc("right", right)
        self.bc = np.ascontiguousarray(np.array([self.left, self.right], dtype=float).T)
        if reference is None:
            reference = 0.0 if faces[0] <= 0.0 <= faces[-1] else float(faces[0])
        reference = float(reference)
        if not (faces[0] <= reference <= faces[-1]):
            raise ValueError(f"reference: must lie in the rod [{faces[0]}, {faces[-1]}], got "
                             f"{reference}")
        self.reference = reference
        P = np.zeros((N_ROWS, n))  # cellnet's rows the rod does not use stay zero
        P[R_E], P[R_K], P[R_KB] = self.f, self.K, self.k
        P[R_PSTAR], P[R_EPSSTAR], P[R_INVTAU] = self.p_star, self.eps_star, 1.0
        self.P = np.ascontiguousarray(P)
        # frozen conductances (hydraulics="cellular"): the eulerian ones at the grown lengths
        self.c0 = conductances_numpy(self.h, self.P, self.bc, True, None)
        self.osmolytes = None if osmolytes is None else _Osmolytes(osmolytes, self.S0)

    # -- the equivalent cellnet chain ------------------------------------------------------
    def to_tissue(self):
        """The :class:`cellnet.Tissue` chain equal to this rod with frozen conductances.

        Cells of length ``h_i``, ``E = f``, ``tau = 1``, ``eps*``, ``k``, ``psi* = p*``, wall
        conductances ``c_j`` (``K/h`` on a uniform grid), outer conductance of the end cells
        ``c_0, c_n`` (half cell in series with the Robin coefficient) towards ``psi_b``.
        """
        import cellnet

        n = self.n_cells
        net = cellnet.chain(n, cell_length=self.h)
        kappa_outer = np.zeros(n)
        psi_outer = np.zeros(n)
        if n == 1:
            raise ValueError("to_tissue: needs at least two cells (a single cell has one "
                             "outer conductance for both ends)")
        kappa_outer[0], psi_outer[0] = self.c0[0], self.bc[2, 0]
        kappa_outer[-1], psi_outer[-1] = self.c0[-1], self.bc[2, 1]
        return cellnet.Tissue(net, E=self.f, tau=1.0, eps_star=self.eps_star,
                              kappa=self.c0[1:-1], k=self.k, psi_star=self.p_star,
                              kappa_outer=kappa_outer, psi_outer=psi_outer,
                              growth=self.growth)

    # -- runs ------------------------------------------------------------------------------
    def initial_state(self, strain0=0.0):
        """Current and grown cell lengths at ``t0``: ``g = h``, ``l = h (1 + eps0)``."""
        eps0 = _per_cell("strain0", strain0, self.S0, lower=-1.0, strict=True)
        G = self.h.copy()
        return G * (1.0 + eps0), G

    def simulate(self, t_span, *, strain0=0.0, t_eval=None, rtol=1e-6, atol=None,
                 method=None, fixed_step=None, first_step=None, max_steps=10**6,
                 newton_tol=1e-10, check_conservation=True, progress=None,
                 callbacks=None):
        """Integrate the rod.

        Parameters
        ----------
        t_span : (float, float)
            Start and end time (``tau``).
        strain0 : float, (n,) array or callable of ``S0``
            Initial elastic strain (the initial grown lengths are the material cell lengths).
        t_eval : array, optional
            Sorted output times inside ``t_span``; default 101 uniform times.
        rtol, atol : float
            Local error tolerances (max norm over cells; ``atol`` in length, default
            ``1e-3 rtol`` times the mean cell length). Ignored by ``"btcs"``.
        method : {"rodas4", "btcs", "BDF", "Radau", "LSODA"}, optional
            Default ``"rodas4"``, or ``"BDF"`` with osmolytes (which take ``"BDF"`` or
            ``"Radau"`` only: the method of lines of the module docstring).
            ``"rodas4"``: the compiled adaptive L-stable Rodas4 loop (with
            ``hydraulics="cellular"`` cellnet's chain loop). ``"btcs"``: the paper's baseline,
            backward Euler with Newton iterations, fixed step ``fixed_step``
            (:mod:`continuum._btcs`). Others: :func:`scipy.integrate.solve_ivp` method of lines
            with the exact sparse Jacobian.
        fixed_step : float, optional
            Fixed time step (``rodas4``: no error control; ``btcs``: required).
        first_step, max_steps
            First step (default: Hairer's estimate) and the step budget (``rodas4``).
        newton_tol : float
            ``btcs`` only: Newton tolerance on the relative update.
        check_conservation : bool
            Warn when the water (or osmolyte) balance is off by more than ``1e-9`` relative.
        progress : callable, optional
            ``progress(t)`` with the simulated time reached (``tau``), strictly increasing,
            from ``t0`` to the end of the run (``t_span[1]`` when it succeeds). Called
            between pieces of work that exist anyway, so the result is bit for bit the same
            as without it: ``rodas4`` every ``PROGRESS_STEPS`` accepted steps (the compiled
            loop is resumed where it paused; ``hydraulics="cellular"``: at the checkpoints
            of cellnet's chain loop, written to a temporary folder), the ``solve_ivp``
            methods after every accepted step (an event that never fires), ``btcs`` at the
            start and the end only.
        callbacks : sequence of callables, optional
            Trackers ``cb(t, state)`` (:mod:`cellnet.numerics.trackers`): called at every output time
            once its row is computed (``state["kind"] == "output"``, with ``length``,
            ``grown_length`` and ``steps``) and, for ``rodas4``, at pauses of the compiled
            loop every ``steps`` accepted steps the callbacks ask for (``kind == "pause"``;
            the results are bit for bit those of a run without pauses). The other methods
            report their outputs after the integration. A callback that raises stops the run:
            :class:`cellnet.IntegrationError` from its exception, ``partial`` the result with
            the outputs before the one whose callback raised (later rows NaN).

        Returns
        -------
        RodResult
        """
        report = Progress(progress)
        t0, t1 = validation.time_span(t_span)
        t_eval = validation.output_times(t_eval, t0, t1)
        if method is None:
            method = "rodas4" if self.osmolytes is None else "BDF"
        if method not in METHODS:
            raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
        if self.osmolytes is not None and method not in ("BDF", "Radau"):
            raise ValueError(f"method: with osmolytes expected 'BDF' or 'Radau' (method of "
                             f"lines), got {method!r}")
        rtol, atol = validation.tolerances(rtol, atol, np.mean(self.h))
        fixed_step = validation.optional_positive("fixed_step", fixed_step)
        first_step = validation.optional_positive("first_step", first_step)
        max_steps = validation.integer("max_steps", max_steps, minimum=1)
        V, G = self.initial_state(strain0)
        tracked = _Trackers(callbacks, t_eval)
        report(t0)
        if self.osmolytes is not None:
            return self._tracked(tracked, self._simulate_osmolytes(
                V, G, t0, t1, t_eval, method, rtol, atol, first_step, check_conservation,
                report))
        eulerian = self.hydraulics == "eulerian"
        green = self.growth == "green"
        total0 = float(V.sum())
        compile_seconds = 0.0
        if method == "btcs":
            if fixed_step is None:
                raise ValueError("fixed_step: required by method='btcs' (a fixed-step scheme)")
            from continuum import _btcs
            start = time.perf_counter()
            out_V, out_G, counters, status = _btcs.integrate(
                V, G, self.P, self.bc, eulerian, self.c0, green, t0, t1, fixed_step, t_eval,
                newton_tol=float(newton_tol))
            if not status:
                report(t1)
            name = "BTCS (backward Euler + Newton, banded)"
        elif method == "rodas4" and not eulerian:
            return self._simulate_tissue(t_span, V, G, t_eval, rtol, atol, first_step,
                                         fixed_step, max_steps, check_conservation, report,
                                         tracked)
        elif method == "rodas4":
            compile_seconds = _warm_up()
            start = time.perf_counter()
            fV, fG, _ = rhs_numpy(V, G, self.P, self.bc, eulerian, self.c0, green)
            if fixed_step is not None:
                h0 = fixed_step
            elif first_step is not None:
                h0 = float(first_step)
                if not (np.isfinite(h0) and h0 > 0):
                    raise ValueError(f"first_step: must be finite and > 0, got {first_step}")
            else:
                from cellnet.numerics import integrate as CI
                h0 = CI.initial_step(V, G, fV, fG, rtol, atol, t1 - t0)
            out_V = np.full((t_eval.size, V.size), np.nan)
            out_G = np.full((t_eval.size, V.size), np.nan)
            counters = np.zeros(6)
            # a requested tiny (first or fixed) step is no collapse, as in cellnet's Tissue
            h_min = min(1e-13 * max(t1 - t0, abs(t1)), 0.5 * h0)
            status, t_reached = self._rodas4(V, G, eulerian, green, t0, t1, h0, rtol,
                                             atol, h_min, t_eval, out_V, out_G,
                                             int(max_steps), counters, fixed_step, report,
                                             tracked)
            status = {CK.STATUS_DONE: "", CK.STATUS_MAX_STEPS:
                      f"max_steps={max_steps} reached at t={t_reached:.6g}",
                      CK.STATUS_STEP_COLLAPSE: f"step size collapsed at t={t_reached:.6g}",
                      CK.STATUS_NOT_FINITE: f"the state left the finite floats after "
                      f"t={t_reached:.6g} (inflow or water ledger overflowed); the last good "
                      f"state is kept"}[status]
            if status.startswith("step size collapsed"):
                stretch = V / G  # the state where the loop stopped
                i = int(np.argmin(stretch))
                if stretch[i] < 0.05:
                    status += (f"; cell {i} (S0 = {self.S0[i]:.4g}) is driven towards zero "
                               f"volume (l/g = {stretch[i]:.3g})")
            name = "Rodas4 (compiled, tridiagonal)"
        else:
            start = time.perf_counter()
            out_V, out_G, counters, status = self._solve_ivp(V, G, t0, t1, t_eval, method,
                                                             rtol, atol, first_step, report)
            name = f"solve_ivp {method} (sparse exact Jacobian)"
        run_seconds = time.perf_counter() - start
        stats = dict(steps=int(counters[0]), rejected_steps=int(counters[1]),
                     linear_solves=int(counters[2]), rhs_evaluations=int(counters[3]),
                     jacobian_evaluations=int(counters[4]),
                     exchanged_volume=float(counters[5]), method=name,
                     compile_seconds=compile_seconds, run_seconds=run_seconds, rtol=rtol,
                     atol=atol)
        if tracked.failure is not None:  # stopped by a callback during the loop
            return self._stopped(tracked, t_eval, out_V, out_G, stats, total0)
        return self._tracked(tracked, self._finish(t_eval, out_V, out_G, stats, total0,
                                                   status, check_conservation))

    def _tracked(self, tracked, result):
        """Report the outputs of a finished run not reported yet; a callback that raises
        turns ``result`` into the partial result of a stopped run."""
        if not tracked:
            return result
        V = np.asarray(result.cell_length)
        ok = np.all(np.isfinite(V), axis=1)
        upto = int(np.argmin(ok)) if not ok.all() else ok.size
        tracked.outputs(V, np.asarray(result.grown_length), upto,
                        int(result.stats.get("steps", 0)))
        if tracked.failure is None:
            return result
        exc, kept = tracked.failure
        for name in ("cell_length", "grown_length"):
            arr = np.array(getattr(result, name), dtype=float)
            arr[kept:] = np.nan
            setattr(result, name, arr)
        t = float(result.t[kept - 1]) if kept else float(result.t[0])
        raise trackers.stopped(exc, t, result) from exc

    def _stopped(self, tracked, t_eval, out_V, out_G, stats, total0):
        """The partial result of a run a callback stopped; raises its IntegrationError."""
        exc, kept = tracked.failure
        out_V[kept:] = np.nan
        out_G[kept:] = np.nan
        t = float(t_eval[kept - 1]) if kept else float(t_eval[0])
        result = self._finish(t_eval, out_V, out_G, stats, total0, "", False)
        raise trackers.stopped(exc, t, result) from exc

    def _rodas4(self, V, G, eulerian, green, t0, t1, h0, rtol, atol, h_min, t_eval, out_V,
                out_G, max_steps, counters, fixed_step, report, tracked):
        """The compiled Rodas4 loop :func:`rod_integrate` from ``t0`` to ``t1``; with a
        ``report``, in pieces of ``PROGRESS_STEPS`` accepted steps.

        A piece ends after an accepted step (its step budget reached), and the loop resumes
        from exactly the state it holds there (``V``, ``G`` in place, ``t``, the next ``h``,
        the next output row; the right-hand side it evaluates on entry is the one it had),
        so the pieces compute the same numbers as one call. The one extra right-hand side
        evaluation per resumption is taken off the counters. Returns ``(status, t)``.
        """
        t, h, i_out = t0, h0, 0
        every = tracked.steps or (PROGRESS_STEPS if (report or tracked) else 0)
        while True:
            piece = min(every, max_steps - int(counters[0])) if every else max_steps
            status, t, h, i_out = rod_integrate(
                V, G, self.P, self.bc, eulerian, self.c0, green, t, t1, h, rtol, atol,
                h_min, t_eval, i_out, out_V, out_G, piece, counters, CK.RODAS_A,
                CK.RODAS_C, CK.RODAS_M, CK.RODAS_GAMMA, float(fixed_step or 0.0))
            report(t)
            tracked.outputs(out_V, out_G, i_out, int(counters[0]))
            if status == CK.STATUS_MAX_STEPS and int(counters[0]) < max_steps:
                tracked.pause(t, V, G, int(counters[0]))
            if tracked.failure is not None:
                return status, t
            if status != CK.STATUS_MAX_STEPS or int(counters[0]) >= max_steps:
                return status, t
            counters[3] -= 1  # the entry evaluation of the resumed loop repeats the last one

    def _simulate_tissue(self, t_span, V, G, t_eval, rtol, atol, first_step, fixed_step,
                         max_steps, check_conservation, report, tracked):
        """hydraulics="cellular": cellnet's compiled chain loop on :meth:`to_tissue`.

        Progress is a pause callback of the tissue's loop (no file is written); the rod's
        own callbacks are handed to the tissue as they are (its state names the rod's
        lengths ``volume``/``grown_volume``).
        """
        tissue = self.to_tissue()
        eps0 = V / G - 1.0
        kw = dict(strain0=eps0, t_eval=t_eval, rtol=rtol, atol=atol, max_steps=max_steps,
                  first_step=first_step, fixed_step=fixed_step, check_conservation=False)
        pauses = []
        stop = None

        def progress(t, state):
            if state["kind"] == "pause":
                pauses.append(t)
                report(t)

        progress.steps = PROGRESS_STEPS
        callbacks = ([progress] if report else []) + tracked.callbacks
        try:
            res = tissue.simulate(t_span, callbacks=callbacks, **kw)
            status = ""
            report(t_span[1])
        except IntegrationError as exc:
            res, status = exc.partial, str(exc)
            if exc.__cause__ is not None:  # a callback stopped the run: so it stops here
                stop = exc.__cause__
        stats = dict(res.stats)
        # the loop resumed after each pause evaluates the right-hand side it already had
        stats["rhs_evaluations"] -= len(pauses)
        stats["method"] = "Rodas4 (cellnet chain loop, frozen conductances)"
        out_V = np.full((t_eval.size, self.n_cells), np.nan)
        out_G = np.full_like(out_V, np.nan)
        out_V[:len(res.t)] = res.volume
        out_G[:len(res.t)] = res.grown_volume
        if stop is not None:
            result = self._finish(t_eval, out_V, out_G, stats, float(V.sum()), "", False)
            t = float(res.t[-1]) if len(res.t) else float(t_eval[0])
            raise trackers.stopped(stop, t, result) from stop
        return self._finish(t_eval, out_V, out_G, stats, float(V.sum()), status,
                            check_conservation)

    def _solve_ivp(self, V, G, t0, t1, t_eval, method, rtol, atol, first_step, report):
        """Method of lines with scipy's implicit integrators and the exact sparse Jacobian."""
        from scipy.integrate import solve_ivp

        n = self.n_cells
        eulerian = self.hydraulics == "eulerian"
        green = self.growth == "green"
        args = (self.P, self.bc, eulerian, self.c0, green)
        counters = np.zeros(6)

        def fun(t, y):
            fV, fG, q = rhs_numpy(y[:n], y[n:2 * n], *args)
            return np.concatenate([fV, fG, [q]])

        def jac(t, y):
            import scipy.sparse as sp
            Jb = jacobian_numpy(y[:n], y[n:2 * n], *args)
            Jm = jacobian_sparse(Jb)
            row = sp.csr_matrix(np.concatenate([Jb[DQ_V], Jb[DQ_G]])[None, :])
            return sp.bmat([[Jm, None], [row, sp.csr_matrix((1, 1))]], format="csc")

        kw = {} if first_step is None else dict(first_step=first_step)
        if method == "LSODA":
            jac_arg = lambda t, y: jac(t, y).toarray()  # noqa: E731
        else:
            jac_arg = jac
        y0 = np.concatenate([V, G, [0.0]])
        if report:
            kw["events"] = report.event()
        sol = solve_ivp(fun, (t0, t1), y0, method=method, t_eval=t_eval, rtol=rtol,
                        atol=np.concatenate([np.full(2 * n, atol), [atol * n]]),
                        jac=jac_arg, **kw)
        out_V = np.full((t_eval.size, n), np.nan)
        out_G = np.full_like(out_V, np.nan)
        m = sol.y.shape[1]
        out_V[:m] = sol.y[:n].T
        out_G[:m] = sol.y[n:2 * n].T
        V[:] = sol.y[:n, -1]
        counters[0] = -1  # solve_ivp does not report its step count
        counters[2] = sol.nlu
        counters[3] = sol.nfev
        counters[4] = sol.njev
        counters[5] = sol.y[-1, -1]
        return out_V, out_G, counters, "" if sol.success else sol.message

    def _simulate_osmolytes(self, V, G, t0, t1, t_eval, method, rtol, atol, first_step,
                            check_conservation, report):
        """Three fields per cell (``l, g, n``): method of lines with solve_ivp (BDF/Radau).

        State interleaved per cell, ``[l_0, g_0, n_0, l_1, ...]``, then the two ledgers
        ``Q_w`` (water taken up) and ``Q_o`` (osmolytes taken up); Jacobian by
        :func:`osmolyte_jacobian_fd` (block tridiagonal, sparse LU inside solve_ivp).
        """
        from scipy.integrate import solve_ivp

        O = self.osmolytes
        n = self.n_cells
        eulerian = self.hydraulics == "eulerian"
        green = self.growth == "green"
        args = (self.P, self.bc, eulerian, self.c0, green, O.D, O.advection, O.obc,
                O.pi_ref, self.h)
        N = O.pi0 * V
        total0, amount0 = float(V.sum()), float(N.sum())

        def fun(t, y):
            return _osmolyte_pack(*osmolyte_rhs_numpy(
                y[0:3 * n:3], y[1:3 * n:3], y[2:3 * n:3], O.xi(t, self.S0), *args))

        pi_scale = max(float(O.pi0.max()), float(O.obc[1].max()), 1e-2)
        scale = np.empty(3 * n + 2)
        scale[0:3 * n:3] = scale[1:3 * n:3] = float(np.mean(self.h))
        scale[2:3 * n:3] = pi_scale * float(np.mean(self.h))
        scale[-2:] = scale[0] * n, scale[2] * n

        def jac(t, y):
            return osmolyte_jacobian_fd(lambda z: fun(t, z), y, fun(t, y), 1e-6 * scale)

        atol_v = np.empty(3 * n + 2)
        atol_v[0:3 * n:3] = atol_v[1:3 * n:3] = atol
        atol_v[2:3 * n:3] = atol * pi_scale
        atol_v[-2], atol_v[-1] = atol * n, atol * pi_scale * n
        y0 = np.concatenate([np.stack([V, G, N], axis=1).ravel(), [0.0, 0.0]])
        kw = {} if first_step is None else dict(first_step=first_step)
        if report:
            kw["events"] = report.event()
        start = time.perf_counter()
        sol = solve_ivp(fun, (t0, t1), y0, method=method, t_eval=t_eval, rtol=rtol,
                        atol=atol_v, jac=jac, **kw)
        run_seconds = time.perf_counter() - start
        m = sol.y.shape[1]
        out_V = np.full((t_eval.size, n), np.nan)
        out_G = np.full_like(out_V, np.nan)
        out_N = np.full_like(out_V, np.nan)
        out_V[:m] = sol.y[0:3 * n:3].T
        out_G[:m] = sol.y[1:3 * n:3].T
        out_N[:m] = sol.y[2:3 * n:3].T
        status = "" if sol.success else sol.message
        Q_w, Q_o = (sol.y[-2, -1], sol.y[-1, -1]) if m else (0.0, 0.0)
        stats = dict(steps=-1, rejected_steps=0, linear_solves=int(sol.nlu),
                     rhs_evaluations=int(sol.nfev), jacobian_evaluations=int(sol.njev),
                     exchanged_volume=float(Q_w), method=f"solve_ivp {method} (osmolytes, "
                     "block-tridiagonal finite-difference Jacobian)", compile_seconds=0.0,
                     run_seconds=run_seconds, rtol=rtol, atol=atol,
                     exchanged_osmolyte=float(Q_o))
        if not status and m == t_eval.size:
            ref = max(amount0, abs(float(out_N[-1].sum())), 1e-300)
            stats["osmolyte_balance_error"] = float(
                (float(out_N[-1].sum()) - amount0 - Q_o) / ref)
        else:
            stats["osmolyte_balance_error"] = float("nan")

        def rates(r):
            fV, _, _, qw, _ = osmolyte_rhs_numpy(out_V[r], out_G[r], out_N[r],
                                                 O.xi(t_eval[r], self.S0), *args)
            return fV, qw

        return self._finish(t_eval, out_V, out_G, stats, total0, status, check_conservation,
                            out_N=out_N, rates=rates)

    def _finish(self, t_eval, out_V, out_G, stats, total0, status, check_conservation,
                out_N=None, rates=None):
        # a solver that does not guard positivity (LSODA, BDF, Radau) may step through zero
        # length: report it with the cell, never return it (the partial result keeps the
        # outputs before that time only)
        bad = np.isfinite(out_V) & ((out_V <= 0.0) | (out_G <= 0.0))
        if bad.any():
            r, i = (int(x[0]) for x in np.nonzero(bad))
            where = (f"cell {i} (S0 = {self.S0[i]:.4g}) reached non-positive length "
                     f"{out_V[r, i]:.3g} at t = {t_eval[r]:.6g}: it is driven towards zero "
                     "volume")
            status = f"{status}; {where}" if status else where
            out_V, out_G = out_V.copy(), out_G.copy()
            out_V[r:] = np.nan
            out_G[r:] = np.nan
            if out_N is not None:
                out_N = out_N.copy()
                out_N[r:] = np.nan
        eulerian = self.hydraulics == "eulerian"
        green = self.growth == "green"
        ok = np.all(np.isfinite(out_V), axis=1)
        last = int(np.flatnonzero(ok)[-1]) if ok.any() else -1
        Vend = out_V[last] if last >= 0 else np.full(self.n_cells, np.nan)
        # the ledger refers to the end of the run; if outputs stop earlier it is not comparable.
        # Relative to the water that moved (initial length + |exchanged|), as the network's:
        # a rod that grows 1e7-fold accumulates round-off in proportion to its final length
        balance, scale = water_balance(total0, float(Vend.sum()), stats["exchanged_volume"])
        if status or last != t_eval.size - 1:
            balance = float("nan")
        stats.update(water_balance_error=balance, water_balance_scale=scale,
                     water_balance_definition=WATER_BALANCE_DEFINITION)
        nt = t_eval.size
        n = self.n_cells
        fV = np.full((nt, n), np.nan)
        inflow = np.full(nt, np.nan)
        for r in range(nt):
            if ok[r] and rates is not None:
                fV[r], inflow[r] = rates(r)
            elif ok[r]:
                fV[r], _, inflow[r] = rhs_numpy(out_V[r], out_G[r], self.P, self.bc, eulerian,
                                                self.c0, green)
        # positions: the material point S0 = reference keeps s = reference
        cum = np.concatenate([np.zeros((nt, 1)), np.cumsum(out_V, axis=1)], axis=1)
        dcum = np.concatenate([np.zeros((nt, 1)), np.cumsum(fV, axis=1)], axis=1)
        r_cell = int(np.clip(np.searchsorted(self.faces0, self.reference, side="right") - 1,
                             0, n - 1))
        theta = (self.reference - self.faces0[r_cell]) / self.h[r_cell]
        s_ref = cum[:, r_cell] + theta * out_V[:, r_cell]
        v_ref = dcum[:, r_cell] + theta * fV[:, r_cell]
        s_faces = cum - s_ref[:, None] + self.reference
        v_faces = dcum - v_ref[:, None]
        eps = out_V / out_G - 1.0
        p = self.f * eps
        if out_N is None:
            pi = None
            psi = p.copy()
        else:
            pi = out_N / out_V
            psi = p - pi + self.osmolytes.pi_ref
        result = RodResult(
            t=t_eval.copy(), S0=self.S0.copy(), faces0=self.faces0.copy(),
            s=0.5 * (s_faces[:, 1:] + s_faces[:, :-1]), s_faces=s_faces, p=p, eps=eps,
            psi=psi, v=0.5 * (v_faces[:, 1:] + v_faces[:, :-1]), v_faces=v_faces,
            cell_length=out_V, grown_length=out_G, length=cum[:, -1], inflow=inflow,
            stats=stats, pi=pi, osmolyte=out_N)
        CK.finish_run(result, f"integration stopped: {status}" if status else None)
        if check_conservation and not abs(balance) <= 1e-9:  # NaN warns too
            warnings.warn(f"rod water balance off by {balance:.3e} (relative)",
                          RuntimeWarning, stacklevel=3)
        ob = stats.get("osmolyte_balance_error", 0.0)
        if check_conservation and abs(ob) > 1e-9:
            warnings.warn(f"rod osmolyte balance off by {ob:.3e} (relative)",
                          RuntimeWarning, stacklevel=3)
        return result
