"""The hydromechanical length ``L_h = sqrt(K E tau)`` and the paper's Sec. 3 estimate of it.

``K`` is the tissue permeability (flux per area per potential gradient,
``[L]^2 / ([T] [P])``), ``E`` the cell-wall stiffness (``[P]``) and ``tau`` the wall-extension
time scale (``[T]``), so that ``L_h`` is a length. For a chain of cells of length ``l`` with
wall permeability ``kappa`` (per unit wall area, ``[L] / ([T] [P])``) the effective
permeability is ``K = kappa l`` and the number of cells per hydromechanical length is
``L_h / l = sqrt(kappa E tau / l)``.
"""
import numpy as np

__all__ = ["hydromechanical_length", "chain_permeability", "cells_per_hydromechanical_length",
           "paper_parameter_estimate"]


def _positive(name, value):
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: must be a real number or array of real numbers") from None
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: must be finite (got {value!r})")
    if np.any(arr <= 0):
        raise ValueError(f"{name}: must be > 0 (got {value!r})")
    return arr


def _out(x):
    return float(x) if np.ndim(x) == 0 else x


def hydromechanical_length(K, E, tau):
    """``L_h = sqrt(K E tau)``, elementwise with numpy broadcasting.

    Parameters
    ----------
    K : float or array_like
        Permeability, ``[L]^2 / ([T] [P])``, finite and > 0 (a scalar, or e.g. the
        eigenvalues / a diagonal entry of an effective permeability tensor).
    E : float or array_like
        Stiffness, ``[P]``, finite and > 0.
    tau : float or array_like
        Time scale, ``[T]``, finite and > 0.

    Returns
    -------
    float or ndarray
        ``[L]``.
    """
    K = _positive("K", K)
    E = _positive("E", E)
    tau = _positive("tau", tau)
    return _out(np.sqrt(K * E * tau))


def chain_permeability(kappa, cell_length):
    """Permeability ``K = kappa l`` of a chain of cells of length ``l`` (wall area = cross-section).

    Parameters
    ----------
    kappa : float or array_like
        Wall permeability per unit wall area, ``[L] / ([T] [P])``, finite and > 0.
    cell_length : float or array_like
        Cell length ``l`` (centre-to-centre distance), ``[L]``, finite and > 0.
    """
    kappa = _positive("kappa", kappa)
    cell_length = _positive("cell_length", cell_length)
    return _out(kappa * cell_length)


def cells_per_hydromechanical_length(kappa, cell_length, E, tau):
    """``L_h / l = sqrt(kappa l E tau) / l = sqrt(kappa E tau / l)`` for a chain of cells.

    Parameters as in :func:`chain_permeability` and :func:`hydromechanical_length`; the
    result is dimensionless.
    """
    l = _positive("cell_length", cell_length)
    L_h = hydromechanical_length(chain_permeability(kappa, l), E, tau)
    return _out(L_h / l)


def paper_parameter_estimate():
    """Reproduce the paper's Sec. 3 estimate of ``L_h / l``.

    Parameters (SI with MPa): ``kappa = 1e-8 .. 1e-7 m s^-1 MPa^-1`` (= 1e-2 .. 1e-1
    um s^-1 MPa^-1), ``E = p / eps = 1 MPa / 0.05 = 20 MPa``, ``l = 10 um``,
    ``tau = 10 .. 1000 s``. With ``L_h / l = sqrt(kappa E tau / l)`` the extremes are

    * min (kappa = 1e-8, tau = 10):   sqrt(1e-8 * 20 * 10 / 1e-5)   = sqrt(0.2) ~= 0.447,
    * max (kappa = 1e-7, tau = 1000): sqrt(1e-7 * 20 * 1000 / 1e-5) = sqrt(200) ~= 14.14,

    i.e. ``L_h`` ranges from about 4.5 um to 141 um. The paper summarises this as "1 to 10
    cells"; the computed range is wider at both ends (0.45 to 14 cells, geometric centre
    ~2.5 cells), so "about 1 to 10" holds only as an order-of-magnitude statement.

    Returns
    -------
    dict
        ``kappa`` (min, max) [m s^-1 MPa^-1], ``E`` [MPa], ``p`` [MPa], ``eps``,
        ``cell_length`` [m], ``tau`` (min, max) [s], ``L_h`` (min, max) [m],
        ``cells_min``, ``cells_max`` (``L_h / l``).
    """
    kappa = (1e-8, 1e-7)
    p, eps = 1.0, 0.05
    E = p / eps
    l = 10e-6
    tau = (10.0, 1000.0)
    K = np.array([chain_permeability(k, l) for k in kappa])
    L_min = hydromechanical_length(K[0], E, tau[0])
    L_max = hydromechanical_length(K[1], E, tau[1])
    return {
        "kappa": kappa, "E": E, "p": p, "eps": eps, "cell_length": l, "tau": tau,
        "L_h": (L_min, L_max),
        "cells_min": cells_per_hydromechanical_length(kappa[0], l, E, tau[0]),
        "cells_max": cells_per_hydromechanical_length(kappa[1], l, E, tau[1]),
    }
