r"""Steady self-similar solutions of the growing rod, solved directly (paper Sec. 3.2-3.3).

Nondimensional as in the paper: time ``tau``, pressure ``E0``, length ``L_h = sqrt(K E0 tau)``,
velocity ``L_h/tau``; ``k`` in ``1/tau``.  The steady problem (eqn self-similar) in the frame
in which the stiffness field ``f(s)`` is at rest is

    v' = p'' + k (p* - p)                    (mass, eqn self-similar1)
    v' = (eps - eps*)_+ + v eps',  p = f eps  (growth, eqn self-similar2)

with the exact ramp ``max(x, 0)``.  As a first-order system in ``y = (p, q = p', v)``:

    p' = q,   v' = G,   q' = G - k (p* - p),   G = (eps - eps*)_+ + v eps',
    eps = p/f,   eps' = q/f - p f'/f^2.

Options: ``kinematics="exact"`` replaces ``v eps'`` by ``v eps'/(1 + eps)`` (the exact
Lagrangian kinematics ``v' = g + v (log alpha)'`` that :class:`continuum.Rod` integrates; the
paper's form is its ``O(eps)`` linearisation); ``growth="green"`` uses the finite-strain law
``((1+eps)^2 - (1+eps*)^2)_+/2``.

Numerical method
----------------
Multi-segment collocation with :func:`scipy.integrate.solve_bvp`.  The line is cut at every
stiffness interface, at ``s = 0`` and at every point where the strain crosses the threshold;
each segment is mapped onto ``t in [0, 1]`` and the segments are stacked into one system
(3 unknowns per segment) with matching conditions as boundary conditions:

* at a stiffness interface ``s_i`` (``f`` jumps, eps = p/f jumps): ``p`` continuous, the water
  flux ``v - p'`` continuous (mass), and the grown-material flux continuous, which for the
  linearised kinematics (``dv/v = d eps`` across the jump) is ``v+ = v- exp(eps+ - eps-)``
  and for the exact one ``v+/(1 + eps+) = v-/(1 + eps-)``.  At ``s = 0`` (``v = 0``) these
  are continuity of ``p``, ``p'`` and ``v``, as the brief of Sec. 3.2 states;
* at ``s = 0``: ``v(0) = 0`` (the observer on the interface; it fixes the frame, the third
  condition of the third-order system);
* at a threshold crossing ``s_c`` (an *unknown* of the problem, a parameter of solve_bvp):
  ``p, p', v`` continuous and ``eps(s_c) = eps*``.  On each side of it the ramp is replaced
  by its active (``x``) or inactive (``0``) branch, so the right-hand side is smooth on every
  segment and the collocation keeps its full order: the kink is an internal point, not
  smoothed.

The crossings are found by a first solve with the exact (Lipschitz) ramp on the segments cut at
the interfaces only; then the problem is re-solved with the crossings as free internal points;
the final solution is checked against the ODEs *with the exact ramp* on a fine grid
(``.residual``).

Boundary conditions at the ends of the truncated line (derivation)
------------------------------------------------------------------
Far from the interface ``f`` tends to a constant ``f_e`` and the solution to the homogeneous
*base solution* of that stiffness: ``p = p_b`` uniform, ``v' = a_b`` uniform (``v`` linear).
Growing base (``p* > f_e eps*``; the linear law): ``a_b = k (p* - p_b) = p_b/f_e - eps*``, so
``p_b = (eps* + k p*)/(1/f_e + k)``, ``a_b = k (p* - f_e eps*)/(1 + k f_e)``; elastic base
(``p* <= f_e eps*``): ``p_b = p*``, ``v`` constant.  Linearising about it,
``dp = p - p_b`` obeys (eliminating ``dv'``; ``g = 1`` growing, ``0`` elastic; frozen
coefficients ``v``, ``f_e``)

    dp'' - (v/f_e) dp' - (k + g/f_e) dp = 0,

whose modes ``exp(lambda s)`` have ``lambda^2 - w lambda - m = 0``, ``w = v/f_e``,
``m = k + g/f_e``.  The bounded solution keeps only the decaying one::

    right end:  p' = lambda_- (p - p_b),  lambda_- = (w - sqrt(w^2 + 4 m))/2 < 0,
    left end:   p' = lambda_+ (p - p_b),  lambda_+ = (w + sqrt(w^2 + 4 m))/2 > 0,

the "decaying-mode Robin condition" (``ends="asymptotic"``, default), evaluated with the
current ``v`` at the end.  For ``v = 0`` it is ``p' = -+sqrt(m) dp`` (exponential decay, the
tip-growth tail ``exp(-sqrt(k) s)``); for ``|v| -> inf`` it is ``p' = -(k f_e + g) dp / v``,
the algebraic decay ``|s|^(-c)`` of the Hermite function ``H_{-c}`` of the small-softening
theory (``c = (1 + k)/a``).  It annihilates the growing mode exactly and the decaying one to
the accuracy of the frozen-coefficient approximation, so the truncation error is the decaying
perturbation at the end times a small factor.  ``ends="no-flux"`` (``p' = 0``, the no-flux ends
of the finite rod of Sec. 3.2, for which the uniform base state is exact far away) is the
simpler alternative; both converge to the same solution as the domain grows (tested).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.integrate import solve_bvp

from continuum.asymptotics import _eta, _nonneg, _positive, _scalar

__all__ = ["SelfSimilarSolution", "self_similar", "TipGrowthFull", "tip_growth"]

KINEMATICS = ("linear", "exact")
GROWTH = ("linear", "green")
ENDS = ("asymptotic", "no-flux")


# --------------------------------------------------------------------------------------------
# the stiffness field
# --------------------------------------------------------------------------------------------

class _Stiffness:
    """``f`` evaluated one-sidedly inside a segment, with a 4th-order derivative."""

    def __init__(self, f, df=None):
        if not callable(f):
            raise ValueError(f"f must be a callable of s, got {f!r}")
        self._f = f
        self._df = df
        self._vectorised = True

    def _call(self, func, s):
        s = np.asarray(s, dtype=float)
        if self._vectorised:
            try:
                out = np.asarray(func(s), dtype=float)
                if out.shape != s.shape:
                    out = np.broadcast_to(out, s.shape).astype(float)
                return out
            except Exception:
                self._vectorised = False
        return np.array([float(func(x)) for x in s.ravel()]).reshape(s.shape)

    def value(self, s, lo, hi):
        """f(s) for s in the closed segment [lo, hi], one-sided limits at its ends."""
        d = 1e-12 * max(hi - lo, 1e-300)
        return self._call(self._f, np.clip(s, lo + d, hi - d))

    def derivative(self, s, lo, hi):
        s = np.asarray(s, dtype=float)
        L = hi - lo
        d = 1e-12 * L
        sc = np.clip(s, lo + d, hi - d)
        if self._df is not None:
            return self._call(self._df, sc)
        h = min(1e-3 * max(1.0, float(np.max(np.abs(s), initial=1.0)) * 1e-2), L / 16.0)
        f = lambda x: self._call(self._f, x)  # noqa: E731
        room_l = sc - 2 * h >= lo + d
        room_r = sc + 2 * h <= hi - d
        central = (-f(np.minimum(sc + 2 * h, hi - d)) + 8 * f(np.minimum(sc + h, hi - d))
                   - 8 * f(np.maximum(sc - h, lo + d)) + f(np.maximum(sc - 2 * h, lo + d))) / (12 * h)
        out = central
        bad = ~(room_l & room_r)
        if np.any(bad):
            x = sc[bad]
            fwd = room_r[bad] | ~room_l[bad]
            sgn = np.where(fwd, 1.0, -1.0)
            pts = [np.clip(x + sgn * j * h, lo + d, hi - d) for j in range(5)]
            fv = [f(pt) for pt in pts]
            one = sgn * (-25 * fv[0] + 48 * fv[1] - 36 * fv[2] + 16 * fv[3] - 3 * fv[4]) / (12 * h)
            out = out.copy()
            out[bad] = one
        return out


# --------------------------------------------------------------------------------------------
# the multi-segment collocation engine
# --------------------------------------------------------------------------------------------

class _Problem:
    """Parameters and constitutive pieces shared by the segments."""

    def __init__(self, f, k, p_star, eps_star, kinematics, growth):
        self.f = f
        self.k, self.p_star, self.eps_star = k, p_star, eps_star
        self.kinematics, self.growth = kinematics, growth

    def excess(self, eps):
        """Argument of the ramp: eps - eps* (linear) or ((1+eps)^2 - (1+eps*)^2)/2."""
        if self.growth == "linear":
            return eps - self.eps_star
        return 0.5 * ((1.0 + eps) ** 2 - (1.0 + self.eps_star) ** 2)

    def excess_slope(self, eps):
        return 1.0 if self.growth == "linear" else 1.0 + eps

    def rhs(self, s, p, q, v, lo, hi, mode):
        f = self.f.value(s, lo, hi)
        df = self.f.derivative(s, lo, hi)
        eps = p / f
        deps = q / f - p * df / (f * f)
        x = self.excess(eps)
        if mode == "exact":
            R = np.maximum(x, 0.0)
        elif mode == "on":
            R = x
        else:
            R = np.zeros_like(x)
        adv = deps if self.kinematics == "linear" else deps / (1.0 + eps)
        G = R + v * adv
        return q, G - self.k * (self.p_star - p), G

    def base(self, fe):
        """(p_b, a_b, growing) of the homogeneous base solution with stiffness fe."""
        k, ps, es = self.k, self.p_star, self.eps_star
        if k == 0.0:
            return es * fe, 0.0, True     # threshold state; v' = 0
        if ps <= fe * es:
            return ps, 0.0, False
        if self.growth == "linear":
            pb = (es + k * ps) / (1.0 / fe + k)
        else:
            # ((1+e)^2 - (1+e*)^2)/2 = k (p* - fe e): quadratic in e = eps
            A, B = 0.5, 1.0 + k * fe
            C = 0.5 - 0.5 * (1.0 + es) ** 2 - k * ps
            e = (-B + math.sqrt(B * B - 4 * A * C)) / (2 * A)
            pb = fe * e
        return pb, k * (ps - pb), True

    def robin(self, p, q, v, fe, side):
        """Residual of the decaying-mode condition at an end (side -1 left, +1 right)."""
        pb, _, growing = self.base(fe)
        eps = p / fe
        if self.k == 0.0:
            growing = bool(self.excess(eps) > 0)
        g = self.excess_slope(eps) if growing else 0.0
        w = v / fe if self.kinematics == "linear" else v / (fe * (1.0 + eps))
        m = self.k + g / fe
        if self.k == 0.0 and not growing:
            return q
        root = math.sqrt(w * w + 4.0 * m)
        lam = 0.5 * (w - root) if side > 0 else 0.5 * (w + root)
        return q - lam * (p - pb)


class _Layout:
    """Breakpoints (fixed floats or free parameters), segment modes and conditions."""

    def __init__(self, points, kinds, modes):
        # points: list of float or ("param", j); kinds: for each interior point, "interface"
        # or "kink"; modes: per segment "exact" | "on" | "off"
        self.points = points
        self.kinds = kinds
        self.modes = modes
        self.n_seg = len(points) - 1

    def positions(self, P):
        return [P[x[1]] if isinstance(x, tuple) else x for x in self.points]


def _solve_layout(prob, layout, ends, v0_at, guess, tol, max_nodes, n_mesh, P0, verbose=0):
    """One solve_bvp on a layout. ends = (left, right) in ENDS or 'apex' (p'=0 and v=0)."""
    N = layout.n_seg
    left, right = ends

    def seg_bounds(P):
        x = layout.positions(P)
        return [(x[j], x[j + 1]) for j in range(N)]

    def fun(t, Y, P=np.zeros(0)):
        out = np.empty_like(Y)
        for j, (lo, hi) in enumerate(seg_bounds(P)):
            L = hi - lo
            s = lo + t * L
            dp, dq, dv = prob.rhs(s, Y[3 * j], Y[3 * j + 1], Y[3 * j + 2], lo, hi,
                                  layout.modes[j])
            out[3 * j] = L * dp
            out[3 * j + 1] = L * dq
            out[3 * j + 2] = L * dv
        return out

    def bc(ya, yb, P=np.zeros(0)):
        b = seg_bounds(P)
        res = []
        lo0, hi0 = b[0]
        p, q, v = ya[0:3]
        fe = float(prob.f.value(np.array([lo0]), lo0, hi0)[0])
        if left == "apex":
            res += [q, v]
        elif left == "no-flux":
            res.append(q)
        else:
            res.append(prob.robin(p, q, v, fe, -1))
        loN, hiN = b[-1]
        p, q, v = yb[3 * (N - 1):3 * N]
        fe = float(prob.f.value(np.array([hiN]), loN, hiN)[0])
        if right == "no-flux":
            res.append(q)
        else:
            res.append(prob.robin(p, q, v, fe, +1))
        for i in range(1, N):
            pm, qm, vm = yb[3 * (i - 1):3 * i]
            pp, qp, vp = ya[3 * i:3 * i + 3]
            x = b[i][0]
            if layout.kinds[i - 1] == "kink":
                fx = float(prob.f.value(np.array([x]), *b[i])[0])
                res += [pp - pm, qp - qm, vp - vm, float(prob.excess(pp / fx))]
            else:
                fm = float(prob.f.value(np.array([x]), *b[i - 1])[0])
                fp = float(prob.f.value(np.array([x]), *b[i])[0])
                em, ep = pm / fm, pp / fp
                J = math.exp(ep - em) if prob.kinematics == "linear" else (1 + ep) / (1 + em)
                res += [pp - pm, vp - J * vm, (qp - qm) - (vp - vm)]
            if v0_at == i:
                res.append(vm)
        return np.array(res, dtype=float)

    t = np.linspace(0.0, 1.0, n_mesh)
    b0 = seg_bounds(P0)
    Y0 = np.empty((3 * N, t.size))
    for j, (lo, hi) in enumerate(b0):
        Y0[3 * j:3 * j + 3] = guess(j, lo + t * (hi - lo), lo, hi)
    kw = {}
    if len(P0):
        kw["p"] = np.asarray(P0, dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = solve_bvp(fun, bc, t, Y0, tol=tol, max_nodes=max_nodes, verbose=verbose, **kw)
    P = sol.p if sol.p is not None else np.zeros(0)
    return sol, seg_bounds(P), P


class _Piecewise:
    """Evaluate a stacked solve_bvp solution on the physical line."""

    def __init__(self, prob, sol, bounds, modes):
        self.prob, self.sol, self.bounds, self.modes = prob, sol, bounds, modes
        self.dsol = sol.sol.derivative()

    def segment_of(self, s):
        edges = np.array([b[0] for b in self.bounds[1:]])
        return np.searchsorted(edges, s, side="right")

    def eval(self, s, deriv=False):
        s = np.asarray(s, dtype=float)
        flat = s.ravel()
        seg = self.segment_of(flat)
        out = np.empty((3, flat.size))
        for j, (lo, hi) in enumerate(self.bounds):
            m = seg == j
            if not np.any(m):
                continue
            t = np.clip((flat[m] - lo) / (hi - lo), 0.0, 1.0)
            if deriv:
                out[:, m] = self.dsol(t)[3 * j:3 * j + 3] / (hi - lo)
            else:
                out[:, m] = self.sol.sol(t)[3 * j:3 * j + 3]
        return out.reshape((3,) + s.shape), seg.reshape(s.shape)

    def fvals(self, s, seg):
        s = np.asarray(s, dtype=float)
        f = np.empty_like(s)
        for j, (lo, hi) in enumerate(self.bounds):
            m = seg == j
            if np.any(m):
                f[m] = self.prob.f.value(s[m], lo, hi)
        return f

    def mesh(self):
        """Nodes of every segment (breakpoints appear twice: left and right limits)."""
        x = self.sol.x
        S, Y, seg = [], [], []
        for j, (lo, hi) in enumerate(self.bounds):
            S.append(lo + x * (hi - lo))
            Y.append(self.sol.y[3 * j:3 * j + 3])
            seg.append(np.full(x.size, j))
        return np.concatenate(S), np.concatenate(Y, axis=1), np.concatenate(seg)

    def residual(self, n_per_segment=4001):
        """Max |residual| of the ODEs with the exact ramp on a fine grid inside each segment."""
        prob = self.prob
        rm = rg = rp = 0.0
        for j, (lo, hi) in enumerate(self.bounds):
            t = np.linspace(0.0, 1.0, n_per_segment)[1:-1]
            s = lo + t * (hi - lo)
            p, q, v = self.sol.sol(t)[3 * j:3 * j + 3]
            dp, dq, dv = self.dsol(t)[3 * j:3 * j + 3] / (hi - lo)
            f = prob.f.value(s, lo, hi)
            df = prob.f.derivative(s, lo, hi)
            eps = p / f
            deps = dp / f - p * df / (f * f)
            adv = deps if prob.kinematics == "linear" else deps / (1.0 + eps)
            growth = dv - (np.maximum(prob.excess(eps), 0.0) + v * adv)
            mass = dv - dq - prob.k * (prob.p_star - p)
            rg = max(rg, float(np.max(np.abs(growth))))
            rm = max(rm, float(np.max(np.abs(mass))))
            rp = max(rp, float(np.max(np.abs(dp - q))))
        return dict(growth=rg, mass=rm, gradient=rp)

    def crossings(self, n_per_segment=4001, tol=1e-7):
        """Threshold crossings (sign changes of the ramp argument) inside the segments."""
        out = []
        for j, (lo, hi) in enumerate(self.bounds):
            t = np.linspace(0.0, 1.0, n_per_segment)
            s = lo + t * (hi - lo)
            p = self.sol.sol(t)[3 * j]
            x = self.prob.excess(p / self.prob.f.value(s, lo, hi))
            # values within round-off of the threshold (e.g. at a kink, the end of a
            # segment) carry no sign: only strict sign changes between the others count
            zero = np.abs(x) <= tol * max(abs(self.prob.eps_star), 1e-3)
            keep = np.nonzero(~zero)[0]
            xs = x[keep]
            idx = np.nonzero(np.sign(xs[:-1]) * np.sign(xs[1:]) < 0)[0]
            for i in idx:
                i0, i1 = keep[i], keep[i + 1]
                w = x[i0] / (x[i0] - x[i1])
                out.append(float(s[i0] + w * (s[i1] - s[i0])))
        return out


def _layout_from(fixed, interfaces_kind, crossings, sign_at):
    """Breakpoints = fixed points + crossings (as parameters); modes from sign_at(lo, hi)."""
    pts = sorted([(x, "fixed") for x in fixed] + [(c, "kink") for c in crossings])
    points, kinds, P0 = [], [], []
    for i, (x, kind) in enumerate(pts):
        if kind == "kink":
            points.append(("param", len(P0)))
            P0.append(x)
        else:
            points.append(x)
        if 0 < i < len(pts) - 1:
            kinds.append("kink" if kind == "kink" else interfaces_kind.get(x, "interface"))
    xs = [x for x, _ in pts]
    modes = [sign_at(xs[j], xs[j + 1]) for j in range(len(xs) - 1)]
    return _Layout(points, kinds, modes), np.array(P0)


class _GuessProvider:
    """``eval``/``fvals`` of a user guess on the fixed segments (as :class:`_Piecewise`)."""

    def __init__(self, prob, fixed, guess):
        self.prob, self.guess = prob, guess
        self.bounds = [(fixed[j], fixed[j + 1]) for j in range(len(fixed) - 1)]

    segment_of = _Piecewise.segment_of
    fvals = _Piecewise.fvals

    def eval(self, s):
        s = np.asarray(s, dtype=float)
        flat = s.ravel()
        seg = self.segment_of(flat)
        out = np.empty((3, flat.size))
        for j, (lo, hi) in enumerate(self.bounds):
            m = seg == j
            if np.any(m):
                out[:, m] = self.guess(np.clip(flat[m], lo, hi), lo, hi)
        return out.reshape((3,) + s.shape), seg.reshape(s.shape)


def _solve(prob, fixed, v0_point, ends, guess, tol, max_nodes, n_mesh, max_passes=4,
           kinks0=None):
    """Exact-ramp solve, then re-solves with the threshold crossings as free internal points.

    ``kinks0``: known approximate crossings of ``guess``; the exact-ramp pass is then skipped
    (and used only as a fallback).  Returns (piecewise, info dict).
    """
    fixed = sorted(fixed)
    passes = []

    def exact_pass():
        # pass 1: exact (Lipschitz) ramp, segments cut at the fixed points only; it only has
        # to locate the crossings, so a looser tolerance is enough
        lay = _Layout(list(fixed), ["interface"] * (len(fixed) - 2), ["exact"] * (len(fixed) - 1))
        v0_at = None
        if v0_point is not None and 0 < fixed.index(v0_point) < len(fixed) - 1:
            v0_at = fixed.index(v0_point)
        sol, bounds, P = _solve_layout(prob, lay, ends, v0_at, lambda j, s, lo, hi: guess(s, lo, hi),
                                       max(tol, 1e-6), max_nodes, n_mesh, np.zeros(0))
        passes.append(dict(kinks=[], status=sol.status, message=sol.message, nodes=sol.x.size))
        return _Piecewise(prob, sol, bounds, lay.modes), sol.status

    if kinks0 is not None:
        prev = _GuessProvider(prob, fixed, guess)
        kinks = sorted(float(x) for x in kinks0)
        fallback = True
    else:
        prev, status = exact_pass()
        if status != 0:
            return prev, dict(passes=passes, success=False, kinks=[],
                              message=f"solve_bvp (exact ramp): {passes[-1]['message']}")
        kinks = prev.crossings()
        fallback = False
    pw = None
    for _ in range(max_passes):

        def sign_at(lo, hi, _pw=prev):
            s = np.linspace(lo, hi, 9)[1:-1]
            (p, q, v), seg = _pw.eval(s)
            x = prob.excess(p / _pw.fvals(s, seg))
            return "on" if np.median(x) > 0 else "off"

        lay2, P0 = _layout_from(fixed, {}, kinks, sign_at)
        v0_at2 = None
        if v0_point is not None:
            xs = sorted(list(fixed) + list(kinks))
            i0 = xs.index(v0_point)
            v0_at2 = i0 if 0 < i0 < len(xs) - 1 else None

        def guess2(j, s, lo, hi, _pw=prev):
            y, _ = _pw.eval(s)
            # one-sided values at the ends of the segment (stiffness steps)
            if s.size:
                y[:, 0] = _pw.eval(np.array([lo + 1e-9 * (hi - lo)]))[0][:, 0]
                y[:, -1] = _pw.eval(np.array([hi - 1e-9 * (hi - lo)]))[0][:, 0]
            return y

        sol2, bounds2, P2 = _solve_layout(prob, lay2, ends, v0_at2, guess2, tol, max_nodes,
                                          n_mesh, P0)
        passes.append(dict(kinks=list(P2), status=sol2.status, message=sol2.message,
                           nodes=sol2.x.size))
        if sol2.status != 0:
            if fallback:
                fallback = False
                prev, status = exact_pass()
                if status != 0:
                    break
                kinks = prev.crossings()
                continue
            break
        pw = _Piecewise(prob, sol2, bounds2, lay2.modes)
        new = pw.crossings()
        if not new and all(_regime_ok(prob, pw, j) for j in range(len(bounds2))):
            return pw, dict(passes=passes, success=True, message="", kinks=list(P2))
        prev = pw
        kinks = sorted(list(P2) + new)
        fallback = False
    if pw is None:
        pw = prev if isinstance(prev, _Piecewise) else exact_pass()[0]
    last = passes[-1]
    msg = (f"solve_bvp with the threshold crossings as internal points: {last['message']}"
           if last["status"] != 0 else "threshold crossings did not settle")
    return pw, dict(passes=passes, success=False, kinks=list(pw.crossings()), message=msg)


def _regime_ok(prob, pw, j, tol=1e-10):
    lo, hi = pw.bounds[j]
    t = np.linspace(0.0, 1.0, 2001)[1:-1]
    s = lo + t * (hi - lo)
    p = pw.sol.sol(t)[3 * j]
    x = prob.excess(p / prob.f.value(s, lo, hi))
    if pw.modes[j] == "on":
        return bool(np.min(x) >= -tol)
    if pw.modes[j] == "off":
        return bool(np.max(x) <= tol)
    return True


# --------------------------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------------------------

class SelfSimilarSolution:
    r"""Steady self-similar solution of the rod; see :func:`self_similar`.

    Attributes
    ----------
    s : ndarray
        Collocation nodes (units ``L_h``), non-decreasing; every breakpoint (interface,
        ``s = 0``, threshold crossing) appears twice, as the left and the right limit.
    p, eps, v, dv, dp : ndarray
        Pressure (``E0``), strain ``p/f`` (jumps at stiffness steps), velocity ``v`` (interface
        frame, ``v(0) = 0``, ``L_h/tau``), expansion rate ``v'`` (``1/tau``) and ``p'``
        (``E0/L_h``) at ``s``.
    f : ndarray
        The stiffness at ``s`` (one-sided at the interfaces).
    growing : ndarray of bool
        ``eps > eps*`` (the ramp is active) at ``s``.
    crossings : list of float
        Threshold crossings (free internal points of the final solve).
    interfaces : tuple of float
        Stiffness interfaces used as matching points.
    residual : dict
        Max absolute residuals on a fine grid with the *exact* ramp: ``growth``
        (``v' - (eps - eps*)_+ - v eps'``, ``1/tau``), ``mass`` (``v' - p'' - k (p* - p)``)
        and ``gradient`` (``p' - q``).
    v_at_zero : float
        ``v(0)`` (0 up to the boundary-condition tolerance).
    success : bool, message : str, stats : dict
    """

    def __init__(self, pw, info, *, k, p_star, eps_star, kinematics, growth, domain,
                 interfaces):
        self._pw = pw
        self.k, self.p_star, self.eps_star = k, p_star, eps_star
        self.kinematics, self.growth = kinematics, growth
        self.domain = domain
        self.interfaces = tuple(interfaces)
        self.crossings = sorted(info.get("kinks", []))
        self.success = bool(info["success"])
        self.message = info["message"]
        s, Y, seg = pw.mesh()
        self.s = s
        self.p, self.dp, self.v = Y
        self.f = pw.fvals(s, seg)
        self.eps = self.p / self.f
        self.dv = np.empty_like(s)
        for j, (lo, hi) in enumerate(pw.bounds):
            m = seg == j
            dp, dq, dv = pw.prob.rhs(s[m], self.p[m], self.dp[m], self.v[m], lo, hi, "exact")
            self.dv[m] = dv
        self.growing = pw.prob.excess(self.eps) > 0
        self.residual = pw.residual()
        (p0, q0, v0), _ = pw.eval(np.array([0.0])) if domain[0] < 0 < domain[1] else \
            pw.eval(np.array([domain[0]]))
        self.v_at_zero = float(v0[0])
        self.stats = dict(passes=info["passes"], nodes=int(pw.sol.x.size),
                          segments=len(pw.bounds))

    def _eval(self, s, i):
        sa = np.asarray(s, dtype=float)
        y, _ = self._pw.eval(sa)
        return y[i][()] if sa.ndim == 0 else y[i]

    def pressure(self, s):
        """``p(s)`` (``E0``); at a breakpoint the right limit."""
        return self._eval(s, 0)

    def pressure_gradient(self, s):
        """``p'(s)`` (``E0/L_h``)."""
        return self._eval(s, 1)

    def velocity(self, s):
        """``v(s)`` (``L_h/tau``), interface frame."""
        return self._eval(s, 2)

    def strain(self, s):
        """``eps = p/f`` (right limit at an interface)."""
        sa = np.asarray(s, dtype=float)
        y, seg = self._pw.eval(np.atleast_1d(sa))
        out = y[0] / self._pw.fvals(np.atleast_1d(sa), seg)
        return out[0] if sa.ndim == 0 else out.reshape(sa.shape)

    def velocity_gradient(self, s):
        """``v'(s)`` (``1/tau``) from the growth law with the exact ramp (right limit)."""
        sa = np.atleast_1d(np.asarray(s, dtype=float))
        y, seg = self._pw.eval(sa)
        out = np.empty_like(sa)
        for j, (lo, hi) in enumerate(self._pw.bounds):
            m = seg == j
            if np.any(m):
                out[m] = self._pw.prob.rhs(sa[m], y[0][m], y[1][m], y[2][m], lo, hi,
                                           "exact")[2]
        return out[0] if np.ndim(s) == 0 else out.reshape(np.shape(s))

    def __repr__(self):
        return (f"SelfSimilarSolution(success={self.success}, segments={len(self._pw.bounds)}, "
                f"crossings={self.crossings}, residual={max(self.residual.values()):.2e})")


def _check_choice(name, value, choices):
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
    return value


def _check_tol(tol):
    tol = _positive("tol", tol)
    if tol >= 1e-2:
        raise ValueError(f"tol must be < 1e-2, got {tol}")
    return tol


def self_similar(f, *, k, p_star, eps_star, domain=(-20.0, 20.0), tol=1e-8, interfaces=None,
                 df=None, kinematics="linear", growth="linear", ends="asymptotic",
                 guess=None, max_nodes=100_000, n_mesh=401):
    r"""Steady self-similar rod (eqn self-similar) on a truncated line, ramp kept exact.

    Solves ``v' = p'' + k (p* - p)``, ``v' = (eps - eps*)_+ + v eps'``, ``p = f eps`` on
    ``domain`` with ``v(0) = 0`` (frame of the interface), matching conditions at the stiffness
    interfaces, the threshold crossings as free internal points, and the decaying-mode Robin
    condition of the local base solution at both ends (derivation in the module docstring).

    Parameters
    ----------
    f : callable
        Stiffness ``f(s) > 0`` (units ``E0``) as a function of the current arclength ``s``
        (units ``L_h``), in the frame where it is at rest; vectorised or scalar.  Steps are
        allowed at the ``interfaces`` (default: ``f.interfaces`` when present, as for
        :func:`continuum.rod.step_stiffness` and :func:`continuum.rod.exponential_stiffness`;
        otherwise none), where ``f`` is evaluated one-sidedly.  Away from them ``f`` must be
        smooth; it should tend to constants at both ends of the domain.
    k : float
        Bulk exchange rate ``>= 0`` (units ``1/tau``).
    p_star : float
        Source pressure ``p*`` (units ``E0``).
    eps_star : float
        Threshold strain ``>= 0``.
    domain : (float, float)
        Truncated line ``(s_left, s_right)``, ``s_left < 0 < s_right`` (units ``L_h``).
    tol : float
        Collocation tolerance of :func:`scipy.integrate.solve_bvp` (relative residual).
    interfaces : sequence of float, optional
        Positions of the stiffness discontinuities (inside ``domain``).
    df : callable, optional
        ``f'(s)`` away from the interfaces; default: 4th-order finite differences inside each
        segment.
    kinematics : {"linear", "exact"}
        ``v eps'`` (the paper, default) or ``v eps'/(1 + eps)`` (the exact kinematics that
        :class:`continuum.Rod` integrates).
    growth : {"linear", "green"}
        ``(eps - eps*)_+`` or ``((1+eps)^2 - (1+eps*)^2)_+/2``.
    ends : {"asymptotic", "no-flux"} or a pair
        End conditions: decaying-mode Robin (default) or ``p' = 0``; a pair sets them apart.
    guess : callable, optional
        ``guess(s) -> (p, p', v)`` arrays; default: the local base solution.
    max_nodes, n_mesh : int
        solve_bvp's node limit and the initial number of nodes per segment.

    Returns
    -------
    SelfSimilarSolution
        ``.s, .p, .v, .eps, .dv`` (also ``.dp``, ``.f``, ``.growing``), ``.residual`` (exact
        ramp), ``.crossings``, ``.v_at_zero`` and callables ``.pressure``, ``.strain``, ...
    """
    if not callable(f):
        raise ValueError(f"f must be a callable of s, got {f!r}")
    k = _nonneg("k", k)
    p_star = _scalar("p_star", p_star)
    eps_star = _nonneg("eps_star", eps_star)
    tol = _check_tol(tol)
    try:
        a, b = (float(x) for x in domain)
    except (TypeError, ValueError):
        raise ValueError(f"domain must be a pair (s_left, s_right), got {domain!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and a < 0.0 < b):
        raise ValueError(f"domain must be finite with s_left < 0 < s_right, got {domain!r}")
    _check_choice("kinematics", kinematics, KINEMATICS)
    _check_choice("growth", growth, GROWTH)
    if isinstance(ends, str):
        ends = (ends, ends)
    try:
        ends = tuple(ends)
    except TypeError:
        raise ValueError(f"ends must be one of {ENDS} or a pair, got {ends!r}") from None
    if len(ends) != 2:
        raise ValueError(f"ends must be one of {ENDS} or a pair, got {ends!r}")
    for e in ends:
        _check_choice("ends", e, ENDS)
    if interfaces is None:
        interfaces = getattr(f, "interfaces", ())
    try:
        interfaces = sorted({float(x) for x in interfaces})
    except (TypeError, ValueError):
        raise ValueError(f"interfaces must be a sequence of numbers, got {interfaces!r}") \
            from None
    for x in interfaces:
        if not (a < x < b):
            raise ValueError(f"interfaces must lie inside domain {domain!r}, got {x}")
    if df is not None and not callable(df):
        raise ValueError(f"df must be a callable or None, got {df!r}")
    if int(max_nodes) < 10:
        raise ValueError(f"max_nodes must be >= 10, got {max_nodes}")
    if int(n_mesh) < 5:
        raise ValueError(f"n_mesh must be >= 5, got {n_mesh}")
    stiff = _Stiffness(f, df)
    test_s = np.linspace(a, b, 2001)
    fv = stiff._call(f, test_s)
    if not (np.all(np.isfinite(fv)) and np.all(fv > 0)):
        raise ValueError("f must be finite and > 0 on the domain")
    prob = _Problem(stiff, k, p_star, eps_star, kinematics, growth)
    fixed = sorted({a, b, 0.0, *interfaces})

    if guess is None:
        def guess_fn(s, lo, hi):
            fe = prob.f.value(s, lo, hi)
            pb = np.empty_like(s)
            ab = np.empty_like(s)
            for i, fi in enumerate(fe):
                pb[i], ab[i], _ = prob.base(float(fi))
            return np.array([pb, np.zeros_like(s), ab * s])
    else:
        if not callable(guess):
            raise ValueError(f"guess must be a callable or None, got {guess!r}")

        def guess_fn(s, lo, hi):
            return np.array([np.asarray(x, dtype=float) * np.ones_like(s) for x in guess(s)])

    pw, info = _solve(prob, fixed, 0.0, ends, guess_fn, tol, int(max_nodes), int(n_mesh))
    res = SelfSimilarSolution(pw, info, k=k, p_star=p_star, eps_star=eps_star,
                              kinematics=kinematics, growth=growth, domain=(a, b),
                              interfaces=interfaces)
    if not res.success:
        warnings.warn(f"self_similar: {res.message}", RuntimeWarning, stacklevel=2)
    elif ends == "asymptotic" or isinstance(ends, (tuple, list)):
        # The decaying-mode end condition linearises about the base state of the end's
        # stiffness; if the solution at that end is in the other regime (e.g. the whole
        # stiff side below threshold under strong competition, k small) the truncated line is
        # too short and the answer is off (measured 3e-4 at k = 1e-3 on (-20, 20)): say so.
        for x, side in ((a, "left"), (b, "right")):
            kind = ends if isinstance(ends, str) else ends[0 if side == "left" else 1]
            if kind != "asymptotic":
                continue
            _, _, growing = prob.base(float(f(x)))
            now = bool(prob.excess(float(res.strain(x))) > 0)
            if prob.k > 0.0 and growing != now:
                res.success = False
                res.message = (f"at the {side} end s = {x:g} the solution is "
                               f"{'growing' if now else 'below threshold'} but the end "
                               f"condition assumes the {'growing' if growing else 'elastic'} "
                               "base state: the domain is too short for this k; widen it")
                warnings.warn(f"self_similar: {res.message}", RuntimeWarning, stacklevel=2)
                break
    return res


# --------------------------------------------------------------------------------------------
# tip growth (Sec. 3.3)
# --------------------------------------------------------------------------------------------

class TipGrowthFull:
    r"""Full nonlinear steady tip-growth solution; see :func:`tip_growth` (``method="full"``).

    Attributes
    ----------
    Sigma : float
        End of the growth zone ``[0, Sigma)`` (where ``eps > eps*``), units ``L_h``.
    v_inf : float
        ``v(Sigma)``, the paper's tip velocity (units ``L_h/tau``).
    v_far : float
        ``v`` far from the tip: beyond ``Sigma`` ``v' = v eps'`` (elastic recoil), so
        ``v_far = v(Sigma) exp(p* - eps*)`` in the limit; computed as ``v(s_max)`` times the
        remaining factor ``exp(p* - eps(s_max))``.
    s, p, eps, v, dv, dp : ndarray
        Grid from the apex (``s = Sigma`` appears twice) and the fields (as
        :class:`SelfSimilarSolution`); ``growing`` the mask ``eps > eps*``.
    growing_zone : bool
        False when the apex is below threshold (``p*/(1 - eta) <= eps*``): then ``Sigma = 0``,
        ``v = 0``, ``p = p*``.
    solution : SelfSimilarSolution or None
        The underlying collocation solution (``.residual`` with the exact ramp).
    asymptotic : TipGrowthSolution or None
        The first-order solution used as the initial guess.
    """

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def __repr__(self):
        return (f"TipGrowthFull(Sigma={self.Sigma:.6g}, v_inf={self.v_inf:.6g}, "
                f"v_far={self.v_far:.6g}, success={self.success})")


def tip_growth(*, k, eta, sigma, eps_star, p_star, method="asymptotic", threshold="exact",
               s=None, s_max=None, tol=1e-8, kinematics="linear", max_nodes=100_000,
               n_mesh=301, no_growth="zero"):
    r"""Tip-like steady growth of Sec. 3.3: threshold location ``Sigma`` and tip velocity.

    Stiffness ``f = 1 - eta exp(-s/sigma)`` on ``s >= 0`` (apex at 0), no flux at the apex
    (``p'(0) = 0``), ``v(0) = 0`` (apex frame, ``v > 0`` towards the base), growth zone
    ``[0, Sigma)`` with ``eps > eps*``, purely elastic beyond; ``eps* >= p*``.

    Parameters
    ----------
    k : float
        Exchange rate with the vasculature (``1/tau``), ``>= 0`` (``> 0`` for ``"full"``).
    eta : float
        Apical softening, ``0 <= eta < 1``.
    sigma : float
        Softening length (``L_h``), ``> 0``.
    eps_star, p_star : float
        Threshold strain and base pressure (``E0``), ``eps* >= p*``, ``eps* >= 0``.
    method : {"asymptotic", "full"}
        ``"asymptotic"``: :func:`continuum.asymptotics.tip_growth_asymptotic` (first order in
        ``eta``; ``threshold`` and ``s`` passed through).  ``"full"``: the nonlinear steady
        problem (eqn self-similar, exact ramp) solved as a free-boundary problem by
        collocation: segments ``[0, Sigma]`` (ramp active) and ``[Sigma, s_max]`` (elastic),
        ``Sigma`` a free parameter fixed by ``eps(Sigma) = eps*`` with ``p, p', v``
        continuous, and at ``s_max`` the decaying-mode Robin condition of the elastic base
        ``p = p*`` (``p' = lambda (p - p*)``, ``lambda = (w - sqrt(w^2 + 4k))/2``,
        ``w = v/f``; the ``p - p* ~ C exp(-sqrt(k) s)`` tail of the paper corrected for the
        advection).
    threshold : {"exact", "linear"}
        Passed to the asymptotic solution (also used as the initial guess of ``"full"``).
    s : array_like, optional
        ``"asymptotic"`` only: output grid.
    s_max : float, optional
        ``"full"``: end of the truncated half-line (default
        ``Sigma_guess + max(30 sigma, 30/sqrt(k))``).
    tol, kinematics, max_nodes, n_mesh
        ``"full"``: as in :func:`self_similar`.
    no_growth : {"zero", "raise"}
        When the apex cannot grow: a zero solution or ``ValueError``.

    Returns
    -------
    TipGrowthSolution (asymptotic) or TipGrowthFull (full)
        Both have ``.Sigma, .v_inf, .v_far, .s, .p, .eps, .v, .dv``.

    Notes
    -----
    Full vs first order (measured, tests/continuum/test_steady.py; ``eps* - p* = D eta`` with
    ``D`` fixed, the scaling of the expansion, ``p* = 0.1``, ``D = 0.05``, ``k = 1``,
    ``sigma = 1``): ``v_inf`` differs by ``O(eta^2)`` (ratio 4.0-4.1 per halving of ``eta``;
    ``v_inf`` itself is ``O(eta)``) for both threshold variants, while ``Sigma`` differs by
    ``O(eta)`` (ratio 1.9-2.0) for both: ``Sigma`` is the root of the threshold excess, whose
    slope is ``O(eta)``, so its ``O(eta^2)`` error moves the root by ``O(eta)``; an
    ``O(eta^2)`` ``Sigma`` would need the second-order solution.  The ``k >> 1`` limit
    ``Sigma -> sigma log(eta eps*/(eps* - p*))`` is approached like ``1/k`` (the exact
    ``p = p*`` tip velocity of :func:`continuum.asymptotics.tip_growth_large_k`
    ``(exact=True)`` too; the paper's ``v_inf`` formula is only its first order in ``eta``).
    """
    from continuum.asymptotics import tip_growth_asymptotic

    _check_choice("method", method, ("asymptotic", "full"))
    _check_choice("threshold", threshold, ("exact", "linear"))
    if method == "asymptotic":
        return tip_growth_asymptotic(k=k, eta=eta, sigma=sigma, eps_star=eps_star,
                                     p_star=p_star, s=s, threshold=threshold,
                                     no_growth=no_growth)
    k = _nonneg("k", k)
    if k == 0.0:
        raise ValueError("k must be > 0 for method='full' (no steady growth zone at k = 0; "
                         "the k -> 0 limit has Sigma -> 0, v_inf -> 0)")
    eta = _eta(eta)
    sigma = _positive("sigma", sigma)
    eps_star = _nonneg("eps_star", eps_star)
    p_star = _scalar("p_star", p_star)
    if p_star > eps_star:
        raise ValueError(f"p_star must be <= eps_star (got p_star={p_star}, eps_star={eps_star})"
                         ": with p* > eps* the base state grows exponentially (Sec. 3.3)")
    _check_choice("kinematics", kinematics, KINEMATICS)
    _check_choice("no_growth", no_growth, ("zero", "raise"))
    tol = _check_tol(tol)
    if s is not None:
        raise ValueError("s is only used by method='asymptotic' (the full solution returns "
                         "its collocation grid; evaluate .solution.pressure(s) etc.)")
    asym = tip_growth_asymptotic(k=k, eta=eta, sigma=sigma, eps_star=eps_star,
                                 p_star=p_star, threshold=threshold)
    if not p_star / (1.0 - eta) > eps_star:
        msg = (f"no growth zone: the apex strain p*/(1 - eta) = {p_star / (1 - eta):.6g} <= "
               f"eps* = {eps_star}")
        if no_growth == "raise":
            raise ValueError(msg)
        s0 = np.linspace(0.0, 10.0 * sigma, 201)
        f0 = 1.0 - eta * np.exp(-s0 / sigma)
        z = np.zeros_like(s0)
        return TipGrowthFull(Sigma=0.0, v_inf=0.0, v_far=0.0, s=s0, p=np.full_like(s0, p_star),
                             eps=p_star / f0, v=z, dv=z, dp=z, growing=z.astype(bool),
                             growing_zone=False, solution=None, asymptotic=asym, success=True,
                             message=msg)
    if eps_star == p_star:
        raise ValueError("eps_star must be > p_star for a finite growth zone")
    Sg = asym.Sigma if asym.growing and asym.Sigma > 0 else sigma * 0.5
    if s_max is None:
        s_max = Sg + max(30.0 * sigma, 30.0 / math.sqrt(k))
    s_max = _positive("s_max", s_max)
    if s_max <= Sg:
        raise ValueError(f"s_max must exceed the growth zone (~{Sg:.3g}), got {s_max}")

    def f(x):
        return 1.0 - eta * np.exp(-np.asarray(x, dtype=float) / sigma)

    def df(x):
        return (eta / sigma) * np.exp(-np.asarray(x, dtype=float) / sigma)

    prob = _Problem(_Stiffness(f, df), k, p_star, eps_star, kinematics, "linear")

    def guess_fn(x, lo, hi):
        return np.array([asym.pressure(x), asym.pressure_gradient(x), asym.velocity(x)])

    pw, info = _solve(prob, [0.0, s_max], None, ("apex", "asymptotic"), guess_fn, tol,
                      int(max_nodes), int(n_mesh), kinks0=[Sg])
    sol = SelfSimilarSolution(pw, info, k=k, p_star=p_star, eps_star=eps_star,
                              kinematics=kinematics, growth="linear", domain=(0.0, s_max),
                              interfaces=())
    cr = sol.crossings
    success = sol.success and len(cr) == 1 and pw.modes[0] == "on"
    message = sol.message
    if sol.success and not success:
        message = (f"unexpected growth-zone structure: crossings {cr}, regimes {pw.modes} "
                   "(expected one growth zone [0, Sigma))")
    Sigma = cr[0] if cr else 0.0
    worst = max((float(v) for v in (sol.residual or {}).values()), default=0.0)
    if success and (Sigma < 0.0 or not worst < 1e-6):
        # a vanishing growth zone can converge to a spurious root (measured at eta = 0.99:
        # Sigma = -2.9e-11 with a 2e-4 growth-law residual): report it, never pass it on
        success = False
        message = (f"the free-boundary solve did not settle: Sigma = {Sigma:.3g}, largest ODE "
                   f"residual {worst:.3g} (growth zone too thin to resolve?)")
    v_inf = float(sol.velocity(Sigma)) if cr else 0.0
    vL = float(sol.velocity(s_max))
    eL = float(sol.strain(s_max))
    v_far = vL * (math.exp(p_star - eL) if kinematics == "linear" else (1 + p_star) / (1 + eL))
    if not success:
        warnings.warn(f"tip_growth(method='full'): {message}", RuntimeWarning, stacklevel=2)
    return TipGrowthFull(Sigma=float(Sigma), v_inf=v_inf, v_far=float(v_far), s=sol.s, p=sol.p,
                         eps=sol.eps, v=sol.v, dv=sol.dv, dp=sol.dp, growing=sol.growing,
                         growing_zone=True, solution=sol, asymptotic=asym, success=success,
                         message=message, residual=sol.residual)
