"""The experimenter's permeability: impose a potential drop across a bounded tissue, divide
flux by gradient (see :doc:`/theory/homogenisation`).

Set-up (choices made here)
--------------------------
* The sample is a bounded (non-periodic) :class:`cellnet.CellNetwork`. Direction ``d``
  (``direction``) is the axis of the imposed drop.
* **Baths.** The cells whose centre lies within ``face_depth`` of the smallest (largest)
  centre coordinate along ``d`` form the ``-`` (``+``) bath layer, or the two sets of cells
  given as ``face_cells``. Their potentials are held at ``+dpsi/2`` (the ``-`` face, low
  ``x``) and ``-dpsi/2`` (the ``+`` face); every other cell conserves water,
  ``sum_j g_ij (psi_j - psi_i) = 0``, and the sides are no-flux.
* **Solve** (``boundary="dirichlet"``, default): exactly that linear problem, one sparse LU
  of the free cells' block of the Laplacian. ``boundary="pin"`` instead runs the tissue
  model: each bath cell exchanges with its reservoir through the bulk exchange
  ``k_i V_i (psi*_i - psi_i)`` with ``k_i`` ``pin_strength`` times its total wall
  conductance over its volume, ``cellnet.Tissue(network, E=E, tau=inf, kappa=kappa,
  k=k_pin, psi_star=...).steady_state()`` (growth off, ``pi = 0`` so ``psi = p``, ``dpsi``
  small against ``E``); the bath potentials then differ from the reservoirs' by a relative
  ``O(1/pin_strength)`` (about 1e-7 at the default).
* **Wall fluxes** ``q_b = g_b (psi_i - psi_j)`` from ``i = edges[b, 0]`` to ``j``, with
  ``g_b = kappa_b A_b``. The total flux ``Q`` is the sum of the wall fluxes out of the
  ``-`` bath cells into the others; by conservation it equals the flux through every cut of
  the sample, and the flux through the mid cross-section (the walls whose bond crosses the
  plane half-way between the baths) is reported beside it (``Q_mid``). No flux is computed
  as a rate times a potential difference at a pinned cell (``k V (psi* - psi)``: a tiny
  difference times a huge rate, which loses most digits).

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


def _face_mask(name, cells, n):
    arr = np.asarray(cells)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise ValueError(f"{name}: a boolean mask must have shape ({n},), got {arr.shape}")
        mask = arr.copy()
    else:
        if arr.dtype.kind not in "iu" or arr.ndim != 1:
            raise ValueError(f"{name}: must be cell indices or a boolean mask of the cells")
        if arr.size and (arr.min() < 0 or arr.max() >= n):
            raise ValueError(f"{name}: cell index out of range 0..{n - 1}")
        mask = np.zeros(n, dtype=bool)
        mask[arr] = True
    if not mask.any():
        raise ValueError(f"{name}: holds no cell")
    return mask


def _dirichlet_potential(network, g, fixed, value):
    """Solve ``sum_j g_ij (psi_j - psi_i) = 0`` on the free cells with ``psi = value`` on the
    ``fixed`` cells (one sparse LU of the free block of the Laplacian)."""
    import scipy.sparse.linalg

    L = network.laplacian(g).tocsr()
    free = ~fixed
    psi = np.where(fixed, value, 0.0)
    if free.any():
        A = L[free][:, free].tocsc()
        rhs = -(L[free][:, fixed] @ value[fixed])
        psi[free] = scipy.sparse.linalg.splu(A).solve(rhs)
    return psi


def measure_permeability(network, *, kappa=1.0, direction=0, dpsi=1e-3, E=1.0,
                         face_depth=None, band=0.5, pin_strength=1e6, boundary="dirichlet",
                         face_cells=None):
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
        lattices of :mod:`cellnet.tissues.network`, including the zig-zag side of a hexagonal patch).
    band : float in (0, 1]
        Central fraction of the span between the bath layers used by the interior estimate.
    pin_strength : float
        Bath exchange conductance relative to the cell's total wall conductance (only for
        ``boundary="pin"``).
    boundary : {"dirichlet", "pin"}
        ``"dirichlet"`` (default): the bath cells' potentials are held exactly at
        ``+-dpsi/2`` and the rest solves ``sum_j g_ij (psi_j - psi_i) = 0`` directly (one
        sparse LU); ``"pin"``: the bath cells exchange with reservoirs through the bulk
        exchange of :class:`cellnet.Tissue` (``k = pin_strength`` times their wall
        conductance), the elastic steady state of the tissue model, whose bath potentials
        differ from the reservoirs by a relative ``O(1/pin_strength)``.
    face_cells : (array_like, array_like), optional
        The ``-`` (``+dpsi/2``) and ``+`` (``-dpsi/2``) bath cells, as index arrays or boolean
        masks, instead of the layers found by ``face_depth`` (e.g. the cells of a label
        image touching two opposite sides).

    Returns
    -------
    dict
        ``K`` (= ``K_interior``, the estimate to report), ``K_interior``, ``K_two_point``
        (``[L]^2/([T][P])``), ``J`` (band flux density vector), ``G`` (band gradient),
        ``Q`` (total flux leaving the ``-`` bath cells through their walls to the other
        cells), ``Q_mid`` (flux through the mid cross-section; equal to ``Q`` by
        conservation), ``water_potential`` (n,), ``n_cells``, ``n_band``, ``n_bath`` (two
        ints), ``steady_state`` (the :class:`cellnet.SteadyState` for ``"pin"``, None for
        ``"dirichlet"``). Every flux is a sum of wall fluxes ``g_b (psi_i - psi_j)``.

    Notes
    -----
    Which estimate to report: ``K_interior``. It measures flux density and gradient in the
    core of the sample, away from the baths, so it estimates the tissue's bulk
    (homogenised) permeability, the ``K`` of the continuum; on a lattice it is exact at every
    size and on irregular tissues it converges fast with the sample. ``K_two_point`` is what
    a bath-to-bath experiment would read on this finite sample: it adds the contact
    resistance of the two faces (cells cut by the faces, walls missing along them), an
    ``O(l/L)`` error for a sample of length ``L`` (e.g. exactly ``1/(2n)`` across a hexagonal
    patch of ``n`` rows), so two estimates 8 % apart on a small sample say that the sample is
    too short for its two-point value, not that ``K`` is uncertain.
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
    if boundary not in ("dirichlet", "pin"):
        raise ValueError(f"boundary: must be 'dirichlet' or 'pin' (got {boundary!r})")
    n = network.n_cells
    x = network.position[:, d]
    vol = np.asarray(network.volume, dtype=float)
    l = float(np.mean(vol)) ** (1.0 / dim)
    if face_cells is not None:
        try:
            lo_cells, hi_cells = face_cells
        except (TypeError, ValueError):
            raise ValueError("face_cells: must be a pair (cells of the - face, cells of the + "
                             "face)") from None
        lo = _face_mask("face_cells[0]", lo_cells, n)
        hi = _face_mask("face_cells[1]", hi_cells, n)
        if np.any(lo & hi):
            raise ValueError(f"face_cells: cell {int(np.argmax(lo & hi))} is in both faces")
    else:
        if face_depth is None:
            face_depth = 0.75 * l
        lo = x <= x.min() + face_depth
        hi = x >= x.max() - face_depth
        if np.any(lo & hi):
            raise ValueError("face_depth: the two bath layers overlap (sample too thin)")
    kap = _kappa_array(network, kappa)
    g = kap * network.wall_area
    i, j = network.edges[:, 0], network.edges[:, 1]
    psi_star = np.where(lo, 0.5 * dpsi, np.where(hi, -0.5 * dpsi, 0.0))
    if boundary == "dirichlet":
        ss = None
        psi = _dirichlet_potential(network, g, lo | hi, psi_star)
    else:
        cell_cond = (np.bincount(i, weights=g, minlength=n)
                     + np.bincount(j, weights=g, minlength=n))
        k_pin = np.where(lo | hi, pin_strength * cell_cond / vol, 0.0)
        tissue = Tissue(network, E=E, tau=np.inf, kappa=kap, k=k_pin, psi_star=psi_star)
        ss = tissue.steady_state()
        psi = ss.water_potential
    q = g * (psi[i] - psi[j])                      # flux from i to j across wall b
    # what leaves the - bath cells through their walls (a sum of wall fluxes: never the
    # difference of a huge pin rate times a tiny potential difference)
    Q = float(q[lo[i] & ~lo[j]].sum() - q[lo[j] & ~lo[i]].sum())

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
    return dict(K=float(K_int), K_interior=float(K_int), K_two_point=float(K_2p), J=J, G=G,
                Q=Q, Q_mid=Q_mid, water_potential=psi, n_cells=n, n_band=int(inb.sum()),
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
    from homogenisation.permeability import effective_permeability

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
