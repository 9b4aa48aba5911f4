"""The hydromechanical length ``L_h = sqrt(K E tau)`` and the paper's Sec. 3 estimate of it.

``K`` is the tissue permeability (flux per area per potential gradient,
``[L]^2 / ([T] [P])``), ``E`` the cell-wall stiffness (``[P]``) and ``tau`` the wall-extension
time scale (``[T]``), so that ``L_h`` is a length. For a chain of cells of length ``l`` with
wall permeability ``kappa`` (per unit wall area, ``[L] / ([T] [P])``) the effective
permeability is ``K = kappa l`` and the number of cells per hydromechanical length is
``L_h / l = sqrt(kappa E tau / l)``.

Definitions used throughout :mod:`homogenisation`
-------------------------------------------------
* **Cell size** ``l``: the ``dim``-th root of the mean cell volume,
  ``l = (|Omega| / n_cells)^(1/dim)`` (:func:`cell_size`; for 2D tissues of unit thickness
  ``sqrt(mean cell area)``). For a chain of cells it is the cell length, for a square or
  cubic lattice the spacing; for the other lattices it differs from the builder's own
  length (see :func:`homogenisation.lattices.prefactor_per_cell_size`).
* **Anisotropy** of a permeability tensor: the ratio of its largest to its smallest
  principal value, ``K_max / K_min`` (:func:`anisotropy`; ``1`` isotropic, ``>= 1``
  always). The principal hydromechanical lengths then differ by ``sqrt(K_max / K_min)``.
"""
from dataclasses import dataclass

import numpy as np

__all__ = ["hydromechanical_length", "chain_permeability", "cells_per_hydromechanical_length",
           "paper_parameter_estimate", "anisotropy", "cell_size", "PrincipalLengths"]

#: The definitions every result of the package uses (stated in the results that use them).
ANISOTROPY_DEFINITION = "K_max / K_min (largest over smallest principal permeability; 1 = isotropic)"
CELL_SIZE_DEFINITION = "l = (mean cell volume)^(1/dim) (2D: sqrt(mean cell area))"


@dataclass
class PrincipalLengths:
    """Hydromechanical lengths of a permeability tensor along its principal directions.

    Attributes
    ----------
    lengths : ndarray (dim,)
        ``L_h,k = sqrt(K_k E tau)`` ([L]), largest first.
    directions : ndarray (dim, dim)
        Unit principal directions as *columns*: ``directions[:, k]`` goes with
        ``lengths[k]`` (sign fixed so that its largest component is positive).
    permeabilities : ndarray (dim,)
        Principal permeabilities ``K_k`` ([L]^2/([T][P])), largest first.
    anisotropy : float
        ``K_max / K_min`` (the package's one definition; ``lengths[0] / lengths[-1]`` is its
        square root).
    definition : str
        What ``anisotropy`` is, in words.
    """

    lengths: np.ndarray
    directions: np.ndarray
    permeabilities: np.ndarray
    anisotropy: float
    definition: str = ANISOTROPY_DEFINITION


def _tensor(K):
    """The symmetric positive definite ``(d, d)`` array ``K`` (d = 2 or 3), checked."""
    K = np.asarray(K, dtype=np.float64)
    if not (K.ndim == 2 and K.shape[0] == K.shape[1] in (1, 2, 3)):
        raise ValueError(f"K: a permeability tensor must be a square 1x1, 2x2 or 3x3 array, "
                         f"got shape {K.shape}")
    if not np.isfinite(K).all():
        raise ValueError(f"K: a permeability tensor must be finite (got {K.tolist()})")
    scale = np.max(np.abs(K))
    if np.max(np.abs(K - K.T)) > 1e-10 * scale:
        raise ValueError(f"K: a permeability tensor must be symmetric (got {K.tolist()})")
    w = np.linalg.eigvalsh(0.5 * (K + K.T))
    if w[0] <= 0:
        raise ValueError(f"K: a permeability tensor must be positive definite (principal "
                         f"values {w.tolist()})")
    return 0.5 * (K + K.T)


def _is_tensor(K, *others):
    return (np.ndim(K) == 2 and np.shape(K)[0] == np.shape(K)[1] in (2, 3)
            and all(np.ndim(x) == 0 for x in others))


def anisotropy(K):
    """``K_max / K_min`` of a symmetric positive definite permeability tensor (``>= 1``).

    The one definition of "anisotropy" in this package: the ratio of the largest to the
    smallest principal permeability (``1`` for an isotropic tissue; for a diagonal ``K`` the
    larger of ``K_xx/K_yy`` and ``K_yy/K_xx``).
    """
    w = np.linalg.eigvalsh(_tensor(K))
    return float(w[-1] / w[0])


def cell_size(network):
    """The cell size ``l = (mean cell volume)^(1/dim)`` of a :class:`cellnet.CellNetwork`.

    The package's one definition of ``l`` (2D tissues have unit thickness, so
    ``sqrt(mean cell area)``); every prefactor ``K/(kappa l)`` reported with it is the
    permeability in units of ``kappa`` times this length.
    """
    v = np.asarray(network.volume, dtype=float)
    return float(np.mean(v) ** (1.0 / network.dim))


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


def hydromechanical_length(K, E, tau, *, tensor=None):
    """``L_h = sqrt(K E tau)``: elementwise, or along the principal axes of a tensor ``K``.

    Parameters
    ----------
    K : float, array_like, or (d, d) tensor
        Permeability, ``[L]^2 / ([T] [P])``. Scalars and arrays: finite and > 0, combined
        elementwise with numpy broadcasting. A symmetric positive definite ``2 x 2`` or
        ``3 x 3`` tensor (e.g. :func:`homogenisation.effective_permeability`) with scalar
        ``E`` and ``tau`` is taken as a tensor (``tensor=False`` forces elementwise).
    E : float or array_like
        Stiffness, ``[P]``, finite and > 0.
    tau : float or array_like
        Time scale, ``[T]``, finite and > 0.
    tensor : bool, optional
        ``True``: ``K`` is a tensor (an error if it is not square 2x2/3x3); ``False``:
        elementwise; default: a tensor when ``K`` is square 2x2/3x3 and ``E``, ``tau`` are
        scalars.

    Returns
    -------
    float or ndarray
        ``[L]``, elementwise.
    PrincipalLengths
        For a tensor: the principal lengths ``sqrt(K_k E tau)`` (largest first), their
        directions, the principal permeabilities and the anisotropy ``K_max / K_min``.
    """
    if tensor is None:
        tensor = _is_tensor(K, E, tau)
    if tensor:
        if not (np.ndim(K) == 2 and np.shape(K)[0] == np.shape(K)[1] in (2, 3)):
            raise ValueError(f"K: tensor=True needs a 2x2 or 3x3 tensor, got shape "
                             f"{np.shape(K)}")
        Kt = _tensor(K)
        E = float(_positive("E", E))
        tau = float(_positive("tau", tau))
        w, vec = np.linalg.eigh(Kt)
        w, vec = w[::-1], vec[:, ::-1]
        sign = np.sign(vec[np.argmax(np.abs(vec), axis=0), np.arange(vec.shape[1])])
        vec = vec * sign
        return PrincipalLengths(lengths=np.sqrt(w * E * tau), directions=vec,
                                permeabilities=w, anisotropy=float(w[0] / w[-1]))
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
