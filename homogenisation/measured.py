"""The experimenter's permeability: impose a potential drop across a bounded tissue, divide
flux by gradient (see :doc:`/theory/homogenisation`).

Set-up (choices made here)
--------------------------
* The sample is a bounded (non-periodic) :class:`cellnet.CellNetwork`. Direction ``d``
  (``direction``) is the axis of the imposed drop.
* **Baths.** The cells whose centre lies within ``face_depth`` of the smallest (largest)
  centre coordinate along ``d`` form the ``-`` (``+``) bath layer. Each bath cell exchanges
  water with a reservoir of potential ``+dpsi/2`` (the ``-`` face, low ``x``) or ``-dpsi/2``
  (the ``+`` face) through the tissue's bulk exchange ``k_i V_i (psi*_i - psi_i)``, with a
  rate ``k_i`` chosen ``pin_strength`` times larger than the cell's total wall conductance
  divided by its volume; elsewhere ``k = 0`` and there is no outer exchange (no-flux sides).
  The bulk exchange is used rather than the outer-wall exchange because it needs no
  boundary-face bookkeeping (corner cells of a lattice, Voronoi cells touching two sides).
  The finite ``pin_strength`` only makes the bath cells' potentials differ from the
  reservoirs' by a relative ``O(1/pin_strength)``; the *interior* estimate below uses only
  the computed potentials and fluxes, so it does not depend on that correction at all, and
  the two-point estimate uses the computed bath-cell potentials, not the reservoir values.
* **Run.** ``cellnet.Tissue(network, E=E, tau=inf, kappa=kappa, k=k_pin, psi_star=...)``
  ``.steady_state()``: the purely elastic steady state at fixed grown volume (growth off).
  ``pi = 0`` so ``psi = p``; ``dpsi`` is kept small against ``E`` (default
  ``1e-3 E``) so the volumes barely change (the volume factor of the bulk exchange only
  touches the bath cells).
* **Wall fluxes** ``q_b = g_b (psi_i - psi_j)`` from ``i = edges[b, 0]`` to ``j``, with
  ``g_b = kappa_b A_b``. The total flux ``Q`` is the water taken up from the ``+dpsi/2``
  reservoir; by conservation it equals the flux through every cut of the sample, and the
  flux through the mid cross-section (the walls whose bond crosses the plane half-way
  between the baths) is reported beside it (``Q_mid``).

Estimates
---------
``K_interior`` (the primary estimate): in the *band* of cells whose centres lie in the
central fraction ``band`` of the span between the two bath layers::

    J = (1/|B|) sum_b w_b q_b d_b,          w_b = (1[i in B] + 1[j in B]) / 2,

the volume-averaged flux density (``|B|`` the band's volume; for a sample with straight
sides this is the flux through a cross-section per unit area, averaged over the
cross-sections of the band), and ``G`` the least-squares slope of ``psi`` against the
cell-centre coordinate along ``d`` over the band cells; ``K_interior = -J_d / G``. For a
lattice under a uniform gradient this is exactly ``K`` of the periodic cell problem.

``K_two_point``: the bath-to-bath measurement ``K = Q L / (A Delta psi)`` with
``Delta psi`` the difference of the *mean computed* potentials of the two bath layers,
``L`` the distance between the mean centre coordinates of the two layers and
``A = |Omega_L| / L``, ``|Omega_L|`` the volume between the layers' centres (all non-bath
cells plus half of each bath cell). It includes the contact (boundary-layer) resistance of
the faces, so it converges like ``O(l/L)`` rather than exponentially.

Length: ``l`` is whatever the caller's builder uses (``K`` is returned in the units of
``kappa`` times length); :func:`measured_permeability` reports ``K/kappa``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["measure_permeability", "measured_permeability", "MeasuredPermeability"]


def _kappa_array(network, kappa):
    if callable(kappa):
        kappa = kappa(network)
    k = np.asarray(kappa, dtype=float)
    if k.ndim == 0:
        k = np.full(network.n_walls, float(k))
    if k.shape != (network.n_walls,):
        raise ValueError(f"kappa: expected a scalar, shape ({network.n_walls},) or a callable "
                         f"of the network, got shape {k.shape}")
    if not np.all(np.isfinite(k)) or np.any(k < 0):
        raise ValueError("kappa: must be finite and >= 0")
    return k


def measure_permeability(network, *, kappa=1.0, direction=0, dpsi=1e-3, E=1.0,
                         face_depth=None, band=0.5, pin_strength=1e6):
    """Measure ``K_dd`` of one bounded network by imposing a potential drop along ``direction``.

    Parameters
    ----------
    network : cellnet.CellNetwork
        Bounded network (``periodic`` False), ``dim >= 1``.
    kappa : float, (m,) array or callable(network) -> (m,)
        Wall permeability per unit wall area, ``[L]/([T][P])``.
    direction : int
        Axis ``d`` of the imposed drop.
    dpsi : float
        Potential difference between the two reservoirs, ``[P]`` (``+dpsi/2`` at low ``x_d``).
    E : float
        Elastic modulus of the cells, ``[P]`` (does not affect ``K``; keep ``dpsi << E``).
    face_depth : float, optional
        Thickness of the bath layers, measured from the extreme cell centres, ``[L]``;
        default ``0.75 l`` with ``l = (mean cell volume)^(1/dim)`` (one cell layer on the
        lattices of :mod:`cellnet.network`, including the zig-zag side of a hexagonal patch).
    band : float in (0, 1]
        Central fraction of the span between the bath layers used by the interior estimate.
    pin_strength : float
        Bath exchange conductance relative to the cell's total wall conductance.

    Returns
    -------
    dict
        ``K_interior``, ``K_two_point`` (``[L]^2/([T][P])``), ``J`` (band flux density
        vector), ``G`` (band gradient), ``Q`` (total flux from the ``+dpsi/2`` reservoir),
        ``Q_mid`` (flux through the mid cross-section), ``n_cells``, ``n_band``, ``n_bath``
        (two ints), ``steady_state`` (the :class:`cellnet.SteadyState`).
    """
    from cellnet.tissue import Tissue

    if network.periodic:
        raise ValueError("network: measure_permeability needs a bounded (non-periodic) network")
    dim = network.dim
    d = int(direction)
    if not 0 <= d < dim:
        raise ValueError(f"direction: must be in 0..{dim - 1}, got {direction}")
    if not (0 < band <= 1):
        raise ValueError(f"band: must lie in (0, 1], got {band}")
    n = network.n_cells
    x = network.position[:, d]
    vol = np.asarray(network.volume, dtype=float)
    l = float(np.mean(vol)) ** (1.0 / dim)
    if face_depth is None:
        face_depth = 0.75 * l
    lo = x <= x.min() + face_depth
    hi = x >= x.max() - face_depth
    if np.any(lo & hi):
        raise ValueError("face_depth: the two bath layers overlap (sample too thin)")
    kap = _kappa_array(network, kappa)
    g = kap * network.wall_area
    i, j = network.edges[:, 0], network.edges[:, 1]
    cell_cond = np.bincount(i, weights=g, minlength=n) + np.bincount(j, weights=g, minlength=n)
    k_pin = np.where(lo | hi, pin_strength * cell_cond / vol, 0.0)
    psi_star = np.where(lo, 0.5 * dpsi, np.where(hi, -0.5 * dpsi, 0.0))
    tissue = Tissue(network, E=E, tau=np.inf, kappa=kap, k=k_pin, psi_star=psi_star)
    ss = tissue.steady_state()
    psi = ss.water_potential
    q = g * (psi[i] - psi[j])                      # flux from i to j across wall b
    inflow = k_pin * ss.volume * (psi_star - psi)
    Q = float(inflow[lo].sum())

    # interior band
    x_lo, x_hi = x[lo].max(), x[hi].min()
    mid = 0.5 * (x_lo + x_hi)
    half = 0.5 * band * (x_hi - x_lo)
    inb = (x >= mid - half) & (x <= mid + half) & ~lo & ~hi
    for e in range(dim):  # keep away from the no-flux sides too: the central core
        if e != d:
            y = network.position[:, e]
            c, hw = 0.5 * (y.min() + y.max()), 0.5 * band * (y.max() - y.min())
            inb &= (y >= c - hw) & (y <= c + hw)
    if inb.sum() < 2:
        raise ValueError("band: fewer than two cells in the measurement band")
    dvec = network.bond_vectors()
    w = 0.5 * (inb[i].astype(float) + inb[j].astype(float))
    J = (w * q) @ dvec / vol[inb].sum()
    xb = x[inb] - x[inb].mean()
    G = float(xb @ (psi[inb] - psi[inb].mean()) / (xb @ xb))
    K_int = -J[d] / G

    # mid cross-section: walls whose bond crosses the plane x = mid
    xi, xj = x[i], x[i] + dvec[:, d]
    cross_fwd = (xi < mid) & (xj >= mid)
    cross_bwd = (xj < mid) & (xi >= mid)
    Q_mid = float(q[cross_fwd].sum() - q[cross_bwd].sum())

    # two-point (bath-to-bath) estimate
    L = float(x[hi].mean() - x[lo].mean())
    dps = float(psi[lo].mean() - psi[hi].mean())
    vol_between = vol[~lo & ~hi].sum() + 0.5 * vol[lo | hi].sum()
    A = vol_between / L
    K_2p = Q_mid * L / (A * dps)
    return dict(K_interior=float(K_int), K_two_point=float(K_2p), J=J, G=G, Q=Q,
                Q_mid=Q_mid, n_cells=n, n_band=int(inb.sum()),
                n_bath=(int(lo.sum()), int(hi.sum())), steady_state=ss)


@dataclass
class MeasuredPermeability:
    """Finite-size study of the measured permeability (:func:`measured_permeability`).

    Attributes
    ----------
    sizes : list
        The sizes passed to the builder.
    n_cells : ndarray of int
    K_interior, K_two_point : ndarray
        ``K_dd / kappa_ref`` of each sample (``kappa_ref`` = the scalar ``kappa``, or 1 when
        ``kappa`` is an array / callable), in units of length.
    K_reference : ndarray or None
        ``K_dd / kappa_ref`` of the periodic counterpart of each size (cell problem,
        :func:`homogenisation.effective_permeability`), or the given reference.
    error_interior, error_two_point : ndarray or None
        Relative errors against ``K_reference``.
    rate_two_point : float or None
        Fitted exponent ``r`` of ``error_two_point ~ C n_cells^(-r/dim)``, i.e. the order in
        the inverse sample width (1 for a contact-resistance error ``O(l/L)``); NaN if the
        errors are at round-off.
    details : list of dict
        The :func:`measure_permeability` output of each size.
    """

    sizes: list
    n_cells: np.ndarray
    K_interior: np.ndarray
    K_two_point: np.ndarray
    K_reference: np.ndarray | None
    error_interior: np.ndarray | None
    error_two_point: np.ndarray | None
    rate_two_point: float | None
    details: list = field(default_factory=list, repr=False)

    def table(self):
        """Rows (list of dict) for CSV output."""
        rows = []
        for a in range(len(self.sizes)):
            row = dict(size=self.sizes[a], n_cells=int(self.n_cells[a]),
                       K_interior=float(self.K_interior[a]),
                       K_two_point=float(self.K_two_point[a]))
            if self.K_reference is not None:
                row.update(K_reference=float(self.K_reference[a]),
                           error_interior=float(self.error_interior[a]),
                           error_two_point=float(self.error_two_point[a]))
            rows.append(row)
        return rows


def measured_permeability(network_builder, sizes, *, kappa=1.0, direction=0,
                          periodic_builder=None, reference=None, **options):
    """The experimenter's measurement of ``K_dd`` on samples of growing size.

    Parameters
    ----------
    network_builder : callable(size) -> cellnet.CellNetwork
        Builds the bounded sample of a given size, e.g.
        ``lambda n: cellnet.hex_lattice(n, n)``.
    sizes : sequence
        Sizes passed to the builders (increasing).
    kappa : float, (m,) array or callable(network) -> (m,) array
        Wall permeability per unit wall area, ``[L]/([T][P])``.
    direction : int
        Axis of the imposed drop.
    periodic_builder : callable(size) -> periodic CellNetwork, optional
        The periodic counterpart; its cell-problem ``K_dd`` (same ``kappa``) is the reference
        of each size (e.g. the periodic Voronoi tessellation of the same generators).
    reference : float, optional
        A fixed reference ``K_dd / kappa_ref`` instead (e.g. 1 for the square and hexagonal
        lattices with ``l`` = centre distance).
    **options
        Passed to :func:`measure_permeability` (``dpsi``, ``E``, ``face_depth``, ``band``,
        ``pin_strength``).

    Returns
    -------
    MeasuredPermeability
    """
    from .permeability import effective_permeability

    sizes = list(sizes)
    kref = float(kappa) if np.ndim(kappa) == 0 and not callable(kappa) else 1.0
    details, K_int, K_2p, n_cells, K_ref = [], [], [], [], []
    for size in sizes:
        net = network_builder(size)
        res = measure_permeability(net, kappa=kappa, direction=direction, **options)
        details.append(res)
        K_int.append(res["K_interior"] / kref)
        K_2p.append(res["K_two_point"] / kref)
        n_cells.append(net.n_cells)
        if periodic_builder is not None:
            pnet = periodic_builder(size)
            kp = kappa(pnet) if callable(kappa) else kappa
            K_ref.append(effective_permeability(pnet, kp)[direction, direction] / kref)
    K_int, K_2p, n_cells = np.array(K_int), np.array(K_2p), np.array(n_cells)
    if periodic_builder is not None:
        K_ref = np.array(K_ref)
    elif reference is not None:
        K_ref = np.full(len(sizes), float(reference))
    else:
        K_ref = None
    err_i = err_2 = rate = None
    if K_ref is not None:
        err_i = np.abs(K_int / K_ref - 1.0)
        err_2 = np.abs(K_2p / K_ref - 1.0)
        dim = details[0]["J"].size
        ok = err_2 > 1e-12
        if ok.sum() >= 2:
            width = n_cells[ok] ** (1.0 / dim)
            rate = float(-np.polyfit(np.log(width), np.log(err_2[ok]), 1)[0])
        else:
            rate = float("nan")
    return MeasuredPermeability(sizes=sizes, n_cells=n_cells, K_interior=K_int,
                                K_two_point=K_2p, K_reference=K_ref, error_interior=err_i,
                                error_two_point=err_2, rate_two_point=rate, details=details)
