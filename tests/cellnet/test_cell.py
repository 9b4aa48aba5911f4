"""Tests for cellnet.cell: the exact solution of one Lockhart--Ortega cell.

The closed form is checked against scipy's Radau integrator applied to
``LockhartCell.rhs``, with the non-smooth threshold crossing located
independently by a solve_ivp event and the integration restarted there.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cellnet.cell import CellResult, LockhartCell

# Reference parameters (MPa, s): relaxation rates E (k_c + Phi) = 8 s^-1 above
# threshold and E k_c = 2 s^-1 below; alpha_c = 1/4.
K_C, PHI, E = 0.5, 1.5, 4.0


def ode_reference(cell, t_span, l0, p0, rtol=1e-12, atol=1e-14):
    """Radau solution at its own steps, split at the first threshold crossing.

    Returns (t, l, p, t_cross) where t_cross is the event time or None.  The
    solver's own step points are used (no dense-output interpolation).
    """
    def event(t, s):
        return s[1] - cell.y

    event.terminal = True
    use_event = p0 != cell.y  # an event function zero at t0 would fire at once
    sol = solve_ivp(cell.rhs, t_span, [l0, p0], method="Radau", rtol=rtol,
                    atol=atol, events=event if use_event else None)
    assert sol.success, sol.message
    t, l, p = sol.t, sol.y[0], sol.y[1]
    t_cross = None
    if use_event and sol.t_events[0].size:
        t_cross = float(sol.t_events[0][0])
        l_c = float(sol.y_events[0][0][0])
        sol2 = solve_ivp(cell.rhs, (t_cross, t_span[1]), [l_c, cell.y],
                         method="Radau", rtol=rtol, atol=atol)
        assert sol2.success, sol2.message
        # at most one crossing: the second segment stays on one side of y
        side = np.sign(sol2.y[1][1:] - cell.y)
        assert np.all(side == side[0])
        t = np.concatenate([t, sol2.t[1:]])
        l = np.concatenate([l, sol2.y[0][1:]])
        p = np.concatenate([p, sol2.y[1][1:]])
    return t, l, p, t_cross


CASES = {
    # name: (cell parameters, t_span, l0, p0, crossing expected)
    # (None: p -> y only asymptotically; once p - y is below round-off the
    # Radau event may fire spuriously, so the event is not checked.)
    "above, relaxing down to p_ss": (dict(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E), (0.0, 2.5), 1.0, 0.7, False),
    "above, rising to p_ss": (dict(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E), (0.0, 2.5), 2.0, 0.35, False),
    "below, crossing upward": (dict(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E), (0.0, 2.5), 1.0, 0.1, True),
    "above, pi < y, crossing downward": (dict(k_c=K_C, Phi=PHI, pi=0.3, y=0.6, E=E), (0.0, 2.5), 1.0, 0.9, True),
    "Phi = 0, from below": (dict(k_c=K_C, Phi=0.0, pi=0.8, y=0.3, E=E), (0.0, 2.5), 1.0, 0.1, True),
    "Phi = 0, from above": (dict(k_c=K_C, Phi=0.0, pi=0.8, y=0.3, E=E), (0.0, 2.5), 1.0, 1.2, False),
    "p0 == y, pi > y": (dict(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E), (0.0, 2.5), 1.0, 0.3, False),
    "p0 == y, pi < y": (dict(k_c=K_C, Phi=PHI, pi=0.2, y=0.3, E=E), (0.0, 2.5), 1.0, 0.3, False),
    "below, pi < y, no crossing": (dict(k_c=K_C, Phi=PHI, pi=0.25, y=0.3, E=E), (0.0, 2.5), 1.0, 0.1, False),
    "above, pi == y, asymptotic": (dict(k_c=K_C, Phi=PHI, pi=0.3, y=0.3, E=E), (0.0, 2.5), 1.0, 0.7, None),
    "shifted start time": (dict(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E), (2.0, 4.5), 1.0, 0.1, True),
}


@pytest.mark.parametrize("name", list(CASES))
def test_closed_form_matches_radau(name):
    params, t_span, l0, p0, crossing = CASES[name]
    cell = LockhartCell(**params)
    t, l_ode, p_ode, t_cross = ode_reference(cell, t_span, l0, p0)
    res = cell.simulate(t_span, l0, p0, t_eval=t)
    err_l = np.max(np.abs(res.length - l_ode) / np.abs(l_ode))
    err_p = np.max(np.abs(res.pressure - p_ode) / np.abs(p_ode))
    print(f"{name}: {t.size} Radau steps, rel. err. length {err_l:.2e}, pressure {err_p:.2e}")
    assert err_l < 1e-8
    assert err_p < 1e-8
    if crossing is not None:
        assert (t_cross is not None) == crossing
    if crossing:
        assert res.t_threshold == pytest.approx(t_cross, rel=1e-8, abs=1e-10)
    elif p0 == cell.y and cell.pi != cell.y:
        assert res.t_threshold == t_span[0]   # leaves the threshold at once
    else:
        assert res.t_threshold is None


def test_result_structure_and_defaults():
    cell = LockhartCell(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E)
    res = cell.simulate((1.0, 3.0), 1.5, 0.1)
    assert isinstance(res, CellResult)
    np.testing.assert_array_equal(res.t, np.linspace(1.0, 3.0, 101))
    for arr in (res.length, res.pressure, res.growing, res.log_length, res.elongation_rate):
        assert arr.shape == (101,)
    assert res.growing.dtype == bool
    assert res.length[0] == 1.5 and res.pressure[0] == 0.1
    np.testing.assert_allclose(res.log_length, np.log(res.length), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(res.elongation_rate, K_C * (0.8 - res.pressure), rtol=1e-14)
    # growing exactly after the crossing
    np.testing.assert_array_equal(res.growing, res.t > res.t_threshold)
    # the crossing itself, from both sides
    at = cell.simulate((1.0, 3.0), 1.5, 0.1, t_eval=[res.t_threshold])
    assert at.pressure[0] == pytest.approx(0.3, abs=1e-15)


def test_crossing_time_formula():
    cell = LockhartCell(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E)
    # below: relax to pi at rate E k_c
    assert cell.time_to_threshold(0.1) == pytest.approx(math.log(0.7 / 0.5) / (E * K_C), rel=1e-15)
    assert cell.time_to_threshold(0.5) == math.inf
    down = LockhartCell(k_c=K_C, Phi=PHI, pi=0.3, y=0.6, E=E)
    p_ss = 0.25 * 0.3 + 0.75 * 0.6
    assert down.time_to_threshold(0.9) == pytest.approx(
        math.log((0.9 - p_ss) / (0.6 - p_ss)) / (E * (K_C + PHI)), rel=1e-15)
    assert down.time_to_threshold(0.6) == 0.0
    assert LockhartCell(K_C, PHI, 0.3, 0.3, E).time_to_threshold(0.3) == math.inf


def test_near_threshold_start_is_stable():
    """p0 a hair above y: crossing time and trajectory from log1p/expm1 forms."""
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 40
    cell = LockhartCell(k_c=K_C, Phi=PHI, pi=0.3, y=0.6, E=E)
    p0 = 0.6 + 2.0 ** -40
    mp = mpmath.mpf
    # the binary values the cell actually holds, in 40-digit arithmetic
    kc, phi, e, pi, y, p0m = mp(K_C), mp(PHI), mp(E), mp(0.3), mp(0.6), mp(p0)
    p_ss = (kc * pi + phi * y) / (kc + phi)
    t_star = mpmath.log((p0m - p_ss) / (y - p_ss)) / (e * (kc + phi))
    got = cell.time_to_threshold(p0)
    assert got == pytest.approx(float(t_star), rel=1e-13)
    # pressure just before the crossing is above y by the right, tiny, amount
    t = 0.5 * float(t_star)
    p_exact = p_ss + (p0m - p_ss) * mpmath.exp(-e * (kc + phi) * mp(t))
    res = cell.simulate((0.0, 1.0), 1.0, p0, t_eval=[t])
    assert float(p_exact - y) > 0
    assert res.pressure[0] - 0.6 == pytest.approx(float(p_exact - y), rel=1e-3)


def test_steady_formula():
    cell = LockhartCell(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E)
    rate, p = cell.steady()
    alpha = K_C / (K_C + PHI)
    assert rate == pytest.approx(alpha * PHI * (0.8 - 0.3), rel=1e-15)
    assert p == pytest.approx(alpha * 0.8 + (1 - alpha) * 0.3, rel=1e-15)
    assert (rate, p) == pytest.approx((0.1875, 0.425), rel=1e-15)
    assert cell.alpha_c == pytest.approx(0.25, rel=1e-15)
    # steadiness: the ODE right-hand side gives dp/dt = 0 and (dl/dt)/l = rate
    dl, dp = cell.rhs(0.0, [1.0, p])
    assert dl == pytest.approx(rate, rel=1e-14)
    assert abs(dp) < 1e-14
    # Phi = 0: no growth, p = pi
    assert LockhartCell(K_C, 0.0, 0.8, 0.3, E).steady() == (0.0, 0.8)


@pytest.mark.parametrize("pi", [0.1, 0.3, -0.2])
def test_steady_without_growth(pi):
    """pi <= y: no steady growth, the cell rests elastically at p = pi."""
    cell = LockhartCell(k_c=K_C, Phi=PHI, pi=pi, y=0.3, E=E)
    assert cell.steady() == (0.0, pi)
    # p = pi is a fixed point ...
    res = cell.simulate((0.0, 10.0), 1.0, pi)
    np.testing.assert_allclose(res.pressure, pi, rtol=0, atol=1e-15)
    np.testing.assert_allclose(res.length, 1.0, rtol=1e-14)
    # ... and the attractor from above the threshold
    res = cell.simulate((0.0, 30.0), 1.0, 0.9)
    assert res.pressure[-1] == pytest.approx(pi, abs=1e-12)
    assert res.elongation_rate[-1] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("p0", [0.05, 0.3, 0.35, 0.9])
def test_long_time_growth_matches_steady(p0):
    cell = LockhartCell(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E)
    rate, p_ss = cell.steady()
    # 40 s: the slowest transient (rate E k_c = 2 s^-1 below y) is e^-80 gone
    t_eval = np.linspace(39.0, 40.0, 11)
    res = cell.simulate((0.0, 40.0), 1.0, p0, t_eval=t_eval)
    measured = np.diff(res.log_length) / np.diff(res.t)
    np.testing.assert_allclose(measured, rate, rtol=1e-10)
    np.testing.assert_allclose(res.elongation_rate, rate, rtol=1e-10)
    np.testing.assert_allclose(res.pressure, p_ss, rtol=1e-12)
    assert res.growing.all()


def test_pressure_approaches_steady_exponentially():
    cell = LockhartCell(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E)
    _, p_ss = cell.steady()
    res = cell.simulate((0.0, 3.0), 1.0, 0.7)
    np.testing.assert_allclose(res.pressure - p_ss,
                               (0.7 - p_ss) * np.exp(-E * (K_C + PHI) * res.t),
                               rtol=1e-12, atol=1e-16)


def test_overflowing_length_keeps_log_length():
    cell = LockhartCell(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E)
    rate, _ = cell.steady()
    with np.errstate(over="ignore"):
        res = cell.simulate((0.0, 1e4), 1.0, 0.425, t_eval=[1e4])
    assert np.isinf(res.length[0])
    assert res.log_length[0] == pytest.approx(rate * 1e4, rel=1e-13)


def test_rhs_vectorised_and_jacobian():
    cell = LockhartCell(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E)
    states = np.array([[1.0, 2.0], [0.1, 0.7]])
    out = cell.rhs(0.0, states)
    for j in range(2):
        np.testing.assert_allclose(out[:, j], cell.rhs(0.0, states[:, j]))
    for s in ([1.3, 0.1], [1.3, 0.7]):
        jac = cell.jacobian(0.0, s)
        h = 1e-7
        fd = np.column_stack([(cell.rhs(0, np.add(s, h * ei)) - cell.rhs(0, np.subtract(s, h * ei))) / (2 * h)
                              for ei in np.eye(2)])
        np.testing.assert_allclose(jac, fd, rtol=1e-7, atol=1e-9)


GOOD = dict(k_c=K_C, Phi=PHI, pi=0.8, y=0.3, E=E)


@pytest.mark.parametrize("name, value", [
    ("k_c", -1.0), ("k_c", 0.0), ("k_c", math.inf), ("Phi", -0.1), ("Phi", math.nan),
    ("pi", math.nan), ("pi", "0.8"), ("pi", 1j), ("y", math.inf), ("y", np.array([0.1, 0.2])),
    ("E", 0.0), ("E", -3.0), ("E", True),
])
def test_bad_parameters_raise(name, value):
    with pytest.raises(ValueError, match=f"^{name} "):
        LockhartCell(**{**GOOD, name: value})


@pytest.mark.parametrize("name, kwargs", [
    ("t_span", dict(t_span=(1.0, 1.0))),
    ("t_span", dict(t_span=(2.0, 1.0))),
    ("t_span", dict(t_span=(0.0, math.inf))),
    ("t_span", dict(t_span=(0.0, 1.0, 2.0))),
    ("l0", dict(l0=0.0)),
    ("l0", dict(l0=-1.0)),
    ("l0", dict(l0=math.nan)),
    ("p0", dict(p0=math.nan)),
    ("t_eval", dict(t_eval=[0.5, 0.2])),
    ("t_eval", dict(t_eval=[0.0, 1.5])),
    ("t_eval", dict(t_eval=[-0.1, 0.5])),
    ("t_eval", dict(t_eval=[[0.1, 0.2]])),
    ("t_eval", dict(t_eval=[0.1, math.nan])),
])
def test_bad_simulate_arguments_raise(name, kwargs):
    cell = LockhartCell(**GOOD)
    args = {**dict(t_span=(0.0, 1.0), l0=1.0, p0=0.5), **kwargs}
    with pytest.raises(ValueError, match=f"^{name} "):
        cell.simulate(**args)


def test_parameters_stored_as_floats():
    cell = LockhartCell(k_c=np.float32(0.5), Phi=1, pi=np.array(0.8), y=0, E=4)
    assert all(type(getattr(cell, n)) is float for n in ("k_c", "Phi", "pi", "y", "E"))
    with pytest.raises(AttributeError):
        cell.k_c = 2.0
