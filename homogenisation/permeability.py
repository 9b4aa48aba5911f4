"""Effective permeability of a periodic cell network: the discrete cell problem (:doc:`/theory/homogenisation`).

Setting
-------
Water flows across wall ``b`` between cells ``i = edges[b, 0]`` and ``j = edges[b, 1]`` at the
volume rate ``g_b (psi_j - psi_i)`` with the wall conductance ``g_b = kappa_b A_b``
(``kappa`` per unit wall area, ``[L] / ([T] [P])``; ``A_b = wall_area[b]``, 2D: wall length
times unit thickness). The bond vector ``d_b = bond_vectors()[b]`` points from ``i`` to the
image of ``j`` across the wall.

Under a macroscopic potential gradient ``G`` the potential is ``psi_i = G . (x_i + chi_i)``
with a periodic corrector ``chi`` (n, dim) solving, at every cell,

    sum over the walls of the cell  g_b (d_b + chi_j - chi_i) = 0      (one equation per dim),

and the mean flux per unit area is ``J = K G`` with::

    K = (1/|cell|) sum_b g_b (d_b + chi_j - chi_i) (x) d_b,   |cell| = |det(lattice_vectors)|

(the volume of one period; 2D: its area times unit thickness). ``K`` has the unit
``[L]^2 / ([T] [P])`` (flux per area per potential gradient). ``K`` is symmetric and equals
``(1/|cell|) sum_b g_b w_b (x) w_b`` with ``w_b = d_b + chi_j - chi_i`` (the energy form).
"""

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph
import scipy.sparse.linalg

__all__ = ["effective_permeability", "wiener_bounds"]

# relative asymmetry of K accepted as round-off before symmetrising
_SYMMETRY_RTOL = 1e-8


def _check_network(network):
    if not getattr(network, "periodic", False):
        raise ValueError("network: effective_permeability needs a periodic network "
                         "(build it with periodic=True)")
    return abs(float(np.linalg.det(network.lattice_vectors)))


def _conductance(network, kappa):
    """Validated wall conductances ``g_b = kappa_b * wall_area_b`` (m,)."""
    m = network.n_walls
    try:
        k = np.asarray(kappa, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"kappa: must be a real scalar or an array of shape ({m},)") from None
    if k.ndim == 0:
        k = np.full(m, float(k))
    elif k.shape != (m,):
        raise ValueError(f"kappa: expected a scalar or shape ({m},) (one value per wall), "
                         f"got shape {k.shape}")
    if not np.isfinite(k).all():
        b = int(np.argmax(~np.isfinite(k)))
        raise ValueError(f"kappa: must be finite (got {k[b]} at wall {b})")
    if np.any(k < 0):
        b = int(np.argmax(k < 0))
        raise ValueError(f"kappa: must be >= 0 (got {k[b]} at wall {b})")
    return k * network.wall_area, k


def _corrector(network, g, d):
    """Periodic corrector chi (n, dim) and the incidence matrix B (m, n).

    Solves ``(B^T diag(g) B) chi = -B^T diag(g) d`` (the cell problem). The matrix is the
    negative graph Laplacian: singular with the constants (one per connected component of the
    walls with g > 0) as null space; one cell per component is pinned to chi = 0 (K does not
    depend on the constant). One sparse LU factorisation, ``dim`` right-hand sides.
    """
    n, dim = network.n_cells, network.dim
    B = network.incidence().tocsr()
    chi = np.zeros((n, dim))
    if n == 1:
        return chi, B
    A = (B.T @ scipy.sparse.diags(g) @ B).tocsr()
    rhs = -(B.T @ (g[:, None] * d))
    # pin the first cell of each connected component of the conducting graph
    _, labels = scipy.sparse.csgraph.connected_components(A, directed=False)
    _, first = np.unique(labels, return_index=True)
    free = np.ones(n, dtype=bool)
    free[first] = False
    if free.any():
        idx = np.flatnonzero(free)
        Ar = A[idx][:, idx].tocsc()
        solve = scipy.sparse.linalg.factorized(Ar)
        sol = np.column_stack([solve(np.ascontiguousarray(rhs[idx, a])) for a in range(dim)])
        chi[idx] = sol
    return chi, B


def _symmetrise(K, what):
    scale = np.max(np.abs(K))
    asym = np.max(np.abs(K - K.T))
    if scale > 0 and asym > _SYMMETRY_RTOL * scale:
        raise RuntimeError(f"{what}: asymmetry {asym:.3e} relative to max |K| = {scale:.3e} is "
                           f"above round-off; the cell problem was not solved accurately")
    return 0.5 * (K + K.T)


def effective_permeability(network, kappa=1.0, *, return_corrector=False):
    """Effective permeability tensor of a periodic network (the discrete cell problem).

    Parameters
    ----------
    network : cellnet.CellNetwork
        A periodic network (``network.periodic``); ``lattice_vectors`` define one period.
    kappa : float or array_like, shape (m,)
        Wall permeability per unit wall area, ``[L] / ([T] [P])`` (flux per wall area per
        potential difference), finite and >= 0; a scalar applies to every wall.
    return_corrector : bool
        Also return the corrector ``chi`` (n, dim), ``[L]`` (cell 0 of each conducting
        component pinned to zero).

    Returns
    -------
    K : ndarray, shape (dim, dim)
        ``K = (1/|cell|) sum_b g_b (d_b + chi_j - chi_i) (x) d_b`` with ``g_b = kappa_b A_b``,
        ``d_b = bond_vectors()[b]``, ``|cell| = |det(lattice_vectors)|`` and ``chi`` the
        periodic corrector of ``sum_b g_b (d_b + chi_j - chi_i) = 0`` at every cell. Unit
        ``[L]^2 / ([T] [P])``. Symmetrised after checking the asymmetry is at round-off
        (RuntimeError otherwise). For one cell per period ``chi = 0`` and ``K`` is the Voigt
        value ``(1/|cell|) sum_b g_b d_b (x) d_b``.

    Notes
    -----
    Exact prefactors, with ``l`` the centre-to-centre distance of neighbouring cells (for the
    square and cubic lattices also the cell side; for the chain the cell length):

    * periodic chain, cells of length ``l``: ``K = kappa l``;
    * square lattice, spacing ``l``: ``K = kappa l I``;
    * cubic lattice, spacing ``l``: ``K = kappa l I``;
    * hexagonal lattice, centre distance ``l`` (wall length ``l/sqrt(3)``, cell area
      ``sqrt(3)/2 l^2``): ``K = (1/A) (l/sqrt(3)) kappa sum_{3 walls} d d^T
      = (2/(sqrt(3) l^2)) (kappa l/sqrt(3)) (3/2) l^2 I = kappa l I``.

    ``K`` does not depend on where each node sits in its cell for fixed conductances: moving
    node ``i`` by ``u_i`` changes ``d_b`` by ``u_j - u_i`` and the corrector absorbs it
    (``chi_i -> chi_i - u_i``).

    Raises
    ------
    ValueError
        ``network`` not periodic; ``kappa`` of the wrong shape, not finite or negative.
    """
    vol = _check_network(network)
    g, _ = _conductance(network, kappa)
    d = network.bond_vectors()
    chi, B = _corrector(network, g, d)
    w = d + B @ chi
    # Energy form K = (1/|cell|) sum_b g_b w_b (x) w_b: equal to the flux form
    # sum_b g_b w_b (x) d_b at the exact corrector (the cell equations make the difference
    # vanish) but symmetric by construction and only quadratically sensitive to the
    # corrector's round-off: measured with kappa over 16 decades, the flux form is 0.65 % off
    # the exact series value, the energy form 1.5e-10.
    _symmetrise((w.T * g) @ d / vol, "effective_permeability")  # accuracy check (flux form)
    K = (w.T * g) @ w / vol
    K = 0.5 * (K + K.T)
    if return_corrector:
        return K, chi
    return K


def wiener_bounds(network, kappa=1.0):
    """Wiener-type bounds ``lower <= K <= upper`` (Loewner order) on the effective permeability.

    Parameters
    ----------
    network : cellnet.CellNetwork
        A periodic network.
    kappa : float or array_like, shape (m,)
        Wall permeability per unit wall area, as in :func:`effective_permeability`.

    Returns
    -------
    lower, upper : ndarray, shape (dim, dim)
        ``upper`` (arithmetic / Voigt) is ``(1/|cell|) sum_b g_b d_b (x) d_b``: the cell-problem
        energy with the corrector set to zero. Since ``G.K G`` is the *minimum* over periodic
        correctors of ``(1/|cell|) sum_b g_b ((d_b + chi_j - chi_i) . G)^2``,
        ``upper - K`` is positive semidefinite.

        ``lower`` (harmonic / Reuss type) comes from the dual (complementary-energy)
        principle ``J.K^{-1} J = min over divergence-free periodic wall fluxes q with mean flux
        J of (1/|cell|) sum_b q_b^2 / g_b``, with the trial flux of the same network with
        *uniform* kappa (``q_b = A_b w0_b . G0``, ``w0_b = d_b + chi0_j - chi0_i``, ``chi0``
        the uniform-kappa corrector). Writing ``K0 = (1/|cell|) sum_b A_b w0_b (x) w0_b`` (the
        effective permeability per unit kappa) and
        ``S = (1/|cell|) sum_b (A_b / kappa_b) w0_b (x) w0_b``, this gives
        ``lower = K0 S^{-1} K0``. It is exact for uniform kappa (``lower = kappa K0``) and for
        series layering along a lattice axis (e.g. square lattice, kappa varying only across
        the x-walls column by column: ``lower_xx = l * harmonic mean of kappa``); it is the
        network analogue of the Reuss bound (harmonic mean of kappa times ``K0``). If a wall
        carrying trial flux has ``kappa_b = 0`` the trial flux is inadmissible and ``lower``
        is the zero matrix (a valid but trivial bound).
    """
    vol = _check_network(network)
    g, k = _conductance(network, kappa)
    d = network.bond_vectors()
    upper = _symmetrise((d.T * g) @ d / vol, "wiener_bounds")

    A = network.wall_area
    chi0, B = _corrector(network, A.astype(np.float64), d)
    w0 = d + B @ chi0
    K0 = _symmetrise((w0.T * A) @ w0 / vol, "wiener_bounds")
    carries = np.linalg.norm(w0, axis=1) * A > 1e-12 * max(np.max(np.abs(w0)), 1e-300) * \
        max(np.max(A), 1e-300)
    if np.any(carries & (k == 0)):
        return np.zeros_like(upper), upper
    with np.errstate(divide="ignore"):
        weight = np.where(carries, A / np.where(k > 0, k, 1.0), 0.0)
    S = _symmetrise((w0.T * weight) @ w0 / vol, "wiener_bounds")
    lower = _symmetrise(K0 @ np.linalg.solve(S, K0), "wiener_bounds")
    return lower, upper
