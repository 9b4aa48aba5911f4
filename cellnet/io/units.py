"""Unit names of stored runs, in the CF / udunits spelling that xarray, pint-xarray and
ParaView users read.

A run is computed in one consistent set of units named by three base units, ``length``,
``time`` and ``pressure`` (a scene's ``[units]`` table; :data:`NONDIMENSIONAL` when it has
none). Every stored quantity is a product of powers of them, written as CF writes it: factors
separated by spaces, each a unit followed by its integer power (``"um s-1 MPa-1"`` for a wall
conductance in um/(s MPa), ``"um2"`` for an area), the dimensionless ``"1"``, factors whose
base unit is ``"1"`` left out.

A base unit is a single unit symbol (``um``, ``mm``, ``s``, ``min``, ``h``, ``MPa``, ``kPa``,
...) or ``"1"`` (nondimensional); compound base units (``"m/s"``, ``"um^2"``) are refused.

>>> SI = {"length": "um", "time": "s", "pressure": "MPa"}
>>> unit(SI, "conductance")
'um s-1 MPa-1'
>>> unit(SI, "volume", dim=2)
'um2'
>>> unit(NONDIMENSIONAL, "conductance")
'1'
"""
from __future__ import annotations

import re

__all__ = ["BASE", "NONDIMENSIONAL", "QUANTITIES", "SUMMARY_QUANTITIES", "PAPER_SCALES",
           "check_units", "unit", "compose", "summary_unit", "paper_scale",
           "LENGTH_IN_METRES"]

#: the base quantities, in the order of a unit string's factors
BASE = ("length", "time", "pressure")
#: the units of a run without a ``[units]`` table
NONDIMENSIONAL = {"length": "1", "time": "1", "pressure": "1"}

#: quantity -> powers of (length, time, pressure); ``"dim"`` / ``"dim-1"`` stand for the
#: tissue's dimension (2D cells are prisms of unit thickness: volume = area)
QUANTITIES = {
    "1": (0, 0, 0),
    "length": (1, 0, 0),
    "area": (2, 0, 0),
    "volume": ("dim", 0, 0),
    "wall_area": ("dim-1", 0, 0),
    "time": (0, 1, 0),
    "pressure": (0, 0, 1),
    "rate": (0, -1, 0),                 # growth rate, 1/time
    "exchange": (0, -1, -1),            # bulk exchange k: 1/(time pressure)
    "conductance": (1, -1, -1),         # wall conductance per unit area kappa
    "permeability": (2, -1, -1),        # Darcy permeability K (L_h^2 = K E tau)
    "tension": (1, 0, 1),               # wall tension / wall modulus of the vertex model
    "flux": ("dim", -1, 0),             # water volume per time
}

#: metres per unit of the length units whose scale is known (to convert a file's pixel size)
LENGTH_IN_METRES = {"nm": 1e-9, "um": 1e-6, "µm": 1e-6, "micron": 1e-6, "mm": 1e-3,
                    "cm": 1e-2, "m": 1.0}

_SYMBOL = re.compile(r"^[A-Za-zµ_]+$")


def check_units(units, *, key="units"):
    """The completed unit table ``{length, time, pressure}`` of ``units`` (missing keys
    ``"1"``).

    Raises
    ------
    ValueError
        ``"units.<name>: ..."`` for an unknown key or a value that is not one unit symbol or
        ``"1"``.
    """
    out = dict(NONDIMENSIONAL)
    if units is None:
        return out
    if not isinstance(units, dict):
        raise ValueError(f"{key}: expected a table {{length, time, pressure}}, got {units!r}")
    for name, v in units.items():
        if name not in BASE:
            raise ValueError(f"{key}.{name}: unknown base unit (expected one of "
                             f"{', '.join(BASE)})")
        if not isinstance(v, str) or not (v == "1" or _SYMBOL.match(v)):
            raise ValueError(f"{key}.{name}: expected one unit symbol such as "
                             f"{ {'length': 'um', 'time': 's', 'pressure': 'MPa'}[name]!r} "
                             f"or '1' (nondimensional), got {v!r}")
        out[name] = v
    return out


def compose(units, powers, dim=None):
    """The CF unit string of the product of ``units[base] ** power`` over the base units.

    Parameters
    ----------
    units : dict
        ``{length, time, pressure}`` names (see :func:`check_units`).
    powers : sequence of 3
        Powers of length, time and pressure: integers, or ``"dim"`` / ``"dim-1"``.
    dim : int, optional
        The tissue's dimension, needed for the powers ``"dim"`` and ``"dim-1"``.
    """
    u = check_units(units)
    factors = []
    for base, power in zip(BASE, powers):
        if isinstance(power, str):
            if dim is None:
                raise ValueError(f"dim: needed for the power {power!r} of {base}")
            power = int(dim) - (1 if power == "dim-1" else 0)
        if power == 0 or u[base] == "1":
            continue
        factors.append(u[base] if power == 1 else f"{u[base]}{power}")
    return " ".join(factors) or "1"


def unit(units, quantity, dim=None):
    """The CF unit string of ``quantity`` (a name of :data:`QUANTITIES`) in ``units``."""
    if quantity not in QUANTITIES:
        raise ValueError(f"quantity: unknown {quantity!r} (known: {sorted(QUANTITIES)})")
    return compose(units, QUANTITIES[quantity], dim)


#: the quantity of each run summary scalar that has a dimension (the others are counts,
#: ratios, strains and relative errors: ``"1"``)
SUMMARY_QUANTITIES = {"t_end": "time", "mean_pressure": "pressure", "min_pressure": "pressure",
                      "max_pressure": "pressure", "total_volume": "volume",
                      "total_grown_volume": "volume", "h": "length"}


def summary_unit(units, name, dim=None):
    """The CF unit string of the run summary scalar ``name`` (:data:`SUMMARY_QUANTITIES`,
    else ``"1"``); a volume needs the tissue's ``dim``."""
    return unit(units, SUMMARY_QUANTITIES.get(name, "1"), dim)


#: the paper's scales that nondimensional models state their quantities in
PAPER_SCALES = ("L_h", "E0", "mu", "tau", "tau0")
_SCALE = re.compile(r"^(1/)?\(?(L_h|E0|mu|tau0|tau)(\^-?\d+)?(\s*[/ ]\s*(L_h|E0|mu|tau0|tau)"
                    r"(\^-?\d+)?)*\)?$")


def paper_scale(text):
    """Whether a unit string is written in the paper's scales (``"L_h"``, ``"L_h/tau"``,
    ``"1/tau"``, ``"L_h^3"``, ...): a nondimensional model's. Such a quantity is stored with
    the CF unit ``"1"`` (it is a pure number) and its scale in a ``scale`` attribute."""
    return isinstance(text, str) and bool(_SCALE.match(text.strip()))
