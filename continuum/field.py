r"""The hydraulic continuum on 2D and 3D domains (linear finite elements, lumped mass).

Model
-----
The continuum limit of a network of Lockhart cells (cells mechanically independent, water
moving between neighbours) on a domain ``Omega`` in *material* coordinates ``X``. Per unit
reference volume: the water volume ``v`` (the current volume of the material around ``X``),
the grown volume ``g``, the stretch ``a = v/g``, the strain ``eps = a - 1``, the turgor
``p = E eps``, the water potential ``psi = p - pi`` (``pi`` the osmotic pressure, fixed), and::

    dv/dt = div(K grad psi) + k v (psi* - psi)                          (water)
    dg/dt = g (eps - eps*)_+ / tau                  (growth="linear")
          = g (a^2 - a*^2)_+ / (2 tau),  a* = 1 + eps*   (growth="green")

with ``K`` the (homogenised) permeability tensor of the tissue in material coordinates
(length^2/(time pressure)), symmetric positive semi-definite, possibly anisotropic and
varying in space (e.g. :func:`homogenisation.effective_permeability` of the cell network);
``E`` (pressure), ``tau`` (time), ``eps*`` (-), the bulk (vascular) exchange rate ``k``
(1/(time pressure)) and its potential ``psi*`` scalars or fields. Boundary parts carry

- no flux (``"no-flux"``, the default on every part not named);
- Dirichlet ``psi = psi_b`` (``("dirichlet", psi_b)``);
- Robin ``("robin", k_out, psi_out)``: the *inward* flux per unit boundary area is
  ``k_out (psi_out - psi)``, i.e. ``-K grad psi . n = k_out (psi - psi_out)`` with ``n`` the
  outer normal (water enters where the outside is wetter; ``k_out = inf`` is Dirichlet).

``psi_b``, ``psi_out`` and ``k_out`` may be scalars or callables of positions. The domain
does not move: growth and swelling are recorded in ``v`` and ``g`` (a Lagrangian
description; like the network, the mechanics is local).

Semi-discretisation
-------------------
Linear (P1) triangles or tetrahedra, assembled with scikit-fem: the stiffness matrix ``S``
with entries ``int K grad phi_j . grad phi_i`` (``K`` sampled at the quadrature points), the
lumped mass ``m_i = int phi_i`` (the dual volume of node ``i``) and the lumped boundary
measure ``b_i = int_Gamma phi_i`` of each Robin part. With nodal volumes ``V_i = m_i v_i``
and ``G_i = m_i g_i`` the equations become

    dV_i/dt = sum_j c_ij (psi_j - psi_i) + k_i V_i (psi*_i - psi_i) + c^e_i (psi^e_i - psi_i)
    dG_i/dt = G_i g(V_i/G_i)

with ``c_ij = -S_ij`` (``S`` has zero row sums), ``c^e_i = k_out,i b_i`` towards
``psi^e_i = psi_out,i``: *exactly* the network model of :class:`cellnet.Tissue`, with the
nodes as cells. The "conductances" ``c_ij`` are negative on edges opposite obtuse angles or
for anisotropic ``K`` (``S`` stays positive semi-definite, which is all the implicit stage
solves need), so the network's input checks are not applied. Dirichlet nodes are removed:
their potential is known, so each coupling ``c_ij`` to a Dirichlet node ``j`` becomes an
outer conductance of node ``i`` towards ``psi_b,j`` (summed with the Robin ones,
``psi^e`` the conductance-weighted mean). A Dirichlet node keeps the stretch ``a_b = 1 +
(psi_b + pi)/E`` and grows as ``G(t) = G(0) exp(g(a_b) t)``. Material interfaces (a
stiffness step) are best placed between nodes, e.g. through element mid-edges, so that the
dual cells of the nodes meet on them.

Time integration: cellnet's network Rodas4 loop (:func:`cellnet.numerics.integrate.run_network`:
L-stable, order 4 with an embedded order-3 estimate, one sparse LU or AMG-preconditioned CG
per stage) on the free nodes. It integrates the volumes themselves, so the water balance
(volume change of the free nodes against the water exchanged through Robin, Dirichlet and
bulk terms) holds to round-off; ``stats["water_balance_error"]`` reports it.

Written by hand (not in scikit-fem): the P1 stiffness and lumped mass for a ``K``
constant per element (:func:`_p1_stiffness`, the same sums vectorised, a little cheaper
and without per-quadrature-point copies; a callable ``K`` still goes through scikit-fem), the
elimination of Dirichlet nodes into outer conductances, the conversion of the stiffness matrix to a conductance list, the Dirichlet
nodes' closed-form states and the Newton solve of the elastic steady state (the network's
own Newton is tied to its positive-conductance checks). scikit-fem assembles every integral.

Units: any consistent set (lengths ``l``, time ``t``, pressure ``P``); 2D domains are slabs of
unit thickness (volumes are areas). Nondimensional as the rod: time ``tau``, pressure ``E0``,
length ``L_h = sqrt(K E0 tau)``.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from cellnet.numerics import loop as CK
from cellnet.numerics import integrate
from cellnet.numerics import validation
from cellnet.numerics.results import RunResult
from cellnet.tissue import ConservationWarning, IntegrationError

from continuum.meshes import as_mesh, mesh_size

__all__ = ["HydraulicField", "FieldResult", "FieldSteadyState", "GROWTH_LAWS"]

GROWTH_LAWS = ("linear", "green")
METHODS = ("rodas4", "BDF", "Radau")
NODAL_PARAMETERS = ("E", "tau", "eps_star", "k", "psi_star", "pi")


# ------------------------------------------------------------------------------------------
# inputs
# ------------------------------------------------------------------------------------------

def _nodal(name, value, x, *, lower=None, strict=False, allow_inf=False):
    """A nodal field (scalar, ``(n,)`` array or callable of node positions ``(n, dim)``)."""
    return validation.per_item(name, value, x.shape[0], x, lower=lower, strict=strict,
                               allow_inf=allow_inf)


def _permeability_at(K, dim, x_q, n_el, n_q):
    """``K`` at the quadrature points as an array ``(dim, dim, n_el, n_q)`` (scikit-fem layout).

    ``K``: scalar, ``(dim, dim)``, ``(n_el,)``, ``(n_el, dim, dim)`` or a callable of
    positions ``(N, dim)`` returning ``(N,)`` or ``(N, dim, dim)``.
    """
    eye = np.eye(dim)
    if callable(K):
        try:
            val = np.asarray(K(x_q.reshape(-1, dim)), dtype=float)
        except Exception as exc:
            raise ValueError(f"K: the callable raised {exc!r}") from exc
        N = n_el * n_q
        if val.shape == ():
            val = np.full(N, float(val))
        if val.shape == (N,):
            val = val[:, None, None] * eye
        elif val.shape == (dim, dim):
            val = np.broadcast_to(val, (N, dim, dim))
        elif val.shape != (N, dim, dim):
            raise ValueError(f"K: the callable must return shape ({N},) or ({N}, {dim}, {dim}) "
                             f"for {N} points, got {val.shape}")
        Kq = val.reshape(n_el, n_q, dim, dim)
    else:
        try:  # booleans and strings refused by name, as everywhere ("1" is no number)
            val = validation.numeric_array("K", K)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"K: expected a number, a ({dim}, {dim}) tensor, per-element "
                             f"values or a callable, got {K!r}") from exc
        if val.ndim == 0:
            val = float(val) * eye
        if val.shape == (dim, dim):
            Kq = np.broadcast_to(val, (n_el, n_q, dim, dim))
        elif val.shape == (n_el,):
            Kq = np.broadcast_to(val[:, None, None, None] * eye, (n_el, n_q, dim, dim))
        elif val.shape == (n_el, dim, dim):
            Kq = np.broadcast_to(val[:, None], (n_el, n_q, dim, dim))
        else:
            raise ValueError(f"K: expected a scalar, shape ({dim}, {dim}), ({n_el},) or "
                             f"({n_el}, {dim}, {dim}), got shape {val.shape}")
    # check the distinct tensors only (a broadcast K is one tensor, not one per point)
    distinct = Kq
    for axis in (0, 1):
        if distinct.shape[axis] > 1 and distinct.strides[axis] == 0:
            distinct = distinct[(slice(None),) * axis + (slice(0, 1),)]
    if not np.all(np.isfinite(distinct)):
        raise ValueError("K: must be finite")
    asym = np.max(np.abs(distinct - np.swapaxes(distinct, -1, -2)))
    scale = max(float(np.max(np.abs(distinct))), 1e-300)
    if asym > 1e-10 * scale:
        raise ValueError(f"K: must be symmetric (largest |K - K^T| = {asym:.3g})")
    low = float(np.min(np.linalg.eigvalsh(np.ascontiguousarray(distinct).reshape(-1, dim,
                                                                                  dim))))
    if low < -1e-12 * scale:
        raise ValueError(f"K: must be positive semi-definite (smallest eigenvalue {low:.3g})")
    return np.ascontiguousarray(np.transpose(Kq, (2, 3, 0, 1)))


def _parse_boundary(boundary, mesh):
    """``{part: (kind, a, b)}`` with kind in no-flux/dirichlet/robin; callables kept."""
    names = sorted(mesh.boundaries) if mesh.boundaries else []
    if boundary is None:
        return {}
    if not isinstance(boundary, dict):
        boundary = {"boundary": boundary}  # one condition on the whole boundary
    parsed = {}
    for part, spec in boundary.items():
        if part != "boundary" and part not in names:
            raise ValueError(f"boundary: unknown part {part!r}; the mesh has {names} (name "
                             "parts with continuum.meshes.with_parts, or use 'boundary' for "
                             "the whole boundary)")
        where = f"boundary[{part!r}]"
        if spec is None or (isinstance(spec, str) and spec.lower() in ("no-flux", "noflux",
                                                                      "neumann")):
            continue
        if isinstance(spec, str) or not isinstance(spec, (tuple, list)) or len(spec) == 0:
            raise ValueError(f"{where}: expected 'no-flux', ('dirichlet', psi_b) or "
                             f"('robin', k_out, psi_out), got {spec!r}")
        kind = str(spec[0]).lower()
        if kind in ("no-flux", "noflux", "neumann") and len(spec) == 1:
            continue
        if kind == "dirichlet" and len(spec) == 2:
            parsed[part] = ("dirichlet", spec[1], None)
        elif kind == "robin" and len(spec) == 3:
            parsed[part] = ("robin", spec[1], spec[2])
        else:
            raise ValueError(f"{where}: expected 'no-flux', ('dirichlet', psi_b) or "
                             f"('robin', k_out, psi_out), got {spec!r}")
    return parsed


# ------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------

@dataclass
class FieldResult(RunResult):
    """Trajectory of :meth:`HydraulicField.simulate` (time-first, one column per mesh node).

    Attributes
    ----------
    t : ndarray (n_t,)
        Output times (time).
    volume, grown_volume : ndarray (n_t, n_nodes)
        Nodal water and grown volumes ``V_i = m_i v_i``, ``G_i = m_i g_i`` (length^dim).
    pressure, water_potential : ndarray (n_t, n_nodes)
        Turgor ``p`` and ``psi = p - pi`` (pressure).
    node_volume : ndarray (n_nodes,)
        Lumped mass ``m_i`` (reference dual volume of each node, length^dim).
    mesh : skfem.MeshTri or skfem.MeshTet
    stats : dict
        ``steps``, ``rejected_steps``, ``linear_solves``, ``rhs_evaluations``,
        ``jacobian_evaluations``, ``exchanged_volume`` (water taken up by the free nodes
        through the boundary and bulk terms), ``water_balance_error`` (relative),
        ``method``, ``linear_solver``, ``n_free``, ``compile_seconds``, ``run_seconds``.
    success : bool
    message : str
    """

    t: np.ndarray
    volume: np.ndarray
    grown_volume: np.ndarray
    pressure: np.ndarray
    water_potential: np.ndarray
    node_volume: np.ndarray
    mesh: object

    @property
    def stretch(self):
        """Elastic stretch ``a = V/G`` (-)."""
        return self.volume / self.grown_volume

    @property
    def strain(self):
        """Elastic strain ``V/G - 1`` (-)."""
        return self.volume / self.grown_volume - 1.0

    @property
    def growth(self):
        """Grown volume per unit reference volume ``g = G/m`` (-)."""
        return self.grown_volume / self.node_volume


@dataclass
class FieldSteadyState:
    """Elastic steady state of :meth:`HydraulicField.steady_state` (one value per node).

    Attributes
    ----------
    volume, pressure, water_potential, stretch : ndarray (n_nodes,)
        Nodal volume (length^dim), turgor and water potential (pressure), stretch ``V/G``.
    boundary_inflow : dict
        Water entering through each Dirichlet or Robin part (volume/time), from the
        discrete balance of the nodes on it.
    newton_iterations : int
    residual : float
        Largest nodal ``|dV/dt|`` left (volume/time).
    """

    volume: np.ndarray
    pressure: np.ndarray
    water_potential: np.ndarray
    stretch: np.ndarray
    boundary_inflow: dict
    newton_iterations: int
    residual: float


# ------------------------------------------------------------------------------------------
# the model
# ------------------------------------------------------------------------------------------

def _warm_up():
    """Compile (or load) the network kernels once per process; return seconds spent
    (:func:`cellnet.numerics.loop.warm_up_network`, shared with the network model)."""
    return CK.warm_up_network()


def _p1_stiffness(mesh, K):
    """P1 stiffness ``int K grad phi_j . grad phi_i`` for ``K`` constant per element
    (``(dim, dim, n_el)``) and the lumped mass ``|e|/(dim + 1)`` per vertex, in closed form.

    What scikit-fem's ``asm`` computes, vectorised over the elements and summed by scipy's
    COO-to-CSR conversion, without the quadrature-point copies of ``K`` and positions:
    0.19 s against 0.25 s of CPU time for 10^5 nodes (2D, after a warm-up call).
    """
    p, t = mesh.p, mesh.t
    d, n_el = t.shape[0] - 1, t.shape[1]
    B = np.stack([p[:, t[k]] - p[:, t[0]] for k in range(1, d + 1)], axis=-1)  # (d, n_el, d)
    B = np.moveaxis(B, 1, 0)  # (n_el, d coords, d edges)
    vol = np.abs(np.linalg.det(B)) / (2.0 if d == 2 else 6.0)
    # gradients of the barycentric coordinates: rows of B^-1 for vertices 1..d, minus their
    # sum for vertex 0
    inv = np.linalg.inv(B)  # (n_el, d edges, d coords)
    grads = np.concatenate([-inv.sum(axis=1, keepdims=True), inv], axis=1)  # (n_el, d+1, d)
    Kg = grads @ np.moveaxis(K, -1, 0)  # (K grad phi_a)^T per element (K symmetric)
    local = (Kg @ np.swapaxes(grads, 1, 2)) * vol[:, None, None]
    rows = np.broadcast_to(t.T[:, :, None], local.shape).ravel()
    cols = np.broadcast_to(t.T[:, None, :], local.shape).ravel()
    n = p.shape[1]
    S = sp.coo_matrix((local.ravel(), (rows, cols)), shape=(n, n)).tocsr()
    m = np.bincount(t.ravel(), weights=np.repeat(vol / (d + 1), d + 1).reshape(n_el, d + 1)
                    .T.ravel(), minlength=n)
    return S, m


class HydraulicField:
    """The hydraulic continuum on a triangle or tetrahedron mesh (see the module docstring).

    Parameters
    ----------
    mesh : skfem.MeshTri, skfem.MeshTet, meshio.Mesh, mesh file or (points, cells)
        The material domain (:func:`continuum.meshes.as_mesh`); boundary parts by name
        (``mesh.boundaries``).
    E : float, (n_nodes,) array or callable
        Elastic modulus (pressure), ``> 0``. Callables take node positions ``(n_nodes, dim)``
        and return ``(n_nodes,)``; the same holds for ``tau``, ``eps_star``, ``k``,
        ``psi_star`` and ``pi``.
    tau : float, array or callable
        Wall synthesis time (time), ``> 0``; ``inf`` switches growth off.
    eps_star : float, array or callable
        Growth threshold strain (-), ``>= 0``.
    K : float, (dim, dim), (n_elements,), (n_elements, dim, dim) or callable
        Permeability (length^2/(time pressure)) in material coordinates, symmetric positive
        semi-definite: a scalar (isotropic), one tensor, per-element values or tensors, or a
        callable of positions ``(N, dim)`` returning ``(N,)`` or ``(N, dim, dim)``, evaluated
        at the quadrature points.
    k : float, array or callable
        Bulk exchange rate (1/(time pressure)), ``>= 0``.
    psi_star : float, array or callable
        Water potential of the bulk source (pressure).
    pi : float, array or callable
        Osmotic pressure (pressure), fixed in time.
    boundary : dict or condition, optional
        ``{part: condition}`` over ``mesh.boundaries`` (parts not named are no-flux), or one
        condition for the whole boundary (also the key ``"boundary"``). Conditions:
        ``"no-flux"``, ``("dirichlet", psi_b)``, ``("robin", k_out, psi_out)`` with
        ``k_out`` in length/(time pressure) and potentials in pressure; each value a scalar
        or a callable of node positions. A node on a Dirichlet part is a Dirichlet node.
    growth : {"linear", "green"}
        Growth law.
    """

    def __init__(self, mesh, *, E=1.0, tau=1.0, eps_star=0.0, K=1.0, k=0.0, psi_star=0.0,
                 pi=0.0, boundary=None, growth="linear"):
        from skfem import Basis, ElementTetP1, ElementTriP1

        if growth not in GROWTH_LAWS:
            raise ValueError(f"growth: expected one of {GROWTH_LAWS}, got {growth!r}")
        self.mesh = as_mesh(mesh)
        self.growth = growth
        self.dim = int(self.mesh.dim())
        x = np.ascontiguousarray(self.mesh.p.T)
        self.x = x
        n = x.shape[0]
        self.n_nodes = n
        self.E = _nodal("E", E, x, lower=0.0, strict=True)
        self.tau = _nodal("tau", tau, x, lower=0.0, strict=True, allow_inf=True)
        self.eps_star = _nodal("eps_star", eps_star, x, lower=0.0)
        self.k = _nodal("k", k, x, lower=0.0)
        self.psi_star = _nodal("psi_star", psi_star, x)
        self.pi = _nodal("pi", pi, x)
        conditions = _parse_boundary(boundary, self.mesh)

        self._element = ElementTriP1() if self.dim == 2 else ElementTetP1()
        if callable(K):  # sampled at the quadrature points, scikit-fem's assembly
            basis = Basis(self.mesh, self._element, intorder=2)
            x_q = np.moveaxis(basis.mapping.F(basis.X), 0, -1)  # (n_el, n_q, dim)
            self.K_q = _permeability_at(K, self.dim, x_q, self.mesh.nelements, x_q.shape[1])
        else:  # one tensor per element: the closed form (_p1_stiffness)
            basis = None
            self.K_q = _permeability_at(K, self.dim, None, self.mesh.nelements, 1)
        self.stiffness, self.node_volume = self._assemble(basis)
        self._setup_boundary(conditions)

    # -- assembly ---------------------------------------------------------------------------
    def _assemble(self, basis):
        from skfem import BilinearForm, LinearForm, asm
        from skfem.helpers import dot, grad, mul

        @BilinearForm
        def darcy(u, v, w):
            return dot(mul(w["K"], grad(u)), grad(v))

        @LinearForm
        def unit(v, w):
            return v

        if basis is None:  # K constant on each element: the closed form
            S, m = _p1_stiffness(self.mesh, self.K_q[:, :, :, 0])
        else:
            S = asm(darcy, basis, K=self.K_q).tocsr()
            m = asm(unit, basis)
        S = 0.5 * (S + S.T)  # exact symmetry of the assembled sums
        return S.tocsr(), np.asarray(m, dtype=float)

    def _part_measure(self, part):
        """Lumped boundary measure ``int_part phi_i`` per node (length^(dim-1))."""
        from skfem import FacetBasis, LinearForm, asm

        facets = (self.mesh.boundary_facets() if part == "boundary"
                  else self.mesh.boundaries[part])
        fb = FacetBasis(self.mesh, self._element, facets=facets, intorder=1)

        @LinearForm
        def unit(v, w):
            return v

        return np.asarray(asm(unit, fb), dtype=float)

    def _boundary_nodes(self, part):
        facets = (self.mesh.boundary_facets() if part == "boundary"
                  else self.mesh.boundaries[part])
        return np.unique(self.mesh.facets[:, facets].ravel())

    def _setup_boundary(self, conditions):
        n, x = self.n_nodes, self.x
        psi_b = np.full(n, np.nan)
        dirichlet_part = np.full(n, "", dtype=object)
        robin_c = np.zeros(n)
        robin_flux = np.zeros(n)  # sum of c psi_out per node
        self.boundary_parts = {}
        for part, (kind, a, b) in conditions.items():
            where = f"boundary[{part!r}]"
            nodes = self._boundary_nodes(part)
            if kind == "robin":
                kr = _nodal(f"{where} k_out", a, x, lower=0.0, allow_inf=True)
                if np.all(np.isinf(kr[nodes])):
                    kind, a = "dirichlet", b
                elif np.any(np.isinf(kr[nodes])):
                    raise ValueError(f"{where}: k_out = inf on only some nodes; split the part")
            if kind == "dirichlet":
                val = _nodal(f"{where} psi_b", a, x)
                prior = nodes[~np.isnan(psi_b[nodes])]  # a corner shared with another part
                clash = prior[~np.isclose(psi_b[prior], val[prior], rtol=1e-12, atol=0.0)]
                if clash.size:
                    i = int(clash[0])
                    raise ValueError(
                        f"{where}: the Dirichlet potential {val[i]:.6g} at node {i} (x = "
                        f"{tuple(float(c) for c in x[i])}) conflicts with "
                        f"{psi_b[i]:.6g} of part {dirichlet_part[i]!r}, which shares the node "
                        f"({clash.size} such node(s)); give both parts the same value there")
                psi_b[nodes] = val[nodes]
                dirichlet_part[nodes] = part
                self.boundary_parts[part] = ("dirichlet", nodes)
            else:
                out = _nodal(f"{where} psi_out", b, x)
                c = kr * self._part_measure(part)
                robin_c += c
                robin_flux += c * out
                self.boundary_parts[part] = ("robin", nodes, c, out)
        fixed = ~np.isnan(psi_b)
        self.dirichlet = np.flatnonzero(fixed)
        self.free = np.flatnonzero(~fixed)
        self.psi_b = psi_b
        self._dirichlet_part = dirichlet_part
        if self.free.size == 0:
            raise ValueError("boundary: every node is a Dirichlet node; nothing to solve")
        E, pi = self.E, self.pi
        a_b = 1.0 + (psi_b[fixed] + pi[fixed]) / E[fixed]
        if np.any(a_b <= 0):
            i = int(self.dirichlet[np.argmin(a_b)])
            raise ValueError(f"boundary: the Dirichlet potential {psi_b[i]:.4g} at node {i} "
                             f"needs a stretch 1 + (psi_b + pi)/E = {np.min(a_b):.4g} <= 0")
        self._dirichlet_stretch = a_b

        # network form on the free nodes: c_ij = -S_ij, Dirichlet couplings -> outer terms
        S = self.stiffness
        free = self.free
        index = np.full(n, -1)
        index[free] = np.arange(free.size)
        coo = sp.triu(S, k=1).tocoo()
        scale = max(float(np.max(np.abs(S.diagonal()))), 1e-300)
        keep = np.abs(coo.data) > 1e-14 * scale
        i, j, c = coo.row[keep], coo.col[keep], -coo.data[keep]
        fi, fj = index[i], index[j]
        both = (fi >= 0) & (fj >= 0)
        self.edges = np.ascontiguousarray(np.stack([fi[both], fj[both]], axis=1), dtype=np.int64)
        self.conductance = np.ascontiguousarray(c[both])
        ce = robin_c[free].copy()
        flux = robin_flux[free].copy()
        for a_idx, b_idx in ((fi, j), (fj, i)):  # free endpoint a, Dirichlet endpoint b
            sel = (a_idx >= 0) & fixed[b_idx]
            np.add.at(ce, a_idx[sel], c[sel])
            np.add.at(flux, a_idx[sel], c[sel] * psi_b[b_idx[sel]])
        tiny = 1e-12 * scale
        lost = (np.abs(ce) <= tiny) & (np.abs(flux) > tiny * (1.0 + np.nanmax(np.abs(psi_b),
                                                                             initial=0.0)))
        if lost.any():
            raise ValueError(f"boundary: at node {int(free[np.flatnonzero(lost)[0]])} the "
                             "couplings to Dirichlet nodes cancel; refine the mesh there")
        self.outer_conductance = np.where(np.abs(ce) > tiny, ce, 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.outer_potential = np.where(np.abs(ce) > tiny, flux / ce, 0.0)
        # the free-node Laplacian (rows sum to zero), used by the steady state
        m = free.size
        e = self.edges
        lap = sp.coo_matrix((np.concatenate([self.conductance, self.conductance]),
                             (np.concatenate([e[:, 0], e[:, 1]]),
                              np.concatenate([e[:, 1], e[:, 0]]))), shape=(m, m)).tocsr()
        self._laplacian = (lap - sp.diags(np.asarray(lap.sum(axis=1)).ravel())).tocsr()

    # -- parameters as the network kernels want them ------------------------------------------
    def _parameter_array(self):
        f = self.free
        P = CK.cell_parameters(f.size, empty=True, E=self.E[f], inv_tau=1.0 / self.tau[f],
                               eps_star=self.eps_star[f], k=self.k[f],
                               psi_star=self.psi_star[f],
                               outer_conductance=self.outer_conductance,
                               outer_potential=self.outer_potential, osmotic=self.pi[f])
        return np.ascontiguousarray(P)

    @property
    def h(self):
        """Mesh size: the longest element edge (length)."""
        return mesh_size(self.mesh)

    def initial_state(self, strain0=0.0):
        """Nodal ``(V, G)`` at the start: ``G = m`` (unit grown volume per reference volume),
        ``V = m (1 + strain0)``; Dirichlet nodes start at their fixed stretch."""
        eps0 = _nodal("strain0", strain0, self.x, lower=-1.0, strict=True)
        G = self.node_volume.copy()
        V = G * (1.0 + eps0)
        V[self.dirichlet] = G[self.dirichlet] * self._dirichlet_stretch
        return V, G

    def _dirichlet_growth_rate(self):
        d = self.dirichlet
        rates = np.array([CK.growth_rate(a, es, 1.0 / tau, self.growth == "green")[0]
                          for a, es, tau in zip(self._dirichlet_stretch, self.eps_star[d],
                                                self.tau[d])])
        return rates

    def _full_state(self, Vf, Gf, G0, rates, t, t0):
        """Nodal arrays (all nodes) from the free-node state at time ``t``."""
        V = np.empty(self.n_nodes)
        G = np.empty(self.n_nodes)
        V[self.free], G[self.free] = Vf, Gf
        d = self.dirichlet
        G[d] = G0[d] * np.exp(rates * (t - t0))
        V[d] = G[d] * self._dirichlet_stretch
        return V, G

    # -- runs -------------------------------------------------------------------------------
    def simulate(self, t_span, *, strain0=0.0, t_eval=None, rtol=1e-6, atol=None,
                 max_steps=10**6, first_step=None, fixed_step=None, callbacks=None,
                 check_conservation=True, method="rodas4", solver="auto"):
        """Integrate the semi-discrete field (cellnet's network Rodas4 loop by default).

        Parameters
        ----------
        t_span : (float, float)
            Start and end time (time).
        strain0 : float, (n_nodes,) array or callable
            Initial elastic strain (the grown volume starts at the reference volume).
        t_eval : array, optional
            Sorted output times inside ``t_span``; default 101 uniform times.
        rtol, atol : float
            Relative and absolute (nodal volume) tolerances of the local error, max norm;
            ``atol`` defaults to ``1e-3 rtol`` times the mean nodal volume.
        max_steps : int
            Accepted steps allowed.
        first_step, fixed_step : float, optional
            First step size, or steps of exactly this size without error control (time).
        callbacks : sequence of callables, optional
            Each is called as ``cb(t, state)`` at every output time with ``state`` a dict of
            read-only nodal arrays ``volume``, ``grown_volume``, ``pressure``,
            ``water_potential``. A callback that raises stops the run: an
            :class:`cellnet.tissue.IntegrationError` (chained to the callback's exception)
            carries the result up to the last completed output in ``.partial``.
        check_conservation : bool
            Warn (:class:`cellnet.tissue.ConservationWarning`) if the water balance of the
            free nodes is off by more than ``1e-9`` relative.
        method : {"rodas4", "BDF", "Radau"}
            ``"rodas4"``: cellnet's compiled-kernel Rosenbrock loop (default). ``"BDF"`` /
            ``"Radau"``: :func:`scipy.integrate.solve_ivp` on the same semi-discretisation
            with its exact sparse Jacobian (:meth:`semi_discretisation`), an independent
            integrator for checks and benchmarks; callbacks then see the outputs after the
            solve, and ``fixed_step``/``max_steps`` do not apply.
        solver : {"auto", "ldl", "amg", "superlu", "amg_python"}
            The stage solver of ``method="rodas4"``
            (:data:`cellnet.numerics.integrate.NETWORK_SOLVERS`): ``"auto"`` applies the
            rule of :func:`cellnet.numerics.integrate.stage_solver`, a name forces that
            solver; ``stats["linear_solver"]`` names the one that ran.

        Returns
        -------
        FieldResult

        Raises
        ------
        IntegrationError
            On a step-size collapse, too many steps or a failing callback (``.partial``).
        """
        t0, t1 = validation.time_span(t_span)
        t_eval = validation.output_times(t_eval, t0, t1)
        V_all, G_all = self.initial_state(strain0)
        rtol, atol = validation.tolerances(rtol, atol, np.mean(self.node_volume))
        max_steps = validation.integer("max_steps", max_steps, minimum=1)
        callbacks = list(callbacks or [])
        for cb in callbacks:
            if not callable(cb):
                raise ValueError(f"callbacks: expected callables, got {cb!r}")
        if fixed_step is not None:
            fixed_step = validation.positive("fixed_step", fixed_step)
        if first_step is not None:
            first_step = validation.positive("first_step", first_step)
        if method not in METHODS:
            raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
        integrate.checked_solver(solver)
        if method != "rodas4":
            return self._solve_ivp(V_all, G_all, t0, t1, t_eval, method, rtol, atol,
                                   first_step, callbacks, check_conservation)

        compile_seconds = _warm_up()
        start = time.perf_counter()
        f = self.free
        V, G = V_all[f].copy(), G_all[f].copy()
        P = self._parameter_array()
        green = self.growth == "green"
        fV, fG, psi = np.empty_like(V), np.empty_like(V), np.empty_like(V)
        CK.network_rhs(V, G, self.edges, self.conductance, P, False, green, fV, fG, psi)
        h0 = (fixed_step or first_step
              or integrate.initial_step(V, G, fV, fG, rtol, atol, t1 - t0))
        state = integrate.StepperState(t0, h0, 0, np.zeros(6))
        h_min = min(1e-13 * max(t1 - t0, abs(t1)), 0.5 * h0)
        total0 = float(V.sum())
        out_V = np.empty((t_eval.size, f.size))
        out_G = np.empty((t_eval.size, f.size))
        rates = self._dirichlet_growth_rate()
        # with callbacks the loop returns after every step (a checkpoint without a file), so
        # each output reaches them when it is written; the step sequence is unchanged
        every = 1 if callbacks else 0
        reported = 0
        failure = None
        status = CK.STATUS_DONE
        while True:
            remaining = int(max_steps - state.counters[0])
            status = integrate.run_network(
                V, G, self.edges, self.conductance, P, False, green, t1, state, rtol=rtol,
                atol=atol, h_min=h_min, t_eval=t_eval, out_V=out_V, out_G=out_G,
                max_steps=remaining, fixed_step=fixed_step or 0.0,
                checkpoint_steps=every, dim=self.dim, solver=solver)
            while reported < state.i_out and failure is None:
                Vn, Gn = self._full_state(out_V[reported], out_G[reported], G_all, rates,
                                          t_eval[reported], t0)
                snapshot = self._snapshot(Vn, Gn)
                try:
                    for cb in callbacks:
                        cb(float(t_eval[reported]), snapshot)
                except Exception as exc:  # the user's callback stops the run
                    failure = exc
                    break
                reported += 1
            if failure is not None or status != CK.STATUS_CHECKPOINT:
                break
        run_seconds = time.perf_counter() - start
        n_done = reported if failure is not None else state.i_out
        stats, exchanged = CK.loop_stats(state.counters)
        balance = (float(V.sum()) - total0 - exchanged) / total0
        stats.update(exchanged_volume=exchanged, water_balance_error=balance, method="Rodas4",
                     linear_solver=state.linear_solver, n_free=int(f.size),
                     n_nodes=self.n_nodes, compile_seconds=compile_seconds,
                     run_seconds=run_seconds, rtol=rtol, atol=atol)
        result = self._assemble_result(t_eval[:n_done], out_V[:n_done], out_G[:n_done],
                                       G_all, rates, t0, stats)
        if failure is not None:
            result.success = False
            result.message = (f"stopped by a callback at t={t_eval[reported]:.6g}: "
                              f"{failure!r}")
            raise IntegrationError(result.message, partial=result) from failure
        stopped = None
        if status != CK.STATUS_DONE:
            reason = {CK.STATUS_STEP_COLLAPSE: f"step size collapsed below {h_min:.3g}",
                      CK.STATUS_MAX_STEPS: f"max_steps={max_steps} reached"}.get(
                          status, f"status {status}")
            a = V / G
            i = int(np.argmin(a))
            reason += (f"; smallest stretch V/G = {a[i]:.4g} at node {int(f[i])} "
                       f"(x = {self.x[f[i]]})")
            stopped = f"integration stopped at t={state.t:.6g}: {reason}"
        CK.finish_run(result, stopped, where="node",
                      outputs=dict(volume=result.volume, grown_volume=result.grown_volume))
        if check_conservation and not abs(balance) <= 1e-9:  # a NaN balance warns too
            warnings.warn(f"water balance violated: relative error {balance:.3e} at t={t1}",
                          ConservationWarning, stacklevel=2)
        return result

    # -- the method of lines with scipy ----------------------------------------------------------
    def semi_discretisation(self):
        """The free nodes' ODE system as plain callables, for other integrators.

        Returns
        -------
        fun : callable ``fun(t, y) -> dy/dt``
            ``y = [V (n_free), G (n_free), Q]``: nodal volumes, grown volumes and the water
            ``Q`` taken up from outside (its rate is the sum of the exchange terms), so that
            ``sum(V) - Q`` is a linear invariant.
        jac : callable ``jac(t, y) -> scipy.sparse.csc_matrix``
            The exact Jacobian ``[[L W_V + D_V, L W_G + D_G, 0], [g_V, g_G, 0], [d_V, d_G,
            0]]`` (``L`` the conductance Laplacian, ``W`` the derivatives of ``psi``, ``D``
            those of the exchange terms, ``g`` those of the growth law), from cellnet's
            kernels.
        """
        f = self.free
        n = f.size
        P = self._parameter_array()
        green = self.growth == "green"
        edges, cond, lap = self.edges, self.conductance, self._laplacian
        fV, fG, psi = np.empty(n), np.empty(n), np.empty(n)
        jd = np.empty((6, n))

        def fun(t, y):
            q = CK.network_rhs(y[:n], y[n:2 * n], edges, cond, P, False, green, fV, fG, psi)
            return np.concatenate([fV, fG, [q]])

        def jac(t, y):
            CK.jacobian_diagonals(y[:n], y[n:2 * n], P, False, green, jd)
            zero = sp.csr_matrix((1, 1))
            return sp.bmat([[lap @ sp.diags(jd[0]) + sp.diags(jd[2]),
                             lap @ sp.diags(jd[1]) + sp.diags(jd[3]), None],
                            [sp.diags(jd[4]), sp.diags(jd[5]), None],
                            [sp.csr_matrix(jd[2][None, :]), sp.csr_matrix(jd[3][None, :]),
                             zero]], format="csc")

        return fun, jac

    def _solve_ivp(self, V_all, G_all, t0, t1, t_eval, method, rtol, atol, first_step,
                   callbacks, check_conservation):
        from scipy.integrate import solve_ivp

        f = self.free
        n = f.size
        fun, jac = self.semi_discretisation()
        y0 = np.concatenate([V_all[f], G_all[f], [0.0]])
        start = time.perf_counter()
        kw = {} if first_step is None else dict(first_step=first_step)
        sol = solve_ivp(fun, (t0, t1), y0, method=method, t_eval=t_eval, rtol=rtol,
                        atol=np.concatenate([np.full(2 * n, atol), [atol * n]]), jac=jac,
                        **kw)
        run_seconds = time.perf_counter() - start
        m = sol.y.shape[1]
        out_V, out_G = sol.y[:n].T, sol.y[n:2 * n].T
        rates = self._dirichlet_growth_rate()
        V_end, Q = sol.y[:n, -1], float(sol.y[-1, -1])
        total0 = float(y0[:n].sum())
        balance = (float(V_end.sum()) - total0 - Q) / total0
        stats = dict(steps=-1, rejected_steps=-1, linear_solves=int(sol.nlu),
                     rhs_evaluations=int(sol.nfev), jacobian_evaluations=int(sol.njev),
                     exchanged_volume=Q, water_balance_error=balance,
                     method=f"scipy solve_ivp {method}", linear_solver="SuperLU (scipy)",
                     n_free=int(n), n_nodes=self.n_nodes, compile_seconds=0.0,
                     run_seconds=run_seconds, rtol=rtol, atol=atol)
        result = self._assemble_result(t_eval[:m], out_V, out_G, G_all, rates, t0, stats)
        for r in range(m):
            snapshot = self._snapshot(result.volume[r].copy(), result.grown_volume[r].copy())
            try:
                for cb in callbacks:
                    cb(float(result.t[r]), snapshot)
            except Exception as exc:
                partial = self._assemble_result(t_eval[:r], out_V[:r], out_G[:r], G_all,
                                                rates, t0, stats)
                partial.success = False
                partial.message = f"stopped by a callback at t={result.t[r]:.6g}: {exc!r}"
                raise IntegrationError(partial.message, partial=partial) from exc
        if not sol.success:
            result.success = False
            result.message = f"solve_ivp ({method}) failed: {sol.message}"
            raise IntegrationError(result.message, partial=result)
        result.message = "reached the end of t_span"
        if check_conservation and not abs(balance) <= 1e-9:  # a NaN balance warns too
            warnings.warn(f"water balance violated: relative error {balance:.3e} at t={t1}",
                          ConservationWarning, stacklevel=3)
        return result

    def _snapshot(self, V, G):
        p = self.E * (V / G - 1.0)
        arrays = dict(volume=V, grown_volume=G, pressure=p, water_potential=p - self.pi)
        for a in arrays.values():
            a.flags.writeable = False
        return arrays

    def _assemble_result(self, t, Vf, Gf, G0, rates, t0, stats):
        nt = t.size
        V = np.empty((nt, self.n_nodes))
        G = np.empty((nt, self.n_nodes))
        for r in range(nt):
            V[r], G[r] = self._full_state(Vf[r], Gf[r], G0, rates, t[r], t0)
        p = self.E * (V / G - 1.0)
        return FieldResult(t=t.copy(), volume=V, grown_volume=G, pressure=p,
                           water_potential=p - self.pi, node_volume=self.node_volume.copy(),
                           mesh=self.mesh, stats=stats)

    # -- elastic steady state ------------------------------------------------------------------
    def steady_state(self, *, grown_volume=None, source=0.0, tol=1e-12, max_iterations=50):
        """Elastic steady state (grown volume fixed, no growth) by Newton's method on the
        free nodes' potentials.

        Parameters
        ----------
        grown_volume : (n_nodes,) array, optional
            Nodal grown volumes ``G`` (length^dim); default the reference ``m``.
        source : float, (n_nodes,) array or callable
            A prescribed water source per unit reference volume (1/time), e.g. ``-q`` for
            the steady axial elongation demand of a stem's cross-section; lumped as ``m_i q_i``.
        tol : float
            Convergence threshold on the Newton update of ``psi``, relative to
            ``max |psi| + max E``.
        max_iterations : int

        Returns
        -------
        FieldSteadyState

        Notes
        -----
        Solves ``0 = sum_j c_ij (psi_j - psi_i) + k_i V_i (psi*_i - psi_i) + c^e_i (psi^e_i -
        psi_i) + m_i q_i`` with ``V = G (1 + (psi + pi)/E)``: linear (one Newton step) when
        ``k = 0``. Without a Dirichlet or Robin part or bulk exchange the state is not unique.
        """
        import scipy.sparse.linalg as spla

        f = self.free
        n = self.n_nodes
        G = (self.node_volume.copy() if grown_volume is None else
             _nodal("grown_volume", grown_volume, self.x, lower=0.0, strict=True))
        q = _nodal("source", source, self.x)
        if (self.dirichlet.size == 0 and not np.any(self.outer_conductance != 0)
                and not np.any(self.k > 0)):
            raise ValueError("steady_state: needs a Dirichlet or Robin boundary part or a "
                             "bulk exchange k > 0; otherwise the steady state is not unique")
        self._check_anchored()
        E, pi, k, ps = self.E[f], self.pi[f], self.k[f], self.psi_star[f]
        Gf, ce, pe, src = G[f], self.outer_conductance, self.outer_potential, (
            self.node_volume * q)[f]
        lap = self._laplacian
        psi = -pi.copy()  # start from the unstressed state (V = G)
        scale = float(np.max(np.abs(E))) + 1.0
        for it in range(1, max_iterations + 1):
            V = Gf * (1.0 + (psi + pi) / E)
            F = lap @ psi + ce * (pe - psi) + k * V * (ps - psi) + src
            J = lap + sp.diags(-ce + k * Gf / E * (ps - psi) - k * V)
            d = spla.spsolve(J.tocsc(), -F)
            psi = psi + d
            if np.max(np.abs(d)) <= tol * (np.max(np.abs(psi)) + scale):
                break
        else:
            raise IntegrationError(f"steady_state: Newton did not converge in {max_iterations} "
                                   f"iterations (last update {np.max(np.abs(d)):.3e})")
        V = Gf * (1.0 + (psi + pi) / E)
        if np.any(V <= 0):
            i = int(np.argmin(V))
            raise IntegrationError(f"steady_state: no physical solution; node {int(f[i])} "
                                   f"needs a stretch {V[i] / Gf[i]:.4g} <= 0")
        F = lap @ psi + ce * (pe - psi) + k * V * (ps - psi) + src
        psi_all = np.empty(n)
        psi_all[f] = psi
        psi_all[self.dirichlet] = self.psi_b[self.dirichlet]
        V_all = G * (1.0 + (psi_all + self.pi) / self.E)
        inflow = self._boundary_inflow(psi_all, V_all, q)
        p = psi_all + self.pi
        return FieldSteadyState(volume=V_all, pressure=p, water_potential=psi_all,
                                stretch=V_all / G, boundary_inflow=inflow,
                                newton_iterations=it, residual=float(np.max(np.abs(F))))

    def _check_anchored(self):
        """Refuse a steady state that is not unique on some connected piece of the mesh: a
        piece with no Dirichlet node, no Robin (or Dirichlet-coupled) exchange and no bulk
        exchange ``k > 0`` has a potential fixed only up to a constant (the whole-mesh check
        once let such a piece come out at psi = 0)."""
        from continuum.meshes import connected_parts

        n_parts, labels = connected_parts(self.mesh)
        if n_parts == 1:
            return
        anchored = np.zeros(n_parts, dtype=bool)
        anchored[labels[self.dirichlet]] = True
        anchored[labels[self.free[self.outer_conductance != 0]]] = True
        anchored[labels[self.k > 0]] = True
        if not anchored.all():
            piece = int(np.flatnonzero(~anchored)[0])
            nodes = np.flatnonzero(labels == piece)
            raise ValueError(
                f"steady_state: the mesh has {n_parts} connected pieces and piece {piece} "
                f"({nodes.size} nodes, e.g. node {int(nodes[0])} at x = "
                f"{tuple(float(c) for c in self.x[nodes[0]])}) has no Dirichlet or Robin "
                "boundary and no bulk exchange k > 0: its steady state is not unique (any "
                "constant potential there); give that piece a boundary condition or remove it")

    def _boundary_inflow(self, psi, V, q):
        """Water entering each Dirichlet/Robin part at steady state (volume/time).

        Robin: ``sum c_i (psi_out - psi_i)``. Dirichlet: the water the part's nodes must take
        up from outside for their own balance, ``(S psi)_i - m_i q_i - k_i V_i (psi* - psi_i)``
        (the consistent reaction; Robin terms on Dirichlet nodes are dropped).
        """
        Spsi = self.stiffness @ psi
        bulk = self.k * V * (self.psi_star - psi)
        out = {}
        for part, spec in self.boundary_parts.items():
            if spec[0] == "robin":
                _, nodes, c, pout = spec
                free = np.isnan(self.psi_b)
                out[part] = float(np.sum((c * (pout - psi))[free]))
            else:
                nodes = np.flatnonzero(self._dirichlet_part == part)
                out[part] = float(np.sum(Spsi[nodes] - self.node_volume[nodes] * q[nodes]
                                         - bulk[nodes]))
        return out
