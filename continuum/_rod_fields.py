"""Stiffness fields and boundary conditions of the rod (:mod:`continuum.rod`).

The fields are vectorised callables of the material coordinate ``S0`` that carry their
interfaces (so that the rod puts a face on each); the boundary conditions are small specs
that :class:`continuum.rod.Rod` parses into its boundary array.
"""
from __future__ import annotations

import numpy as np

# ------------------------------------------------------------------------------------------
# stiffness fields and boundary conditions
# ------------------------------------------------------------------------------------------

class _Field:
    """A stiffness field: a vectorised callable of the material coordinate with interfaces."""

    def __init__(self, func, interfaces=(), description=""):
        self._func = func
        self.interfaces = tuple(float(x) for x in interfaces)
        self.description = description

    def __call__(self, S0):
        return self._func(np.asarray(S0, dtype=float))

    def __repr__(self):
        return f"<stiffness {self.description}>"


def step_stiffness(eta, s0=0.0):
    """``f = 1 - eta theta(S0 - s0)``: the competition problem (Sec. 3.2), soft for ``S0 >= s0``.

    Parameters
    ----------
    eta : float
        Softening, ``0 <= eta < 1``.
    s0 : float
        Material position of the interface (units ``L_h``); :class:`Rod` puts a face there.
    """
    eta = _check_eta(eta)
    s0 = float(s0)
    return _Field(lambda S: 1.0 - eta * (S >= s0), (s0,), f"step eta={eta} at {s0}")


def exponential_stiffness(eta, sigma, s0=0.0):
    """``f = 1 - eta exp(-(S0 - s0)/sigma)`` for ``S0 >= s0`` (``1 - eta`` below): Sec. 3.3.

    The convection-dominated hormone profile ``rho = rho0 exp(-s/sigma)`` with
    ``f = 1 - eta rho/rho0``; ``s0`` is the apex (a face is put there).
    """
    eta = _check_eta(eta)
    sigma = float(sigma)
    if not (np.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma: must be finite and > 0, got {sigma}")
    s0 = float(s0)
    return _Field(lambda S: 1.0 - eta * np.exp(-np.maximum(S - s0, 0.0) / sigma), (s0,),
                  f"exponential eta={eta} sigma={sigma} from {s0}")


def hormone_concentration(s, *, D, v_a, beta, rho0=1.0, v=None, dv=None, s_max=None,
                          n_grid=4000):
    r"""Steady hormone profile of Sec. 3.3: ``D rho'' - (v + v_a) rho' - (v' + beta) rho = 0``.

    ``rho(0) = rho0`` at the apex, bounded as ``s -> inf``. With ``v = None`` (``v = 0``) the
    solution is ``rho0 exp(-s/sigma_eff)``, ``1/sigma_eff = (sqrt(v_a^2 + 4 D beta) - v_a)/(2D)``,
    which tends to ``beta/v_a`` as ``D -> 0``: the convection-dominated length is
    ``sigma = v_a/beta`` (paper erratum: the text writes ``sigma = beta/v_a``, which is an
    inverse length). With a velocity field ``v(s)`` (callable, ``dv`` its derivative, default
    by finite differences) the linear problem is solved by second-order finite differences on
    ``[0, s_max]`` with the decaying asymptotic condition at ``s_max``.

    Parameters
    ----------
    s : array_like
        Distance from the apex (units ``L_h``), ``>= 0``.
    D : float
        Diffusivity (``L_h^2/tau``), ``>= 0``.
    v_a : float
        Active transport velocity (``L_h/tau``), ``> 0``.
    beta : float
        Decay rate (``1/tau``), ``> 0``.
    """
    s = np.asarray(s, dtype=float)
    D, v_a, beta = float(D), float(v_a), float(beta)
    if not (np.isfinite(D) and D >= 0):
        raise ValueError(f"D: must be finite and >= 0, got {D}")
    if not (np.isfinite(v_a) and v_a > 0):
        raise ValueError(f"v_a: must be finite and > 0, got {v_a}")
    if not (np.isfinite(beta) and beta > 0):
        raise ValueError(f"beta: must be finite and > 0, got {beta}")
    if np.any(s < 0):
        raise ValueError("s: distances from the apex must be >= 0")

    def rate(vv, dvv):
        w = vv + v_a
        if D == 0:
            return (dvv + beta) / w
        return (np.sqrt(w * w + 4 * D * (dvv + beta)) - w) / (2 * D)

    if v is None:
        return rho0 * np.exp(-rate(0.0, 0.0) * s)
    if dv is None:
        def dv(x, _v=v):
            e = 1e-6
            return (_v(x + e) - _v(x - e)) / (2 * e)
    r_inf = rate(0.0, 0.0)
    if s_max is None:
        s_max = float(np.max(s, initial=0.0)) + 30.0 / r_inf
    x = np.linspace(0.0, s_max, n_grid)
    dx = x[1] - x[0]
    vv, dvv = np.asarray(v(x), float) + v_a, np.asarray(dv(x), float) + beta
    if D == 0:
        # first-order problem: rho'/rho = -(v' + beta)/(v + v_a), trapezoidal quadrature
        from scipy.integrate import cumulative_trapezoid
        lg = -cumulative_trapezoid(dvv / vv, x, initial=0.0)
        return rho0 * np.exp(np.interp(s, x, lg))
    from scipy.linalg import solve_banded
    ab = np.zeros((3, n_grid))
    rhs = np.zeros(n_grid)
    ab[1] = -2 * D / dx**2 - dvv
    ab[0, 1:] = D / dx**2 - vv[:-1] / (2 * dx)   # upper (coefficient of rho_{i+1} in row i)
    ab[2, :-1] = D / dx**2 + vv[1:] / (2 * dx)   # lower (coefficient of rho_{i-1} in row i)
    ab[1, 0], ab[0, 1], rhs[0] = 1.0, 0.0, rho0
    r_end = rate(vv[-1] - v_a, dvv[-1] - beta)
    ab[1, -1] = 1.0 / dx + r_end                  # (rho_N - rho_{N-1})/dx = -r rho_N
    ab[2, -2] = -1.0 / dx
    rho = solve_banded((1, 1), ab, rhs)
    return np.interp(s, x, rho)


def hormone_stiffness(eta, *, D=0.0, v_a=1.0, beta=1.0, rho0=1.0, v=None, s0=0.0):
    """``f = 1 - eta rho/rho0`` with ``rho`` from :func:`hormone_concentration` (Sec. 3.3).

    Evaluated on the material coordinate ``S0 - s0`` (distance from the apex at ``s0`` in the
    initial configuration); ``1 - eta`` for ``S0 < s0``.
    """
    eta = _check_eta(eta)

    def f(S):
        d = np.maximum(np.asarray(S, float) - s0, 0.0)
        return 1.0 - eta * hormone_concentration(d, D=D, v_a=v_a, beta=beta, rho0=rho0,
                                                 v=v) / rho0
    hormone_concentration(np.zeros(1), D=D, v_a=v_a, beta=beta, rho0=rho0, v=v)  # validate
    return _Field(f, (float(s0),), f"hormone eta={eta} D={D} v_a={v_a} beta={beta}")


def _check_eta(eta):
    try:
        eta = float(eta)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"eta: expected a number, got {eta!r}") from exc
    if not (np.isfinite(eta) and 0.0 <= eta < 1.0):
        raise ValueError(f"eta: must satisfy 0 <= eta < 1, got {eta}")
    return eta


def no_flux():
    """Boundary condition: no water flux (``K dpsi/ds = 0``)."""
    return ("no-flux",)


def dirichlet(psi):
    """Boundary condition ``psi = psi_b`` (eqn dirichlet), pressure units ``E0``."""
    return ("dirichlet", float(psi))


def robin(coefficient, psi):
    """Boundary condition: inward flux ``coefficient (psi_e - psi)`` (eqn robin, sign fixed).

    ``coefficient`` in ``L_h/(tau E0)``; ``inf`` is Dirichlet, ``0`` no flux.
    """
    return ("robin", float(coefficient), float(psi))


def _parse_bc(name, spec):
    """-> (resistance, open, psi_b)."""
    if spec is None or (isinstance(spec, str) and spec.lower() in ("no-flux", "noflux",
                                                                  "neumann")):
        return 0.0, 0.0, 0.0
    if isinstance(spec, str) or not isinstance(spec, (tuple, list)) or len(spec) == 0:
        raise ValueError(f"{name}: expected 'no-flux', ('dirichlet', psi) or "
                         f"('robin', coefficient, psi), got {spec!r}")
    kind = str(spec[0]).lower()
    try:
        if kind in ("no-flux", "noflux", "neumann") and len(spec) == 1:
            return 0.0, 0.0, 0.0
        if kind == "dirichlet" and len(spec) == 2:
            psi = float(spec[1])
            if not np.isfinite(psi):
                raise ValueError
            return 0.0, 1.0, psi
        if kind == "robin" and len(spec) == 3:
            kr, psi = float(spec[1]), float(spec[2])
            if np.isnan(kr) or kr < 0 or not np.isfinite(psi):
                raise ValueError
            if kr == 0:
                return 0.0, 0.0, 0.0
            return (0.0 if np.isinf(kr) else 1.0 / kr), 1.0, psi
    except (TypeError, ValueError):
        raise ValueError(f"{name}: invalid boundary condition {spec!r} (coefficient must be "
                         ">= 0, potentials finite)") from None
    raise ValueError(f"{name}: expected 'no-flux', ('dirichlet', psi) or "
                     f"('robin', coefficient, psi), got {spec!r}")
