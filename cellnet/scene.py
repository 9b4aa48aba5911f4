"""Scenes: a run described as data, validated in full before any work starts.

A scene is a nested dict, or a TOML file with the same tables. The top-level key ``model``
picks what is run (default ``"chain"``); ``name`` and ``description`` are free text; a
``[sweep]`` table turns the scene into a parameter grid (``cellnet sweep``)::

    [sweep]                      # "table.key" = [values]: the Cartesian product of the lists
    "parameters.k" = [0.5, 1.0, 2.0]
    "run.t_end" = [1.0, 3.0]

Every model but ``comparison`` can be swept (a validity study is its own sweep). Refused,
naming the swept key: ``self-similar.k`` and ``tip.k`` (the model's own list of ``k``: each
point solves all of them), ``cylinder.dynamic`` (a sweep's points are all steady or all
dynamic) and the dynamic cylinder keys on a steady cylinder. Each point runs as ``cellnet
run`` would run it; :mod:`cellnet.sweep` gathers summaries and final profiles into one file.

``model = "chain"`` (the default; the competition problem of Sec. 3.2, discretely)::

    [chain]                      # geometry: n cells of length cell_length along x
    n = 400
    cell_length = 1.0            # length
    [parameters]
    E = 1.0                      # modulus left of the step (pressure)
    eta = 0.3                    # softening: E = E (1 - eta) right of the step (-)
    step_position = 0.5          # fraction of the chain where the step sits
    tau = 1.0                    # time
    eps_star = 0.0               # strain threshold (-)
    lh_over_l = 10.0             # hydromechanical length in cells: sets kappa
    k = 1.0                      # bulk exchange rate (1/(time pressure))
    psi_star = 0.05              # bulk source water potential (pressure)
    pi = 0.0                     # osmotic pressure (pressure)
    growth = "linear"            # or "green"
    [physics]                    # optional
    osmolytes = "fixed"          # or "conserved"
    division = false
    [run]
    t_end = 3.0                  # time
    n_output = 61
    rtol = 1e-6
    strain0 = 0.025
    [output]                     # optional: what is stored
    fields = ["volume", "grown_volume", "pressure", "water_potential", "osmotic_pressure"]
    times = 61                   # a count of uniform times on [0, t_end], or a list of times

``kappa`` follows from ``L_h = sqrt(K E tau)`` with the chain permeability ``K = kappa l``
(``l`` the cell length): ``kappa = (lh_over_l l)^2 / (l E tau)``.

``model = "network"`` (any cellnet geometry and the full :class:`cellnet.Tissue`)::

    [network]
    kind = "square"              # square | hex | cubic | voronoi | chain
    nx = 20                      # square, hex, cubic (and ny; nz for cubic)
    spacing = 1.0                # square, hex, cubic, chain (length)
    periodic = false
    # voronoi: n (cells), box = [lx, ly], seed, lloyd_iterations; chain: n, spacing
    [parameters]                 # each: a number, a per-cell list (kappa: per wall), or a field
    E = {type = "step", axis = 0, at = 10.0, left = 1.0, right = 0.7}
    tau = 1.0                    # inf: no growth
    eps_star = 0.0
    kappa = {type = "random", low = 1.0, high = 3.0, seed = 4}
    k = 0.0
    psi_star = 0.0
    pi = 0.0
    kappa_outer = {type = "exponential", axis = 0, origin = 0.0, base = 0.0,
                   amplitude = 1.0, length = 5.0}   # base + amplitude exp(-(x - origin)/length)
    psi_outer = 0.0
    [physics]
    growth = "linear"            # or "green"
    osmolytes = "fixed"          # or "conserved"
    division = false             # kind = "chain" only
    [run]                        # t_end, n_output, rtol, strain0
    [output]                     # fields, times (as for the chain)

Fields are functions of the cell position (of the wall midpoint for ``kappa``): ``step``
(``left`` where ``x[axis] < at``, else ``right``), ``exponential``
(``base + amplitude exp(-(x[axis] - origin)/length)``) and ``random`` (uniform on
``[low, high)``, reproducible through ``seed``).

``model = "rod"`` (:class:`continuum.Rod`, nondimensional: ``L_h``, ``tau``, ``E0``)::

    [rod]
    domain = [-10.0, 10.0]       # material extent S0 (L_h)
    n_cells = 200
    growth = "linear"            # or "green"
    hydraulics = "eulerian"      # or "cellular"
    left = "no-flux"             # or {type = "dirichlet", psi = 0.1}
    right = {type = "robin", coefficient = 1.0, psi = 0.1}
    [parameters]                 # number, per-cell list or field of S0 (axis 0)
    stiffness = {type = "step", at = 0.0, left = 1.0, right = 0.7}   # f(S0), E0
    permeability = 1.0
    k = 1.0
    p_star = 0.1
    eps_star = 0.1
    [run]                        # t_end, n_output, rtol, strain0, method
    [output]
    fields = ["p", "eps", "s", "v"]
    times = 11

``model = "cylinder"`` (the steady stem of Sec. 4, :meth:`continuum.Cylinder.steady`)::

    [cylinder]
    A = 1.0                      # reference radius (L_h)
    dtau = 0.5                   # tau_z(R) = 1 + dtau (R/A)^2
    p_a = 0.3
    mu = 1.0
    lam = 1.0
    alpha_star = 1.0
    xi_f = 0.0
    n_points = 101               # profile points from the axis to the surface
    [map]                        # optional: continuum.steady_map over a grid
    A = [0.5, 1.0, 2.0]
    dtau = [0.0, 0.5, 1.0]
    processes = 1
    [output]
    fields = ["R", "r", "p", "t_r", "t_theta", "t_z", "T_z"]

``model = "cylinder"`` with ``dynamic = true`` (the growing stem of Sec. 4.3.2,
:meth:`continuum.Cylinder.simulate`; no ``[map]``)::

    [cylinder]                   # A, dtau, p_a, mu, lam, alpha_star, xi_f as above
    dynamic = true
    t_end = 30.0                 # tau0 (default 30)
    n_output = 301               # uniform output times; at most 0.1 apart (default: so)
    N = 12                       # Chebyshev intervals, 4..19 (default 12)
    tau_r = 10.0                 # radial and hoop growth times (default 10; inf: off)
    tau_theta = 10.0
    rtol = 1e-6

The dynamic keys are refused without ``dynamic = true``. Output spacing: coarser output
times broke the water balance of ``Cylinder.simulate`` (measured), so they are refused; a
water-balance warning of the run makes it a numerical failure (exit code 3).

``model = "self-similar"`` (Fig. 2: :func:`continuum.self_similar` across a stiffness step
``f = 1 | 1 - eta`` and :func:`continuum.competition_asymptotic`, for each ``k``)::

    [self-similar]
    k = [1.0, 3.0, 5.0]          # 1/tau, each > 0
    eta = 0.3
    p_star = 0.15                # >= eps_star (the first-order solution needs it)
    eps_star = 0.1
    domain = [-20.0, 20.0]       # L_h, s_left < 0 < s_right
    tol = 1e-8
    kinematics = "linear"        # or "exact"
    growth = "linear"            # or "green"

Stored: ``k`` and, per ``k[i]``, ``k<i>/s, p, v, dv`` (collocation nodes) and
``k<i>/p_asymptotic`` at the same ``s``.

``model = "tip"`` (Fig. 3: :func:`continuum.tip_growth`, full and first order, for each
``k``)::

    [tip]
    k = [0.1, 1.0, 10.0]         # 1/tau, each > 0
    eta = 0.5
    sigma = 1.0                  # L_h
    eps_star = 0.1
    p_star = 0.095               # < eps_star
    threshold = "exact"          # or "linear" (first-order solution)
    s_max = 8.0                  # first-order profiles on n_points of [0, s_max]
    n_points = 401
    tol = 1e-8

Stored: ``k``, ``Sigma_full``, ``Sigma_asymptotic``, ``v_inf_full``, ``v_inf_asymptotic``,
``v_far_full`` (per ``k``) and ``k<i>/full/{s,p,eps,v}``, ``k<i>/asymptotic/{s,p,eps,v}``.

``model = "sphere"`` (Fig. 8(b): :meth:`continuum.Sphere.simulate`)::

    [sphere]
    A = 0.03                     # inner and outer reference radii (L_h), B > A
    B = 0.1
    pi_a = 0.2
    psi_a = 0.0
    k_b = 0.5
    psi_ev = 0.0
    alpha_star = 1.0
    mu = 1.0
    lam = 1.0
    D = 1.0
    tau_r = 1.0
    tau_theta = 1.0
    osmolytes = "quasi-steady"   # or "transient"
    N = 24                       # material cells, >= 4
    initial = "elastic"          # or "uniform"
    method = "BDF"               # or "Radau", "LSODA"
    [run]
    t_end = 80.0
    n_output = 81
    rtol = 1e-6
    [output]
    fields = ["r", "p", "pi", "psi", "T_r", "T_theta"]   # also t_r, t_theta, alpha_*, gamma_*
    times = 81

``model = "comparison"`` (a validity study, :func:`homogenisation.compare.run_validity_study`)::

    [comparison]
    study = "competition"
    quick = true
    # optional overrides (competition only): etas, hs (lists), k, p_star, eps_star,
    # half_length; study = "tip" or "disc" runs the other validity studies with defaults

Every scene is validated in full before any work starts (:func:`validate_scene`, then
:func:`prepare`, which builds the model objects and checks per-cell values); a problem raises
:class:`SceneError` naming the key as ``table.key``, its line in the TOML file when the scene
was read from one, and what was expected.
"""
from __future__ import annotations

import copy
import json
import math
import os
import re
from dataclasses import dataclass, field

import numpy as np

MODELS = ("chain", "network", "rod", "cylinder", "comparison", "self-similar", "tip",
          "sphere")
TISSUE_FIELDS = ("volume", "grown_volume", "pressure", "water_potential", "osmotic_pressure")
ROD_FIELDS = ("p", "eps", "s", "v")
CYLINDER_FIELDS = ("R", "r", "p", "t_r", "t_theta", "t_z", "T_z")
SPHERE_FIELDS = ("r", "p", "pi", "psi", "t_r", "t_theta", "T_r", "T_theta", "alpha_r",
                 "alpha_theta", "gamma_r", "gamma_theta")
# output spacing of a dynamic cylinder: measured, coarser output times broke the water balance
# of Cylinder.simulate (N = 12, A = dtau = 1: dt = 0.25 off by 3e4, dt = 0.1 by 5e-5)
CYLINDER_MAX_OUTPUT_STEP = 0.1
_CYLINDER_DYNAMIC_KEYS = ("t_end", "n_output", "N", "tau_r", "tau_theta", "rtol")
NETWORK_KINDS = ("square", "hex", "cubic", "voronoi", "chain")
_KIND_KEYS = {
    "square": ("nx", "ny", "spacing", "periodic"),
    "hex": ("nx", "ny", "spacing", "periodic"),
    "cubic": ("nx", "ny", "nz", "spacing", "periodic"),
    "voronoi": ("n", "box", "seed", "lloyd_iterations", "periodic"),
    "chain": ("n", "spacing", "periodic"),
}


class SceneError(ValueError):
    """A scene key is unknown, misplaced, or has a bad value.

    Attributes
    ----------
    key : str
        The offending key, ``table.key`` (``table`` alone for a table, ``scene`` for the
        scene as a whole).
    message : str
        What was expected (and what was found).
    line : int or None
        The key's line in the TOML file, when the scene was read from a file.
    """

    def __init__(self, key, message=None, line=None):
        if message is None:  # one string "key: message"
            key, _, message = str(key).partition(": ")
        self.key, self.message, self.line = key, message, line
        where = f" (line {line})" if line else ""
        super().__init__(f"{key}{where}: {message}")


# ------------------------------------------------------------------------------------------
# value checkers: each takes (key, value) and returns the normalised value or raises
# ------------------------------------------------------------------------------------------

def _is_number(v):
    return not isinstance(v, bool) and isinstance(v, (int, float))


def _bad(key, expected, v):
    raise SceneError(key, f"expected {expected}, got {v!r}")


def number(expected="a finite number", ok=lambda x: True, allow_inf=False):
    def check(key, v):
        if not _is_number(v) or math.isnan(v) or (math.isinf(v) and not allow_inf):
            _bad(key, expected if expected.startswith("a") else f"a number {expected}", v)
        if not ok(float(v)):
            _bad(key, expected if expected.startswith("a") else f"a number {expected}", v)
        return float(v)
    check.expected = expected
    return check


def integer(expected="an integer", ok=lambda x: True):
    def check(key, v):
        if isinstance(v, bool) or not isinstance(v, int) or not ok(v):
            _bad(key, expected, v)
        return int(v)
    return check


def boolean():
    def check(key, v):
        if not isinstance(v, bool):
            _bad(key, "true or false", v)
        return v
    return check


def choice(*options):
    def check(key, v):
        if v not in options:
            _bad(key, "one of " + ", ".join(repr(o) for o in options), v)
        return v
    return check


def numbers(expected="a non-empty list of finite numbers", ok=lambda x: True, length=None):
    def check(key, v):
        if not isinstance(v, list) or not v or (length is not None and len(v) != length):
            _bad(key, expected, v)
        out = []
        for i, x in enumerate(v):
            if not _is_number(x) or not math.isfinite(x) or not ok(float(x)):
                _bad(f"{key}[{i}]", expected.replace("a non-empty list of", "").strip()
                     or "a finite number", x)
            out.append(float(x))
        return out
    return check


_FIELD_KEYS = {
    "step": {"axis": 0, "at": None, "left": None, "right": None},
    "exponential": {"axis": 0, "origin": 0.0, "base": None, "amplitude": None,
                    "length": None},
    "random": {"low": None, "high": None, "seed": 0},
}


def field_value(expected="", ok=lambda x: True, allow_inf=False, one_dimensional=False):
    """A number, a list of numbers (per cell) or a field table ``{type = ...}``."""
    what = f"a number{' ' + expected if expected else ''}, a per-cell list or a field table " \
           "{type = 'step' | 'exponential' | 'random', ...}"
    scalar = number(expected or "a finite number", ok, allow_inf)

    def check(key, v):
        if _is_number(v):
            try:
                return scalar(key, v)
            except SceneError:
                _bad(key, what, v)
        if isinstance(v, list):
            if not v:
                _bad(key, what, v)
            out = []
            for i, x in enumerate(v):
                if not _is_number(x) or math.isnan(x) or (math.isinf(x) and not allow_inf) \
                        or not ok(float(x)):
                    _bad(f"{key}[{i}]", f"a number {expected}".strip(), x)
                out.append(float(x))
            return out
        if isinstance(v, dict):
            kind = v.get("type")
            if kind not in _FIELD_KEYS:
                raise SceneError(f"{key}.type", f"expected one of {sorted(_FIELD_KEYS)}, got "
                                                f"{kind!r}")
            spec = _FIELD_KEYS[kind]
            out = {"type": kind}
            for sub, x in v.items():
                if sub == "type":
                    continue
                if sub not in spec:
                    raise SceneError(f"{key}.{sub}", f"unknown key of a {kind!r} field "
                                                     f"(expected {sorted(spec)})")
                if sub in ("axis", "seed"):
                    out[sub] = integer("an integer >= 0", lambda a: a >= 0)(f"{key}.{sub}", x)
                else:
                    out[sub] = number()(f"{key}.{sub}", x)
            for sub, default in spec.items():
                if sub not in out:
                    if default is None:
                        raise SceneError(f"{key}.{sub}", f"missing (a {kind!r} field needs "
                                                         f"{sorted(spec)})")
                    out[sub] = default
            if one_dimensional and out.get("axis", 0) != 0:
                raise SceneError(f"{key}.axis", f"expected 0 (a rod has one axis), got "
                                                f"{out['axis']}")
            if kind == "exponential" and out["length"] == 0:
                raise SceneError(f"{key}.length", "expected a nonzero number, got 0")
            if kind == "random" and not out["low"] <= out["high"]:
                raise SceneError(f"{key}.high", f"expected >= low ({out['low']}), got "
                                                f"{out['high']}")
            for sub in ("left", "right", "low", "high"):  # exponentials: checked on use
                if sub in out and not ok(out[sub]):
                    raise SceneError(f"{key}.{sub}", f"expected a number {expected}, got "
                                                     f"{out[sub]!r}")
            return out
        _bad(key, what, v)
    return check


def boundary():
    def check(key, v):
        if v in ("no-flux",):
            return v
        if isinstance(v, dict):
            kind = v.get("type")
            need = {"dirichlet": ("psi",), "robin": ("coefficient", "psi")}.get(kind)
            if need is None:
                raise SceneError(f"{key}.type", f"expected 'dirichlet' or 'robin', got "
                                                f"{kind!r}")
            out = {"type": kind}
            for sub, x in v.items():
                if sub == "type":
                    continue
                if sub not in need:
                    raise SceneError(f"{key}.{sub}", f"unknown key of a {kind!r} boundary "
                                                     f"condition (expected {list(need)})")
                if sub == "coefficient":
                    out[sub] = number(">= 0", lambda c: c >= 0, allow_inf=True)(
                        f"{key}.{sub}", x)
                else:
                    out[sub] = number()(f"{key}.{sub}", x)
            for sub in need:
                if sub not in out:
                    raise SceneError(f"{key}.{sub}", f"missing (a {kind!r} condition needs "
                                                     f"{list(need)})")
            return out
        _bad(key, "'no-flux', {type = 'dirichlet', psi = ...} or {type = 'robin', "
                  "coefficient = ..., psi = ...}", v)
    return check


def field_names(options):
    def check(key, v):
        if not isinstance(v, list) or not v or len(set(v)) != len(v):
            _bad(key, f"a non-empty list of distinct names from {list(options)}", v)
        for i, name in enumerate(v):
            if name not in options:
                _bad(f"{key}[{i}]", f"one of {list(options)}", name)
        return list(v)
    return check


def output_times():
    def check(key, v):
        if _is_number(v) and isinstance(v, int):
            if v < 2:
                _bad(key, "a count >= 2 or a non-empty sorted list of times", v)
            return int(v)
        out = numbers("a count >= 2 or a non-empty sorted list of times", lambda x: x >= 0)(
            key, v)
        if any(b < a for a, b in zip(out, out[1:])):
            _bad(key, "times sorted in increasing order", v)
        return out
    return check


def optional(check):
    def opt(key, v):
        return check(key, v)
    opt.optional = True
    return opt


_POS = ("> 0", lambda x: x > 0)
_NONNEG = (">= 0", lambda x: x >= 0)
_RTOL = number("in [1e-14, 1)", lambda x: 1e-14 <= x < 1)
_STRAIN = number("> -1", lambda x: x > -1)

# model -> table -> key -> (checker, default); a default None means "absent unless given"
_SCHEMAS = {
    "chain": {
        "chain": {"n": (integer("an integer >= 2", lambda x: x >= 2), 400),
                  "cell_length": (number(*_POS), 1.0)},
        "parameters": {"E": (number(*_POS), 1.0),
                       "eta": (number("in [0, 1)", lambda x: 0 <= x < 1), 0.3),
                       "step_position": (number("in (0, 1)", lambda x: 0 < x < 1), 0.5),
                       "tau": (number(*_POS), 1.0),
                       "eps_star": (number(*_NONNEG), 0.0),
                       "lh_over_l": (number(*_POS), 10.0),
                       "k": (number(*_NONNEG), 1.0),
                       "psi_star": (number(), 0.05),
                       "pi": (number(*_NONNEG), 0.0),
                       "growth": (choice("linear", "green"), "linear")},
        "physics": {"osmolytes": (choice("fixed", "conserved"), "fixed"),
                    "division": (boolean(), False)},
        "run": {"t_end": (number(*_POS), 3.0),
                "n_output": (integer("an integer >= 2", lambda x: x >= 2), 61),
                "rtol": (_RTOL, 1e-6), "strain0": (_STRAIN, 0.025)},
        "output": {"fields": (field_names(TISSUE_FIELDS), list(TISSUE_FIELDS)),
                   "times": (optional(output_times()), None)},
    },
    "network": {
        "network": {"kind": (choice(*NETWORK_KINDS), "square"),
                    "nx": (integer("an integer >= 1", lambda x: x >= 1), 10),
                    "ny": (integer("an integer >= 1", lambda x: x >= 1), 10),
                    "nz": (integer("an integer >= 1", lambda x: x >= 1), 4),
                    "n": (integer("an integer >= 2", lambda x: x >= 2), 50),
                    "spacing": (number(*_POS), 1.0),
                    "periodic": (boolean(), False),
                    "box": (numbers("a list of 2 numbers > 0", lambda x: x > 0, length=2),
                            [7.0, 7.0]),
                    "seed": (integer("an integer >= 0", lambda x: x >= 0), 0),
                    "lloyd_iterations": (integer("an integer >= 0", lambda x: x >= 0), 0)},
        "parameters": {"E": (field_value(*_POS), 1.0),
                       "tau": (field_value("> 0 (inf: no growth)", lambda x: x > 0,
                                           allow_inf=True), 1.0),
                       "eps_star": (field_value(*_NONNEG), 0.0),
                       "kappa": (field_value(*_NONNEG), 1.0),
                       "k": (field_value(*_NONNEG), 0.0),
                       "psi_star": (field_value(), 0.0),
                       "pi": (field_value(*_NONNEG), 0.0),
                       "kappa_outer": (field_value(*_NONNEG), 0.0),
                       "psi_outer": (field_value(), 0.0)},
        "physics": {"growth": (choice("linear", "green"), "linear"),
                    "osmolytes": (choice("fixed", "conserved"), "fixed"),
                    "division": (boolean(), False)},
        "run": {"t_end": (number(*_POS), 1.0),
                "n_output": (integer("an integer >= 2", lambda x: x >= 2), 11),
                "rtol": (_RTOL, 1e-6), "strain0": (_STRAIN, 0.02)},
        "output": {"fields": (field_names(TISSUE_FIELDS), list(TISSUE_FIELDS)),
                   "times": (optional(output_times()), None)},
    },
    "rod": {
        "rod": {"domain": (numbers("a list of 2 finite numbers [S0_min, S0_max]",
                                   length=2), [-10.0, 10.0]),
                "n_cells": (integer("an integer >= 2", lambda x: x >= 2), 200),
                "growth": (choice("linear", "green"), "linear"),
                "hydraulics": (choice("eulerian", "cellular"), "eulerian"),
                "left": (boundary(), "no-flux"),
                "right": (boundary(), "no-flux")},
        "parameters": {"stiffness": (field_value(*_POS, one_dimensional=True), 1.0),
                       "permeability": (field_value(*_POS, one_dimensional=True), 1.0),
                       "k": (field_value(*_NONNEG, one_dimensional=True), 1.0),
                       "p_star": (field_value(one_dimensional=True), 0.1),
                       "eps_star": (field_value(*_NONNEG, one_dimensional=True), 0.1)},
        "run": {"t_end": (number(*_POS), 3.0),
                "n_output": (integer("an integer >= 2", lambda x: x >= 2), 11),
                "rtol": (_RTOL, 1e-6), "strain0": (_STRAIN, 0.1),
                "method": (choice("rodas4", "BDF", "Radau", "LSODA"), "rodas4")},
        "output": {"fields": (field_names(ROD_FIELDS), list(ROD_FIELDS)),
                   "times": (optional(output_times()), None)},
    },
    "cylinder": {
        "cylinder": {"A": (number(*_POS), 1.0),
                     "dtau": (number("> -1", lambda x: x > -1), 0.5),
                     "p_a": (number(), 0.3),
                     "mu": (number(*_POS), 1.0),
                     "lam": (number(*_NONNEG), 1.0),
                     "alpha_star": (number(*_POS), 1.0),
                     "xi_f": (number(), 0.0),
                     "n_points": (integer("an integer >= 2", lambda x: x >= 2), 101),
                     "tol": (number("in [1e-14, 1e-2]", lambda x: 1e-14 <= x <= 1e-2),
                             1e-10),
                     "dynamic": (boolean(), False),
                     "t_end": (optional(number(*_POS)), None),
                     "n_output": (optional(integer("an integer >= 2", lambda x: x >= 2)),
                                  None),
                     "N": (optional(integer("an integer in [4, 19] (N >= 20 is unreliable, "
                                            "see Cylinder.simulate)",
                                            lambda x: 4 <= x <= 19)), None),
                     "tau_r": (optional(number("> 0 (inf: no radial growth)",
                                               lambda x: x > 0, allow_inf=True)), None),
                     "tau_theta": (optional(number("> 0 (inf: no hoop growth)",
                                                   lambda x: x > 0, allow_inf=True)), None),
                     "rtol": (optional(_RTOL), None)},
        "map": {"A": (numbers("a non-empty list of numbers > 0", lambda x: x > 0), None),
                "dtau": (numbers("a non-empty list of numbers > -1", lambda x: x > -1),
                         None),
                "processes": (integer("an integer >= 1", lambda x: x >= 1), 1),
                "tol": (number("in [1e-14, 1e-2]", lambda x: 1e-14 <= x <= 1e-2), 1e-8)},
        "output": {"fields": (field_names(CYLINDER_FIELDS), list(CYLINDER_FIELDS))},
    },
    "comparison": {
        "comparison": {"study": (choice("competition", "tip", "disc"), "competition"),
                       "quick": (boolean(), True),
                       "etas": (optional(numbers("a non-empty list of numbers in [0, 1)",
                                                 lambda x: 0 <= x < 1)), None),
                       "hs": (optional(numbers("a non-empty list of numbers > 0",
                                               lambda x: x > 0)), None),
                       "k": (optional(number(*_POS)), None),
                       "p_star": (optional(number(*_NONNEG)), None),
                       "eps_star": (optional(number(*_NONNEG)), None),
                       "half_length": (optional(number(*_POS)), None)},
    },
    "self-similar": {
        "self-similar": {"k": (numbers("a non-empty list of numbers > 0", lambda x: x > 0),
                               [1.0, 3.0, 5.0]),
                         "eta": (number("in [0, 1)", lambda x: 0 <= x < 1), 0.3),
                         "p_star": (number(), 0.15),
                         "eps_star": (number(*_NONNEG), 0.1),
                         "domain": (numbers("a list of 2 finite numbers [s_left, s_right]",
                                            length=2), [-20.0, 20.0]),
                         "tol": (number("in [1e-14, 1e-2)", lambda x: 1e-14 <= x < 1e-2),
                                 1e-8),
                         "kinematics": (choice("linear", "exact"), "linear"),
                         "growth": (choice("linear", "green"), "linear")},
    },
    "tip": {
        "tip": {"k": (numbers("a non-empty list of numbers > 0", lambda x: x > 0),
                      [0.1, 1.0, 10.0]),
                "eta": (number("in [0, 1)", lambda x: 0 <= x < 1), 0.5),
                "sigma": (number(*_POS), 1.0),
                "eps_star": (number(*_NONNEG), 0.1),
                "p_star": (number(), 0.095),
                "threshold": (choice("exact", "linear"), "exact"),
                "s_max": (number(*_POS), 8.0),
                "n_points": (integer("an integer >= 2", lambda x: x >= 2), 401),
                "tol": (number("in [1e-14, 1e-2)", lambda x: 1e-14 <= x < 1e-2), 1e-8)},
    },
    "sphere": {
        "sphere": {"A": (number(*_POS), 0.03),
                   "B": (number(*_POS), 0.1),
                   "pi_a": (number(*_NONNEG), 0.2),
                   "psi_a": (number(), 0.0),
                   "k_b": (number(">= 0", lambda x: x >= 0, allow_inf=True), 0.5),
                   "psi_ev": (number(), 0.0),
                   "alpha_star": (number(*_POS), 1.0),
                   "mu": (number(*_POS), 1.0),
                   "lam": (number(*_NONNEG), 1.0),
                   "D": (number(*_POS), 1.0),
                   "tau_r": (number("> 0 (inf: no radial growth)", lambda x: x > 0,
                                    allow_inf=True), 1.0),
                   "tau_theta": (number("> 0 (inf: no hoop growth)", lambda x: x > 0,
                                        allow_inf=True), 1.0),
                   "osmolytes": (choice("quasi-steady", "transient"), "quasi-steady"),
                   "N": (integer("an integer >= 4", lambda x: x >= 4), 24),
                   "initial": (choice("elastic", "uniform"), "elastic"),
                   "method": (choice("BDF", "Radau", "LSODA"), "BDF")},
        "run": {"t_end": (number(*_POS), 80.0),
                "n_output": (integer("an integer >= 2", lambda x: x >= 2), 81),
                "rtol": (_RTOL, 1e-6)},
        "output": {"fields": (field_names(SPHERE_FIELDS),
                              ["r", "p", "pi", "psi", "T_r", "T_theta"]),
                   "times": (optional(output_times()), None)},
    },
}
_OPTIONAL_TABLES = {("cylinder", "map")}

DEFAULT_SCENE = {
    "name": "default",
    "description": "chain of 400 cells with a stiffness step (eta = 0.3) at its middle, "
                   "L_h = 10 cells, bulk water supply k = 1 (the competition problem of "
                   "paper Sec. 3.2, discretely)",
    "chain": {"n": 400, "cell_length": 1.0},
    "parameters": {"E": 1.0, "eta": 0.3, "step_position": 0.5, "tau": 1.0, "eps_star": 0.0,
                   "lh_over_l": 10.0, "k": 1.0, "psi_star": 0.05, "pi": 0.0,
                   "growth": "linear"},
    "run": {"t_end": 3.0, "n_output": 61, "rtol": 1e-6, "strain0": 0.025},
}

BUILTIN_SCENES = {
    "default": DEFAULT_SCENE,
    "chain-division": {
        "name": "chain-division", "model": "network",
        "description": "chain of 20 dividing cells fed from the bulk (k = 1, psi* = 0.4): "
                       "the cell count grows, the mean cell length stays put",
        "network": {"kind": "chain", "n": 20},
        "parameters": {"kappa": 5.0, "k": 1.0, "psi_star": 0.4},
        "physics": {"division": True},
        "run": {"t_end": 4.0, "n_output": 9, "strain0": 0.1},
    },
    "lattice-rim": {
        "name": "lattice-rim", "model": "network",
        "description": "20 x 20 square lattice fed only through its rim (kappa_outer = 2, "
                       "psi_outer = 0.1), L_h ~ 2 cells: the rim grows, the core starves",
        "network": {"kind": "square", "nx": 20, "ny": 20},
        "parameters": {"kappa": 5.0, "eps_star": 0.02, "kappa_outer": 2.0,
                       "psi_outer": 0.1},
        "run": {"t_end": 2.0, "n_output": 11, "strain0": 0.03},
    },
    "voronoi": {
        "name": "voronoi", "model": "network",
        "description": "bounded Voronoi tissue of 150 cells (2 Lloyd iterations) with a "
                       "stiffness step at x = 6 and bulk supply: hydraulic competition in 2D",
        "network": {"kind": "voronoi", "n": 150, "box": [12.0, 12.0], "seed": 1,
                    "lloyd_iterations": 2},
        "parameters": {"E": {"type": "step", "axis": 0, "at": 6.0, "left": 1.0,
                             "right": 0.6},
                       "kappa": 10.0, "k": 1.0, "psi_star": 0.05},
        "run": {"t_end": 2.0, "n_output": 11, "strain0": 0.02},
    },
    "hex-gradient": {
        "name": "hex-gradient", "model": "network",
        "description": "16 x 16 hexagonal lattice, stiffness decaying exponentially along x, "
                       "random wall conductances, Green-strain growth",
        "network": {"kind": "hex", "nx": 16, "ny": 16},
        "parameters": {"E": {"type": "exponential", "axis": 0, "origin": 0.0, "base": 0.6,
                             "amplitude": 0.4, "length": 5.0},
                       "kappa": {"type": "random", "low": 2.0, "high": 6.0, "seed": 3},
                       "k": 1.0, "psi_star": 0.05},
        "physics": {"growth": "green"},
        "run": {"t_end": 1.0, "n_output": 6, "strain0": 0.02},
        "output": {"fields": ["pressure", "volume"]},
    },
    "rod-competition": {
        "name": "rod-competition", "model": "rod",
        "description": "continuum rod (Sec. 3.2) with a stiffness step f = 1 | 0.7 at S0 = 0, "
                       "k = 1, p* = 0.1, eps* = 0.1: the soft side loses water",
        "rod": {"domain": [-10.0, 10.0], "n_cells": 200},
        "parameters": {"stiffness": {"type": "step", "at": 0.0, "left": 1.0, "right": 0.7},
                       "k": 1.0, "p_star": 0.1, "eps_star": 0.1},
        "run": {"t_end": 3.0, "n_output": 11, "strain0": 0.1},
    },
    "cylinder-steady": {
        "name": "cylinder-steady", "model": "cylinder",
        "description": "steady growing stem (Sec. 4), A = 1, dtau = 0.5, p_a = 0.3, with a "
                       "small (A, dtau) map",
        "cylinder": {"A": 1.0, "dtau": 0.5, "p_a": 0.3},
        "map": {"A": [0.5, 1.0, 2.0, 4.0], "dtau": [0.0, 0.5, 1.0]},
    },
    "compare-competition": {
        "name": "compare-competition", "model": "comparison",
        "description": "discrete chain vs continuum on the competition problem (quick: "
                       "h = 1, 0.5, 0.25 L_h, eta = 0.3): errors and fitted orders",
        "comparison": {"study": "competition", "quick": True},
    },
    "compare-tip": {
        "name": "compare-tip", "model": "comparison",
        "description": "validity study, tip growth (Sec. 3.3): discrete chains vs the "
                       "continuum growth zone (quick: h = 1, 0.5, 0.25 L_h), errors in "
                       "Sigma, v_inf, p and fitted orders",
        "comparison": {"study": "tip", "quick": True},
    },
    "compare-disc": {
        "name": "compare-disc", "model": "comparison",
        "description": "validity study, 2D disc of cells fed at its rim vs the stem's "
                       "parabola (Sec. 4; quick: l/a = 1/4, 1/8, 1/16), errors and fitted "
                       "orders in l/a",
        "comparison": {"study": "disc", "quick": True},
    },
    "fig2-competition": {
        "name": "fig2-competition", "model": "self-similar",
        "description": "paper Fig. 2: steady hydraulic competition across a stiffness step "
                       "(eta = 0.3, p* = 0.15, eps* = 0.1) for k = 1, 3, 5, full solution "
                       "and first-order closed form (figure's values; full resolution, no "
                       "inset L_c(k) sweep)",
        "self-similar": {"k": [1.0, 3.0, 5.0], "eta": 0.3, "p_star": 0.15,
                         "eps_star": 0.1, "domain": [-20.0, 20.0]},
    },
    "fig3-tip-growth": {
        "name": "fig3-tip-growth", "model": "tip",
        "description": "paper Fig. 3: tip-like steady growth (eta = 0.5, sigma = 1, "
                       "eps* = 0.1, p* = 0.095) for k = 0.1, 1, 10, full and first order: "
                       "Sigma, v_inf and profiles (3 k instead of the inset's k sweep; "
                       "profiles on 401 points of [0, 8])",
        "tip": {"k": [0.1, 1.0, 10.0], "eta": 0.5, "sigma": 1.0, "eps_star": 0.1,
                "p_star": 0.095, "s_max": 8.0, "n_points": 401},
    },
    "fig5-cylinder-maps": {
        "name": "fig5-cylinder-maps", "model": "cylinder",
        "description": "paper Fig. 5: steady stem maps over A in [0.2, 8], dtau in [0, 4] "
                       "(p_a = 0.3, lam = mu = 1, alpha* = 1) on a 9 x 9 grid (the figure: "
                       "41 x 41), profiles of case 1 (A = 4, dtau = 0)",
        "cylinder": {"A": 4.0, "dtau": 0.0, "p_a": 0.3},
        "map": {"A": [0.2 + 0.975 * i for i in range(9)],
                "dtau": [0.5 * i for i in range(9)]},
    },
    "fig6-apparent-modulus": {
        "name": "fig6-apparent-modulus", "model": "cylinder",
        "description": "paper Fig. 6: apparent axial modulus M_z / M_z^0 of the residually "
                       "stressed stem over A in [0.2, 8], dtau in [0, 4] on a 9 x 9 grid "
                       "(the figure: 41 x 41; map/M_z_ratio), profiles of case 2 "
                       "(A = 1.5, dtau = 3)",
        "cylinder": {"A": 1.5, "dtau": 3.0, "p_a": 0.3},
        "map": {"A": [0.2 + 0.975 * i for i in range(9)],
                "dtau": [0.5 * i for i in range(9)]},
    },
    "fig7-dynamic-cylinder": {
        "name": "fig7-dynamic-cylinder", "model": "cylinder",
        "description": "paper Fig. 7: dynamic growth of the stem (A = 1, dtau = 1, "
                       "tau_r = tau_theta = 10), N = 12, t in [0, 30] (the figure script: "
                       "[0, 60]) at 301 output times",
        "cylinder": {"A": 1.0, "dtau": 1.0, "dynamic": True, "t_end": 30.0,
                     "n_output": 301, "N": 12, "tau_r": 10.0, "tau_theta": 10.0},
    },
    "fig8b-sphere": {
        "name": "fig8b-sphere", "model": "sphere",
        "description": "paper Fig. 8(b): growing hollow sphere fed from its inner face "
                       "(A = 0.03, B = 0.1, pi_a = 0.2, k_b = 0.5, psi_a = psi_ev = 0), "
                       "N = 12 cells and t in [0, 40] (the figure script: N = 24, [0, 80])",
        "sphere": {"A": 0.03, "B": 0.1, "pi_a": 0.2, "psi_a": 0.0, "k_b": 0.5,
                   "psi_ev": 0.0, "alpha_star": 1.0, "lam": 1.0, "D": 1.0, "N": 12},
        "run": {"t_end": 40.0, "n_output": 41},
    },
}


def _model_of(scene):
    model = scene.get("model", "chain")
    if model not in MODELS:
        raise SceneError("model", f"expected one of {', '.join(map(repr, MODELS))}, got "
                                  f"{model!r}")
    return model


def validate_scene(scene: dict, *, sweep_points=True) -> dict:
    """Check every key and value of ``scene``; return a completed copy (defaults filled in).

    Parameters
    ----------
    scene : dict
    sweep_points : bool
        Also validate every point of a ``[sweep]`` grid.

    Raises
    ------
    SceneError
        Naming the offending key (``table.key``) and what was expected.
    """
    if not isinstance(scene, dict):
        raise SceneError("scene", f"expected a table, got {type(scene).__name__}")
    model = _model_of(scene)
    schema = _SCHEMAS[model]
    out = {"name": DEFAULT_SCENE["name"] if model == "chain" else model, "model": model,
           "description": DEFAULT_SCENE["description"] if model == "chain" else ""}
    if model == "chain":  # the built-in default values of the chain scene
        base = copy.deepcopy(DEFAULT_SCENE)
    else:
        base = {}
    for table, keys in schema.items():
        if (model, table) in _OPTIONAL_TABLES and table not in scene:
            continue
        out[table] = {k: copy.deepcopy(d) for k, (_, d) in keys.items() if d is not None}
        out[table].update(base.get(table, {}))
    for key, value in scene.items():
        if key in ("name", "description", "source"):
            if not isinstance(value, str):
                _bad(key, "a string", value)
            out[key] = value
            continue
        if key in ("model", "sweep"):
            continue
        if key not in schema:
            raise SceneError(key, f"unknown table for model {model!r} (expected one of "
                                  f"{sorted(schema) + ['sweep']})")
        if not isinstance(value, dict):
            raise SceneError(key, f"expected a table, got {value!r}")
        for sub, v in value.items():
            spec = schema[key].get(sub)
            if spec is None:
                raise SceneError(f"{key}.{sub}", f"unknown key (expected one of "
                                                 f"{sorted(schema[key])})")
            out[key][sub] = spec[0](f"{key}.{sub}", v)
    _cross_checks(model, scene, out)
    if "sweep" in scene:
        out["sweep"] = _validate_sweep(scene["sweep"], out)
        if sweep_points:
            expand_sweep(out)
    return out


def _cross_checks(model, given, out):
    """Checks that involve more than one key."""
    run = out.get("run")
    times = (out.get("output") or {}).get("times")
    if isinstance(times, list) and run and times[-1] > run["t_end"]:
        raise SceneError("output.times", f"expected times in [0, run.t_end = "
                                         f"{run['t_end']}], got {times[-1]}")
    if model == "chain":
        if out["physics"]["osmolytes"] == "conserved" and out["parameters"]["pi"] <= 0:
            raise SceneError("parameters.pi", "expected > 0 with physics.osmolytes = "
                                              "'conserved'")
    if model == "network":
        net = out["network"]
        kind = net["kind"]
        for sub in given.get("network", {}):
            if sub != "kind" and sub not in _KIND_KEYS[kind]:
                raise SceneError(f"network.{sub}", f"not used by kind {kind!r} (its keys: "
                                                   f"{', '.join(('kind',) + _KIND_KEYS[kind])})")
        out["network"] = {k: v for k, v in net.items()  # the completed table: its keys only
                          if k == "kind" or k in _KIND_KEYS[kind]}
        if out["physics"]["division"] and (kind != "chain" or net["periodic"]):
            raise SceneError("physics.division", "expected false unless network.kind = "
                                                 "'chain' (division is implemented for open "
                                                 "chains only)")
        dim = {"chain": 1, "cubic": 3}.get(kind, 2)
        for sub, v in out["parameters"].items():
            if isinstance(v, dict) and v.get("axis", 0) >= dim:
                raise SceneError(f"parameters.{sub}.axis", f"expected an axis < {dim} (the "
                                                           f"{kind} network is {dim}-D), got "
                                                           f"{v['axis']}")
        if out["physics"]["osmolytes"] == "conserved":
            pi = out["parameters"]["pi"]
            if _is_number(pi) and pi <= 0:
                raise SceneError("parameters.pi", "expected > 0 with physics.osmolytes = "
                                                  "'conserved'")
    if model == "rod":
        a, b = out["rod"]["domain"]
        if not b > a:
            raise SceneError("rod.domain", f"expected S0_min < S0_max, got {[a, b]}")
    if model == "cylinder":
        c = out["cylinder"]
        if not c["dynamic"]:
            for sub in _CYLINDER_DYNAMIC_KEYS:
                if sub in c:
                    raise SceneError(f"cylinder.{sub}", "used only with cylinder.dynamic = "
                                                        "true (the steady stem has no time)")
        else:
            if "map" in out:
                raise SceneError("map", "expected no [map] with cylinder.dynamic = true (the "
                                        "map is of steady solutions)")
            for sub, default in (("t_end", 30.0), ("N", 12), ("tau_r", 10.0),
                                 ("tau_theta", 10.0), ("rtol", 1e-6)):
                c.setdefault(sub, default)
            step = CYLINDER_MAX_OUTPUT_STEP
            fewest = _cylinder_output_count({"t_end": c["t_end"]})
            if "n_output" in c and c["t_end"] / (c["n_output"] - 1) > step * (1 + 1e-9):
                raise SceneError("cylinder.n_output", f"expected output times at most {step} "
                                                      f"apart (n_output >= {fewest} for t_end "
                                                      f"= {c['t_end']}): coarser output times "
                                                      "broke the water balance of "
                                                      "Cylinder.simulate, measured")
    if model == "cylinder" and "map" in out:
        for sub in ("A", "dtau"):
            if sub not in out["map"]:
                raise SceneError(f"map.{sub}", "missing (a [map] needs the lists A and dtau)")
    if model == "self-similar":
        c = out["self-similar"]
        a, b = c["domain"]
        if not a < 0.0 < b:
            raise SceneError("self-similar.domain", f"expected s_left < 0 < s_right (the step "
                                                    f"sits at s = 0), got {[a, b]}")
        if c["p_star"] < c["eps_star"]:
            raise SceneError("self-similar.p_star", f"expected >= self-similar.eps_star "
                                                    f"({c['eps_star']}): the asymptotic "
                                                    f"solution needs p* >= eps*, got "
                                                    f"{c['p_star']}")
    if model == "tip":
        c = out["tip"]
        if not c["p_star"] < c["eps_star"]:
            raise SceneError("tip.p_star", f"expected < tip.eps_star ({c['eps_star']}): with "
                                           f"p* >= eps* there is no finite growth zone "
                                           f"(Sec. 3.3), got {c['p_star']}")
    if model == "sphere":
        s = out["sphere"]
        if not s["B"] > s["A"]:
            raise SceneError("sphere.B", f"expected > sphere.A ({s['A']}): the outer radius "
                                         f"exceeds the inner one, got {s['B']}")
    if model == "comparison":
        c = out["comparison"]
        if c.get("p_star") is not None and c.get("eps_star") is not None \
                and c["p_star"] < c["eps_star"]:
            raise SceneError("comparison.p_star", f"expected >= comparison.eps_star "
                                                  f"({c['eps_star']}), got {c['p_star']}")


def _cylinder_output_count(c):
    """The number of uniform output times on ``[0, t_end]`` of a dynamic ``[cylinder]``
    table: its ``n_output``, else the fewest at most ``CYLINDER_MAX_OUTPUT_STEP`` apart.

    The default is derived here, not stored in the completed scene, so that each point of a
    sweep over ``cylinder.t_end`` gets its own.
    """
    if c.get("n_output") is not None:
        return c["n_output"]
    return int(math.ceil(c["t_end"] / CYLINDER_MAX_OUTPUT_STEP - 1e-9)) + 1


def _validate_sweep(sweep, scene) -> dict:
    """``[sweep]`` maps ``"table.key"`` to a non-empty list of values (a Cartesian grid).

    Every model but ``comparison`` can be swept (a validity study is its own sweep: it runs
    its own grid of resolutions and parameters). Refused combinations, each naming the swept
    key: ``self-similar.k`` and ``tip.k`` (the model's own list of ``k``: give all values
    there, every point then solves each of them), ``cylinder.dynamic`` (the points of one
    sweep are all steady or all dynamic: their results have different layouts) and, for a
    steady cylinder, the dynamic keys (used only with ``cylinder.dynamic = true``).

    Parameters
    ----------
    sweep : dict
        The ``[sweep]`` table as given.
    scene : dict
        The completed scene (without its sweep) whose keys are swept.
    """
    model = scene["model"]
    if model == "comparison":
        raise SceneError("sweep", "not available for model 'comparison' (a validity study "
                                  "is its own sweep)")
    schema = _SCHEMAS[model]
    if not isinstance(sweep, dict) or not sweep:
        raise SceneError("sweep", "expected a table of 'table.key' = [values, ...]")
    out = {}
    for name, values in sweep.items():
        table, _, sub = name.partition(".")
        if table not in schema or sub not in schema[table]:
            raise SceneError(f"sweep.{name}", f"unknown scene key (expected 'table.key' with "
                                              f"table in {sorted(schema)})")
        if not isinstance(values, list) or not values:
            raise SceneError(f"sweep.{name}", "expected a non-empty list of values")
        if model in ("self-similar", "tip") and name == f"{model}.k":
            raise SceneError(f"sweep.{name}", f"not available: {model}.k is the model's own "
                                              f"list of k (put every value there; each point "
                                              f"of the sweep solves all of them)")
        if model == "cylinder" and sub == "dynamic":
            raise SceneError(f"sweep.{name}", "not available: the points of a sweep are all "
                                              "steady or all dynamic (set cylinder.dynamic in "
                                              "the scene)")
        if model == "cylinder" and sub in _CYLINDER_DYNAMIC_KEYS \
                and not scene["cylinder"]["dynamic"]:
            raise SceneError(f"sweep.{name}", "used only with cylinder.dynamic = true (the "
                                              "steady stem has no time)")
        out[name] = list(values)
    return out


def expand_sweep(scene: dict) -> list:
    """The validated point scenes of a sweep, in row-major order of the ``[sweep]`` keys.

    Every point is validated before any runs, so a bad value is refused up front (with the
    key named); the returned scenes carry no ``sweep`` table.
    """
    import itertools

    grid = scene.get("sweep") or {}
    base = {k: v for k, v in scene.items() if k != "sweep"}
    points = []
    for combo in itertools.product(*grid.values()):
        point = copy.deepcopy(base)
        for name, value in zip(grid, combo):
            table, _, sub = name.partition(".")
            point.setdefault(table, {})[sub] = value
        try:
            points.append(validate_scene(point))
        except SceneError as exc:
            raise SceneError(f"sweep.{exc.key}", f"point {dict(zip(grid, combo))}: "
                                                 f"{exc.message}") from exc
    return points


# ------------------------------------------------------------------------------------------
# reading scenes, with the line of every key
# ------------------------------------------------------------------------------------------

_BARE = r'(?:"[^"]*"|\'[^\']*\'|[A-Za-z0-9_\-]+)'
_DOTTED = rf"{_BARE}(?:\s*\.\s*{_BARE})*"


def _split_dotted(text):
    return [p.strip().strip("\"'") for p in re.findall(_BARE, text)]


def key_lines(text: str) -> dict:
    """Map every ``table.key`` of a TOML text (and of its inline tables) to its line number."""
    lines, table = {}, []
    for no, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        m = re.match(rf"^\[\[?\s*({_DOTTED})\s*\]\]?", s)
        if m:
            table = _split_dotted(m.group(1))
            lines.setdefault(".".join(table), no)
            continue
        m = re.match(rf"^({_DOTTED})\s*=", s)
        if m:
            full = ".".join(table + _split_dotted(m.group(1)))
            lines.setdefault(full, no)
            rest = s[m.end():]
            if rest.lstrip().startswith("{"):
                for sub in re.findall(r"([A-Za-z0-9_\-]+)\s*=", rest):
                    lines.setdefault(f"{full}.{sub}", no)
    return lines


def line_of(key: str, lines: dict):
    """The line of ``key`` (or of its closest enclosing key or table) in ``lines``."""
    key = re.sub(r"\[\d+\]$", "", key)
    if key.startswith("sweep.") and key not in lines:  # a bad point: the swept key's line
        parts = key[len("sweep."):]
        for candidate in (f"sweep.{parts}", parts):
            if candidate in lines:
                return lines[candidate]
    while key:
        if key in lines:
            return lines[key]
        key = key.rpartition(".")[0]
    return None


def load_scene(source) -> dict:
    """A validated scene from a dict, a built-in name or a TOML file path.

    Errors of a file name the key's line (``SceneError.line``).
    """
    import tomllib

    if isinstance(source, dict):
        return validate_scene(source)
    source = os.fspath(source)
    if source in BUILTIN_SCENES:
        return validate_scene(BUILTIN_SCENES[source])
    if not os.path.exists(source):
        raise SceneError("scene", f"{source!r} is neither a built-in scene "
                                  f"({', '.join(BUILTIN_SCENES)}) nor an existing file")
    with open(source, "rb") as fh:
        raw = fh.read()
    text = raw.decode("utf-8", errors="replace")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        raise SceneError("scene", f"{source} is not valid TOML ({exc})",
                         int(m.group(1)) if m else None) from exc
    try:
        scene = validate_scene(data)
        prepare(scene)  # per-cell values and model constructors: everything before any work
    except SceneError as exc:
        raise SceneError(exc.key, exc.message, line_of(exc.key, key_lines(text))) from exc
    scene["source"] = os.path.abspath(source)
    return scene


# ------------------------------------------------------------------------------------------
# building the model objects
# ------------------------------------------------------------------------------------------

def _coordinate(positions, axis):
    pos = np.asarray(positions, dtype=float)
    return pos if pos.ndim == 1 else pos[:, axis]


def make_field(spec):
    """A callable of positions ``(n, dim)`` (or material coordinates ``(n,)``) from a field
    table (see the module docstring); a number or a list passes through as an array."""
    if not isinstance(spec, dict):
        return np.asarray(spec, dtype=float) if isinstance(spec, list) else spec
    kind = spec["type"]
    if kind == "step":
        def f(pos):
            return np.where(_coordinate(pos, spec["axis"]) < spec["at"], spec["left"],
                            spec["right"])
        f.interfaces = (spec["at"],)
    elif kind == "exponential":
        def f(pos):
            x = _coordinate(pos, spec["axis"])
            return spec["base"] + spec["amplitude"] * np.exp(-(x - spec["origin"])
                                                             / spec["length"])
    else:
        def f(pos):
            n = np.asarray(pos).shape[0]
            return np.random.default_rng(spec["seed"]).uniform(spec["low"], spec["high"], n)
    f.spec = spec
    return f


_PHYSICS_KEYS = {"growth", "osmolytes", "division"}


def _model_error(exc, table="parameters"):
    """A model constructor's ``ValueError("name: ...")`` as a SceneError on ``table.name``."""
    name, _, message = str(exc).partition(": ")
    if name in _PHYSICS_KEYS:
        table = "physics"
    if name in ("strain0", "rtol"):
        table = "run"
    if name == "t_eval":
        return SceneError("output.times", message)
    return SceneError(f"{table}.{name}" if message else table, message or str(exc))


def build_network(scene: dict):
    """The :class:`cellnet.CellNetwork` of a validated network (or chain) scene."""
    from . import network as nw

    if scene["model"] == "chain":
        c = scene["chain"]
        return nw.chain(c["n"], c["cell_length"])
    n = scene["network"]
    kind = n["kind"]
    if kind == "square":
        return nw.square_lattice(n["nx"], n["ny"], n["spacing"], periodic=n["periodic"])
    if kind == "hex":
        return nw.hex_lattice(n["nx"], n["ny"], n["spacing"], periodic=n["periodic"])
    if kind == "cubic":
        return nw.cubic_lattice(n["nx"], n["ny"], n["nz"], n["spacing"],
                                periodic=n["periodic"])
    if kind == "voronoi":
        return nw.voronoi_tissue(n["n"], box=tuple(n["box"]), seed=n["seed"],
                                 lloyd_iterations=n["lloyd_iterations"],
                                 periodic=n["periodic"])
    return nw.chain(n["n"], n["spacing"], periodic=n["periodic"])


def build_tissue(scene: dict):
    """The :class:`cellnet.Tissue` of a validated chain or network scene."""
    from .tissue import Tissue

    net = build_network(scene)
    p = scene["parameters"]
    if scene["model"] == "chain":
        c, phys = scene["chain"], scene.get("physics", {})
        l = c["cell_length"]
        x = net.position[:, 0]
        x_step = p["step_position"] * c["n"] * l
        E = np.where(x < x_step, p["E"], p["E"] * (1.0 - p["eta"]))
        kappa = (p["lh_over_l"] * l) ** 2 / (l * p["E"] * p["tau"])
        return Tissue(net, E=E, tau=p["tau"], eps_star=p["eps_star"], kappa=kappa, k=p["k"],
                      psi_star=p["psi_star"], pi=p["pi"], growth=p["growth"],
                      osmolytes=phys.get("osmolytes", "fixed"),
                      division=phys.get("division", False))
    phys = scene["physics"]
    try:
        return Tissue(net, **{k: make_field(v) for k, v in p.items()},
                      growth=phys["growth"], osmolytes=phys["osmolytes"],
                      division=phys["division"])
    except ValueError as exc:
        raise _model_error(exc) from exc


def _boundary(spec):
    if spec == "no-flux":
        return "no-flux"
    if spec["type"] == "dirichlet":
        return ("dirichlet", spec["psi"])
    return ("robin", spec["coefficient"], spec["psi"])


def build_rod(scene: dict):
    """The :class:`continuum.Rod` of a validated rod scene."""
    from continuum.rod import Rod  # lazy: only rod scenes load the continuum layer

    r, p = scene["rod"], scene["parameters"]
    try:
        return Rod(domain=tuple(r["domain"]), n_cells=r["n_cells"],
                   stiffness=make_field(p["stiffness"]),
                   permeability=make_field(p["permeability"]), k=make_field(p["k"]),
                   p_star=make_field(p["p_star"]), eps_star=make_field(p["eps_star"]),
                   growth=r["growth"], hydraulics=r["hydraulics"],
                   left=_boundary(r["left"]), right=_boundary(r["right"]))
    except ValueError as exc:
        name = str(exc).partition(":")[0]
        table = "rod" if name in ("domain", "n_cells", "left", "right", "faces",
                                  "reference") else "parameters"
        raise _model_error(exc, table) from exc


def build_cylinder(scene: dict):
    """The :class:`continuum.Cylinder` of a validated cylinder scene."""
    from continuum.cylinder import Cylinder

    c = scene["cylinder"]
    growth = {k: c[k] for k in ("tau_r", "tau_theta") if k in c}
    try:
        return Cylinder(c["A"], c["dtau"], p_a=c["p_a"], mu=c["mu"], lam=c["lam"],
                        alpha_star=c["alpha_star"], xi_f=c["xi_f"], **growth)
    except ValueError as exc:
        raise _model_error(exc, "cylinder") from exc


def build_sphere(scene: dict):
    """The :class:`continuum.Sphere` of a validated sphere scene."""
    from continuum.sphere import Sphere

    c = {k: v for k, v in scene["sphere"].items() if k not in ("N", "initial", "method")}
    try:
        return Sphere(c.pop("A"), c.pop("B"), **c)
    except ValueError as exc:
        raise _model_error(exc, "sphere") from exc


def prepare(scene: dict):
    """Build the model object of a validated scene (Tissue, Rod, Cylinder, or None).

    This is the last part of validation: per-cell list lengths and field values are checked
    here, and the constructors' own checks become :class:`SceneError` on the scene key.
    """
    model = scene["model"]
    if model in ("chain", "network"):
        return build_tissue(scene)
    if model == "rod":
        return build_rod(scene)
    if model == "cylinder":
        return build_cylinder(scene)
    if model == "sphere":
        return build_sphere(scene)
    return None


def output_times_of(scene: dict) -> np.ndarray:
    """The output times of a scene: ``[output] times`` (a count or a list), else
    ``run.n_output`` uniform times on ``[0, run.t_end]``."""
    r = scene["run"]
    times = (scene.get("output") or {}).get("times")
    if times is None:
        times = r["n_output"]
    if isinstance(times, int):
        return np.linspace(0.0, r["t_end"], times)
    return np.asarray(times, dtype=float)


# ------------------------------------------------------------------------------------------
# summaries
# ------------------------------------------------------------------------------------------

def summarise(scene: dict, tissue, result) -> dict:
    """Cells per ``L_h``, pressure drop across the step and transition length of a chain run.

    Definitions (see :doc:`/theory/errata`): ``Delta p`` is the difference of the plateau pressures far
    left and far right of the step (means over the outer quarters of each side); the
    transition length is ``L_c = -Delta p / (2 p'(0))`` with ``p'(0)`` the pressure gradient
    across the step (cell-centre difference of the two cells beside it), a length.
    """
    p = scene["parameters"]
    pressure = np.asarray(result.pressure[-1])
    V = np.asarray(result.volume[-1])
    n = pressure.size
    centres = np.cumsum(V) - 0.5 * V  # current cell centres (unit cross-section)
    i_step = int(np.argmax(tissue.E < p["E"]))  # first softened cell
    left = pressure[: max(i_step // 4, 1)]
    right = pressure[n - max((n - i_step) // 4, 1):]
    delta_p = float(left.mean() - right.mean())
    slope = (pressure[i_step] - pressure[i_step - 1]) / (centres[i_step] - centres[i_step - 1])
    l_now = float(V.mean())
    K = float(tissue.kappa.mean()) * l_now
    L_h = float(np.sqrt(K * p["E"] * p["tau"]))
    L_c = float(-delta_p / (2.0 * slope)) if slope != 0 else float("inf")
    return {"cells_per_L_h": L_h / l_now, "L_h": L_h, "pressure_drop": delta_p,
            "transition_length": L_c, "transition_length_cells": L_c / l_now,
            "transition_length_over_L_h": L_c / L_h, "t_end": float(result.t[-1]),
            "n_cells": int(n)}


def summarise_network(tissue, result) -> dict:
    """Scalars of a network run at its last output time."""
    if len(result.t) == 0:
        return {"t_end": float("nan"), "n_cells": int(tissue.network.n_cells)}
    p = np.asarray(result.pressure[-1])
    V = np.asarray(result.volume[-1])
    V0 = np.asarray(result.volume[0])
    return {"t_end": float(result.t[-1]), "n_cells": int(p.size),
            "mean_pressure": float(p.mean()), "min_pressure": float(p.min()),
            "max_pressure": float(p.max()), "volume_ratio": float(V.sum() / V0.sum()),
            "divisions": int(result.stats.get("divisions", 0)),
            "water_balance_error": float(result.stats.get("water_balance_error", 0.0))}


# ------------------------------------------------------------------------------------------
# running a scene
# ------------------------------------------------------------------------------------------

@dataclass
class Outcome:
    """What :func:`compute` returns: the raw result, the summary and how to store it."""

    model: str
    ok: bool
    message: str
    summary: dict
    result: object = None
    tissue: object = None
    extra: dict = field(default_factory=dict)


def _checkpoint_time(path):
    import h5py

    with h5py.File(path, "r") as f:
        return float(json.loads(f.attrs["checkpoint"])["t"])


def simulated_time(scene: dict):
    """The end of the simulated time span of a scene's run (for a progress line), or None
    for the models without one (steady solutions, validity studies)."""
    if scene["model"] in ("chain", "network", "rod", "sphere"):
        return scene["run"]["t_end"]
    if scene["model"] == "cylinder" and scene["cylinder"]["dynamic"]:
        return scene["cylinder"]["t_end"]
    return None


def compute(scene: dict, *, prepared=None, checkpoint=None, checkpoint_steps=100,
            restart=None, progress=None, out_dir=None) -> Outcome:
    """Run a validated scene; nothing is written except checkpoints (and, for a comparison,
    its tables and figures in ``out_dir``).

    Parameters
    ----------
    prepared : object, optional
        The result of :func:`prepare` (built again when omitted).
    checkpoint, checkpoint_steps, restart
        Passed to :meth:`cellnet.Tissue.simulate` (chain and network models).
    progress : callable, optional
        ``progress(t)`` with the simulated time: chain and network runs at each checkpoint
        (so only with ``checkpoint``); dynamic rod, dynamic cylinder and sphere runs as
        their ``simulate`` methods report it (``progress`` of :meth:`continuum.Rod.simulate`,
        :meth:`continuum.Cylinder.simulate`, :meth:`continuum.Sphere.simulate`). The result
        is the same with and without it. Steady models take none.
    """
    model = scene["model"]
    if prepared is None:
        prepared = prepare(scene)
    if model in ("chain", "network"):
        return _compute_tissue(scene, prepared, checkpoint, checkpoint_steps, restart,
                               progress)
    if model == "rod":
        return _compute_rod(scene, prepared, progress)
    if model == "cylinder":
        if scene["cylinder"]["dynamic"]:
            return _compute_cylinder_dynamic(scene, prepared, progress)
        return _compute_cylinder(scene, prepared)
    if model == "self-similar":
        return _compute_self_similar(scene)
    if model == "tip":
        return _compute_tip(scene)
    if model == "sphere":
        return _compute_sphere(scene, prepared, progress)
    return _compute_comparison(scene, out_dir or ".")


def _compute_tissue(scene, tissue, checkpoint, checkpoint_steps, restart, progress):
    from .tissue import IntegrationError

    r = scene["run"]
    kwargs = dict(strain0=r["strain0"], t_eval=output_times_of(scene), rtol=r["rtol"])
    if checkpoint is not None:
        kwargs.update(checkpoint=checkpoint, checkpoint_steps=checkpoint_steps)
        if progress is not None:
            kwargs["on_checkpoint"] = lambda path: progress(_checkpoint_time(path))
    ok, message = True, "reached the end of t_span"
    try:
        result = tissue.simulate((0.0, r["t_end"]), restart=restart, **kwargs)
    except IntegrationError as exc:
        result, ok, message = exc.partial, False, str(exc)
    except ValueError as exc:
        if str(exc).startswith("restart"):
            raise SceneError("restart", str(exc).partition(": ")[2]) from exc
        raise _model_error(exc) from exc
    division = bool(tissue.division)
    if scene["model"] == "chain" and not division and len(result.t):
        summary = summarise(scene, tissue, result)
    else:
        summary = summarise_network(tissue, result)
    return Outcome(scene["model"], ok, message, summary, result, tissue)


def _compute_rod(scene, rod, progress):
    from continuum.rod import RodIntegrationError

    r = scene["run"]
    ok, message = True, "reached the end of t_span"
    try:
        res = rod.simulate((0.0, r["t_end"]), strain0=r["strain0"], rtol=r["rtol"],
                           t_eval=output_times_of(scene), method=r["method"],
                           progress=progress)
    except RodIntegrationError as exc:
        res, ok, message = exc.partial, False, str(exc)
    summary = {"t_end": float(res.t[-1]) if res is not None and len(res.t) else float("nan")}
    if res is not None and len(res.t):
        p = res.p[-1]
        summary.update(length=float(res.length[-1]), length0=float(res.length[0]),
                       min_pressure=float(p.min()), max_pressure=float(p.max()),
                       pressure_left=float(p[0]), pressure_right=float(p[-1]),
                       water_balance_error=float(res.stats.get("water_balance_error", 0)))
    return Outcome("rod", ok, message, summary, res)


def _compute_cylinder(scene, cyl):
    c = scene["cylinder"]
    try:
        st = cyl.steady(tol=c["tol"], n_points=c["n_points"])
    except (RuntimeError, ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
        return Outcome("cylinder", False, f"steady solve failed: {exc}", {}, None)
    summary = {name: float(getattr(st, name)) for name in
               ("zeta_dot", "a", "mean_pressure", "central_pressure", "M_z", "M_z0")}
    summary["delta_T_z"] = float(st.delta_T_z)
    extra = {}
    if "map" in scene:
        from continuum.cylinder import steady_map

        m = scene["map"]
        cmap = steady_map(m["A"], m["dtau"], processes=m["processes"], tol=m["tol"],
                          p_a=c["p_a"], mu=c["mu"], lam=c["lam"],
                          alpha_star=c["alpha_star"], xi_f=c["xi_f"])
        extra["map"] = cmap
        summary["map_failed_points"] = len(cmap.messages)
    return Outcome("cylinder", True, "steady solution found", summary, st, extra=extra)


def _caught(fn):
    """``fn()`` with its RuntimeWarnings caught: (value, list of warning texts)."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        value = fn()
    return value, [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]


_SOLVE_ERRORS = (RuntimeError, ValueError, FloatingPointError, np.linalg.LinAlgError)


def _compute_cylinder_dynamic(scene, cyl, progress):
    c = scene["cylinder"]
    times = np.linspace(0.0, c["t_end"], _cylinder_output_count(c))
    try:
        res, warned = _caught(lambda: cyl.simulate((0.0, c["t_end"]), N=c["N"], t_eval=times,
                                                   rtol=c["rtol"], progress=progress))
    except _SOLVE_ERRORS as exc:
        return Outcome("cylinder", False, f"dynamic run failed: {exc}", {}, None)
    ok = len(res.t) == len(times) and not warned
    message = "; ".join(warned) or ("reached the end of t_span" if ok else
                                    str(res.stats.get("message", "stopped early")))
    summary = {"t_end": float(res.t[-1]), "a0": float(res.a[0]), "a": float(res.a[-1]),
               "zeta_dot": float(res.zeta_dot[-1]), "zeta": float(res.zeta[-1]),
               "mean_pressure": float(res.mean_pressure[-1]),
               "central_pressure": float(res.central_pressure[-1]),
               "water_balance_error": float(res.stats.get("water_balance_error", np.nan))}
    return Outcome("cylinder", ok, message, summary, res, extra={"dynamic": True})


def _compute_self_similar(scene):
    from continuum.asymptotics import competition_asymptotic
    from continuum.rod import step_stiffness
    from continuum.steady import self_similar

    c = scene["self-similar"]
    par = dict(p_star=c["p_star"], eps_star=c["eps_star"])
    runs, summary, notes = [], {}, []
    for k in c["k"]:
        try:
            full, warned = _caught(lambda: self_similar(
                step_stiffness(c["eta"]), k=k, domain=tuple(c["domain"]), tol=c["tol"],
                kinematics=c["kinematics"], growth=c["growth"], **par))
            p_asym = competition_asymptotic(full.s, eta=c["eta"], k=k, **par)
        except _SOLVE_ERRORS as exc:
            return Outcome("self-similar", False, f"k = {k:g}: {exc}", summary, runs)
        notes += [f"k = {k:g}: {w}" for w in warned]
        if not full.success:
            notes.append(f"k = {k:g}: {full.message}")
        runs.append((k, full, np.asarray(p_asym, dtype=float)))
        inner = np.abs(full.s) <= 6.0
        summary[f"k={k:g}:pressure_drop"] = float(full.p[0] - full.p[-1])
        summary[f"k={k:g}:max_abs_p_minus_asymptotic"] = float(
            np.max(np.abs(full.p[inner] - p_asym[inner])))
        summary[f"k={k:g}:residual"] = float(max(full.residual.values()))
    ok = not notes
    return Outcome("self-similar", ok, "; ".join(notes) or "steady solutions found", summary,
                   runs)


def _compute_tip(scene):
    from continuum.steady import tip_growth

    c = scene["tip"]
    par = dict(eta=c["eta"], sigma=c["sigma"], eps_star=c["eps_star"], p_star=c["p_star"],
               threshold=c["threshold"])
    s = np.linspace(0.0, c["s_max"], c["n_points"])
    runs, summary, notes = [], {}, []
    for k in c["k"]:
        try:
            asym = tip_growth(k=k, s=s, **par)
            full, warned = _caught(lambda: tip_growth(k=k, method="full", tol=c["tol"],
                                                      **par))
        except _SOLVE_ERRORS as exc:
            return Outcome("tip", False, f"k = {k:g}: {exc}", summary, runs)
        notes += [f"k = {k:g}: {w}" for w in warned]
        if not full.success:
            notes.append(f"k = {k:g}: {full.message}")
        runs.append((k, full, asym))
        for name, sol in (("full", full), ("asymptotic", asym)):
            summary[f"k={k:g}:Sigma_{name}"] = float(sol.Sigma)
            summary[f"k={k:g}:v_inf_{name}"] = float(sol.v_inf)
    ok = not notes
    return Outcome("tip", ok, "; ".join(notes) or "tip solutions found", summary, runs)


def _compute_sphere(scene, sph, progress):
    c, r = scene["sphere"], scene["run"]
    times = output_times_of(scene)
    try:
        res, warned = _caught(lambda: sph.simulate((0.0, r["t_end"]), t_eval=times,
                                                   rtol=r["rtol"], N=c["N"],
                                                   initial=c["initial"], method=c["method"],
                                                   progress=progress))
    except _SOLVE_ERRORS as exc:
        return Outcome("sphere", False, f"sphere run failed: {exc}", {}, None)
    ok = len(res.t) == len(times) and not warned
    message = "; ".join(warned) or ("reached the end of t_span" if ok else "stopped early")
    summary = {"t_end": float(res.t[-1]), "outer_radius0": float(res.outer_radius[0]),
               "outer_radius": float(res.outer_radius[-1]),
               "inner_radius": float(res.inner_radius[-1]),
               "outer_pressure0": float(res.p[0, -1]), "outer_pressure": float(res.p[-1, -1]),
               "water_balance_error": float(res.water_balance_error()),
               "osmolyte_balance_error": float(res.osmolyte_balance_error())}
    return Outcome("sphere", ok, message, summary, res)


def _compute_comparison(scene, out_dir):
    from homogenisation.compare import run_validity_study  # lazy: optional layer

    c = dict(scene["comparison"])
    study, quick = c.pop("study"), c.pop("quick")
    params = {k: v for k, v in c.items() if v is not None}
    report = run_validity_study(study, out_dir=out_dir, quick=quick, **params)
    summary = {}
    for row in report["orders"]:
        label = ",".join(f"{key}={row[key]}" for key in ("eta", "rim")
                         if row.get(key) is not None)
        for k, v in row.items():
            if k.startswith("order_") and isinstance(v, (int, float)):
                summary[f"{label}:{k}" if label else k] = float(v)
    return Outcome("comparison", True, "study finished", summary, report)


def save_outcome(path, scene: dict, outcome: Outcome):
    """Write an :class:`Outcome` to one HDF5 file (atomically), storing only the requested
    fields at the requested times."""
    from . import storage

    stored = dict(scene, summary=outcome.summary)
    if outcome.model in ("chain", "network"):
        return storage.save_result(path, outcome.result, network=outcome.tissue.network,
                                   scene=stored, fields=scene["output"]["fields"],
                                   model=outcome.model)
    datasets, groups = {}, {}
    if outcome.model == "rod":
        res = outcome.result
        if res is not None:
            datasets["t"] = (res.t, "tau", "output time", True)
            datasets["S0"] = (res.S0, "L_h", "material cell centres", False)
            datasets["faces0"] = (res.faces0, "L_h", "material cell faces", False)
            desc = {"p": ("E0", "pressure p"), "eps": ("1", "elastic strain l/g - 1"),
                    "s": ("L_h", "current cell-centre positions"),
                    "v": ("L_h/tau", "velocity of the cell centres")}
            for name in scene["output"]["fields"]:
                datasets[name] = (getattr(res, name), *desc[name], True)
    elif outcome.model == "cylinder" and outcome.extra.get("dynamic"):
        res = outcome.result
        if res is not None:
            _dynamic_cylinder_datasets(datasets, res, scene["output"]["fields"])
            groups["scalars"] = dict(outcome.summary)
    elif outcome.model == "self-similar":
        _self_similar_datasets(datasets, outcome.result)
    elif outcome.model == "tip":
        _tip_datasets(datasets, outcome.result)
    elif outcome.model == "sphere":
        if outcome.result is not None:
            _sphere_datasets(datasets, outcome.result, scene["output"]["fields"])
            groups["scalars"] = dict(outcome.summary)
    elif outcome.model == "cylinder":
        st = outcome.result
        if st is not None:
            desc = {"R": ("L_h", "material radius, axis to surface"),
                    "r": ("L_h", "current radius"), "p": ("mu", "turgor pressure"),
                    "t_r": ("mu", "radial partial stress"),
                    "t_theta": ("mu", "hoop partial stress"),
                    "t_z": ("mu", "axial partial stress"),
                    "T_z": ("mu", "total axial stress t_z - p")}
            for name in scene["output"]["fields"]:
                datasets[name] = (getattr(st, name), *desc[name], False)
            groups["scalars"] = {k: v for k, v in outcome.summary.items()
                                 if k != "map_failed_points"}
        cmap = outcome.extra.get("map")
        if cmap is not None:
            datasets["map/A_values"] = (cmap.A_values, "L_h", "reference radii", False)
            datasets["map/dtau_values"] = (cmap.dtau_values, "tau0", "axial growth-time "
                                                                     "increments", False)
            for name in ("delta_T_z", "zeta_dot", "mean_pressure", "central_pressure",
                         "M_z_ratio", "a", "inequality"):
                datasets[f"map/{name}"] = (getattr(cmap, name), "", f"{name} over (dtau, A)",
                                           False)
    else:
        report = outcome.result
        for group, rows in (("table", report["rows"]), ("orders", report["orders"])):
            for col in rows[0] if rows else []:
                values = [row.get(col) for row in rows]
                if all(isinstance(v, (int, float, np.number)) or v is None for v in values):
                    data = np.array([np.nan if v is None else v for v in values], dtype=float)
                else:
                    data = np.array([str(v) for v in values], dtype="S")
                datasets[f"{group}/{col}"] = (data, "", f"{group} column {col}", False)
        stored["files"] = [os.fspath(f) for f in report["files"]]
    return storage.save_datasets(path, datasets, scene=stored, model=outcome.model,
                                 success=outcome.ok, message=outcome.message, groups=groups)


_CYLINDER_DESC = {"R": ("L_h", "material radius, axis to surface"),
                  "r": ("L_h", "current radius"), "p": ("mu", "turgor pressure"),
                  "t_r": ("mu", "radial partial stress"),
                  "t_theta": ("mu", "hoop partial stress"),
                  "t_z": ("mu", "axial partial stress"),
                  "T_z": ("mu", "total axial stress t_z - p")}


def _dynamic_cylinder_datasets(datasets, res, fields):
    datasets["t"] = (res.t, "tau0", "output time", True)
    for name in fields:
        units, desc = _CYLINDER_DESC[name]
        if name == "R":
            datasets["R"] = (res.R, units, desc + " (collocation nodes)", False)
        else:
            datasets[name] = (getattr(res, name), units, desc + " (time, node)", True)
    for name, units, desc in (("a", "L_h", "surface radius"),
                              ("zeta", "1", "ln(l/L), the axial stretch"),
                              ("zeta_dot", "1/tau0", "relative elongation rate"),
                              ("mean_pressure", "mu", "cross-section mean turgor"),
                              ("central_pressure", "mu", "turgor on the axis"),
                              ("water", "L_h^2", "water volume per unit reference length"),
                              ("influx", "L_h^2/tau0", "surface water inflow rate per unit "
                                                       "reference length")):
        datasets[name] = (getattr(res, name), units, desc, True)


def _self_similar_datasets(datasets, runs):
    datasets["k"] = (np.array([k for k, _, _ in runs], dtype=float), "1/tau",
                     "bulk exchange rates (one group k<i> each)", False)
    for i, (k, full, p_asym) in enumerate(runs):
        g = f"k{i}"
        desc = f" of the full steady solution, k = {k:g} (collocation nodes; breakpoints twice)"
        datasets[f"{g}/s"] = (full.s, "L_h", "arclength from the step" + desc, False)
        datasets[f"{g}/p"] = (full.p, "E0", "pressure" + desc, False)
        datasets[f"{g}/v"] = (full.v, "L_h/tau", "velocity (interface frame)" + desc, False)
        datasets[f"{g}/dv"] = (full.dv, "1/tau", "expansion rate v'" + desc, False)
        datasets[f"{g}/p_asymptotic"] = (p_asym, "E0", f"first-order closed-form pressure "
                                                       f"(competition_asymptotic) at {g}/s",
                                         False)


def _tip_datasets(datasets, runs):
    ks = np.array([k for k, _, _ in runs], dtype=float)
    datasets["k"] = (ks, "1/tau", "exchange rates (one group k<i> each)", False)
    for name, units, desc in (("Sigma", "L_h", "end of the growth zone"),
                              ("v_inf", "L_h/tau", "tip velocity v(Sigma)")):
        for kind, idx in (("full", 1), ("asymptotic", 2)):
            datasets[f"{name}_{kind}"] = (np.array([float(getattr(r[idx], name))
                                                    for r in runs]), units,
                                          f"{desc}, {kind} solution, per k", False)
    datasets["v_far_full"] = (np.array([float(r[1].v_far) for r in runs]), "L_h/tau",
                              "velocity far from the tip, full solution, per k", False)
    for i, (k, full, asym) in enumerate(runs):
        for kind, sol in (("full", full), ("asymptotic", asym)):
            g = f"k{i}/{kind}"
            where = f"{kind} solution, k = {k:g}"
            datasets[f"{g}/s"] = (sol.s, "L_h", f"arclength from the apex, {where}", False)
            datasets[f"{g}/p"] = (sol.p, "E0", f"pressure, {where}", False)
            datasets[f"{g}/eps"] = (sol.eps, "1", f"elastic strain, {where}", False)
            datasets[f"{g}/v"] = (sol.v, "L_h/tau", f"velocity (apex frame), {where}", False)


_SPHERE_DESC = {"r": ("L_h", "current cell-centre radius"), "p": ("mu", "turgor pressure"),
                "pi": ("mu", "osmotic pressure"), "psi": ("mu", "water potential"),
                "t_r": ("mu", "radial partial stress"), "t_theta": ("mu", "hoop partial stress"),
                "T_r": ("mu", "total radial stress t_r - p"),
                "T_theta": ("mu", "total hoop stress t_theta - p"),
                "alpha_r": ("1", "radial elastic stretch"),
                "alpha_theta": ("1", "hoop elastic stretch"),
                "gamma_r": ("1", "radial growth stretch"),
                "gamma_theta": ("1", "hoop growth stretch")}


def _sphere_datasets(datasets, res, fields):
    datasets["t"] = (res.t, "tau", "output time", True)
    datasets["R"] = (res.R, "L_h", "material cell-centre radii, inner to outer", False)
    for name in fields:
        units, desc = _SPHERE_DESC[name]
        datasets[name] = (getattr(res, name), units, desc + " (time, cell)", True)
    for name, units, desc in (("inner_radius", "L_h", "inner radius a(t)"),
                              ("outer_radius", "L_h", "outer radius b(t)"),
                              ("volume", "L_h^3", "shell (water) volume"),
                              ("water_in", "L_h^3", "cumulative water inflow at a"),
                              ("water_out", "L_h^3", "cumulative water outflow at b")):
        datasets[name] = (getattr(res, name), units, desc, True)


def summary_lines(scene: dict, outcome: Outcome) -> list:
    """Human-readable lines of a run's summary (the chain keeps its classic report)."""
    s = outcome.summary
    if outcome.model == "chain" and "cells_per_L_h" in s:
        st = outcome.result.stats
        return [f"cells per L_h    {s['cells_per_L_h']:.4g}",
                f"pressure drop    {s['pressure_drop']:.6g} across the stiffness step",
                f"transition len.  {s['transition_length']:.4g} "
                f"({s['transition_length_cells']:.3g} cells, "
                f"{s['transition_length_over_L_h']:.3g} L_h), L_c = -dp / (2 p'(0))",
                f"integration      {st['steps']} steps ({st['rejected_steps']} rejected), "
                f"{st['run_seconds']:.3g} s run, {st['compile_seconds']:.3g} s "
                f"compile/cache load, water balance {st['water_balance_error']:.1e}"]
    lines = [f"{k:16s} {v:.6g}" if isinstance(v, float) else f"{k:16s} {v}"
             for k, v in s.items()]
    stats = getattr(outcome.result, "stats", None)
    if isinstance(stats, dict) and "steps" in stats:
        lines.append(f"integration      {stats['steps']} steps, "
                     f"{stats.get('run_seconds', float('nan')):.3g} s run")
    return lines
