r"""One Lockhart--Ortega cell, solved exactly.

A single cylindrical plant cell of length :math:`l` takes up water and grows
(Oliveri & Cheddadi, *Hydromechanical field theory of plant morphogenesis*,
Sec. "The hydromechanical basis of cell growth"):

.. math::

    \dot l = k_c\, l\, (\pi - p)
    \qquad\text{(eqn ortega-fluxes: water uptake)},

    \frac{\dot l}{l} = \Phi\, (p - y)_+ + \frac{\dot p}{E}
    \qquad\text{(eqn ortega: wall creep plus elasticity)},

with the ramp :math:`(x)_+ = \max(x, 0)` (the paper prints
:math:`\max(x, \cdot)`; this is the corrected form, see :doc:`/theory/errata`).
In steady growth (:math:`\dot p = 0`, eqn lockhart-pressure)

.. math::

    \frac{\dot l}{l} = \alpha_c \Phi (\pi - y), \qquad
    p = \alpha_c \pi + (1 - \alpha_c) y, \qquad
    \alpha_c = \frac{k_c}{k_c + \Phi}.

Eliminating :math:`\dot l` gives a closed equation for the turgor,

.. math::

    \dot p = E\,\bigl[k_c (\pi - p) - \Phi (p - y)_+\bigr],

which is piecewise linear in :math:`p`.  Above the threshold (:math:`p > y`)
the pressure relaxes exponentially, at rate :math:`E (k_c + \Phi)`, to the
steady pressure :math:`p_{ss} = \alpha_c\pi + (1-\alpha_c) y`; below it
(:math:`p < y`) it relaxes at rate :math:`E k_c` to :math:`\pi`.  Since
:math:`p_{ss} - y = \alpha_c (\pi - y)`, a trajectory crosses the threshold
at most once, upwards if :math:`\pi > y` and downwards if :math:`\pi < y`, at
a time known in closed form.  The length follows from
:math:`\ln l(t) = \ln l_0 + k_c \int_0^t (\pi - p)\,\mathrm dt'`, integrated
exactly on each phase.  :meth:`LockhartCell.simulate` evaluates this exact
solution (no ODE solver is involved); :meth:`LockhartCell.rhs` gives the ODE
right-hand side for independent checks.

Units: any consistent set.  The reference set is seconds and megapascals:
pressures ``pi``, ``y``, ``E`` in MPa, ``k_c`` and ``Phi`` in MPa^-1 s^-1,
time in s; lengths in any unit (the model is invariant under rescaling of
``l``).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

__all__ = ["LockhartCell", "CellResult"]


# ---------------------------------------------------------------------------
# validation helpers
# ---------------------------------------------------------------------------

def _real_scalar(name, value):
    """Return ``value`` as a finite Python float or raise ``ValueError``.

    The message always starts with ``name``.
    """
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be a real number, got the boolean {value!r}")
    if isinstance(value, numbers.Real):
        v = float(value)
    elif (isinstance(value, np.ndarray) and value.ndim == 0
          and value.dtype.kind in "iuf"):
        v = float(value)
    else:
        raise ValueError(f"{name} must be a real number, got {value!r}")
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v!r}")
    return v


def _validate_t_span(t_span):
    try:
        arr = np.asarray(t_span)
    except Exception as exc:  # pragma: no cover - exotic inputs
        raise ValueError(f"t_span must be a pair (t0, t1) of finite numbers, got {t_span!r}") from exc
    if arr.shape != (2,) or arr.dtype.kind not in "iuf":
        raise ValueError(f"t_span must be a pair (t0, t1) of finite numbers, got {t_span!r}")
    t0, t1 = float(arr[0]), float(arr[1])
    if not (math.isfinite(t0) and math.isfinite(t1)):
        raise ValueError(f"t_span must be finite, got {t_span!r}")
    if not t1 > t0:
        raise ValueError(f"t_span must be increasing (t0 < t1), got {t_span!r}")
    return t0, t1


def _validate_t_eval(t_eval, t0, t1):
    if t_eval is None:
        return np.linspace(t0, t1, 101)
    try:
        arr = np.asarray(t_eval)
    except Exception as exc:  # pragma: no cover - exotic inputs
        raise ValueError(f"t_eval must be a 1-D array of times, got {t_eval!r}") from exc
    if arr.ndim != 1 or (arr.size and arr.dtype.kind not in "iuf"):
        raise ValueError(f"t_eval must be a 1-D array of real times, got shape {arr.shape}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise ValueError("t_eval must contain finite times only")
    if arr.size and (arr.min() < t0 or arr.max() > t1):
        raise ValueError(f"t_eval must lie within t_span = ({t0!r}, {t1!r})")
    if arr.size > 1 and np.any(np.diff(arr) < 0):
        raise ValueError("t_eval must be sorted in increasing order")
    return arr


# ---------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class CellResult:
    """Trajectory of one Lockhart cell (exact solution).

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        Times, s.
    length : ndarray, shape (n_t,)
        Cell length ``l(t)``, in the unit of ``l0``.  Overflows to ``inf``
        for very long growth; use :attr:`log_length` then.
    pressure : ndarray, shape (n_t,)
        Turgor pressure ``p(t)``, MPa.
    growing : ndarray of bool, shape (n_t,)
        ``p > y``: the wall creeps (irreversible growth is active).
    t_threshold : float or None
        Time, s, at which the trajectory passes through ``p = y`` and switches
        regime, if that happens within ``t_span`` (ends included); ``None``
        otherwise.  A trajectory that starts exactly at ``p0 == y`` and moves
        away (``pi != y``) reports ``t_threshold = t_span[0]``; one that only
        approaches ``y`` asymptotically (``pi == y``) reports ``None``.
    log_length : ndarray, shape (n_t,)
        ``ln l(t)`` (natural log of the length in the unit of ``l0``),
        accurate even where :attr:`length` overflows.
    elongation_rate : ndarray, shape (n_t,)
        Relative elongation rate ``(dl/dt)/l = k_c (pi - p)``, s^-1 (creep plus
        elastic part).
    """

    t: np.ndarray
    length: np.ndarray
    pressure: np.ndarray
    growing: np.ndarray
    t_threshold: float | None
    log_length: np.ndarray = field(repr=False)
    elongation_rate: np.ndarray = field(repr=False)


# ---------------------------------------------------------------------------
# the cell
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class LockhartCell:
    """One cylindrical Lockhart--Ortega cell (paper eqns ortega-fluxes, ortega).

    ``dl/dt = k_c l (pi - p)`` and ``(dl/dt)/l = Phi (p - y)_+ + (dp/dt)/E``.

    Parameters
    ----------
    k_c : float
        Effective hydraulic conductivity of the cell per unit length (water
        uptake rate per unit water-potential difference), MPa^-1 s^-1; > 0.
    Phi : float
        Wall extensibility, MPa^-1 s^-1; >= 0 (0: a purely elastic cell).
    pi : float
        Osmotic pressure in excess of the outside, MPa; any finite value.
    y : float
        Yield (threshold) pressure above which the wall creeps, MPa; any
        finite value.
    E : float
        Effective Young's modulus of the cell (wall), MPa; > 0.

    Raises
    ------
    ValueError
        If a parameter is not a finite real number or violates its bound; the
        message starts with the parameter's name.

    Notes
    -----
    All parameters are checked before anything else happens and stored as
    Python floats; instances are immutable.
    """

    k_c: float
    Phi: float
    pi: float
    y: float
    E: float

    def __post_init__(self):
        k_c = _real_scalar("k_c", self.k_c)
        Phi = _real_scalar("Phi", self.Phi)
        pi = _real_scalar("pi", self.pi)
        y = _real_scalar("y", self.y)
        E = _real_scalar("E", self.E)
        if not k_c > 0:
            raise ValueError(f"k_c must be positive, got {k_c!r}")
        if not Phi >= 0:
            raise ValueError(f"Phi must be non-negative, got {Phi!r}")
        if not E > 0:
            raise ValueError(f"E must be positive, got {E!r}")
        for name, v in (("k_c", k_c), ("Phi", Phi), ("pi", pi), ("y", y), ("E", E)):
            object.__setattr__(self, name, v)

    # -- derived quantities -------------------------------------------------

    @property
    def alpha_c(self):
        """``k_c / (k_c + Phi)``, dimensionless, in (0, 1]."""
        return self.k_c / (self.k_c + self.Phi)

    @property
    def steady_pressure_target(self):
        """Pressure, MPa, to which ``p`` relaxes while ``p > y``.

        ``alpha_c pi + (1 - alpha_c) y``; it equals the steady-growth pressure
        when ``pi > y`` and lies at or below ``y`` otherwise.
        """
        return (self.k_c * self.pi + self.Phi * self.y) / (self.k_c + self.Phi)

    @property
    def growing_relaxation_rate(self):
        """Pressure relaxation rate above threshold, ``E (k_c + Phi)``, s^-1."""
        return self.E * (self.k_c + self.Phi)

    @property
    def elastic_relaxation_rate(self):
        """Pressure relaxation rate below threshold, ``E k_c``, s^-1."""
        return self.E * self.k_c

    # -- steady growth ------------------------------------------------------

    def steady(self):
        """Steady growth rate and pressure (paper eqn lockhart-pressure, eq. 3).

        Returns
        -------
        growth_rate : float
            Relative growth rate ``(dl/dt)/l = alpha_c Phi (pi - y)``, s^-1.
        pressure : float
            Turgor ``p = alpha_c pi + (1 - alpha_c) y``, MPa.

        Notes
        -----
        The formula holds for ``pi > y`` (then ``y < p <= pi``).  When
        ``pi <= y`` there is no steady growth: the cell equilibrates
        elastically, with no water uptake, at ``p = pi`` (a fixed point of the
        dynamics, below or at the threshold), and ``(0.0, pi)`` is returned.
        The two branches agree at ``pi == y``.  With ``Phi == 0`` the rate is
        0 and ``p = pi``.
        """
        if self.pi <= self.y:
            return 0.0, float(self.pi)
        rate = self.k_c * self.Phi * (self.pi - self.y) / (self.k_c + self.Phi)
        return float(rate), float(self.steady_pressure_target)

    # -- ODE form -----------------------------------------------------------

    def rhs(self, t, state):
        """Right-hand side of the ODE system for ``state = (l, p)``.

        Parameters
        ----------
        t : float
            Time, s (unused: the system is autonomous).
        state : array_like, shape (2,) or (2, k)
            Length ``l`` (any unit) and pressure ``p``, MPa.

        Returns
        -------
        ndarray, shape like ``state``
            ``(dl/dt, dp/dt)`` with ``dl/dt = k_c l (pi - p)`` (length unit
            s^-1) and ``dp/dt = E (k_c (pi - p) - Phi (p - y)_+)`` (MPa s^-1).
            Suitable for :func:`scipy.integrate.solve_ivp` (also with
            ``vectorized=True``).
        """
        l, p = np.asarray(state, dtype=float)
        uptake = self.k_c * (self.pi - p)
        creep = self.Phi * np.maximum(p - self.y, 0.0)
        return np.array([l * uptake, self.E * (uptake - creep)])

    def jacobian(self, t, state):
        """Jacobian of :meth:`rhs` with respect to ``(l, p)``.

        The ramp is differentiated one-sidedly: the creep term counts only
        where ``p > y`` strictly.

        Returns
        -------
        ndarray, shape (2, 2)
        """
        l, p = (float(v) for v in np.asarray(state, dtype=float))
        phi = self.Phi if p > self.y else 0.0
        return np.array([[self.k_c * (self.pi - p), -self.k_c * l],
                         [0.0, -self.E * (self.k_c + phi)]])

    # -- exact solution -----------------------------------------------------

    def _phases(self, p0):
        """Phase structure of the trajectory from ``p0``.

        Returns ``(first, t_star, second)`` where each phase is a triple
        ``(target pressure, relaxation rate, pi - target)`` and ``t_star`` is the time (from the start)
        at which the trajectory reaches ``y`` and switches from the first to
        the second phase (``inf`` if it never does; 0 if it starts at ``y``
        and leaves it).
        """
        y, pi = self.y, self.pi
        # pi - p_ss = Phi (pi - y) / (k_c + Phi), formed without cancellation
        drift = self.Phi * (pi - y) / (self.k_c + self.Phi)
        above = (self.steady_pressure_target, self.growing_relaxation_rate, drift)
        below = (pi, self.elastic_relaxation_rate, 0.0)
        if p0 > y:
            if pi < y:
                # relaxes towards p_ss < y; y - p_ss = alpha_c (y - pi) > 0
                gap = self.k_c * (y - pi) / (self.k_c + self.Phi)
                t_star = math.log1p((p0 - y) / gap) / above[1]
                return above, t_star, below
            return above, math.inf, below
        if p0 < y:
            if pi > y:
                t_star = math.log1p((y - p0) / (pi - y)) / below[1]
                return below, t_star, above
            return below, math.inf, above
        # p0 == y exactly: leaves the threshold at once unless pi == y
        if pi > y:
            return above, 0.0, above
        if pi < y:
            return below, 0.0, below
        return below, math.inf, below  # fixed point p = y = pi

    def time_to_threshold(self, p0):
        """Time, s, after which a trajectory started at ``p0`` reaches ``y``.

        Parameters
        ----------
        p0 : float
            Initial pressure, MPa.

        Returns
        -------
        float
            The crossing time measured from the start (closed form, via
            ``log1p``), ``0.0`` if ``p0 == y`` and ``pi != y``, ``inf`` if the
            trajectory never reaches ``y`` in finite time (``pi >= y`` from
            above, ``pi <= y`` from below, or ``p0 == y == pi``).
        """
        p0 = _real_scalar("p0", p0)
        return self._phases(p0)[1]

    @staticmethod
    def _phase(tau, p_start, target, rate, drift):
        """``p(tau)`` and ``int_0^tau (pi - p) dt`` on one exponential phase.

        ``drift`` is ``pi - target``.
        """
        em1 = np.expm1(-rate * tau)              # e^{-rate tau} - 1, in (-1, 0]
        p = p_start - (target - p_start) * em1   # = target + (p_start - target) e^{-rate tau}
        integral = drift * tau + (p_start - target) * em1 / rate
        return p, integral

    def simulate(self, t_span, l0, p0, t_eval=None):
        """Exact trajectory from ``(l0, p0)`` at ``t_span[0]``.

        The closed-form solution is evaluated (no ODE solver): the pressure
        relaxes exponentially in each regime, the threshold crossing time is
        computed analytically, and ``ln l`` is the exact integral of
        ``k_c (pi - p)`` over each phase (``expm1``/``log1p`` forms).

        Parameters
        ----------
        t_span : pair of float
            ``(t0, t1)``, s; finite, ``t0 < t1``.  The initial state is at ``t0``.
        l0 : float
            Initial length, > 0 (any unit; ``length`` comes back in it).
        p0 : float
            Initial turgor pressure, MPa; finite (may be below or above ``y``,
            or negative).
        t_eval : array_like, optional
            Sorted output times, s, within ``t_span`` (ends included).  Default:
            101 uniformly spaced times from ``t0`` to ``t1``.

        Returns
        -------
        CellResult
            ``.t``, ``.length``, ``.pressure``, ``.growing``, ``.t_threshold``
            (plus ``.log_length``, ``.elongation_rate``).

        Raises
        ------
        ValueError
            For a bad ``t_span``, ``l0``, ``p0`` or ``t_eval``; the message
            starts with the argument's name.  All checks precede any work.
        """
        t0, t1 = _validate_t_span(t_span)
        l0 = _real_scalar("l0", l0)
        if not l0 > 0:
            raise ValueError(f"l0 must be positive, got {l0!r}")
        p0 = _real_scalar("p0", p0)
        t = _validate_t_eval(t_eval, t0, t1)

        phase1, t_star, phase2 = self._phases(p0)
        tau = t - t0
        first = tau <= t_star
        p = np.empty_like(tau)
        integral = np.empty_like(tau)

        p[first], integral[first] = self._phase(tau[first], p0, *phase1)
        if np.any(~first):
            # integral over the whole first phase, exactly (using p(t*) = y):
            # (pi - q1) t* - (p0 - y) / rate1
            _, rate1, drift1 = phase1
            int1 = drift1 * t_star - (p0 - self.y) / rate1
            p2, int2 = self._phase(tau[~first] - t_star, self.y, *phase2)
            p[~first] = p2
            integral[~first] = int1 + int2

        log_growth = self.k_c * integral
        length = l0 * np.exp(log_growth)
        log_length = math.log(l0) + log_growth
        t_threshold = t0 + t_star if t_star <= t1 - t0 else None
        return CellResult(
            t=t,
            length=length,
            pressure=p,
            growing=p > self.y,
            t_threshold=t_threshold,
            log_length=log_length,
            elongation_rate=self.k_c * (self.pi - p),
        )
