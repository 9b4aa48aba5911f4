"""Random tissues: finite-size studies of periodic Voronoi tissues and random wall
conductances against the effective-medium approximation (see :doc:`/theory/homogenisation`).

Definitions
-----------
* **Cell length** of a Voronoi tissue: ``l = (mean cell volume)^(1/dim)``, i.e.
  ``sqrt(Lx Ly / n_cells)`` in 2D (unit thickness) and ``(Lx Ly Lz / n_cells)^(1/3)`` in 3D.
  Every Voronoi result is the dimensionless prefactor
  ``K/(kappa l)`` of the isotropic part ``K_iso = trace(K)/dim`` of the cell-problem tensor
  (:func:`homogenisation.effective_permeability`); the anisotropy
  ``K_max / K_min`` of each sample (:func:`homogenisation.anisotropy`, the package's one
  definition) is reported beside it (it tends to 1 as the sample grows, the ensemble being
  isotropic).
* **Confidence interval**: over ``n_seeds`` independent tissues (seeds ``0..n_seeds-1``
  offset by ``seed0``), mean ``+- t_{0.975, n-1} s / sqrt(n)`` (Student t, ``s`` the sample
  standard deviation): a 95% interval for the ensemble mean at that size. It shrinks like
  ``1/sqrt(n_seeds n_cells)`` because the sample-to-sample scatter of a periodic
  tessellation of ``n_cells`` cells decreases like ``n_cells^(-1/2)``.
* **Random wall conductances** on the periodic square lattice of spacing ``l``: wall ``b``
  has ``kappa_b = kappa_0 exp(sigma Z_b)`` (lognormal, median ``kappa_0``, ``Z_b`` standard
  normal, independent), ``K/(kappa_0 l)`` is reported (isotropic part).
* **Bond effective-medium approximation** (Kirkpatrick 1973): a bond of conductance ``g``
  embedded in the uniform medium ``g_m`` of a lattice of coordination ``z`` sees the rest of
  the network as the conductance ``(z/2 - 1) g_m`` in parallel (for a regular lattice the
  two-point conductance across a bond of the uniform medium is ``2 g_m / z`` by symmetry and
  superposition: inject unit current at one end, spread equally over ``z`` bonds, and
  extract at the other; the bond itself carries ``2/z`` of it, so the rest carries
  ``1 - 2/z`` at the same voltage ``2/(z g_m)``, i.e. has conductance
  ``(z/2 - 1) g_m``). Replacing ``g_m`` by ``g`` on one bond makes a voltage fluctuation
  ``proportional to (g_m - g)/(g + (z/2 - 1) g_m)``; requiring its mean to vanish gives

      E[(g - g_m) / (g + (z/2 - 1) g_m)] = 0.

  On the square lattice ``z = 4`` and the factor is ``z/2 - 1 = 1``:
  ``E[(g - g_m)/(g + g_m)] = 0``. With spacing ``l`` the walls have area ``l``, so
  ``g_b = kappa_b l`` and the uniform medium has ``K = g_m = kappa_m l``; the EMA of the
  ``kappa_b`` (the equation is homogeneous of degree 0) gives ``K/(kappa_0 l) =
  kappa_m/kappa_0``.
  It is exact for uniform ``g`` and, for the square lattice, exact for every distribution
  that is symmetric under ``g -> g_0^2/g`` (e.g. the lognormal: then ``g_m = g_0`` because
  the terms of ``g`` and ``g_0^2/g`` cancel pairwise), which is also Keller-Dykhne's exact
  duality result for that lattice; the finite-size samples then scatter about ``g_0``.
  For asymmetric distributions (e.g. two-valued with unequal weights) the EMA is an
  approximation, accurate to a few percent for moderate contrast.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize, stats

__all__ = [
    "confidence_interval",
    "voronoi_finite_size",
    "ema_conductance",
    "ema_lognormal",
    "random_conductance_study",
]


def confidence_interval(values, confidence=0.95):
    """Mean and Student-t confidence half-width of ``values`` (1D).

    Returns
    -------
    (mean, half_width, std) : tuple of float
        ``half_width = t_{(1+confidence)/2, n-1} std / sqrt(n)`` (``nan`` for one value).
    """
    v = np.asarray(values, dtype=float).ravel()
    n = v.size
    if n == 0:
        raise ValueError("values: empty")
    mean = float(v.mean())
    if n == 1:
        return mean, float("nan"), float("nan")
    std = float(v.std(ddof=1))
    t = float(stats.t.ppf(0.5 * (1.0 + confidence), n - 1))
    return mean, t * std / math.sqrt(n), std


def _iso_aniso(K):
    from homogenisation.lengths import anisotropy

    return float(np.trace(K) / K.shape[0]), anisotropy(K)


def voronoi_finite_size(n_cells, n_seeds=8, *, lloyd_iterations=0, kappa=1.0, seed0=0,
                        confidence=0.95, with_bounds=True, dim=2):
    """Finite-size study of ``K/(kappa l)`` for periodic Voronoi tissues.

    Parameters
    ----------
    n_cells : sequence of int
        Numbers of cells per period (the period is the unit square or cube, so
        ``l = (1/n_cells)^(1/dim)``).
    n_seeds : int
        Independent tissues per size (seeds ``seed0 + 0 .. n_seeds - 1``).
    lloyd_iterations : int
        0 for Poisson-Voronoi tissues; ``> 0`` for Lloyd-relaxed (more regular) ones.
    kappa : float
        Uniform wall permeability per unit wall area (``[L]/([T][P])``).
    confidence : float
        Level of the interval (default 95%).
    with_bounds : bool
        Also report the mean Wiener bounds (uniform kappa: the upper (Voigt) bound).
    dim : int
        2 (unit square, cells of unit thickness) or 3 (unit cube).

    Returns
    -------
    list of dict
        One row per size: ``n_cells``, ``dim``, ``l``, ``n_seeds``, ``mean``, ``ci`` (half-width),
        ``std``, ``lower``/``upper`` (the interval), ``anisotropy`` (mean ``K_max/K_min``),
        ``definitions`` (of ``l`` and of the anisotropy, in words), ``voigt`` (mean
        upper bound / (kappa l)) and ``values`` (the per-seed prefactors).
    """
    import cellnet

    from homogenisation.lengths import ANISOTROPY_DEFINITION, CELL_SIZE_DEFINITION
    from homogenisation.permeability import effective_permeability, wiener_bounds

    if dim not in (2, 3):
        raise ValueError(f"dim: must be 2 or 3 (got {dim!r})")
    rows = []
    for n in n_cells:
        n = int(n)
        l = (1.0 / n) ** (1.0 / dim)
        vals, anis, voigt = [], [], []
        for s in range(int(n_seeds)):
            net = cellnet.voronoi_tissue(n, box=(1.0,) * dim, seed=seed0 + s,
                                         lloyd_iterations=lloyd_iterations, periodic=True)
            K = effective_permeability(net, kappa)
            iso, an = _iso_aniso(K)
            vals.append(iso / (kappa * l))
            anis.append(an)
            if with_bounds:
                _, up = wiener_bounds(net, kappa)
                voigt.append(np.trace(up) / dim / (kappa * l))
        mean, ci, std = confidence_interval(vals, confidence)
        row = dict(n_cells=n, dim=dim, l=l, n_seeds=int(n_seeds), lloyd_iterations=int(lloyd_iterations),
                   mean=mean, ci=ci, std=std, lower=mean - ci, upper=mean + ci,
                   anisotropy=float(np.mean(anis)), values=np.array(vals),
                   definitions=dict(l=CELL_SIZE_DEFINITION, anisotropy=ANISOTROPY_DEFINITION))
        if with_bounds:
            row["voigt"] = float(np.mean(voigt))
        rows.append(row)
    return rows


def ema_conductance(g, weights=None, *, z=4):
    """Bond effective-medium conductance ``g_m``: root of ``E[(g - g_m)/(g + (z/2-1) g_m)] = 0``.

    Parameters
    ----------
    g : array_like
        Conductance values (> 0): a sample (equal weights) or the support of a discrete
        distribution.
    weights : array_like, optional
        Probabilities of the values (normalised here); default equal.
    z : int
        Coordination number of the lattice (4: square; 6: triangular; 3: honeycomb, i.e. the
        hexagonal-cell tissue; 2: a chain, where the EMA is the exact harmonic mean).

    Returns
    -------
    float
        ``g_m``, between the harmonic and the arithmetic mean of ``g``.
    """
    g = np.asarray(g, dtype=float).ravel()
    if g.size == 0 or np.any(~np.isfinite(g)) or np.any(g <= 0):
        raise ValueError("g: must be a non-empty array of finite values > 0")
    w = np.full(g.size, 1.0 / g.size) if weights is None else np.asarray(weights, float).ravel()
    if w.shape != g.shape or np.any(w < 0) or w.sum() <= 0:
        raise ValueError("weights: must be >= 0, one per value, not all zero")
    w = w / w.sum()
    c = 0.5 * z - 1.0
    if c < 0:
        raise ValueError(f"z: must be >= 2, got {z}")
    lo, hi = 1.0 / float(w @ (1.0 / g)), float(w @ g)
    if hi - lo <= 1e-15 * hi:
        return hi
    if c == 0:  # chain: series, exact harmonic mean
        return lo

    def F(gm):
        return float(w @ ((g - gm) / (g + c * gm)))

    return float(optimize.brentq(F, lo, hi, xtol=1e-15 * hi, rtol=4 * np.finfo(float).eps))


def ema_lognormal(sigma, *, median=1.0, z=4, n_nodes=80):
    """EMA conductance of the lognormal ``g = median exp(sigma Z)``, ``Z ~ N(0, 1)``.

    The expectation is evaluated by Gauss-Hermite quadrature with ``n_nodes`` nodes. For
    ``z = 4`` the exact answer is ``median`` (see the module notes); for other ``z`` it is not.
    """
    x, w = np.polynomial.hermite_e.hermegauss(int(n_nodes))
    return ema_conductance(median * np.exp(sigma * x), w / w.sum(), z=z)


def random_conductance_study(n, sigma, n_seeds=8, *, distribution="lognormal", kappa0=1.0,
                             spacing=1.0, seed0=0, confidence=0.95, values=None, probs=None):
    """Random per-wall conductances on a periodic ``n x n`` square lattice against the EMA.

    Parameters
    ----------
    n : int
        Cells per side of the period.
    sigma : float
        Lognormal: standard deviation of ``log kappa`` (``kappa_b = kappa0 exp(sigma Z_b)``).
    distribution : {"lognormal", "discrete"}
        ``"discrete"``: ``kappa_b`` drawn from ``values`` with probabilities ``probs``
        (times ``kappa0``); ``sigma`` is then ignored.
    spacing : float
        Lattice spacing ``l`` (centre distance = side).

    Returns
    -------
    dict
        ``mean``, ``ci``, ``std`` of ``K_iso/(kappa0 l)`` over the seeds, ``ema`` (the EMA
        prediction ``g_m / kappa0``, from the distribution, not the samples), ``ema_samples``
        (mean of the EMA of each sample's own conductances), ``relative_difference``
        ``(mean - ema)/ema``, ``values``, ``bounds`` (mean Wiener lower/upper prefactors).
    """
    import cellnet

    from homogenisation.permeability import effective_permeability, wiener_bounds

    net = cellnet.square_lattice(int(n), int(n), spacing, periodic=True)
    vals, ema_s, lows, ups = [], [], [], []
    for s in range(int(n_seeds)):
        rng = np.random.default_rng(seed0 + s)
        if distribution == "lognormal":
            kap = kappa0 * np.exp(sigma * rng.standard_normal(net.n_walls))
        elif distribution == "discrete":
            v = np.asarray(values, float)
            kap = kappa0 * rng.choice(v, size=net.n_walls, p=np.asarray(probs, float))
        else:
            raise ValueError(f"distribution: expected 'lognormal' or 'discrete', got "
                             f"{distribution!r}")
        K = effective_permeability(net, kap)
        vals.append(np.trace(K) / 2.0 / (kappa0 * spacing))
        ema_s.append(ema_conductance(kap) / kappa0)
        lo, up = wiener_bounds(net, kap)
        lows.append(np.trace(lo) / 2.0 / (kappa0 * spacing))
        ups.append(np.trace(up) / 2.0 / (kappa0 * spacing))
    if distribution == "lognormal":
        ema = ema_lognormal(sigma)
    else:
        ema = ema_conductance(np.asarray(values, float), np.asarray(probs, float))
    mean, ci, std = confidence_interval(vals, confidence)
    return dict(n=int(n), sigma=float(sigma), distribution=distribution, mean=mean, ci=ci,
                std=std, ema=float(ema), ema_samples=float(np.mean(ema_s)),
                relative_difference=(mean - ema) / ema, values=np.array(vals),
                bounds=(float(np.mean(lows)), float(np.mean(ups))))
