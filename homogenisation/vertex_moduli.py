r"""The in-plane elasticity of a pressurised vertex tissue: a periodic cell problem.

A 2D tissue of the vertex model (:class:`cellnet.VertexTissue`) is a network of elastic walls,
tension ``T_w = Y_w (l_w/L_w - 1)``, enclosing cells of water held at given areas (volumes, unit
thickness) whose pressures ``p_c`` are the multipliers of the area constraints. On the scale of
many cells it is a prestressed elastic solid. This module computes that solid's incremental
moduli from one period of a periodic tissue (see :doc:`/theory/homogenisation`, section "The
continuum of the vertex model", for the derivation and the closed form of the honeycomb).

The periodic cell problem
-------------------------
Unknowns: the vertex positions ``x_v`` of one period and the lattice vectors, the columns of
``B`` (a vertex's image with the integer offset ``n`` sits at ``x_v + B n``); the cell
pressures ``p_c``. The Lagrangian ``L = W - sum_c p_c (A_c - V_c)`` with the wall energy
``W = sum_w Y_w L_w e_w^2/2``, ``e_w = l_w/L_w - 1``, is made stationary in ``x``, ``p`` and
the symmetric stretch ``U`` of ``B = U B_0`` (the box's rotation and the translations are rigid
motions: the rotation is left out, one vertex is pinned). Stationarity in ``B`` says the
tissue is free: its macroscopic (Cauchy) stress, by the virial theorem

``sigma = sigma_w - pbar 1``, ``sigma_w = (1/|box|) sum_w T_w l_w (x) l_w / l_w``,
``pbar = sum_c p_c A_c/|box|``,

vanishes. Newton on the KKT system (sparse, exact Hessians), backtracking on the residual.

Incremental moduli
------------------
About that prestressed free state the box is given a small strain ``eps`` (``delta B = eps B``)
and the vertices relax, linearised (the exact derivative, no finite differences). Two
constraints on the cells are offered:

- *drained* (``stiffness``): the cells' pressures are held (water moves freely between the
  cells of a period), the areas follow;
- *fixed volumes* (``stiffness_fixed_volumes``): each cell keeps its share of the box,
  ``delta V_c = V_c tr(eps)`` (no water moves between cells); the uniform pressure mode, which
  the microscale leaves undetermined at a given box, does not enter the wall stress.

The reported tangent is that of the wall-network stress, ``d sigma_w / d eps``, the pressure
set apart: the poromorphoelastic continuum (:class:`continuum.MorphoelasticField`) carries the
turgor as a field of its own, ``T = T_s(A) - p 1``, so ``sigma_w`` is its solid stress ``T_s``
and at fixed turgor the total stress changes by ``delta T_s`` alone. For the regular honeycomb
the two constraints give the same tensor (every cell's area is the box's over the number of
cells whatever the vertices do). The tensors are in Voigt form, rows ``(sigma_xx, sigma_yy,
sigma_xy)``, columns ``(eps_xx, eps_yy, gamma_xy = 2 eps_xy)``.

The continuum's moduli
----------------------
The neo-Hookean solid of the continuum, ``T_s = J_A^-1 mu (A A^T - 1) + lam (J_A - 1) 1`` in
plane strain (``A_33 = 1``), prestressed at ``A_0 = alpha 1`` (in-plane), has the turgor
``p_0 = mu u + lam (alpha^2 - 1)`` with ``u = 1 - alpha^-2`` and the incremental Cauchy moduli

``delta T_s = 2 mu eps + (lam alpha^2 - mu u) tr(eps) 1``: shear ``G = mu``, 2D bulk
``K = lam alpha^2 + mu (1 - u)``.

Matching ``G``, ``K`` and ``p_0`` to the vertex tissue's drained shear and bulk moduli and its
mean pressure gives ``mu = G``, ``u = (sqrt(K^2 + 4 G p_0) - K)/(2 G)``,
``alpha = (1 - u)^(-1/2)``, ``lam = (K - G (1 - u)) (1 - u)``: a continuum whose reference
mesh is the tissue's present shape starts from ``G_0 = diag(1/alpha, 1/alpha, 1)`` and turgor
``p_0``, and responds to small strains as the walls do.

Units: lengths ``[L]`` of the geometry; ``Y`` force per unit thickness (a 1D modulus,
``[P][L]``); moduli and pressures ``[P] = [Y]/[L]``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["vertex_elasticity", "VertexElasticity", "honeycomb_moduli",
           "neo_hookean_parameters", "isotropic_parts"]

_R = np.array([[0.0, 1.0], [-1.0, 0.0]])      # y_a x y_b = y_a^T R y_b


# ------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------

@dataclass
class VertexElasticity:
    """Effective in-plane elasticity of a pressurised periodic vertex tissue.

    Attributes
    ----------
    stiffness : ndarray (3, 3)
        Drained tangent of the wall-network stress (cells at held pressures), Voigt form
        (rows ``sigma_xx, sigma_yy, sigma_xy``; columns ``eps_xx, eps_yy, gamma_xy``),
        ``[P]``: the continuum's ``d T_s / d eps`` about the prestressed state.
    stiffness_fixed_volumes : ndarray (3, 3)
        The same at fixed cell volumes (each cell keeps its share of the box), ``[P]``.
    bulk, shear : float
        Isotropic parts of ``stiffness``: 2D bulk modulus ``K = (C11 + C22 + 2 C12)/4``
        (``delta tr(sigma)/2`` per areal strain ``tr(eps)``) and shear modulus
        ``G = ((C11 + C22 - 2 C12)/4 + C66)/2``, ``[P]``.
    shear_fixed_volumes : float
        ``G`` of ``stiffness_fixed_volumes``, ``[P]``.
    anisotropy : float
        Distance of ``stiffness`` from its isotropic part, relative:
        ``|C - C_iso| / |C_iso|`` (Frobenius; 0 for the honeycomb).
    pressure : float
        Mean turgor ``pbar = sum_c p_c A_c / |box|`` of the prestressed state, ``[P]``.
    pressure_spread : float
        Area-weighted standard deviation of the cells' pressures over ``pbar`` (0 for the
        honeycomb).
    stress : ndarray (2, 2)
        The wall-network stress ``sigma_w`` of the prestressed state (``= pbar 1`` when the
        tissue is free), ``[P]``.
    tension : ndarray (n_walls,)
        Wall tensions ``T_w``, ``[Y]``.
    cell_pressure, cell_area : ndarray (n_cells,)
        ``p_c`` (``[P]``) and ``A_c`` (``[L]^2``) of the prestressed state.
    cell_size : float
        ``l = sqrt(mean cell area)`` of the prestressed state, ``[L]`` (the regular
        honeycomb of side ``a``: ``l = (3 sqrt(3)/2)^(1/2) a``).
    vertices : ndarray (nv, 2)
        Vertex positions of the prestressed state (pinned vertex 0 kept in place), ``[L]``.
    lattice : ndarray (2, 2)
        Lattice vectors (columns) of the prestressed period, ``[L]``.
    mu, lam, alpha : float
        Parameters of :class:`continuum.MorphoelasticField` (plane strain) with these drained
        moduli and turgor: Lame moduli ``[P]`` and the elastic stretch ``alpha`` of the
        prestressed reference (module notes); ``nan`` where the match has no solution with
        ``lam > 0`` (``G <= 0`` or ``K <= G (1 - u)``).
    stats : dict
        ``newton_iterations``, ``residual`` (largest scaled KKT residual), ``total_stress``
        (largest ``|sigma|`` of the relaxed free state over ``pbar``), ``asymmetry``
        (``|C - C^T|/|C|`` before symmetrisation: the tangent of ``sigma_w`` carries the
        change of the mean turgor when cells of unequal pressure trade area, a term of the
        order of ``pressure_spread`` times the areas' scatter; ``stiffness`` is the symmetric
        part; 0 for the honeycomb).
    """

    stiffness: np.ndarray
    stiffness_fixed_volumes: np.ndarray
    bulk: float
    shear: float
    shear_fixed_volumes: float
    anisotropy: float
    pressure: float
    pressure_spread: float
    stress: np.ndarray
    tension: np.ndarray
    cell_pressure: np.ndarray
    cell_area: np.ndarray
    cell_size: float
    vertices: np.ndarray
    lattice: np.ndarray
    mu: float
    lam: float
    alpha: float
    stats: dict = field(default_factory=dict)


def isotropic_parts(C):
    """``(K, G)`` of a 2D Voigt stiffness: its isotropic projection, built from the rotation
    invariants ``C_iijj = C11 + C22 + 2 C12 = 4 K`` and ``C_ijij = C11 + C22 + 2 C66 =
    2 K + 4 G``."""
    C = np.asarray(C, dtype=float)
    c12 = 0.5 * (C[0, 1] + C[1, 0])
    K = (C[0, 0] + C[1, 1] + 2.0 * c12) / 4.0
    G = ((C[0, 0] + C[1, 1] - 2.0 * c12) / 4.0 + C[2, 2]) / 2.0
    return float(K), float(G)


def _isotropic_tensor(K, G):
    return np.array([[K + G, K - G, 0.0], [K - G, K + G, 0.0], [0.0, 0.0, G]])


def honeycomb_moduli(Y, side, strain):
    """Closed form: the regular honeycomb of elastic walls in tension.

    Parameters
    ----------
    Y : float
        Wall modulus (force per unit thickness, ``[P][L]``).
    side : float
        Present side ``a`` of the hexagons, ``[L]``.
    strain : float
        Wall strain ``s = a/L - 1`` (``L`` the rest length), > -1.

    Returns
    -------
    dict
        ``tension T = Y s``; ``pressure p = T/(sqrt(3) a)`` (free tissue);
        ``bulk K = Y/(2 sqrt(3) a)`` (drained: the cells at held pressure);
        ``shear G = T (T + 3 k a) / (2 sqrt(3) a (T + k a))`` with the axial wall stiffness
        ``k = Y/L``, i.e. ``G = Y s (3 + 4 s)/(2 sqrt(3) a (1 + 2 s))``
        (``-> (3/2) p`` as ``s -> 0``; ``0`` at zero tension: the honeycomb of slack walls is a
        mechanism); ``C11 = K + G``, ``C12 = K - G``, ``C66 = G`` (isotropic); and the
        internal relaxation factor ``(k - T/a)/(k + T/a)`` of the two vertex sublattices.
        All moduli and pressures ``[P]``. Derivation: :doc:`/theory/homogenisation`.
    """
    Y, a, s = float(Y), float(side), float(strain)
    if not (a > 0 and np.isfinite(a)):
        raise ValueError(f"side: must be finite and > 0, got {side!r}")
    if not (s > -1 and np.isfinite(s)):
        raise ValueError(f"strain: must be finite and > -1, got {strain!r}")
    L = a / (1.0 + s)
    T = Y * s
    k = Y / L
    K = Y / (2.0 * np.sqrt(3.0) * a)
    G = T * (T + 3.0 * k * a) / (2.0 * np.sqrt(3.0) * a * (T + k * a))
    return dict(tension=T, pressure=T / (np.sqrt(3.0) * a), bulk=K, shear=G,
                C11=K + G, C12=K - G, C66=G, relaxation=(k - T / a) / (k + T / a))


def neo_hookean_parameters(bulk, shear, pressure):
    """``(mu, lam, alpha)`` of the plane-strain neo-Hookean solid of
    :class:`continuum.MorphoelasticField` whose prestressed state ``A = alpha 1`` (in plane,
    ``A_33 = 1``) carries the turgor ``pressure`` and has the incremental 2D bulk and shear
    moduli ``bulk``, ``shear`` (module notes). ``nan`` where no match with ``lam > 0``
    exists."""
    K, G, p0 = float(bulk), float(shear), float(pressure)
    if not (G > 0 and K > 0 and p0 >= 0):
        return np.nan, np.nan, np.nan
    u = (np.sqrt(K * K + 4.0 * G * p0) - K) / (2.0 * G)
    lam = (K - G * (1.0 - u)) * (1.0 - u)
    if not (lam > 0 and u < 1):
        return np.nan, np.nan, np.nan
    return G, float(lam), float((1.0 - u) ** -0.5)


# ------------------------------------------------------------------------------------------
# geometry of one period: y = x_v + B n at every wall end and cell corner
# ------------------------------------------------------------------------------------------

class _Period:
    """The linear maps from ``z = (x (2 nv), vec B (4, row-major))`` to wall vectors and cell
    corners of a periodic 2D complex."""

    def __init__(self, geo):
        import scipy.sparse as sp

        wv = np.asarray(geo.wall_vertices, dtype=np.int64)
        wvo = np.asarray(geo.wall_vertex_offset, dtype=float)
        self.nv = nv = geo.vertices.shape[0]
        self.nw = nw = wv.shape[0]
        self.nc = nc = geo.n_cells
        self.nz = nz = 2 * nv + 4
        dn = wvo[:, 1] - wvo[:, 0]                     # (nw, 2) offset difference
        self.wall_ends = wv
        self.dn = dn
        rows, cols, vals = [], [], []
        for i in range(2):
            r = 2 * np.arange(nw) + i
            rows += [r, r]
            cols += [2 * wv[:, 1] + i, 2 * wv[:, 0] + i]
            vals += [np.ones(nw), -np.ones(nw)]
            for k in range(2):
                rows.append(r)
                cols.append(np.full(nw, 2 * nv + 2 * i + k))
                vals.append(dn[:, k])
        self.D = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                       np.concatenate(cols))),
                               shape=(2 * nw, nz))
        cv = [np.asarray(c, dtype=np.int64) for c in geo.cell_vertices]
        co = [np.asarray(o, dtype=float) for o in geo.cell_vertex_offset]
        sizes = np.array([c.size for c in cv])
        self.ncorner = n = int(sizes.sum())
        v = np.concatenate(cv)
        o = np.concatenate(co)
        cell = np.repeat(np.arange(nc), sizes)
        start = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        nxt = np.arange(n) + 1
        last = start + sizes - 1
        nxt[last] = start
        self.corner_cell, self.corner_next = cell, nxt
        rows, cols, vals = [], [], []
        for i in range(2):
            r = 2 * np.arange(n) + i
            rows.append(r)
            cols.append(2 * v + i)
            vals.append(np.ones(n))
            for k in range(2):
                rows.append(r)
                cols.append(np.full(n, 2 * nv + 2 * i + k))
                vals.append(o[:, k])
        self.P = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                       np.concatenate(cols))),
                               shape=(2 * n, nz))
        # sum_c w_c A_c = (1/2) y^T Q(w) y: blocks R/2 at (k, next k) and R^T/2 at (next k, k)
        a = np.repeat(2 * np.arange(n)[:, None], 2, axis=1) + np.arange(2)
        b = np.repeat(2 * nxt[:, None], 2, axis=1) + np.arange(2)
        self._qr = np.concatenate([a[:, 0], a[:, 1], b[:, 1], b[:, 0]])   # R entries (0,1),(1,0)
        self._qc = np.concatenate([b[:, 1], b[:, 0], a[:, 0], a[:, 1]])
        self._qs = np.concatenate([np.full(n, 0.5), np.full(n, -0.5), np.full(n, 0.5),
                                   np.full(n, -0.5)])
        self._qcell = np.tile(cell, 4)
        # cell-sum of corner quantities
        self.S = sp.csr_matrix((np.ones(n), (cell, np.arange(n))), shape=(nc, n))

    def z(self, x, B):
        return np.concatenate([np.ravel(x), np.ravel(B)])

    def Q(self, w):
        import scipy.sparse as sp

        n2 = 2 * self.ncorner
        return sp.csr_matrix((self._qs * np.asarray(w)[self._qcell], (self._qr, self._qc)),
                             shape=(n2, n2))

    def areas(self, z):
        y = (self.P @ z).reshape(-1, 2)
        yn = y[self.corner_next]
        cross = y[:, 0] * yn[:, 1] - y[:, 1] * yn[:, 0]
        return 0.5 * np.bincount(self.corner_cell, cross, minlength=self.nc)

    def area_jacobian(self, z):
        """``dA_c/dz`` (nc, nz), sparse."""
        import scipy.sparse as sp

        y = self.P @ z
        g = self.Q(np.ones(self.nc)) @ y             # each corner's gradient of its cell's area
        n = self.ncorner
        rows = np.repeat(self.corner_cell, 2)
        G = sp.csr_matrix((g, (rows, np.arange(2 * n))), shape=(self.nc, 2 * n))
        return (G @ self.P).tocsr()

    def walls(self, z, Y, L):
        """Wall vectors, lengths, tensions, force vectors ``g_w = T_w t_w`` and the 2x2
        Hessians ``(Y/L) t t^T + (T/l)(1 - t t^T)``."""
        d = (self.D @ z).reshape(-1, 2)
        l = np.hypot(d[:, 0], d[:, 1])
        t = d / l[:, None]
        T = Y * (l / L - 1.0)
        g = T[:, None] * t
        tt = t[:, :, None] * t[:, None, :]
        H = (Y / L)[:, None, None] * tt + (T / l)[:, None, None] * (np.eye(2) - tt)
        return d, l, T, g, H

    def energy(self, z, Y, L):
        d = (self.D @ z).reshape(-1, 2)
        l = np.hypot(d[:, 0], d[:, 1])
        return float(np.sum(0.5 * Y * L * (l / L - 1.0) ** 2))

    def wall_hessian(self, H):
        import scipy.sparse as sp

        nw = self.nw
        r = (2 * np.arange(nw))[:, None, None] + np.arange(2)[None, :, None]
        c = (2 * np.arange(nw))[:, None, None] + np.arange(2)[None, None, :]
        r, c = np.broadcast_arrays(r, c)
        Hb = sp.csr_matrix((H.ravel(), (r.ravel(), c.ravel())), shape=(2 * nw, 2 * nw))
        return (self.D.T @ Hb @ self.D).tocsr()


# ------------------------------------------------------------------------------------------
# the cell problem
# ------------------------------------------------------------------------------------------

def _stretch_map(B0):
    """``vec(B) = vec(U B0)`` with ``U = 1 + [[s0, s1], [s1, s2]]``: (4, 3) matrix ``dvecB/ds``."""
    E = [np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0, 1.0], [1.0, 0.0]]),
         np.array([[0.0, 0.0], [0.0, 1.0]])]
    return np.stack([(e @ B0).ravel() for e in E], axis=1)


def _check_tension(T, where):
    bad = np.flatnonzero(~(T > 0))
    if bad.size:
        w = int(bad[np.argmin(T[bad])])
        raise ValueError(f"{where}: wall {w} is not in tension (T = {T[w]:.3g}); a tissue of "
                         "slack walls is a mechanism and has no shear modulus (raise strain0 "
                         "or the pressure)")


def _wall_stress(per, z, Y, L, area):
    d, l, T, g, H = per.walls(z, Y, L)
    return np.einsum("wi,wj->ij", g, d) / area


def _solve_reference(per, x0, B0, Y, L, V, pressure, *, tol, max_iterations):
    """The free prestressed state: Newton on the KKT system in ``(x_free, s, p)`` (held
    volumes ``V``) or ``(x_free, s)`` (held pressure)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    nv, nc = per.nv, per.nc
    free = np.arange(2, 2 * nv)                      # vertex 0 pinned
    Smap = _stretch_map(B0)
    nx = free.size
    held_p = pressure is not None
    x = np.array(x0, dtype=float).copy()
    s = np.zeros(3)
    p = np.full(nc, float(pressure) if held_p else 0.0)
    if not held_p:   # a first guess of the pressures: the wall-stress trace per area
        z = per.z(x, B0)
        sig = _wall_stress(per, z, Y, L, abs(np.linalg.det(B0)))
        p[:] = 0.5 * np.trace(sig)
    fscale = float(np.mean(Y))                       # forces [Y]
    lscale = float(np.mean(L))

    def state(x, s, p):
        U = np.eye(2) + np.array([[s[0], s[1]], [s[1], s[2]]])
        B = U @ B0
        z = per.z(x, B)
        d, l, T, g, H = per.walls(z, Y, L)
        gz = per.D.T @ g.ravel()
        Cz = per.area_jacobian(z)
        A = per.areas(z)
        grad = gz - Cz.T @ p                          # dL/dz
        r_x = grad[:2 * nv][free]
        r_s = Smap.T @ grad[2 * nv:]
        r = [r_x / fscale, r_s / (fscale * lscale)]
        if not held_p:
            r.append((A - V) / lscale ** 2)
        return z, B, T, Cz, A, np.concatenate(r)

    def jacobian(z, T, Cz, p):
        Hz = per.wall_hessian(per.walls(z, Y, L)[4]) - per.P.T @ per.Q(p) @ per.P
        Zm = sp.bmat([[sp.eye(2 * nv, format="csr")[:, free], None],
                      [None, sp.csr_matrix(Smap)]], format="csr")
        Hr = Zm.T @ Hz @ Zm
        if held_p:
            return Hr.tocsc()
        Cr = Cz @ Zm
        return sp.bmat([[Hr, -Cr.T], [Cr, None]], format="csc")

    z, B, T, Cz, A, r = state(x, s, p)
    nr = np.max(np.abs(r))
    its = 0
    for its in range(1, max_iterations + 1):
        if nr < tol:
            break
        Jm = jacobian(z, T, Cz, p)
        scale = np.concatenate([np.full(nx, fscale), np.full(3, fscale * lscale)]
                               + ([] if held_p else [np.full(nc, lscale ** 2)]))
        try:
            with np.errstate(all="raise"):
                dx = spla.spsolve(Jm, -r * scale)
        except (RuntimeError, FloatingPointError) as exc:
            raise RuntimeError(f"vertex_elasticity: singular KKT matrix at Newton iteration "
                               f"{its} ({exc}); the tissue has a mechanism (walls out of "
                               "tension?)") from None
        if not np.all(np.isfinite(dx)):
            _check_tension(T, "vertex_elasticity")
            raise RuntimeError("vertex_elasticity: singular KKT matrix (a mechanism)")
        lam = 1.0
        while True:
            xt = x.copy()
            xt.ravel()[free] += lam * dx[:nx]
            st = s + lam * dx[nx:nx + 3]
            pt = p if held_p else p + lam * dx[nx + 3:]
            zt, Bt, Tt, Czt, At, rt = state(xt, st, pt)
            nrt = np.max(np.abs(rt))
            if np.all(np.isfinite(rt)) and (nrt < (1.0 - 1e-4 * lam) * nr or nrt < tol):
                break
            lam *= 0.5
            if lam < 1e-6:
                raise RuntimeError(f"vertex_elasticity: Newton found no descent at iteration "
                                   f"{its} (scaled residual {nr:.3g})")
        x, s, p, z, B, T, Cz, A, r, nr = xt, st, pt, zt, Bt, Tt, Czt, At, rt, nrt
    else:
        if nr >= tol:
            raise RuntimeError(f"vertex_elasticity: Newton did not converge in "
                               f"{max_iterations} iterations (scaled residual {nr:.3g})")
    _check_tension(T, "vertex_elasticity (prestressed state)")
    if np.any(A <= 0):
        c = int(np.argmin(A))
        raise ValueError(f"vertex_elasticity: cell {c} turned inside out (area {A[c]:.3g})")
    return x, B, p, its, nr


def _relax_drained(per, x, B, Y, L, p, *, tol=1e-13, max_iterations=30):
    """Vertices at a prescribed box ``B`` with the cells at the pressures ``p`` (held):
    Newton on ``d/dx (W - p.A) = 0`` (vertex 0 pinned). Returns the positions (nv, 2)."""
    import scipy.sparse.linalg as spla

    nv = per.nv
    free = np.arange(2, 2 * nv)
    x = np.array(x, dtype=float).copy()
    fscale = float(np.mean(Y))
    for _ in range(max_iterations):
        z = per.z(x, B)
        d, l, T, g, H = per.walls(z, Y, L)
        grad = per.D.T @ g.ravel() - per.area_jacobian(z).T @ p
        r = grad[free]
        if np.max(np.abs(r)) < tol * fscale:
            return x
        Hz = (per.wall_hessian(H) - per.P.T @ per.Q(p) @ per.P).tocsr()
        x.ravel()[free] -= spla.spsolve(Hz[free][:, free].tocsc(), r)
    raise RuntimeError("vertex_elasticity: the drained relaxation did not converge")


def _relax_fixed_volumes(per, x, B, Y, L, V, p, *, tol=1e-13, max_iterations=30):
    """Vertices and pressures at a prescribed box ``B`` with the cells' volumes ``V`` held
    (``sum V = det B``): Newton on the KKT system bordered by the uniform pressure mode,
    which the microscale leaves undetermined (its level is kept at ``sum p``). Returns
    ``(x, p)``."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    nv, nc = per.nv, per.nc
    free = np.arange(2, 2 * nv)
    x = np.array(x, dtype=float).copy()
    p = np.array(p, dtype=float).copy()
    level = float(p.sum())
    fscale, ascale = float(np.mean(Y)), float(np.mean(V))
    one = sp.csr_matrix(np.ones((nc, 1)))
    for _ in range(max_iterations):
        z = per.z(x, B)
        d, l, T, g, H = per.walls(z, Y, L)
        Cz = per.area_jacobian(z)
        r_x = (per.D.T @ g.ravel() - Cz.T @ p)[free]
        r_a = per.areas(z) - V
        if max(np.max(np.abs(r_x)) / fscale, np.max(np.abs(r_a)) / ascale) < tol:
            return x, p
        Hz = (per.wall_hessian(H) - per.P.T @ per.Q(p) @ per.P).tocsr()
        Cx = Cz[:, free]
        K = sp.bmat([[Hz[free][:, free], -Cx.T, None], [Cx, None, one],
                     [None, one.T, None]], format="csc")
        step = spla.spsolve(K, -np.concatenate([r_x, r_a, [p.sum() - level]]))
        x.ravel()[free] += step[:free.size]
        p += step[free.size:free.size + nc]
    raise RuntimeError("vertex_elasticity: the fixed-volume relaxation did not converge")


def _tangents(per, x, B, Y, L, p):
    """Drained and fixed-volume tangents ``d sigma_w / d eps`` (Voigt) of the state."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    nv, nc = per.nv, per.nc
    z = per.z(x, B)
    d, l, T, g, H = per.walls(z, Y, L)
    area = float(np.linalg.det(B))
    sig = np.einsum("wi,wj->ij", g, d) / area
    Hz = (per.wall_hessian(H) - per.P.T @ per.Q(p) @ per.P).tocsr()
    Cz = per.area_jacobian(z)
    A = per.areas(z)
    free = np.arange(2, 2 * nv)
    bcols = np.arange(2 * nv, 2 * nv + 4)
    Hxx = Hz[free][:, free].tocsc()
    Hxb = Hz[free][:, bcols].toarray()
    Cx = Cz[:, free]
    Cb = Cz[:, bcols].toarray()
    strains = [np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [0.0, 1.0]]),
               np.array([[0.0, 0.5], [0.5, 0.0]])]
    db = np.stack([(e @ B).ravel() for e in strains], axis=1)          # (4, 3)
    dV = np.outer(A, [np.trace(e) for e in strains])                    # (nc, 3)
    rhs_b = -Hxb @ db
    lu = spla.splu(Hxx)
    dx_drained = lu.solve(rhs_b)
    one = sp.csr_matrix(np.ones((nc, 1)))
    K = sp.bmat([[Hxx, -Cx.T, None], [Cx, None, one], [None, one.T, None]], format="csc")
    rhs = np.vstack([rhs_b, -Cb @ db + dV, np.zeros((1, 3))])
    sol = spla.splu(K).solve(rhs)
    dx_fixed = sol[:free.size]
    out = []
    for dxs in (dx_drained, dx_fixed):
        C = np.empty((3, 3))
        for j, e in enumerate(strains):
            dz = np.zeros(per.nz)
            dz[free] = dxs[:, j]
            dz[bcols] = db[:, j]
            dd = (per.D @ dz).reshape(-1, 2)
            dg = np.einsum("wij,wj->wi", H, dd)
            ds = (np.einsum("wi,wj->ij", dg, d) + np.einsum("wi,wj->ij", g, dd)) / area \
                - np.trace(e) * sig
            C[:, j] = [ds[0, 0], ds[1, 1], 0.5 * (ds[0, 1] + ds[1, 0])]
        out.append(C)
    return out[0], out[1], sig, T, A


def _per_wall(name, value, nw):
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(nw, float(arr))
    if arr.shape != (nw,):
        raise ValueError(f"{name}: expected a scalar or one value per wall ({nw}), got shape "
                         f"{arr.shape}")
    return arr


def vertex_elasticity(geometry, *, Y=1.0, strain0=0.05, pressure=None, rotation=0.0,
                      tol=1e-12, max_iterations=50):
    """Effective in-plane elasticity of a pressurised periodic vertex tissue (module notes).

    Parameters
    ----------
    geometry : cellnet.CellComplex or cellnet.CellNetwork
        A periodic 2D cell complex (``cellnet.hex_lattice(..., periodic=True)``,
        ``cellnet.voronoi_tissue(..., periodic=True)``), or a network carrying one.
    Y : float or (n_walls,) array
        Wall modulus, force per unit thickness ``[P][L]``, > 0.
    strain0 : float or (n_walls,) array
        Wall prestrain: the rest lengths are ``L_w = l_w/(1 + strain0)`` of the geometry's
        wall lengths (as :meth:`cellnet.VertexTissue.simulate` starts), > -1.
    pressure : float, optional
        ``None`` (default): the cells keep the geometry's areas as their volumes and the
        pressures follow (the multipliers); a value ``[P]``: every cell is held at this turgor
        and the areas follow (drained prestressed state). Either way the box relaxes to a free
        tissue (zero macroscopic stress).
    rotation : float
        Rotate the whole period by this angle (radians) before solving; the results are then
        in the rotated frame (a check of objectivity).
    tol, max_iterations : Newton's tolerance on the scaled KKT residual and iteration cap.

    Returns
    -------
    VertexElasticity
        The drained and fixed-volume stiffness tensors (Voigt), the isotropic bulk and shear
        moduli, the mean turgor and the matched parameters ``mu, lam, alpha`` of
        :class:`continuum.MorphoelasticField`.

    Raises
    ------
    ValueError
        For a non-periodic or 3D geometry, bad parameters, or a prestressed state with a wall
        out of tension (named) or an inverted cell.
    RuntimeError
        When Newton fails or the KKT matrix is singular.
    """
    geo = getattr(geometry, "geometry", geometry)
    if geo is None or not hasattr(geo, "cell_walls"):
        raise ValueError("geometry: expected a cellnet.CellComplex or a CellNetwork that "
                         "carries one")
    if geo.dim != 2:
        raise ValueError(f"geometry: the vertex model is 2D, got a {geo.dim}D complex")
    if not geo.periodic:
        raise ValueError("geometry: the cell problem needs a periodic complex (build the "
                         "tissue with periodic=True)")
    per = _Period(geo)
    nw = per.nw
    Y = _per_wall("Y", Y, nw)
    if not np.all(np.isfinite(Y) & (Y > 0)):
        raise ValueError("Y: must be finite and > 0")
    s0 = _per_wall("strain0", strain0, nw)
    if not np.all(np.isfinite(s0) & (s0 > -1)):
        raise ValueError("strain0: must be finite and > -1")
    if pressure is not None:
        pressure = float(pressure)
        if not (np.isfinite(pressure) and pressure > 0):
            raise ValueError(f"pressure: must be finite and > 0 (or None), got {pressure!r}")
    rotation = float(rotation)
    if not np.isfinite(rotation):
        raise ValueError("rotation: must be finite")
    c, s = np.cos(rotation), np.sin(rotation)
    Rot = np.array([[c, -s], [s, c]])
    x0 = np.asarray(geo.vertices, dtype=float) @ Rot.T
    B0 = Rot @ np.diag(np.asarray(geo.box, dtype=float))
    L = np.asarray(geo.wall_areas(), dtype=float) / (1.0 + s0)
    V = np.asarray(geo.cell_volumes(), dtype=float)
    x, B, p, its, res = _solve_reference(per, x0, B0, Y, L, V, pressure, tol=tol,
                                         max_iterations=max_iterations)
    C_d, C_v, sig, T, A = _tangents(per, x, B, Y, L, p)
    asym = float(max(np.linalg.norm(C - C.T) / np.linalg.norm(C) for C in (C_d, C_v)))
    C_d, C_v = 0.5 * (C_d + C_d.T), 0.5 * (C_v + C_v.T)
    area = float(np.linalg.det(B))
    pbar = float(np.sum(p * A) / area)
    spread = float(np.sqrt(np.sum(A * (p - pbar) ** 2) / area) / pbar) if pbar else np.nan
    K, G = isotropic_parts(C_d)
    _, Gv = isotropic_parts(C_v)
    iso = _isotropic_tensor(K, G)
    aniso = float(np.linalg.norm(C_d - iso) / np.linalg.norm(iso))
    mu, lam, alpha = neo_hookean_parameters(K, G, pbar)
    total = sig - pbar * np.eye(2)
    return VertexElasticity(
        stiffness=C_d, stiffness_fixed_volumes=C_v, bulk=K, shear=G, shear_fixed_volumes=Gv,
        anisotropy=aniso, pressure=pbar, pressure_spread=spread, stress=sig, tension=T,
        cell_pressure=p.copy(), cell_area=A, cell_size=float(np.sqrt(area / per.nc)),
        vertices=x, lattice=B, mu=mu, lam=lam, alpha=alpha,
        stats=dict(newton_iterations=its, residual=float(res),
                   total_stress=float(np.max(np.abs(total)) / abs(pbar)) if pbar else np.nan,
                   asymmetry=asym))
