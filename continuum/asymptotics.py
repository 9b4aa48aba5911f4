r"""Closed-form (small-softening) solutions of the growing rod, paper Sec. 3.2-3.3.

Everything here is nondimensional, in the units of the paper: time ``tau``, pressure ``E0``
(so pressures and strains are both measured in units of ``E0``/dimensionless), length
``L_h = sqrt(K E0 tau)``; velocities are in ``L_h / tau``.  ``k`` is the bulk exchange rate in
units of ``1/tau`` (``xi_f = k (p* - p)``).

Two problems of the steady self-similar rod (eqn self-similar)

    v' = p'' + k (p* - p)                       (mass, eqn self-similar1)
    v' = (eps - eps*)_+ + v eps',   p = f eps   (growth, eqn self-similar2)

are solved to first order in the softening ``eta``:

* **Hydraulic competition** (Sec. 3.2): ``f = 1 - eta theta(s)`` on the whole line, the frame
  sits on the interface (``v(0) = 0``), the growth threshold is ignored (``p* >= eps >= eps*``).
  See :func:`competition_asymptotic` and friends.
* **Tip growth** (Sec. 3.3): ``f = 1 - eta exp(-s/sigma)`` on ``s >= 0`` (apex at ``s = 0``),
  no flux at the apex, ``eps* >= p*``, a growth zone ``[0, Sigma)`` followed by a purely elastic
  zone.  See :func:`tip_growth_asymptotic` and :func:`tip_growth_large_k`.

Errata of the paper used here (re-derived below; see also :doc:`/theory/errata`):

* eqn asymptotic-pressure is correct but its prefactor ``pi csc(pi c)/(Gamma(c/2) Gamma(1-c))``
  is ``0 * inf`` at integer ``c`` (the figure's own parameters give ``c = 80`` and ``c = 144``);
  it equals ``Gamma(c)/Gamma(c/2) = 1/(2 H_{-c}(0))``.  The ``s < 0`` branch is evaluated as
  ``-H_{-c}(-x)/(2 H_{-c}(0))`` instead of a difference of two growing terms.
* the small-``k`` formula lacks a factor ``eps*``.
* ``L_c = -p'(0)/(2 Delta p)`` is an inverse length; the statements of the text
  (``L_c <= 1``, ``L_c`` grows when ``k`` decreases) hold for ``L_c = -Delta p/(2 p'(0))``.
* eqn tip-growth-p1 omits the threshold offset ``-(eps* - p*)/eta``.

Hermite functions of negative (non-integer) degree
--------------------------------------------------
For ``c > 0`` and every real ``x``

    H_{-c}(x) = 1/Gamma(c) * int_0^inf t^(c-1) exp(-t^2 - 2 x t) dt

(DLMF 12.5.1 for the parabolic cylinder function ``U(a, z)`` with
``H_nu(x) = 2^(nu/2) exp(x^2/2) U(-nu - 1/2, sqrt(2) x)``, ``t -> sqrt(2) t``).

It is positive, decreasing in ``x``, ``H_{-c}(x) ~ (2x)^(-c)`` as ``x -> +inf`` and it grows
like ``exp(x^2)`` as ``x -> -inf``.  We evaluate the *ratio* ``H_{-c}(x)/H_{-c}(0)``, the only
combination the rod needs, from this integral: with ``t = t* e^v``, where ``t*`` maximises the
integrand (``2 t*^2 + 2 x t* = c``), the integrand becomes
``exp(g(v))``, ``g(v) = c v - t*^2 expm1(2v) - 2 x t* expm1(v)``, smooth, unimodal, with
``g(0) = g'(0) = 0`` and ``g''(0) = -(2 t*^2 + c)``; the trapezoidal rule on the real line is
then spectrally accurate.  The peak values combine in closed form,

    log(H_{-c}(x)/H_{-c}(0)) = -c asinh(x/sqrt(2c)) - x t* + log J(x) - log J(0),
    J(x) = int exp(g(v)) dv,

which never overflows (the paper's figure has ``c`` up to 144, where ``Gamma`` and
``2^c`` are ~1e100) and loses no accuracy at large ``c`` or large ``|x|``.  Measured against
mpmath (40 digits) the relative error of the ratio is below 1e-12 for
``c in [0.01, 1e5]`` and ``x in [-3, 100]``.

The textbook alternatives were checked (see the tests) and are kept for comparison
(:func:`hermite_function` ``method=``):

* ``"kummer"``: ``H_nu(x) = 2^nu sqrt(pi) [1F1(-nu/2; 1/2; x^2)/Gamma((1-nu)/2)
  - 2x 1F1((1-nu)/2; 3/2; x^2)/Gamma(-nu/2)]``, a difference of two terms growing like
  ``exp(x^2)``: for ``x > 0`` it loses ``~ x^2 / ln 10`` digits plus the ``(2x)^(-c)`` decay
  (useless beyond ``x ~ 2-3`` at ``c ~ 100``); fine for ``x <= 0``.
* ``"tricomi"``: ``H_nu(x) = 2^nu U(-nu/2, 1/2, x^2)`` for ``x >= 0`` (scipy.special.hyperu),
  stable in principle, but scipy's ``hyperu`` (scipy 1.17) returns NaN for ``U(72, 1/2, z)``
  with ``z`` in about ``[0.25, 5.5]`` (the figure's ``c = 144``, ``|s|`` from 3.5 to 16) and
  has relative errors up to 3e-8 near ``z ~ 5`` for ``c = 3``.
"""

from __future__ import annotations

import math

import numpy as np

from cellnet.numerics.validation import nonnegative as _nonneg
from cellnet.numerics.validation import positive as _positive
from cellnet.numerics.validation import scalar as _scalar
from scipy import optimize, special

__all__ = [
    "hermite_function",
    "log_hermite_function",
    "base_solution",
    "competition_asymptotic",
    "competition_pressure_gradient",
    "competition_velocity_gradient",
    "competition_no_flux",
    "competition_small_k",
    "competition_small_k_velocity_gradient",
    "pressure_drop",
    "transition_length",
    "velocity_gradient_jump",
    "jump_amplification",
    "TipGrowthSolution",
    "tip_growth_asymptotic",
    "tip_growth_large_k",
]


# --------------------------------------------------------------------------------------------
# input validation
# --------------------------------------------------------------------------------------------

def _eta(value):
    x = _scalar("eta", value)
    if not 0.0 <= x < 1.0:
        raise ValueError(f"eta must satisfy 0 <= eta < 1, got {x}")
    return x


def _coords(name, s):
    arr = np.asarray(s, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def _out(arr, like):
    """Return a numpy float for 0-d input, an array otherwise."""
    arr = np.asarray(arr, dtype=float)
    return arr[()] if np.ndim(like) == 0 else arr


# --------------------------------------------------------------------------------------------
# Hermite functions of negative degree
# --------------------------------------------------------------------------------------------

_TRUNC = 60.0      # integrand cut where exp(g) < exp(-60) (relative 1e-26)
_H_FRAC = 1.0 / 3.0  # trapezoid step <= w/3, w = 1/sqrt(2 t*^2 + c) the peak width ...
_H_MAX = 0.1        # ... and <= 0.1 (analyticity strip of expm1(2v) for small c)
_CHUNK = 2_000_000  # nodes per vectorised block


def _peak(c, x):
    """Location t* > 0 of the maximum of t^(c-1) exp(-t^2 - 2xt) in log t, stable form."""
    sq = np.sqrt(x * x + 2.0 * c)
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = c / (x + sq)
    return np.where(x >= 0, pos, 0.5 * (sq - x))


def _log_J(c, x):
    """log int exp(g(v)) dv, g(v) = c v - t*^2 expm1(2v) - 2 x t* expm1(v); x a 1-D array."""
    x = np.asarray(x, dtype=float)
    ts = _peak(c, x)
    A = ts * ts
    B = 2.0 * x * ts

    def g(v):
        return c * v - A * np.expm1(2.0 * v) - B * np.expm1(v)

    G = _TRUNC
    # Left end: -t*^2 expm1(2v) <= t*^2 and -2 x t* expm1(v) <= max(2 x t*, 0) for v < 0,
    # so g(v) <= c v + t*^2 + max(2xt*, 0) and v = -(G + that)/c - 1 has g < -G.
    lo = -(G + A + np.maximum(B, 0.0)) / c - 1.0
    hi = np.zeros_like(x)
    for _ in range(70):
        mid = 0.5 * (lo + hi)
        below = g(mid) < -G
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    v_left = lo
    # Right end: for v >= 0, g'' is decreasing, so g(v) <= g''(0) v^2 / 2.
    w = 1.0 / np.sqrt(2.0 * A + c)
    lo = np.zeros_like(x)
    hi = np.sqrt(2.0 * G) * w
    for _ in range(70):
        mid = 0.5 * (lo + hi)
        below = g(mid) < -G
        hi = np.where(below, mid, hi)
        lo = np.where(below, lo, mid)
    v_right = hi
    step = np.minimum(_H_FRAC * w, _H_MAX)
    n_nodes = np.ceil((v_right - v_left) / step).astype(np.int64) + 1
    out = np.empty_like(x)
    size = max(1, _CHUNK // int(n_nodes.max()))
    for i in range(0, x.size, size):
        idx = slice(i, i + size)
        n = int(n_nodes[idx].max())
        frac = np.linspace(0.0, 1.0, n)
        width = v_right[idx] - v_left[idx]
        V = v_left[idx, None] + width[:, None] * frac
        vals = np.exp(c * V - A[idx, None] * np.expm1(2.0 * V) - B[idx, None] * np.expm1(V))
        out[idx] = np.log(vals.sum(axis=1) * (width / (n - 1)))
    return out


def _log_hermite_ratio(c, x):
    """log(H_{-c}(x) / H_{-c}(0)) for scalar c > 0 and real x (any shape)."""
    x = np.asarray(x, dtype=float)
    flat = x.ravel()
    res = np.zeros_like(flat)
    nz = flat != 0.0
    if np.any(nz):
        xs = flat[nz]
        ts = _peak(c, xs)
        lj = _log_J(c, np.concatenate([xs, [0.0]]))
        res[nz] = -c * np.arcsinh(xs / math.sqrt(2.0 * c)) - xs * ts + lj[:-1] - lj[-1]
    return res.reshape(x.shape)


def _log_gamma_half_ratio(z):
    """log(Gamma(z + 1/2) / Gamma(z)) for z > 0, accurate also for huge z."""
    z = float(z)
    if z < 30.0:
        return float(special.gammaln(z + 0.5) - special.gammaln(z))
    # log Gamma(z+a) - log Gamma(z+b) ~ (a-b) log z + sum_n (-1)^n (B_n(a)-B_n(b))/(n(n-1) z^(n-1))
    iz = 1.0 / z
    iz2 = iz * iz
    return (0.5 * math.log(z) - iz / 8.0 + iz * iz2 / 192.0 - iz * iz2 * iz2 / 640.0
            + 17.0 * iz * iz2 ** 3 / 14336.0)


def _log_hermite_at_zero(c):
    # H_nu(0) = 2^nu sqrt(pi) / Gamma((1 - nu)/2)
    return -c * math.log(2.0) + 0.5 * math.log(math.pi) - float(special.gammaln(0.5 * (1.0 + c)))


def log_hermite_function(nu, x):
    r"""Natural logarithm of the Hermite function ``H_nu(x)`` of negative degree.

    ``H_nu(x) > 0`` for ``nu < 0`` and every real ``x``, so the logarithm is always defined;
    use it where ``H_nu`` itself over- or underflows (large ``-nu`` or ``|x|``).

    Parameters
    ----------
    nu : float
        Degree, ``nu < 0`` (any non-integer or integer value).
    x : array_like
        Real argument(s).

    Returns
    -------
    float or ndarray
        ``log H_nu(x)``.
    """
    nu = _scalar("nu", nu)
    if nu >= 0:
        raise ValueError(f"nu must be < 0 (negative degree), got {nu}")
    xa = _coords("x", x)
    c = -nu
    return _out(_log_hermite_ratio(c, xa) + _log_hermite_at_zero(c), x)


def hermite_function(nu, x, *, method="integral"):
    r"""Hermite function ``H_nu(x)`` of negative, possibly non-integer degree ``nu``.

    ``H_nu`` solves ``y'' - 2 x y' + 2 nu y = 0`` and, for ``nu < 0``, decays as
    ``(2x)^nu`` when ``x -> +inf`` (the solution that stays bounded on ``x > 0``).

    Parameters
    ----------
    nu : float
        Degree, ``nu < 0``.
    x : array_like
        Real argument(s).
    method : {"integral", "kummer", "tricomi"}
        ``"integral"`` (default): the integral representation
        ``H_nu(x) = int_0^inf t^(-nu-1) exp(-t^2 - 2xt) dt / Gamma(-nu)`` by a spectrally
        accurate trapezoidal rule (see the module docstring), accurate everywhere.
        ``"kummer"``: two-term formula with ``scipy.special.hyp1f1`` (cancellation for
        ``x > 0``, kept for comparison).  ``"tricomi"``: ``2^nu U(-nu/2, 1/2, x^2)`` with
        ``scipy.special.hyperu``, ``x >= 0`` only (scipy's ``hyperu`` fails in places).

    Returns
    -------
    float or ndarray
        ``H_nu(x)`` (may overflow to ``inf`` or underflow to 0; see
        :func:`log_hermite_function`).
    """
    nu = _scalar("nu", nu)
    if nu >= 0:
        raise ValueError(f"nu must be < 0 (negative degree), got {nu}")
    xa = _coords("x", x)
    c = -nu
    if method == "integral":
        with np.errstate(over="ignore"):
            return _out(np.exp(_log_hermite_ratio(c, xa) + _log_hermite_at_zero(c)), x)
    if method == "kummer":
        # H_{-c}(x)/H_{-c}(0) = 1F1(c/2; 1/2; x^2) - 2 x Gamma((1+c)/2)/Gamma(c/2) 1F1((1+c)/2; 3/2; x^2)
        ratio = (special.hyp1f1(0.5 * c, 0.5, xa * xa)
                 - 2.0 * xa * math.exp(_log_gamma_half_ratio(0.5 * c))
                 * special.hyp1f1(0.5 * (1.0 + c), 1.5, xa * xa))
        return _out(ratio * math.exp(_log_hermite_at_zero(c)), x)
    if method == "tricomi":
        if np.any(xa < 0):
            raise ValueError("x must be >= 0 for method='tricomi'")
        with np.errstate(over="ignore", invalid="ignore"):
            return _out(np.exp(-c * math.log(2.0)) * special.hyperu(0.5 * c, 0.5, xa * xa), x)
    raise ValueError(f"method must be 'integral', 'kummer' or 'tricomi', got {method!r}")


# --------------------------------------------------------------------------------------------
# Hydraulic competition (paper Sec. 3.2)
# --------------------------------------------------------------------------------------------
#
# Derivation (first order in eta; threshold ignored, p* >= eps >= eps*).
#   O(1): p0 = eps0 uniform, v0' = a uniform.  Mass: a = k (p* - p0); growth: a = p0 - eps*.
#         => p0 = (eps* + k p*)/(1 + k),  a = k (p* - eps*)/(1 + k) = (p* - eps*)/(1 + 1/k).
#   O(eta): eps = p/f = p (1 + eta theta + ...) => eps1 = p1 + p0 theta(s), and
#         eps1' = p1' + p0 delta(s) with s delta(s) = 0.  Mass: v1' = p1'' - k p1;
#         growth: v1' = eps1 + v0 eps1' = p1 + p0 theta + a s p1'.  Eliminating v1':
#             p1'' - a s p1' - (1 + k) p1 = p0 theta(s)                    (eqn p1)
#   Scale x = s sqrt(a/2): p1_xx - 2 x p1_x - 2 c p1 = (2 p0/a) theta,  c = (1 + k)/a,
#   the Hermite equation of degree nu = -c.  Its solutions are H_{-c}(x) and H_{-c}(-x);
#   H_{-c}(x) ~ (2x)^(-c) decays as x -> +inf, while H_{-c}(x) grows like exp(x^2) as
#   x -> -inf.  Bounded solution:
#       s > 0:  p1 = A H_{-c}(x) - p0/(1 + k)           (particular solution -p0/(1+k))
#       s < 0:  p1 = B H_{-c}(-x)
#   C^1 at 0: A H'(0) = -B H'(0) => B = -A;  C^0: 2 A H_{-c}(0) = p0/(1 + k).  Hence, with
#   Delta p = eta p0/(1 + k) and r(x) = H_{-c}(|x|)/H_{-c}(0) in (0, 1],
#       p(s) = p0 - Delta p/2 - sgn(s) (Delta p/2) (1 - r(x)),
#   i.e. p - (p0 - Delta p/2) is odd in s.  For s > 0 this is
#   p0 + Delta p [H_{-c}(x)/(2 H_{-c}(0)) - 1]; for s < 0, p0 - Delta p H_{-c}(-x)/(2 H_{-c}(0)).
#   The paper's form follows from H_nu(x) + H_nu(-x) = 2 H_nu(0) 1F1(-nu/2; 1/2; x^2) and
#   1/(2 H_{-c}(0)) = 2^(c-1) Gamma((1+c)/2)/sqrt(pi) = Gamma(c)/Gamma(c/2)   (duplication)
#                   = pi csc(pi c)/(Gamma(c/2) Gamma(1-c))                  (reflection).
#   Derivative: H_nu' = 2 nu H_{nu-1} gives r'(x) = -2 R(c) H_{-c-1}(x)/H_{-c-1}(0) with
#   R(c) = Gamma((1+c)/2)/Gamma(c/2), so p'(s) = -Delta p sqrt(a/2) R(c) r_{c+1}(x) (even in s).
#   a = 0 (k = 0 or p* = eps*): p1'' - (1+k) p1 = p0 theta, r(x) -> exp(-sqrt(1+k) |s|)
#   (also the c -> inf limit of the above, since sqrt(a/2) R(c) -> sqrt(1+k)/2).
#   Expansion rate: v' = a + eta (p1 + p0 theta + a s p1') (growth law), identical to
#   p'' + k (p* - p) (mass) once eqn p1 holds; its jump at s = 0 is eta p0.


class _Competition:
    __slots__ = ("eta", "k", "p_star", "eps_star", "p0", "a", "c", "dp", "m")

    def __init__(self, eta, k, p_star, eps_star, *, need_eta=True):
        self.eta = _eta(eta) if need_eta else (0.0 if eta is None else _eta(eta))
        self.k = _nonneg("k", k)
        self.p_star = _scalar("p_star", p_star)
        self.eps_star = _nonneg("eps_star", eps_star)
        if self.p_star < self.eps_star:
            raise ValueError(
                f"p_star must be >= eps_star (got p_star={self.p_star}, eps_star={self.eps_star}):"
                " the competition solution ignores the growth threshold and needs p* >= eps >= eps*")
        self.p0 = (self.eps_star + self.k * self.p_star) / (1.0 + self.k)
        self.a = self.k * (self.p_star - self.eps_star) / (1.0 + self.k)
        self.m = math.sqrt(1.0 + self.k)
        self.c = (1.0 + self.k) / self.a if self.a > 0 else math.inf
        if not math.isfinite(self.c):
            self.a = 0.0
        self.dp = self.eta * self.p0 / (1.0 + self.k)

    def one_minus_r(self, s_abs):
        """1 - H_{-c}(x)/H_{-c}(0), x = |s| sqrt(a/2)."""
        if self.a == 0.0:
            return -np.expm1(-self.m * s_abs)
        return -np.expm1(_log_hermite_ratio(self.c, s_abs * math.sqrt(0.5 * self.a)))

    def slope_factor(self):
        """-p'(0)/Delta p = sqrt(a/2) R(c)."""
        if self.a == 0.0:
            return 0.5 * self.m
        return math.sqrt(0.5 * self.a) * math.exp(_log_gamma_half_ratio(0.5 * self.c))

    def r_shifted(self, s_abs):
        """H_{-c-1}(x)/H_{-c-1}(0)."""
        if self.a == 0.0:
            return np.exp(-self.m * s_abs)
        return np.exp(_log_hermite_ratio(self.c + 1.0, s_abs * math.sqrt(0.5 * self.a)))

    def pressure(self, s):
        sgn = np.where(s >= 0, 1.0, -1.0)
        return self.p0 - 0.5 * self.dp - sgn * 0.5 * self.dp * self.one_minus_r(np.abs(s))

    def gradient(self, s):
        return -self.dp * self.slope_factor() * self.r_shifted(np.abs(s))

    def velocity_gradient(self, s):
        theta = (s >= 0).astype(float)
        return (self.a + (self.pressure(s) - self.p0) + self.a * s * self.gradient(s)
                + self.eta * self.p0 * theta)


def base_solution(*, k, p_star, eps_star):
    r"""Base (``eta = 0``) state of the competition problem, Sec. 3.2.

    Parameters
    ----------
    k : float
        Bulk exchange rate with the outside, ``k >= 0`` (units ``1/tau``).
    p_star : float
        Base effective pressure ``p*`` (units ``E0``), ``p* >= eps*``.
    eps_star : float
        Growth threshold strain ``eps* >= 0``.

    Returns
    -------
    (p0, a) : tuple of float
        Uniform pressure ``p0 = eps0 = (eps* + k p*)/(1 + k)`` (the Lockhart pressure, units
        ``E0``) and uniform expansion rate ``a = (p* - eps*)/(1 + 1/k) = k (p* - eps*)/(1 + k)``
        (units ``1/tau``; ``v0 = a s``).  ``k = 0`` gives ``(eps*, 0)``.
    """
    P = _Competition(None, k, p_star, eps_star, need_eta=False)
    return P.p0, P.a


def competition_asymptotic(s, *, eta, k, p_star, eps_star):
    r"""Pressure ``p(s)`` across a stiffness step, first order in ``eta`` (eqn asymptotic-pressure).

    Stiffness ``f = 1 - eta theta(s)`` (soft for ``s >= 0``), bulk source ``k (p* - p)``,
    steady self-similar growth, growth threshold ignored.  With ``x = s sqrt(a/2)``,
    ``c = (1 + k)/a`` and ``Delta p = eta p0/(1 + k)``:

        p = p0 + Delta p [H_{-c}(x)/(2 H_{-c}(0)) - 1]      (s >= 0)
        p = p0 - Delta p  H_{-c}(-x)/(2 H_{-c}(0))           (s < 0)

    which is the paper's formula with its prefactor written as ``1/(2 H_{-c}(0))`` (finite at
    integer ``c``) and its ``s < 0`` branch in the non-cancelling form.  ``p`` is continuous and
    ``C^1``; ``p(0) = p0 - Delta p/2``; ``p -> p0`` (``s -> -inf``) and ``p0 - Delta p``
    (``s -> +inf``).  For ``a = 0`` (``k = 0`` or ``p* = eps*``) the exact ``c -> inf`` limit
    ``p0 - Delta p [theta(s) - sgn(s) exp(-sqrt(1+k)|s|)/2]`` is used (``k = 0`` gives
    :func:`competition_small_k`).

    The model assumes ``p* >= eps >= eps*`` everywhere, i.e. roughly ``a >= Delta p/2``; for
    small ``k`` the stiff side falls below the threshold (the paper's "nonphysical" limit)
    and the formula then describes the threshold-free equations only.

    Parameters
    ----------
    s : array_like
        Current arclength (units ``L_h``), interface at ``s = 0``.
    eta : float
        Softening, ``0 <= eta < 1``.
    k : float
        Bulk exchange rate, ``k >= 0`` (units ``1/tau``).
    p_star, eps_star : float
        Base pressure (units ``E0``) and threshold strain, ``p* >= eps* >= 0``.

    Returns
    -------
    float or ndarray
        ``p(s)`` (units ``E0``), to ``O(eta^2)``.
    """
    P = _Competition(eta, k, p_star, eps_star)
    sa = _coords("s", s)
    return _out(P.pressure(sa), s)


def competition_pressure_gradient(s, *, eta, k, p_star, eps_star):
    r"""``p'(s)`` of :func:`competition_asymptotic` (units ``E0/L_h``), first order in ``eta``.

    ``p'(s) = -Delta p sqrt(a/2) R(c) H_{-c-1}(|x|)/H_{-c-1}(0)`` with
    ``R(c) = Gamma((1+c)/2)/Gamma(c/2)``; even in ``s``, negative, extremal at ``s = 0``.
    Parameters as in :func:`competition_asymptotic`.
    """
    P = _Competition(eta, k, p_star, eps_star)
    sa = _coords("s", s)
    return _out(P.gradient(sa), s)


def competition_velocity_gradient(s, *, eta, k, p_star, eps_star):
    r"""Expansion rate ``v'(s)`` of the competition problem, first order in ``eta``.

    ``v' = a + eta (p1 + p0 theta(s) + a s p1')`` (growth law, eqn self-similar2 at first order),
    which equals ``p'' + k (p* - p)`` (eqn self-similar1) because ``p1`` solves eqn p1.  ``v'``
    jumps by ``eta p0`` at the interface; at ``s = 0`` the soft-side value ``v'(0+)`` is returned
    (``theta(0) = 1`` as in the paper).  Far field: ``a`` (``s -> -inf``) and
    ``a + eta p0/(1 + 1/k)`` (``s -> +inf``), the ``K = 0`` values.

    Parameters as in :func:`competition_asymptotic`; returns units ``1/tau``.
    """
    P = _Competition(eta, k, p_star, eps_star)
    sa = _coords("s", s)
    return _out(P.velocity_gradient(sa), s)


def competition_no_flux(s, *, eta, k, p_star, eps_star):
    r"""The ``K = 0`` (no longitudinal flux) solution: ``(p(s), v'(s))``, piecewise constant.

    ``p = p0 - eta p0 theta(s)/(1 + k)``, ``v' = a + eta p0 theta(s)/(1 + 1/k)``: the far-field
    values of :func:`competition_asymptotic` / :func:`competition_velocity_gradient`.
    (With ``K = 0`` the first-order equation is ``-a s p1' - (1+k) p1 = p0 theta``, whose only
    bounded solutions are these constants; ``|s|^(-c)`` is singular.)  ``theta(0) = 1``.

    Returns
    -------
    (p, dv) : pressure (units ``E0``) and expansion rate (units ``1/tau``).
    """
    P = _Competition(eta, k, p_star, eps_star)
    sa = _coords("s", s)
    theta = (sa >= 0).astype(float)
    p = P.p0 - P.dp * theta
    dv = P.a + P.eta * P.p0 * (P.k / (1.0 + P.k)) * theta
    return _out(p, s), _out(dv, s)


def competition_small_k(s, *, eta, eps_star):
    r"""``k -> 0`` limit of :func:`competition_asymptotic` (corrected: the paper lacks ``eps*``).

        p(s) = eps* - (eta eps*/2) [theta(-s) e^s + theta(s) (2 - e^(-s))] + O(eta^2)

    Derivation: ``k -> 0`` gives ``p0 -> eps*``, ``a -> 0``, so eqn p1 becomes
    ``p1'' - p1 = eps* theta(s)``; the bounded ``C^1`` solution is
    ``p1 = -(eps*/2) e^s`` (``s < 0``), ``-eps* + (eps*/2) e^(-s)`` (``s >= 0``).

    Parameters
    ----------
    s : array_like
        Arclength (units ``L_h``).
    eta : float
        Softening, ``0 <= eta < 1``.
    eps_star : float
        Threshold strain ``>= 0``.
    """
    eta = _eta(eta)
    eps_star = _nonneg("eps_star", eps_star)
    sa = _coords("s", s)
    prof = np.where(sa < 0, np.exp(np.minimum(sa, 0.0)), 2.0 - np.exp(-np.maximum(sa, 0.0)))
    return _out(eps_star - 0.5 * eta * eps_star * prof, s)


def competition_small_k_velocity_gradient(s, *, eta, eps_star):
    r"""``k -> 0`` limit of :func:`competition_velocity_gradient`:
    ``v' = (eta eps*/2) sgn(s) e^(-|s|)`` (``sgn(0) = +1``): the stiff side shrinks as much as the
    soft side grows (water is conserved in the rod when ``k = 0``)."""
    eta = _eta(eta)
    eps_star = _nonneg("eps_star", eps_star)
    sa = _coords("s", s)
    sgn = np.where(sa >= 0, 1.0, -1.0)
    return _out(0.5 * eta * eps_star * sgn * np.exp(-np.abs(sa)), s)


def pressure_drop(*, eta, k, p_star, eps_star):
    r"""Pressure drop between the asymptotes, ``Delta p = p(-inf) - p(+inf) = eta p0/(1 + k)``
    (units ``E0``).  Parameters as in :func:`competition_asymptotic`."""
    return _Competition(eta, k, p_star, eps_star).dp


def transition_length(*, k, p_star, eps_star, eta=None, definition="length"):
    r"""Size of the transition zone of the competition problem.

    Parameters
    ----------
    k, p_star, eps_star : float
        As in :func:`competition_asymptotic`.
    eta : float, optional
        Accepted for symmetry with :func:`pressure_drop`; the result does not depend on it
        (``p'(0)`` and ``Delta p`` are both proportional to ``eta``).
    definition : {"length", "paper_inverse"}
        ``"length"`` (default): ``L_c = -Delta p/(2 p'(0)) = 1/(sqrt(2a) R(c))``, the length the
        paper's text describes: ``L_c <= 1``, ``L_c -> 1`` as ``k -> 0``, ``L_c`` increases when
        ``k`` decreases; for ``a -> 0`` it is ``1/sqrt(1 + k)``.  Geometrically it is the distance
        over which the tangent at ``s = 0`` covers half the drop.
        ``"paper_inverse"``: the paper's literal ``-p'(0)/(2 Delta p) = 1/(4 L_c)``, an inverse
        length (erratum: it *decreases* when ``k`` decreases).

    Returns
    -------
    float
        ``L_c`` (units ``L_h``) or ``1/(4 L_c)`` (units ``1/L_h``).
    """
    P = _Competition(eta, k, p_star, eps_star, need_eta=False)
    slope = P.slope_factor()  # -p'(0)/Delta p
    if definition == "length":
        return 0.5 / slope
    if definition == "paper_inverse":
        return 0.5 * slope
    raise ValueError(f"definition must be 'length' or 'paper_inverse', got {definition!r}")


def velocity_gradient_jump(*, eta, k, p_star, eps_star, no_flux=False):
    r"""Jump ``v'(0+) - v'(0-)`` of the expansion rate at the interface (units ``1/tau``).

    With longitudinal flux (``K > 0``): ``eta p0`` (``p`` is continuous, so the jump is that of
    ``eta p0 theta``).  With ``no_flux=True`` (``K = 0``): ``eta p0/(1 + 1/k)``.  Their ratio is
    :func:`jump_amplification` ``= 1 + 1/k``.
    """
    P = _Competition(eta, k, p_star, eps_star)
    if no_flux:
        return P.eta * P.p0 * P.k / (1.0 + P.k)
    return P.eta * P.p0


def jump_amplification(k):
    r"""Amplification ``1 + 1/k`` of the jump of ``v'`` at ``s = 0`` by longitudinal water
    exchange, relative to ``K = 0`` (``inf`` for ``k = 0``)."""
    k = _nonneg("k", k)
    return math.inf if k == 0 else 1.0 + 1.0 / k


# --------------------------------------------------------------------------------------------
# Tip growth (paper Sec. 3.3)
# --------------------------------------------------------------------------------------------
#
# Derivation.  f = 1 - eta e^(-s/sigma), s >= 0 from the apex, p'(0) = 0 (no flux at the tip),
# eps* >= p*; base p0 = eps0 = p*, v0 = 0 (below threshold: no growth at O(1)).
# Growth needs eps - eps* = O(eta), so write D = (eps* - p*)/eta = O(1).  At O(eta), with
# eps1 = p1 + p* e^(-s/sigma) and v eps' = O(eta^2):
#   growth zone [0, Sigma):  v1' = eps1 - D = p1'' - k p1
#       => p1'' - (1+k) p1 = p* e^(-s/sigma) - D         (corrected eqn tip-growth-p1)
#   elastic zone (Sigma, inf): v1' = 0 = p1'' - k p1     (eqn tip-growth-p2)
# Let m = sqrt(1+k), q = sqrt(k), b = 1/sigma.  A bounded particular solution for s > 0 is
#   C + Pi(s),  C = D/m^2,  Pi(s) = -(p*/2m) int_0^inf e^(-m|s-t|) e^(-b t) dt
#                                 = -(p*/2m) [J(s) + e^(-b s)/(m + b)],
#   J(s) = int_0^s e^(-m(s-t) - b t) dt = s e^(-min(m,b) s) exprel(-|m-b| s)
# (no singularity at the resonance m sigma = 1), Pi'(s) = -(p*/2) [e^(-bs)/(m+b) - J(s)].
# Growth zone:  p1 = C + Pi(s) + alpha e^(-m s) + beta e^(-m (Sigma - s));
# elastic zone: p1 = T e^(-q (s - Sigma))  (bounded; p1 = T at Sigma).
# Threshold at Sigma:  exact  p/f = eps*  <=>  p1(Sigma) = T = D - eps* e^(-b Sigma)  (exactly)
#                      linear eps* + eta(eps1 - D) = eps*  <=>  T = D - p* e^(-b Sigma).
# Conditions: p1'(0) = 0, p1(Sigma) = T, p1'(Sigma) = -q T (C^1).  With eps_ = e^(-m Sigma):
#   alpha = Pi'(0)/m + beta eps_,   beta = (-q T - Pi'(Sigma) + eps_ Pi'(0)) / (m (1 - eps_^2)),
# and eliminating alpha, beta from p1(Sigma) = T gives the transcendental equation
#   F(Sigma) = m tanh(m Sigma) (C + Pi(Sigma) - T) - Pi'(Sigma) + sech(m Sigma) Pi'(0) - q T = 0,
# every term bounded (no e^(m Sigma) growth).  F(0) = -q T(0): positive iff T(0) < 0, i.e. iff
# the apex is above threshold in the base state (exact: eta > 1 - p*/eps*); F(inf) =
# D (1/m - m - q) < 0 for D > 0.  So a root exists when the apex can grow; we take the first
# sign change of F on a grid (geometric near 0, doubled outwards until F < 0) and refine it
# with brentq.  Sigma -> sigma log(eta eps*/(eps* - p*)) as k -> inf (p1 -> 0, T = 0) with the
# exact threshold, and sigma log(eta p*/(eps* - p*)) with the linear one.
# Velocity (frame on the apex, v > 0 towards the base, v(0) = 0): integrate v' = p'' + k(p* - p)
#   v(s) = eta [p1'(s) - k int_0^s p1]  and, using the ODE, int_0^s p1 = (p1' - p* sigma
#   (1 - e^(-s/sigma)) + D s)/(1+k), so on [0, Sigma]
#   v(s) = eta p1'(s)/(1+k) + k/(1+k) [eta p* sigma (1 - e^(-s/sigma)) - (eps* - p*) s],
# and v' = p'' + k(p* - p) = eta (p1'' - k p1) = 0 beyond Sigma: v(inf) = v(Sigma) = v_inf
# (the elastic recoil v eps' there is O(eta^2): the full problem has v(inf) = v(Sigma)
# exp(p* - eps*), checked in the tests); v_inf is the speed of the apex relative to the base.
# In the growth zone v' = eta p1 + eta p* e^(-s/sigma) - (eps* - p*).


class TipGrowthSolution:
    r"""First-order tip-growth solution (Sec. 3.3); see :func:`tip_growth_asymptotic`.

    Attributes
    ----------
    Sigma : float
        Threshold location, end of the growth zone ``[0, Sigma)`` (units ``L_h``).
    v_inf : float
        ``v(Sigma)``: speed of the apex relative to the base (units ``L_h/tau``).
    v_far : float
        ``v`` as ``s -> inf``; equal to ``v_inf`` at this order (``v' = 0`` beyond ``Sigma``).
        The full steady problem has ``v_far = v(Sigma) exp(p* - eps*)`` (elastic recoil
        ``v' = v eps'`` beyond ``Sigma``), a relative ``O(eta)`` difference.
    s, p, eps, v, dv : ndarray
        Grid (units ``L_h``; contains ``Sigma``) and the pressure (units ``E0``), strain
        ``p/f``, velocity ``v`` (apex frame, positive towards the base) and ``v'`` on it.
    growing : bool
        False when there is no growth zone (then ``Sigma = 0``, ``v = 0``, ``p = p*``).
    negative_growth_fraction : float
        Fraction of ``[0, Sigma)`` where ``v' < 0``: 0 for a consistent ``threshold="linear"``
        solution; with
        ``"exact"`` the linearised ``v'`` ends at ``-eta (eps* - p*) e^(-Sigma/sigma)`` (an
        ``O(eta^2)`` artefact), so a small fraction near ``Sigma`` is expected.
    consistent : bool
        False when ``v' < 0`` over more than 10% of the growth zone, or the strain
        (:meth:`threshold_excess`) exceeds the threshold beyond ``Sigma``.
    message : str
        Explanation (why there is no growth zone, or of an inconsistency).
    threshold : str
        The threshold condition used (``"exact"`` or ``"linear"``).
    """

    def __init__(self, *, k, eta, sigma, eps_star, p_star, threshold, Sigma, coeffs, growing,
                 message, s):
        self.k, self.eta, self.sigma = k, eta, sigma
        self.eps_star, self.p_star = eps_star, p_star
        self.threshold = threshold
        self.Sigma = float(Sigma)
        self._coeffs = coeffs
        self.growing = bool(growing)
        self.message = message
        if s is None:
            tail = max(self.Sigma, 8.0 * sigma, 10.0 / math.sqrt(k) if k > 0 else 1.0)
            s = np.union1d(np.linspace(0.0, self.Sigma, 321),
                           self.Sigma + tail * np.linspace(0.0, 1.0, 481) ** 2)
        self.s = _coords("s", s)
        if np.any(self.s < 0):
            raise ValueError("s must be >= 0 (arclength from the apex)")
        self.v_inf = float(self.velocity(self.Sigma))
        self.v_far = self.v_inf
        self.p = self.pressure(self.s)
        self.eps = self.strain(self.s)
        self.v = self.velocity(self.s)
        self.dv = self.velocity_gradient(self.s)
        self.consistent = True
        self.negative_growth_fraction = 0.0
        if self.growing:
            sg = np.linspace(0.0, self.Sigma, 2001)[:-1]
            se = self.Sigma + np.linspace(0.0, 1.0, 401)[1:] ** 2 * (10.0 * sigma + 10.0 / math.sqrt(k))
            dv = self.velocity_gradient(sg)
            self.negative_growth_fraction = float(np.mean(dv < 0))
            xe = self.threshold_excess(se)
            tol = 1e-9 * max(abs(eps_star), abs(p_star), 1e-300)
            parts = []
            if self.negative_growth_fraction > 0.1:
                parts.append(f"v' < 0 over {100 * self.negative_growth_fraction:.0f}% of the "
                             f"growth zone (min v' = {dv.min():.3g}, max v' = {dv.max():.3g})")
            if xe.max() > tol:
                parts.append(f"strain above threshold beyond Sigma (max excess {xe.max():.3g})")
            if parts:
                self.consistent = False
                self.message = ("first-order solution not self-consistent: " + "; ".join(parts)
                                + (" (with threshold='exact' the linearised growth rate is "
                                   "-eta (eps* - p*) exp(-Sigma/sigma) = O(eta^2) at Sigma, which "
                                   "dominates when growth is weak, e.g. small k; use "
                                   "threshold='linear')" if threshold == "exact" else ""))

    def threshold_excess(self, s):
        """Strain minus threshold as the chosen ``threshold`` measures it: ``p/f - eps*``
        (``"exact"``) or ``eta (p1 + p* e^(-s/sigma)) - (eps* - p*)`` (``"linear"``, equal to
        ``v'`` in the growth zone).  Positive in ``[0, Sigma)``, negative beyond, zero at
        ``Sigma`` for a consistent solution."""
        sa = _coords("s", s)
        if self.threshold == "exact":
            return _out(self.strain(sa) - self.eps_star, s)
        p1 = self._p1(sa)[0]
        return _out(self.eta * (p1 + self.p_star * np.exp(-sa / self.sigma))
                    - (self.eps_star - self.p_star), s)

    # -- first-order pressure perturbation p1 and its derivative
    def _p1(self, s):
        s = np.asarray(s, dtype=float)
        if not self.growing:
            return np.zeros_like(s), np.zeros_like(s)
        m, q, b, C, T, alpha, beta, ps = self._coeffs
        S = self.Sigma
        g = s < S
        sg = np.where(g, s, S)
        Jv = _J(m, b, sg)
        eb = np.exp(-b * sg)
        Pi = -(ps / (2.0 * m)) * (Jv + eb / (m + b))
        dPi = -(ps / 2.0) * (eb / (m + b) - Jv)
        em = np.exp(-m * sg)
        eS = np.exp(-m * (S - sg))
        p1g = C + Pi + alpha * em + beta * eS
        dp1g = dPi - m * alpha * em + m * beta * eS
        se = np.where(g, S, s)
        ee = np.exp(-q * (se - S))
        return np.where(g, p1g, T * ee), np.where(g, dp1g, -q * T * ee)

    def pressure(self, s):
        """``p(s) = p* + eta p1(s)`` (units ``E0``)."""
        sa = _coords("s", s)
        return _out(self.p_star + self.eta * self._p1(sa)[0], s)

    def pressure_gradient(self, s):
        """``p'(s)`` (units ``E0/L_h``); zero at the apex, continuous at ``Sigma``."""
        sa = _coords("s", s)
        return _out(self.eta * self._p1(sa)[1], s)

    def strain(self, s):
        """``eps = p/f``, ``f = 1 - eta exp(-s/sigma)``."""
        sa = _coords("s", s)
        return _out(self.pressure(sa) / (1.0 - self.eta * np.exp(-sa / self.sigma)), s)

    def velocity_gradient(self, s):
        """``v'(s)`` (units ``1/tau``): ``eta p1 + eta p* e^(-s/sigma) - (eps* - p*)`` on
        ``[0, Sigma)``, 0 beyond."""
        sa = _coords("s", s)
        if not self.growing:
            return _out(np.zeros_like(sa), s)
        p1 = self._p1(sa)[0]
        dv = self.eta * (p1 + self.p_star * np.exp(-sa / self.sigma)) - (self.eps_star - self.p_star)
        return _out(np.where(sa < self.Sigma, dv, 0.0), s)

    def velocity(self, s):
        """``v(s)`` in the apex frame, ``v(0) = 0``, positive towards the base (units
        ``L_h/tau``); constant (``v_inf``) beyond ``Sigma``."""
        sa = _coords("s", s)
        if not self.growing:
            return _out(np.zeros_like(sa), s)
        k, eta, sigma = self.k, self.eta, self.sigma
        sc = np.minimum(sa, self.Sigma)
        dp1 = self._p1(sc)[1] - self._p1(np.zeros(1))[1][0]   # p1'(0) = 0 up to round-off
        v = (eta * dp1 / (1.0 + k) + k / (1.0 + k)
             * (eta * self.p_star * sigma * (-np.expm1(-sc / sigma)) - (self.eps_star - self.p_star) * sc))
        return _out(v, s)

    def __repr__(self):
        return (f"TipGrowthSolution(Sigma={self.Sigma:.6g}, v_inf={self.v_inf:.6g}, "
                f"growing={self.growing}, consistent={self.consistent}, threshold={self.threshold!r})")


def _J(m, b, s):
    """int_0^s exp(-m (s - t) - b t) dt, stable for all m, b > 0 (also m = b)."""
    return s * np.exp(-min(m, b) * s) * special.exprel(-abs(m - b) * s)


def _tip_equation(k, eta, sigma, eps_star, p_star, threshold):
    m = math.sqrt(1.0 + k)
    q = math.sqrt(k)
    b = 1.0 / sigma
    D = (eps_star - p_star) / eta
    C = D / (1.0 + k)
    e_thr = eps_star if threshold == "exact" else p_star
    dPi0 = -(p_star / 2.0) / (m + b)

    def T(S):
        return D - e_thr * np.exp(-b * S)

    def Pi(S):
        return -(p_star / (2.0 * m)) * (_J(m, b, S) + np.exp(-b * S) / (m + b))

    def dPi(S):
        return -(p_star / 2.0) * (np.exp(-b * S) / (m + b) - _J(m, b, S))

    def F(S):
        S = np.asarray(S, dtype=float)
        mS = m * S
        sech = np.where(mS < 350.0, 1.0 / np.cosh(np.minimum(mS, 350.0)), 0.0)
        return m * np.tanh(mS) * (C + Pi(S) - T(S)) - dPi(S) + sech * dPi0 - q * T(S)

    def coeffs(S):
        eS = math.exp(-m * S)
        TS = float(T(S))
        beta = (-q * TS - float(dPi(S)) + eS * dPi0) / (m * (-math.expm1(-2.0 * m * S)))
        alpha = dPi0 / m + beta * eS
        return (m, q, b, C, TS, alpha, beta, p_star)

    return F, T, coeffs


def tip_growth_asymptotic(*, k, eta, sigma, eps_star, p_star, s=None, threshold="exact",
                          no_growth="zero"):
    r"""Tip-like self-similar growth to first order in ``eta`` (Sec. 3.3, corrected).

    Stiffness ``f = 1 - eta exp(-s/sigma)`` (hormone-softened apex), ``s >= 0`` measured from
    the apex, no flux at the apex (``p'(0) = 0``), ``eps* >= p*`` (no growth without softening),
    base state ``p = p*``, ``v = 0``.  Growth zone ``[0, Sigma)``:
    ``p1'' - (1+k) p1 = p* exp(-s/sigma) - (eps* - p*)/eta`` (the paper's eqn tip-growth-p1 omits
    the last term); elastic zone: ``p1'' - k p1 = 0``; ``p`` bounded, ``C^1`` at ``Sigma``; the
    threshold is reached at ``Sigma``.  ``Sigma`` is the first root of a transcendental equation
    (derived in the source) found with ``scipy.optimize.brentq``.

    Parameters
    ----------
    k : float
        Exchange rate with the vasculature, ``k >= 0`` (units ``1/tau``).  ``k = 0`` gives
        ``growing=False``, ``Sigma = 0``, ``v_inf = 0``: the ``k -> 0`` limit of the
        ``threshold="linear"`` solution (the first-order problem is degenerate at ``k = 0``).
    eta : float
        Apical softening, ``0 <= eta < 1``.
    sigma : float
        Softening length, ``sigma > 0`` (units ``L_h``).
    eps_star : float
        Threshold strain, ``eps* >= p*`` and ``eps* >= 0``.
    p_star : float
        Base pressure (units ``E0``).  The expansion treats ``(eps* - p*)/eta`` as ``O(1)``.
    s : array_like, optional
        Grid for the returned arrays (``>= 0``); default: 801 points over the growth zone and
        the decay of the elastic zone, plus ``Sigma``.
    threshold : {"exact", "linear"}
        Threshold condition at ``Sigma``.  ``"exact"`` (default): ``p/f = eps*``, i.e.
        ``p1(Sigma) = D - eps* e^(-Sigma/sigma)``; its ``k -> inf`` limit is exactly the paper's
        ``Sigma = sigma log(eta eps*/(eps* - p*))`` and ``v_inf`` formula.  ``"linear"``: the
        linearised strain ``eps* + eta (eps1 - D) = eps*`` (``p1(Sigma) = D - p* e^(-Sigma/sigma)``),
        the self-consistent first-order choice: ``v'`` is continuous and vanishes at ``Sigma``,
        ``Sigma -> 0`` as ``k -> 0`` (like ``k^(1/4)``); ``Sigma -> sigma log(eta p*/(eps* - p*))``
        as ``k -> inf``.  The two differ by ``O(eta)`` in ``Sigma`` and ``O(eta^2)`` in ``v``; with
        ``"exact"`` the linearised ``v'`` is ``-eta (eps* - p*) e^(-Sigma/sigma)`` (``O(eta^2)``)
        at ``Sigma^-``, which makes the solution inconsistent (``v' < 0`` over part of the
        growth zone, ``Sigma`` tending to a spurious finite value) when ``k`` is small; the
        result's ``consistent`` flag reports this.
    no_growth : {"zero", "raise"}
        If the apex cannot grow (``eta <= 1 - p*/eps*`` for ``"exact"``, ``eta <= eps*/p* - 1``
        for ``"linear"``, ``eta = 0``, or ``k = 0``): return ``Sigma = 0`` with
        ``growing=False`` and a ``message`` (``"zero"``) or raise ``ValueError`` (``"raise"``).

    Returns
    -------
    TipGrowthSolution
        ``.Sigma``, ``.v_inf`` (``= v(Sigma)``), ``.v_far`` (``v(inf) = v_inf`` at this order),
        arrays ``.s, .p, .eps, .v, .dv`` and callables ``.pressure, .strain, .velocity,
        .velocity_gradient, .pressure_gradient``.  Sign convention: frame attached to the apex,
        ``v(0) = 0``, ``v > 0`` towards the base (the base recedes from the apex at ``v_inf``).
    """
    k = _nonneg("k", k)
    eta = _eta(eta)
    sigma = _positive("sigma", sigma)
    eps_star = _nonneg("eps_star", eps_star)
    p_star = _scalar("p_star", p_star)
    if p_star > eps_star:
        raise ValueError(f"p_star must be <= eps_star (got p_star={p_star}, eps_star={eps_star}):"
                         " with p* > eps* the base state grows exponentially (Sec. 3.3)")
    if threshold not in ("exact", "linear"):
        raise ValueError(f"threshold must be 'exact' or 'linear', got {threshold!r}")
    if no_growth not in ("zero", "raise"):
        raise ValueError(f"no_growth must be 'zero' or 'raise', got {no_growth!r}")
    common = dict(k=k, eta=eta, sigma=sigma, eps_star=eps_star, p_star=p_star,
                  threshold=threshold, s=s)

    def none(msg):
        if no_growth == "raise":
            raise ValueError(msg)
        return TipGrowthSolution(Sigma=0.0, coeffs=None, growing=False, message=msg, **common)

    if eta == 0.0:
        return none("eta = 0: no softening, no growth zone (eps* >= p*)")
    e_thr = eps_star if threshold == "exact" else p_star
    if eps_star - p_star >= eta * e_thr:
        return none(f"no growth zone: the apex is below threshold in the base state "
                    f"(eta = {eta} <= {(eps_star - p_star) / e_thr} = (eps* - p*)/"
                    f"{'eps*' if threshold == 'exact' else 'p*'})")
    if k == 0.0:
        return none("k = 0: the growth zone vanishes (k -> 0 limit: Sigma -> 0, v_inf -> 0); "
                    "the first-order problem is degenerate at k = 0 (p0 = p* is not selected)")
    F, T, coeffs = _tip_equation(k, eta, sigma, eps_star, p_star, threshold)
    # Bracket: F(0+) = -q T(0) > 0 here; F(inf) = D (1/m - m - q) < 0 if D > 0.
    D = (eps_star - p_star) / eta
    hi = max(sigma, 1.0, sigma * math.log(max(eta * e_thr / max(eps_star - p_star, 1e-300), 1.0)))
    while True:
        f_hi = float(F(hi))
        if f_hi < 0:
            break
        if (f_hi == 0.0 and D == 0.0) or hi > 1e6 * max(sigma, 1.0 / math.sqrt(k), 1.0):
            raise ValueError("no finite threshold location: the growth zone is unbounded "
                             "(eps* = p*: the softened rod stays above threshold at this order)")
        hi *= 2.0
    grid = np.unique(np.concatenate([hi * np.geomspace(1e-14, 1.0, 600), np.linspace(0, hi, 2001)[1:]]))
    vals = F(grid)
    neg = np.nonzero(vals <= 0)[0]
    j = int(neg[0])
    if j == 0:
        Sigma = float(grid[0])
    else:
        Sigma = optimize.brentq(lambda S: float(F(S)), grid[j - 1], grid[j], xtol=1e-15,
                                rtol=4 * np.finfo(float).eps, maxiter=500)
    return TipGrowthSolution(Sigma=Sigma, coeffs=coeffs(Sigma), growing=True, message="", **common)


def tip_growth_large_k(*, eta, sigma, eps_star, p_star, exact=False):
    r"""``k >> 1`` limit of tip growth (``p = p*`` everywhere): ``(Sigma, v_inf)``.

    ``Sigma = sigma log(eta eps*/(eps* - p*))`` is exact in this limit (it only uses the
    threshold ``p*/f(Sigma) = eps*``), for any ``eta``; it is also the ``k -> inf`` limit of
    :func:`tip_growth_asymptotic` with ``threshold="exact"``.  The paper's

        v_inf ~ p* sigma (p*/eps* - 1 + eta) + sigma (p* - eps*) log(eta eps*/(eps* - p*))

    is first order in ``eta``: it is the ``k -> inf`` limit of the first-order solution, while
    the exact ``p = p*`` problem, ``v' = p*/f - eps* + v eps'`` with ``eps = p*/f``, gives
    ``v(Sigma) = exp(eps*) int_0^Sigma (p*/f - eps*) exp(-p*/f) ds`` (``exact=True``); the two
    differ by ``O(eta^2)`` (with ``eps* - p* = O(eta)``).

    Parameters
    ----------
    eta, sigma, eps_star, p_star : float
        As in :func:`tip_growth_asymptotic`.
    exact : bool
        Return the exact ``p = p*`` tip velocity instead of the paper's first-order formula.

    Returns
    -------
    (Sigma, v_inf) : tuple of float
        ``(0, 0)`` when ``eta <= 1 - p*/eps*`` (no growth zone).
    """
    eta = _eta(eta)
    sigma = _positive("sigma", sigma)
    eps_star = _nonneg("eps_star", eps_star)
    p_star = _scalar("p_star", p_star)
    if p_star > eps_star:
        raise ValueError(f"p_star must be <= eps_star (got p_star={p_star}, eps_star={eps_star})")
    if eps_star == p_star:
        raise ValueError("eps_star must be > p_star for a finite growth zone (Sigma = inf)")
    if eta * eps_star <= eps_star - p_star:
        return 0.0, 0.0
    L = math.log(eta * eps_star / (eps_star - p_star))
    Sigma = sigma * L
    if not exact:
        v = p_star * sigma * (p_star / eps_star - 1.0 + eta) + sigma * (p_star - eps_star) * L
        return Sigma, v
    from scipy import integrate

    def integrand(s):
        e = p_star / (1.0 - eta * math.exp(-s / sigma))
        return (e - eps_star) * math.exp(eps_star - e)

    val, _ = integrate.quad(integrand, 0.0, Sigma, epsabs=0.0, epsrel=1e-13, limit=200)
    return Sigma, val
