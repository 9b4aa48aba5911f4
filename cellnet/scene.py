"""Scenes: a run described as data, validated in full before any work starts.

A scene is a nested dict (or a TOML file with the same tables)::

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
    growth = "linear"
    [run]
    t_end = 3.0                  # time
    n_output = 61
    rtol = 1e-6
    strain0 = 0.025

``kappa`` follows from ``L_h = sqrt(K E tau)`` with the chain permeability ``K = kappa l``
(``l`` the cell length): ``kappa = (lh_over_l l)^2 / (l E tau)``.
"""
from __future__ import annotations

import copy

import numpy as np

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

BUILTIN_SCENES = {"default": DEFAULT_SCENE}

_SCHEMA = {
    "chain": {"n": int, "cell_length": float},
    "parameters": {"E": float, "eta": float, "step_position": float, "tau": float,
                   "eps_star": float, "lh_over_l": float, "k": float, "psi_star": float,
                   "pi": float, "growth": str},
    "run": {"t_end": float, "n_output": int, "rtol": float, "strain0": float},
}


class SceneError(ValueError):
    """A scene key is unknown, missing its table, or has a bad value."""


def validate_scene(scene: dict) -> dict:
    """Check every key and value of ``scene``; return a completed copy (defaults filled in).

    Raises
    ------
    SceneError
        Naming the offending key (``table.key``) and what was expected.
    """
    if not isinstance(scene, dict):
        raise SceneError(f"scene: expected a table, got {type(scene).__name__}")
    out = copy.deepcopy(DEFAULT_SCENE)
    for key, value in scene.items():
        if key in ("name", "description"):
            out[key] = str(value)
            continue
        if key == "sweep":
            out["sweep"] = _validate_sweep(value)
            continue
        if key not in _SCHEMA:
            raise SceneError(f"{key}: unknown table (expected one of {sorted(_SCHEMA)})")
        if not isinstance(value, dict):
            raise SceneError(f"{key}: expected a table")
        for sub, v in value.items():
            kind = _SCHEMA[key].get(sub)
            if kind is None:
                raise SceneError(f"{key}.{sub}: unknown key (expected one of "
                                 f"{sorted(_SCHEMA[key])})")
            if kind is str:
                if not isinstance(v, str):
                    raise SceneError(f"{key}.{sub}: expected a string, got {v!r}")
            elif kind is int:
                if isinstance(v, bool) or not isinstance(v, int):
                    raise SceneError(f"{key}.{sub}: expected an integer, got {v!r}")
            else:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                    raise SceneError(f"{key}.{sub}: expected a finite number, got {v!r}")
                v = float(v)
            out[key][sub] = v
    c, p, r = out["chain"], out["parameters"], out["run"]
    checks = [
        (c["n"] >= 2, "chain.n", "an integer >= 2"),
        (c["cell_length"] > 0, "chain.cell_length", "> 0"),
        (p["E"] > 0, "parameters.E", "> 0"),
        (0 <= p["eta"] < 1, "parameters.eta", "in [0, 1)"),
        (0 < p["step_position"] < 1, "parameters.step_position", "in (0, 1)"),
        (p["tau"] > 0, "parameters.tau", "> 0"),
        (p["eps_star"] >= 0, "parameters.eps_star", ">= 0"),
        (p["lh_over_l"] > 0, "parameters.lh_over_l", "> 0"),
        (p["k"] >= 0, "parameters.k", ">= 0"),
        (p["pi"] >= 0, "parameters.pi", ">= 0"),
        (p["growth"] in ("linear", "green"), "parameters.growth", "'linear' or 'green'"),
        (r["t_end"] > 0, "run.t_end", "> 0"),
        (r["n_output"] >= 2, "run.n_output", ">= 2"),
        (1e-14 <= r["rtol"] < 1, "run.rtol", "in [1e-14, 1)"),
        (r["strain0"] > -1, "run.strain0", "> -1"),
    ]
    for ok, key, expected in checks:
        if not ok:
            table, sub = key.split(".")
            raise SceneError(f"{key}: expected {expected}, got {out[table][sub]!r}")
    return out


def _validate_sweep(sweep) -> dict:
    """``[sweep]`` maps ``"table.key"`` to a non-empty list of values (a Cartesian grid)."""
    if not isinstance(sweep, dict) or not sweep:
        raise SceneError("sweep: expected a table of 'table.key' = [values, ...]")
    out = {}
    for name, values in sweep.items():
        table, _, sub = name.partition(".")
        if table not in _SCHEMA or sub not in _SCHEMA[table]:
            raise SceneError(f"sweep.{name}: unknown scene key (expected 'table.key' with "
                             f"table in {sorted(_SCHEMA)})")
        if not isinstance(values, list) or not values:
            raise SceneError(f"sweep.{name}: expected a non-empty list of values")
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
            point[table][sub] = value
        try:
            points.append(validate_scene(point))
        except SceneError as exc:
            raise SceneError(f"sweep: point {dict(zip(grid, combo))}: {exc}") from exc
    return points


def load_scene(source) -> dict:
    """A validated scene from a built-in name or a TOML file path."""
    import os
    import tomllib

    if isinstance(source, dict):
        return validate_scene(source)
    if source in BUILTIN_SCENES:
        return validate_scene(BUILTIN_SCENES[source])
    if not os.path.exists(source):
        raise SceneError(f"scene: {source!r} is neither a built-in scene "
                         f"({', '.join(BUILTIN_SCENES)}) nor an existing file")
    with open(source, "rb") as fh:
        try:
            data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise SceneError(f"scene: {source} is not valid TOML ({exc})") from exc
    return validate_scene(data)


def build_tissue(scene: dict):
    """The :class:`cellnet.Tissue` of a validated chain scene."""
    from .network import chain
    from .tissue import Tissue

    c, p = scene["chain"], scene["parameters"]
    net = chain(c["n"], c["cell_length"])
    l = c["cell_length"]
    x = net.position[:, 0]
    x_step = p["step_position"] * c["n"] * l
    E = np.where(x < x_step, p["E"], p["E"] * (1.0 - p["eta"]))
    kappa = (p["lh_over_l"] * l) ** 2 / (l * p["E"] * p["tau"])
    return Tissue(net, E=E, tau=p["tau"], eps_star=p["eps_star"], kappa=kappa, k=p["k"],
                  psi_star=p["psi_star"], pi=p["pi"], growth=p["growth"])


def summarise(scene: dict, tissue, result) -> dict:
    """Cells per ``L_h``, pressure drop across the step and transition length of a chain run.

    Definitions (DESIGN.md §2.6): ``Delta p`` is the difference of the plateau pressures far
    left and far right of the step (means over the outer quarters of each side); the
    transition length is ``L_c = -Delta p / (2 p'(0))`` with ``p'(0)`` the pressure gradient
    across the step (cell-centre difference of the two cells beside it), a length.
    """
    c, p = scene["chain"], scene["parameters"]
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
