r"""The poromorphoelastic field on 2D and 3D finite-element meshes (the paper's Sec. 2).

Model
-----
A growing tissue as a finite-strain poromorphoelastic solid, in material coordinates ``X`` of
the reference domain ``B0``: displacement ``u``, deformation gradient ``F = 1 + Grad u``,
``J = det F``, growth tensor ``G``, elastic part ``A = F G^-1`` (so ``F = A G`` and
``J = J_A J_G``), elastic strain ``E = (A^T A - 1)/2``, turgor ``p``, water potential
``psi = p - pi`` with the osmotic pressure ``pi`` given.

- Solid: compressible neo-Hookean energy per intermediate volume
  ``Psi_s(A) = mu/2 (tr A^T A - 3 - 2 ln J_A) + lam/2 (J_A - 1)^2``, partial stress
  ``T_s = J_A^-1 [mu (A A^T - 1) + lam J_A (J_A - 1) 1]``, total stress ``T = T_s - p 1``.
- Momentum, quasi-static: ``Div P + b = 0`` with ``P = J T F^-T`` (``b`` an optional body
  force per reference volume); on each boundary part a traction (free by default), a given
  displacement, a symmetry plane (rollers) or a rigid plate (one shared normal displacement,
  no net force).
- Water (Darcy, ``K`` the permeability in the current configuration), pulled back:
  ``dJ/dt = Div(J F^-1 K F^-T Grad psi) + J k (psi* - psi) [+ s]``; on each part no flux,
  Dirichlet ``psi = psi_b`` or Robin: the inward flux per *current* area
  ``k_b (psi_b - psi)`` (current area ``da = J |F^-T N| dA``).
- Growth: ``dG/dt G^-1 = calK : (E - E*)_+``, the ramp acting on the eigenvalues of the
  symmetric tensor; ``calK : S = D S D`` with ``D = sum_k tau_k^(-1/2) a_k a_k^T`` for the
  principal growth times ``tau_k`` along the material directions ``a_k`` (isotropic: ``S/tau``;
  a diagonal ``S`` in the frame grows as ``S_kk/tau_k``, the stem's ``tau_r, tau_theta, tau_z``).

Modes: tetrahedra (3D); triangles in plane strain (``F_33 = 1``; ``G_33`` evolves by the same
law, ``A_33 = 1/G_33``: from ``G_33 = 1`` and a threshold ``E*_33 >= 0`` it stays 1); triangles
in the axisymmetric mode, coordinates ``(R, Z)`` with the hoop stretch ``F_33 = 1 + u_R/R``,
volumes ``2 pi R dR dZ`` (the route to the stem and the sphere), ``u_R = 0`` on the axis.

Discretisation
--------------
Taylor-Hood: P2 displacement, P1 turgor (inf-sup stable), the growth tensor at the quadrature
points, bases and quadrature from scikit-fem, residual and exact Jacobian summed by hand
(:mod:`continuum._morpho_assembly`). The water content of each P1 node,
``w_i = int phi_i J dX``, is a differential unknown, and the turgor is the Lagrange multiplier
of that constraint in the mechanics, so the semi-discrete system is an index-1 DAE
``M y' = F(y)`` (differential ``w, G``; algebraic ``u, p``) whose algebraic Jacobian
``[[K, -B^T], [B, 0]]`` is the Taylor-Hood saddle point. It is integrated by Rodas4 (the
tableau of cellnet's integrators, order 4 with an embedded order-3 error estimate, L-stable,
stiffly accurate) with the singular mass matrix and the exact sparse Jacobian, one sparse LU
per step: in each stage matrix the growth block (one 5x5 or 9x9 block per quadrature point)
and the water contents' block (``sigma`` times the identity) are eliminated first, and SciPy's
SuperLU factorises what is left, a structurally symmetric regularised saddle point in
``(u, p)`` (minimum degree on ``A + A^T``, diagonal pivoting). The pointwise laws run as
compiled kernels (:mod:`continuum._morpho_kernels`, numba), checked against their numpy
reference (:mod:`continuum._morpho_forms`). The consistent initial state and every output state are put on the equilibrium
manifold by Newton. Outputs between steps interpolate ``w, G`` by cubic Hermite and solve the
mechanics there.

Conservation: ``sum_i w_i`` is the water of the nodes with a water content; its change equals
the ledger of the bulk, Robin and Dirichlet exchange integrated by the same stages, to round-off
(``stats["water_balance_error"]``), and ``int J dX`` equals the water at every output
(``stats["volume_error"]``, the Newton tolerance).

Units: any consistent set (length, time, pressure); ``mu, lam`` pressure, ``tau`` time, ``K``
length^2/(time pressure), ``k`` 1/(time pressure), ``k_b`` length/(time pressure). 2D plane
strain domains are slabs of unit thickness.
"""
from __future__ import annotations

import inspect
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import _morpho_forms as mf
from ._morpho_assembly import Discretisation
from .field import _parse_boundary, _permeability_at
from .meshes import as_mesh, mesh_size

from cellnet.numerics import loop as RK
from cellnet.numerics import validation
from cellnet.numerics.errors import IntegrationError
from cellnet.numerics.results import RunResult

__all__ = ["MorphoelasticField", "MorphoelasticResult", "InvertedElementError"]


class InvertedElementError(ValueError):
    """An element turned inside out (``J <= 0`` at one of its quadrature points)."""


# ------------------------------------------------------------------------------------------
# inputs
# ------------------------------------------------------------------------------------------

def _at_points(name, value, xq, n_el, n_q, *, lower=None, strict=False, allow_inf=False):
    """A scalar field at the quadrature points: scalar, per element ``(n_el,)`` or callable of
    material positions ``(N, dim)``."""
    N = n_el * n_q
    if not callable(value) and np.ndim(value) == 1 and np.shape(value) == (n_el,):
        value = np.repeat(validation.numeric_array(name, value), n_q)   # per element
    return validation.per_item(name, value, N, xq, lower=lower, strict=strict,
                               allow_inf=allow_inf)


def _frame(frame, dim, xq, n_el, n_q):
    """Rotations (N, 3, 3) whose columns are the principal growth directions."""
    N = n_el * n_q
    R = np.broadcast_to(np.eye(3), (N, 3, 3)).copy()
    if frame is None:
        return R
    if callable(frame):
        try:
            val = np.asarray(frame(xq), dtype=float)
        except Exception as exc:
            raise ValueError(f"frame: the callable raised {exc!r}") from exc
    else:
        val = np.asarray(frame, dtype=float)
    if val.shape == (dim, dim):
        val = np.broadcast_to(val, (N, dim, dim))
    elif val.shape == (n_el, dim, dim):
        val = np.repeat(val, n_q, axis=0)
    elif val.shape != (N, dim, dim):
        raise ValueError(f"frame: expected a ({dim}, {dim}) rotation, one per element "
                         f"({n_el}, {dim}, {dim}) or a callable returning ({N}, {dim}, {dim})"
                         f", got shape {val.shape}")
    if not np.all(np.isfinite(val)):
        raise ValueError("frame: must be finite")
    err = np.max(np.abs(np.swapaxes(val, 1, 2) @ val - np.eye(dim)))
    if err > 1e-8:
        raise ValueError(f"frame: the directions must be orthonormal (largest |Q^T Q - 1| = "
                         f"{err:.3g})")
    R[:, :dim, :dim] = val
    return R


def _three(name, value):
    """A scalar, or a sequence of three (one per principal direction)."""
    if isinstance(value, (list, tuple)) and len(value) == 3:
        return list(value), False
    if isinstance(value, np.ndarray) and value.shape == (3,):
        return list(value), False
    return [value] * 3, True


def _space_time(name, fn):
    """``fn(x)`` or ``fn(x, t)`` as a callable of ``(x, t)`` returning floats, whose failures
    name the parameter."""
    try:
        n_args = len(inspect.signature(fn).parameters)
    except (TypeError, ValueError):   # builtins without a signature: pass both
        n_args = 2

    def g(x, t):
        try:
            out = fn(x, t) if n_args >= 2 else fn(x)
        except Exception as exc:
            raise ValueError(f"{name}: the callable raised {exc!r}") from exc
        return np.asarray(out, dtype=float)
    return g


def _vector_function(name, value, dim):
    """A constant vector ``(dim,)`` or a callable ``f(x (n, dim)[, t]) -> (n, dim)`` as a
    callable of ``(x, t)``."""
    if callable(value):
        call = _space_time(name, value)

        def f(x, t):
            out = call(x, t)
            if out.shape == (dim,):
                out = np.broadcast_to(out, (x.shape[0], dim))
            if out.shape != (x.shape[0], dim):
                raise ValueError(f"{name}: the callable must return shape ({x.shape[0]}, "
                                 f"{dim}), got {out.shape}")
            return out
        return f
    v = validation.numeric_array(name, value)
    if v.shape != (dim,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: expected a finite vector of length {dim} or a callable, "
                         f"got {value!r}")
    return lambda x, t, _v=v: np.broadcast_to(_v, (x.shape[0], dim))


def _scalar_function(name, value):
    """A constant or a callable ``f(x (n, dim)[, t]) -> (n,)`` as a callable of ``(x, t)``."""
    if callable(value):
        call = _space_time(name, value)

        def f(x, t):
            out = call(x, t)
            if out.ndim == 0:
                out = np.broadcast_to(out, (x.shape[0],))
            if out.shape != (x.shape[0],):
                raise ValueError(f"{name}: the callable must return shape ({x.shape[0]},), "
                                 f"got {out.shape}")
            return out
        return f
    v = validation.scalar(name, value)
    return lambda x, t, _v=v: np.full(x.shape[0], _v)


def _parse_mechanics(mechanics, mesh, dim):
    names = sorted(mesh.boundaries) if mesh.boundaries else []
    if mechanics is None:
        return {}
    if not isinstance(mechanics, dict):
        raise ValueError("mechanics: expected a dict {boundary part: condition}, got "
                         f"{type(mechanics).__name__}")
    parsed = {}
    for part, spec in mechanics.items():
        if part not in names:
            raise ValueError(f"mechanics: unknown part {part!r}; the mesh has {names}")
        where = f"mechanics[{part!r}]"
        if spec is None or (isinstance(spec, str) and spec.lower() in ("free", "traction-free")):
            continue
        if isinstance(spec, str) and spec.lower() in ("symmetry", "roller", "rollers"):
            parsed[part] = ("roller", None)
            continue
        if isinstance(spec, str) and spec.lower() in ("fixed", "clamped"):
            parsed[part] = ("displacement", _vector_function(where, np.zeros(dim), dim))
            continue
        if isinstance(spec, (tuple, list)) and len(spec) == 3 and str(spec[0]).lower() == "plate":
            force = validation.scalar(f"{where} force", spec[2])
            spec = spec[:2]
        else:
            force = 0.0
        if not isinstance(spec, (tuple, list)) or len(spec) != 2:
            raise ValueError(f"{where}: expected 'free', 'symmetry', 'fixed', ('traction', t0)"
                             f", ('displacement', u_b), ('roller', axis) or ('plate', axis), "
                             f"got {spec!r}")
        kind = str(spec[0]).lower()
        if kind == "traction":
            parsed[part] = ("traction", _vector_function(where, spec[1], dim))
        elif kind == "displacement":
            parsed[part] = ("displacement", _vector_function(where, spec[1], dim))
        elif kind in ("roller", "plate"):
            axis = spec[1]
            if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)) \
                    or not 0 <= axis < dim:
                raise ValueError(f"{where}: the axis must be an integer in [0, {dim}), got "
                                 f"{axis!r}")
            parsed[part] = (kind, int(axis)) if kind == "roller" else (kind, (int(axis), force))
        else:
            raise ValueError(f"{where}: unknown condition {spec[0]!r}; expected 'traction', "
                             "'displacement', 'roller' or 'plate'")
    return parsed


# ------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------

@dataclass
class MorphoelasticResult(RunResult):
    """Trajectory of :meth:`MorphoelasticField.simulate` (time first).

    Attributes
    ----------
    t : ndarray (n_t,)
        Output times (time).
    displacement : ndarray (n_t, n_nodes, dim)
        Displacement of the mesh vertices (length); ``mesh.p.T + displacement`` is the
        current shape.
    pressure : ndarray (n_t, n_nodes)
        Turgor at the vertices (pressure).
    growth : ndarray (n_t, n_elements, 3, 3)
        The growth tensor ``G`` averaged over each element's quadrature points (-); 2D modes
        carry ``G_33`` (out of plane / hoop).
    stress : ndarray (n_t, n_elements, 3, 3)
        The total Cauchy stress ``T = T_s - p 1`` averaged over each element (pressure).
    volume : ndarray (n_t,)
        Current volume ``int J dX`` (length^dim; 2D plane strain per unit thickness).
    water : ndarray (n_t,)
        Water content of the domain (length^dim): the nodal contents ``w_i`` plus, on
        Dirichlet nodes, ``int phi_i J dX``.
    exchanged : ndarray (n_t,)
        Water taken up from the outside since the start (length^dim).
    mesh, mode : the reference mesh and ``"plane_strain"``, ``"axisymmetric"`` or ``"3d"``.
    final_state : ndarray
        The last state vector (for :meth:`MorphoelasticField.point_fields`).
    stats : dict
        ``steps``, ``rejected_steps``, ``jacobian_evaluations``, ``factorisations``,
        ``linear_solves``, ``newton_iterations``, ``unknowns``, ``exchanged_volume`` (water
        taken up by the last output), ``water_balance_error``
        (relative change of the water not accounted for by the ledger), ``volume_error``
        (largest relative ``|int J - water|`` at the outputs), ``min_J`` (smallest ``J`` at
        a quadrature point over the outputs), ``method``, ``run_seconds``.
    """

    t: np.ndarray
    displacement: np.ndarray
    pressure: np.ndarray
    growth: np.ndarray
    stress: np.ndarray
    volume: np.ndarray
    water: np.ndarray
    exchanged: np.ndarray
    mesh: object
    mode: str
    final_state: np.ndarray


# ------------------------------------------------------------------------------------------
# the model
# ------------------------------------------------------------------------------------------

class MorphoelasticField:
    """The poromorphoelastic field on a triangle or tetrahedron mesh (module docstring).

    Parameters
    ----------
    mesh : skfem.MeshTri, skfem.MeshTet, meshio.Mesh, path or (points, cells)
        The reference domain (see :func:`continuum.meshes.as_mesh`), with named boundary
        parts for the conditions.
    mu, lam : float, (n_elements,) array or callable
        Lame moduli of the neo-Hookean solid (pressure); ``mu > 0``, ``lam > 0``. A callable
        receives material positions ``(N, dim)`` and returns ``(N,)``.
    tau : float, callable, or a sequence of three
        Growth time (time; ``inf`` = no growth): one value (isotropic), or the principal
        growth times along the directions of ``frame`` (2D modes: the third is out of plane /
        hoop), each a scalar or callable.
    e_star : float or sequence of three
        Threshold of the elastic strain ``E`` (isotropic, or along the frame's directions).
    K : float, (dim, dim), per element or callable
        Permeability in the current configuration (length^2/(time pressure)), as
        :class:`continuum.HydraulicField` takes it.
    k, psi_star : float or callable
        Bulk exchange ``J k (psi* - psi)`` per reference volume (``k`` 1/(time pressure),
        ``psi*`` pressure).
    pi : float, (n_nodes,) or callable
        Osmotic pressure at the vertices (pressure), fixed.
    water : dict, optional
        ``{part: condition}``: ``"no-flux"`` (default), ``("dirichlet", psi_b)``,
        ``("robin", k_b, psi_b)`` (inward flux ``k_b (psi_b - psi)`` per current area).
    mechanics : dict, optional
        ``{part: condition}``: ``"free"`` (default), ``("traction", t0)`` (a dead load per
        reference area), ``("displacement", u_b)``, ``"fixed"``, ``"symmetry"`` (rollers on
        a plane normal to a coordinate axis), ``("roller", axis)``, ``("plate", axis)`` (the
        ``axis`` displacement shared by the part, no net force: a free end cap) or
        ``("plate", axis, force)`` (the plate carries that total force along ``axis``). Rigid
        motions must be fixed by them (``ValueError`` otherwise).
    geometry : {"auto", "plane_strain", "axisymmetric"}
        Triangles: plane strain (default) or axisymmetric ``(R, Z)``, ``R >= 0``.
    frame : None, (dim, dim), (n_elements, dim, dim) or callable
        Principal growth directions (columns) in material coordinates.
    body_force : callable ``f(X, t) -> (N, dim)``, optional
        Body force per reference volume (for manufactured solutions).
    water_source : callable ``f(X, t) -> (N,)``, optional
        Water source per reference volume (volume/time).
    intorder : int
        Quadrature order (default 4).
    """

    def __init__(self, mesh, *, mu, lam, tau=np.inf, e_star=0.0, K=1.0, k=0.0, psi_star=0.0,
                 pi=0.0, water=None, mechanics=None, geometry="auto", frame=None,
                 body_force=None, water_source=None, intorder=4):
        mesh = as_mesh(mesh)
        dim = mesh.p.shape[0]
        if geometry not in ("auto", "plane_strain", "axisymmetric"):
            raise ValueError(f"geometry: expected 'auto', 'plane_strain' or 'axisymmetric', "
                             f"got {geometry!r}")
        if dim == 3:
            if geometry == "axisymmetric":
                raise ValueError("geometry: 'axisymmetric' needs a triangle mesh in (R, Z)")
            mode = "3d"
        else:
            mode = "axisymmetric" if geometry == "axisymmetric" else "plane_strain"
        if mode == "axisymmetric" and mesh.p[0].min() < -1e-12 * mesh_size(mesh):
            raise ValueError("mesh: the axisymmetric mode needs R = x >= 0 (the axis at x = 0)"
                             f", got min x = {mesh.p[0].min():.3g}")
        intorder = validation.integer("intorder", intorder, minimum=2, maximum=10)
        self.mesh, self.mode, self.dim = mesh, mode, dim
        self.disc = d = Discretisation(mesh, mode, intorder)
        xq, n_el, n_q = d.xq, d.n_el, d.n_q
        par = {}
        par["mu"] = _at_points("mu", mu, xq, n_el, n_q, lower=0.0, strict=True)
        try:
            par["lam"] = _at_points("lam", lam, xq, n_el, n_q, lower=0.0, strict=True)
        except ValueError as exc:
            raise ValueError(f"{exc} (lambda <= 0: the energy has no positive bulk stiffness "
                             "and the solid may invert; use lam > 0)") from None
        R = _frame(frame, dim, xq, n_el, n_q)
        taus, iso = _three("tau", tau)
        inv_sqrt = np.empty((d.N, 3))
        for j, tj in enumerate(taus):
            name = "tau" if iso else f"tau[{j}]"
            v = _at_points(name, tj, xq, n_el, n_q, lower=0.0, strict=True, allow_inf=True)
            inv_sqrt[:, j] = 1.0 / np.sqrt(v)
        par["D"] = np.einsum("nia,na,nja->nij", R, inv_sqrt, R)
        es, es_iso = _three("e_star", e_star)
        ev = np.empty((d.N, 3))
        for j, ej in enumerate(es):
            ev[:, j] = _at_points("e_star" if es_iso else f"e_star[{j}]", ej, xq, n_el, n_q)
        par["Estar"] = np.einsum("nia,na,nja->nij", R, ev, R)
        Kq = _permeability_at(K, dim, xq.T.reshape(dim, n_el, n_q), n_el, n_q)
        K3 = np.zeros((d.N, 3, 3))
        K3[:, :dim, :dim] = np.transpose(Kq, (2, 3, 0, 1)).reshape(d.N, dim, dim)
        par["K"] = K3
        par["k"] = _at_points("k", k, xq, n_el, n_q, lower=0.0)
        par["psi_star"] = _at_points("psi_star", psi_star, xq, n_el, n_q)
        verts = np.ascontiguousarray(mesh.p.T)
        par["pi"] = validation.per_item("pi", pi, mesh.nvertices, verts)
        par["body"] = None if body_force is None else _vector_function("body_force",
                                                                          body_force, dim)
        par["source"] = None if water_source is None else _scalar_function("water_source",
                                                                             water_source)
        self.par = par
        self._setup_mechanics(_parse_mechanics(mechanics, mesh, dim))
        self._setup_water(_parse_boundary(water, mesh) if water is not None else {})
        self._layout()

    # ------------------------------------------------------------ boundary conditions
    def _part_facets(self, part):
        return np.asarray(self.mesh.boundaries[part])

    def _part_dofs(self, part):
        return np.unique(self.disc.bu.get_dofs(self._part_facets(part)).all())

    def _setup_mechanics(self, conds):
        d, dim = self.disc, self.dim
        n_u = d.n_u
        fixed = np.zeros(n_u, dtype=bool)
        u_fix = np.zeros(n_u)
        plates = []
        for part, (kind, val) in conds.items():
            dofs = self._part_dofs(part)
            if kind == "traction":
                fd = d.facet_data(self._part_facets(part))
                d.traction.append((fd, val))
            elif kind == "displacement":
                nodes = dofs
                vals = val(d.doflocs[nodes], 0.0)
                fixed[nodes] = True
                u_fix[nodes] = vals[np.arange(nodes.size), d.dof_comp[nodes]]
            else:
                axis, force = (val, 0.0) if kind == "roller" else val
                facets = self._part_facets(part)
                normals = self._facet_normals(facets)
                if axis is None:  # symmetry: the part must be a plane normal to an axis
                    mean = np.abs(normals).mean(axis=0)
                    axis = int(np.argmax(mean))
                if np.max(1.0 - np.abs(normals[:, axis])) > 1e-8:
                    raise ValueError(f"mechanics[{part!r}]: a {kind} needs a plane boundary "
                                     f"part normal to axis {axis} (its facets' normals differ)")
                sel = dofs[d.dof_comp[dofs] == axis]
                if kind == "roller":
                    fixed[sel] = True
                    u_fix[sel] = 0.0
                else:
                    plates.append((part, axis, sel, force))
        if self.mode == "axisymmetric":  # u_R = 0 on the axis
            on_axis = (np.abs(d.doflocs[:, 0]) <= 1e-12 * mesh_size(self.mesh)) & (
                d.dof_comp == 0)
            fixed[on_axis] = True
            u_fix[on_axis] = 0.0
        self.plate_force = np.array([pl[3] for pl in plates], dtype=float)
        plates = [pl[:3] for pl in plates]
        for part, axis, sel in plates:
            if np.any(fixed[sel]):
                raise ValueError(f"mechanics[{part!r}]: the plate's displacement is fixed "
                                 "elsewhere too (a displacement or roller condition on the "
                                 "same degrees of freedom)")
        tied = np.zeros(n_u, dtype=bool)
        for _, _, sel in plates:
            if np.any(tied[sel]):
                raise ValueError("mechanics: two plates share degrees of freedom")
            tied[sel] = True
        free = np.flatnonzero(~fixed & ~tied)
        cols = np.empty(n_u, dtype=np.int64)
        cols[free] = np.arange(free.size)
        rows = list(free)
        cc = list(cols[free])
        for j, (_, _, sel) in enumerate(plates):
            rows += list(sel)
            cc += [free.size + j] * sel.size
        n_red = free.size + len(plates)
        self.P = sp.csr_matrix((np.ones(len(rows)), (np.array(rows, dtype=np.int64),
                                                     np.array(cc, dtype=np.int64))),
                               shape=(n_u, n_red))
        self.PT = self.P.T.tocsr()
        self.u_fix = u_fix
        self.n_red = n_red
        self.plates = plates
        self._check_rigid(fixed, plates)

    def _facet_normals(self, facets):
        m = self.mesh
        p = m.p[:, m.facets[:, facets]]           # (dim, dim verts, nf)
        if self.dim == 2:
            t = p[:, 1] - p[:, 0]
            n = np.stack([t[1], -t[0]], axis=1)
        else:
            n = np.cross((p[:, 1] - p[:, 0]).T, (p[:, 2] - p[:, 0]).T)
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def _check_rigid(self, fixed, plates):
        d, dim = self.disc, self.dim
        X = d.doflocs
        c = d.dof_comp
        modes, names = [], []
        if self.mode == "axisymmetric":
            modes.append((c == 1).astype(float))
            names.append("the translation along Z")
        else:
            for a in range(dim):
                modes.append((c == a).astype(float))
                names.append(f"the translation along {'xyz'[a]}")
            pairs = [(0, 1)] if dim == 2 else [(0, 1), (1, 2), (2, 0)]
            for a, b in pairs:
                r = np.zeros(d.n_u)
                r[c == a] = -X[c == a, b]
                r[c == b] = X[c == b, a]
                modes.append(r)
                names.append(f"the rotation in the {'xyz'[a]}{'xyz'[b]} plane")
        M = np.array(modes).T                          # (n_u, n_modes)
        blocks = [M[fixed]]
        for _, _, sel in plates:
            blocks.append(M[sel] - M[sel].mean(axis=0))
        C = np.vstack(blocks) if blocks else np.zeros((0, M.shape[1]))
        scale = max(float(np.abs(M).max()), 1.0)
        if C.shape[0] == 0:
            free_modes = np.eye(M.shape[1])
        else:
            _, s, Vt = np.linalg.svd(C, full_matrices=True)
            s = np.concatenate([s, np.zeros(M.shape[1] - s.size)])
            free_modes = Vt[s <= 1e-9 * scale * np.sqrt(C.shape[0])]
        if len(free_modes):
            v = free_modes[0]
            name = names[int(np.argmax(np.abs(v)))]
            raise ValueError("mechanics: the conditions leave a rigid motion free "
                             f"({name}); fix it with 'displacement', 'symmetry' or 'roller'"
                             " conditions on boundary parts")

    def _setup_water(self, conds):
        d = self.disc
        n_p = d.n_p
        dirichlet = np.zeros(n_p, dtype=bool)
        p_b = np.zeros(n_p)
        verts = np.ascontiguousarray(self.mesh.p.T)
        for part, (kind, a, b) in conds.items():
            facets = (np.arange(self.mesh.facets.shape[1])[self.mesh.boundary_facets()]
                      if part == "boundary" else self._part_facets(part))
            if kind == "dirichlet":
                nodes = np.unique(self.mesh.facets[:, facets])
                vals = validation.per_item(f"water[{part!r}] psi_b", a, nodes.size,
                                           verts[nodes])
                dirichlet[nodes] = True
                p_b[nodes] = vals + self.par["pi"][nodes]
            else:
                fd = d.facet_data(facets)
                kb = validation.per_item(f"water[{part!r}] k_b", a, fd["x"].shape[0], fd["x"],
                                         lower=0.0)
                psib = validation.per_item(f"water[{part!r}] psi_b", b, fd["x"].shape[0],
                                           fd["x"])
                d.robin.append((fd, kb, psib))
        self.dirichlet = dirichlet
        self.p_b = p_b
        self.wet = np.flatnonzero(~dirichlet)       # nodes with a water content
        self.dry = np.flatnonzero(dirichlet)

    def _layout(self):
        d = self.disc
        self.o_p = self.n_red
        self.o_w = self.o_p + d.n_p
        self.o_G = self.o_w + self.wet.size
        self.o_e = self.o_G + d.N * d.n_gc
        self.n_y = self.o_e + 1
        self.n_alg = self.o_w
        mass = np.zeros(self.n_y)
        mass[self.o_w:] = 1.0
        self.mass = mass

    # ------------------------------------------------------------ state pieces
    def _split(self, y):
        d = self.disc
        u = self.P @ y[:self.o_p] + self.u_fix
        p = y[self.o_p:self.o_w]
        w = y[self.o_w:self.o_G]
        G = d.growth_tensor(y[self.o_G:self.o_e])
        return u, p, w, G

    def _inverted(self, J, t=None):
        d = self.disc
        bad = np.flatnonzero(~(J > 0))
        if bad.size:
            e = int(bad[0] // d.n_q)
            at = "" if t is None else f" at t={t:.6g}"
            return (f"element {e} is inverted{at} (J = {J[bad[0]]:.3g} <= 0 at a quadrature "
                    f"point near X = {np.round(d.xq[bad[0]], 6).tolist()})")
        return None

    def residual(self, y, *, t=0.0, jacobian=False):
        """``F(y)`` of ``M y' = F(y)`` (and its sparse Jacobian)."""
        d = self.disc
        u, p, w, G = self._split(y)
        ev = d.evaluate(u, p, G, self.par, t=t, jacobian=jacobian)
        Fv = np.empty(self.n_y)
        Fv[:self.o_p] = self.PT @ ev["Ru"]
        if self.plate_force.size:
            Fv[self.n_red - self.plate_force.size:self.o_p] -= self.plate_force
        cons = ev["W"].copy()
        cons[self.wet] -= w
        cons[self.dry] = p[self.dry] - self.p_b[self.dry]
        Fv[self.o_p:self.o_w] = cons
        Fv[self.o_w:self.o_G] = ev["Rw"][self.wet]
        Fv[self.o_G:self.o_e] = ev["rate"]
        Fv[self.o_e] = ev["exchange"][self.wet].sum() - ev["darcy"][self.dry].sum()
        if not jacobian:
            return Fv, ev
        P, PT = self.P, self.PT
        wet, dry = self.wet, self.dry
        n_p = d.n_p
        Iw = sp.csr_matrix((np.ones(wet.size), (wet, np.arange(wet.size))),
                           shape=(n_p, wet.size))
        Cp = sp.csr_matrix((np.ones(dry.size), (dry, dry)), shape=(n_p, n_p))
        Bw = ev["Bw"]
        if dry.size:
            keep = np.ones(n_p)
            keep[dry] = 0.0
            Bw = sp.diags(keep) @ Bw
        Dwu = ev["Dwu"] + ev["Xu"]
        Dwp = ev["Dwp"] + ev["Xp"]
        ewet = np.zeros(n_p)
        ewet[wet] = 1.0
        edry = np.zeros(n_p)
        edry[dry] = 1.0
        e_u = (ewet @ ev["Xu"] - edry @ ev["Dwu"]) @ P
        e_p = ewet @ ev["Xp"] - edry @ ev["Dwp"]
        Jxx = sp.bmat([
            [PT @ ev["Kuu"] @ P, PT @ ev["Kup"], None],
            [Bw @ P, Cp, -Iw],
            [Dwu[wet] @ P, Dwp[wet], None],
        ], format="csc")
        e_row = np.concatenate([e_u, e_p, np.zeros(wet.size)])
        return Fv, ev, _Jacobian(self, Jxx, e_row, ev["KuG"], ev["GGu"], ev["GGG"])

    # ------------------------------------------------------------ Newton on the mechanics
    def _newton(self, y, *, t=0.0, tol=1e-11, max_iterations=30, what="equilibrium"):
        """Solve the algebraic rows for ``(u~, p)`` with ``(w, G)`` fixed."""
        y = y.copy()
        na = self.n_alg
        scale = self._residual_scale()
        its = 0
        for its in range(1, max_iterations + 1):
            Fv, ev, Jm = self.residual(y, t=t, jacobian=True)
            msg = self._inverted(ev["J"], t)
            if msg:
                raise InvertedElementError(f"{what}: {msg}")
            r = Fv[:na]
            nr = np.max(np.abs(r) / scale)
            if nr < tol:
                return y, its - 1
            Ja = Jm[:na, :na].tocsc()
            try:
                dx = spla.spsolve(Ja, -r)
            except RuntimeError as exc:
                raise IntegrationError(f"{what}: singular Jacobian of the mechanics ({exc})")
            if not np.all(np.isfinite(dx)):
                raise IntegrationError(f"{what}: singular Jacobian of the mechanics (a rigid "
                                       "motion or a mechanism left free?)")
            lam = 1.0
            while True:
                yt = y.copy()
                yt[:na] += lam * dx
                Ft, evt = self.residual(yt, t=t)
                okJ = np.all(evt["J"] > 0)
                if okJ and np.max(np.abs(Ft[:na]) / scale) < (1 - 1e-4 * lam) * nr:
                    break
                lam *= 0.5
                if lam < 1e-4:
                    if okJ and np.max(np.abs(dx)) < 1e-12 * max(1.0, np.max(np.abs(y[:na]))):
                        return yt, its
                    msg = self._inverted(evt["J"], t)
                    raise IntegrationError(f"{what}: Newton did not converge (residual "
                                           f"{nr:.3g}" + (f"; {msg}" if msg else "") + ")")
            y = yt
        raise IntegrationError(f"{what}: Newton did not converge in {max_iterations} "
                               f"iterations (residual {nr:.3g})")

    def _residual_scale(self):
        """Scales of the algebraic rows: forces ``mu |e|``, water contents ``|phi_i|``."""
        if getattr(self, "_rscale", None) is None:
            d = self.disc
            vol = np.bincount(d.pdofs.ravel(), d._per_element(
                d.w[:, None] * d.phi).ravel(), minlength=d.n_p)
            L = mesh_size(self.mesh)
            mu = float(np.mean(self.par["mu"]))
            fs = np.full(self.n_red, mu * np.mean(vol) / L)
            ws = vol.copy()
            ws[self.dry] = mu
            self._rscale = np.concatenate([fs, ws])
        return self._rscale

    # ------------------------------------------------------------ initial state
    def _lift(self, y):
        """Interior displacement that carries the prescribed boundary displacements in by the
        linear elasticity of the undeformed state (a Newton start that keeps small elements
        near a displaced boundary upright)."""
        if not np.any(self.u_fix):
            return y
        d = self.disc
        u0 = np.zeros(d.n_u)
        G = d.growth_tensor(y[self.o_G:self.o_e])
        p = y[self.o_p:self.o_w]
        K = d.evaluate(u0, p, G, self.par, jacobian=True)["Kuu"]
        y = y.copy()
        y[:self.o_p] = spla.spsolve((self.PT @ K @ self.P).tocsc(), -(self.PT @ (K @ self.u_fix)))
        return y

    def _growth0(self, G0):
        d = self.disc
        if G0 is None:
            G = np.broadcast_to(np.eye(3), (d.N, 3, 3)).copy()
        elif callable(G0):
            G = np.asarray(G0(d.xq), dtype=float)
            if G.shape != (d.N, 3, 3):
                raise ValueError(f"G0: the callable must return ({d.N}, 3, 3), got {G.shape}")
        else:
            g = np.asarray(G0, dtype=float)
            if g.ndim == 0:
                g = float(g) * np.eye(3)
            if g.shape != (3, 3):
                raise ValueError(f"G0: expected a scalar, a (3, 3) tensor or a callable, got "
                                 f"shape {g.shape}")
            G = np.broadcast_to(g, (d.N, 3, 3)).copy()
        if not np.all(np.isfinite(G)) or np.any(np.linalg.det(G) <= 0):
            raise ValueError("G0: must be finite with det G > 0 at every point")
        return G

    def initial_state(self, *, p0=0.0, G0=None, t=0.0):
        """The consistent state with the turgor ``p0`` (vertices; Dirichlet nodes take their
        value) and growth ``G0`` (``None``: identity; a scalar ``g``: ``g 1``; a ``(3, 3)``
        tensor; or a callable of the points returning ``(N, 3, 3)``): the mechanics is solved
        by Newton at that turgor and the water contents are taken from the result."""
        d = self.disc
        verts = np.ascontiguousarray(self.mesh.p.T)
        p = validation.per_item("p0", p0, d.n_p, verts).copy()
        p[self.dry] = self.p_b[self.dry]
        G = self._growth0(G0)
        y = np.zeros(self.n_y)
        y[self.o_p:self.o_w] = p
        y[self.o_G:self.o_e] = d.growth_components(G)
        # mechanics at the given turgor: solve the momentum rows with p fixed
        y = self._mechanics_at_pressure(self._lift(y), t)
        W, _ = d.water_content(self.P @ y[:self.o_p] + self.u_fix)
        y[self.o_w:self.o_G] = W[self.wet]
        return y

    def _mechanics_at_pressure(self, y, t, tol=1e-11, max_iterations=40):
        y = y.copy()
        n = self.n_red
        scale = self._residual_scale()[:n]
        for _ in range(max_iterations):
            Fv, ev, Jm = self.residual(y, t=t, jacobian=True)
            msg = self._inverted(ev["J"], t)
            if msg:
                raise InvertedElementError(f"initial state: {msg}")
            r = Fv[:n]
            nr = np.max(np.abs(r) / scale)
            if nr < tol:
                return y
            dx = spla.spsolve(Jm[:n, :n].tocsc(), -r)
            lam = 1.0
            while lam > 1e-4:
                yt = y.copy()
                yt[:n] += lam * dx
                Ft, evt = self.residual(yt, t=t)
                if np.all(evt["J"] > 0) and np.max(np.abs(Ft[:n]) / scale) < nr:
                    break
                lam *= 0.5
            y = yt
        raise IntegrationError(f"initial state: the mechanics at the given turgor did not "
                               f"converge (residual {nr:.3g})")

    # ------------------------------------------------------------ steady state
    def steady_state(self, *, G0=None, p_guess=0.0, tol=1e-11, max_iterations=40):
        """The state where the water no longer moves (``w' = 0``) at frozen growth ``G0``.

        Solves the mechanics and the water rows for ``(u, p)`` by Newton (a steady state of
        the water for ``tau = inf``; for manufactured solutions). Returns ``(u, p)``: the
        full P2 displacement coefficients and the nodal turgor.
        """
        d = self.disc
        verts = np.ascontiguousarray(self.mesh.p.T)
        y = np.zeros(self.n_y)
        p = validation.per_item("p_guess", p_guess, d.n_p, verts).copy()
        p[self.dry] = self.p_b[self.dry]
        y[self.o_p:self.o_w] = p
        y[self.o_G:self.o_e] = d.growth_components(self._growth0(G0))
        y = self._lift(y)
        n, na = self.n_red, self.n_alg
        wet = self.wet
        rows = np.concatenate([np.arange(n), self.o_p + self.dry,
                               self.o_w + np.arange(wet.size)])
        scale = self._residual_scale()
        rscale = np.concatenate([scale[:n], scale[n + self.dry], scale[n + wet]])
        L = mesh_size(self.mesh)
        for _ in range(max_iterations):
            Fv, ev, Jm = self.residual(y, jacobian=True)
            msg = self._inverted(ev["J"])
            if msg:
                raise InvertedElementError(f"steady state: {msg}")
            r = Fv[rows]
            nr = np.max(np.abs(r) / rscale)
            A = Jm[rows][:, :na].tocsc()
            dx = spla.spsolve(A, -r)
            lam = 1.0
            while True:   # damped: keep every element upright and the residual decreasing
                yt = y.copy()
                yt[:na] += lam * dx
                Ft, evt = self.residual(yt)
                if np.all(evt["J"] > 0) and (np.max(np.abs(Ft[rows]) / rscale) < nr
                                             or lam == 1.0 and nr < 1e-8):
                    break
                lam *= 0.5
                if lam < 1e-4:
                    raise IntegrationError("steady state: Newton found no descent (residual "
                                           f"{nr:.3g})")
            y = yt
            if lam == 1.0 and np.max(np.abs(dx[:n])) < tol * L and \
                    np.max(np.abs(dx[n:])) < tol * max(1.0, np.max(np.abs(y[n:na]))):
                u = self.P @ y[:n] + self.u_fix
                return u, y[n:na].copy()
        raise IntegrationError("steady state: Newton did not converge")

    # ------------------------------------------------------------ outputs
    def point_fields(self, y):
        """Fields at the quadrature points of a state ``y``: dict of ``F, G, p, T`` (stress),
        ``J, J_A, J_G`` and the points ``X`` and weights ``w``."""
        d = self.disc
        u, p, w, G = self._split(y)
        F = d.deformation(u)
        pq = d.p1_at_points(p)
        T, J, JA, JG = mf.cauchy_stress(F, G, pq, self.par["mu"], self.par["lam"])
        return dict(F=F, G=G, p=pq, T=T, J=J, J_A=JA, J_G=JG, X=d.xq, w=d.w, u=u)

    def plate_displacements(self, y):
        """The displacement of each rigid plate (in the order of ``mechanics``), length."""
        k = self.plate_force.size
        return np.array(y[self.n_red - k:self.n_red])

    def displacement_at(self, y, X):
        """Displacement (n, dim) at material points ``X`` (n, dim) of a state ``y``."""
        u = self._split(y)[0]
        X = np.asarray(X, dtype=float)
        probes = self.disc.bu.probes(X.T)
        return (probes @ u).reshape(self.dim, -1).T

    # ------------------------------------------------------------ time integration
    def simulate(self, t_span, *, t_eval=None, rtol=1e-6, atol=None, p0=0.0, G0=None,
                 solver="auto", max_steps=100000, first_step=None, callbacks=None):
        """Integrate the DAE from a consistent state (Rodas4, exact Jacobian).

        Parameters
        ----------
        t_span : (float, float)
            Start and end time (time).
        t_eval : array, optional
            Output times inside ``t_span`` (default 101 uniform times).
        rtol, atol : float
            Local error tolerances (max norm over the unknowns): relative, and absolute for
            the nodal water contents (length^dim; default ``1e-3 rtol`` of the mean content).
            Displacements are measured against ``1e-3 rtol`` of the domain's size, the
            turgor against ``1e-3 rtol`` of the larger of ``mean(mu)`` and ``max |p0|``,
            ``G`` against ``1e-3 rtol``.
        p0, G0 : initial turgor and growth (see :meth:`initial_state`).
        solver : {"auto", "rodas4"}
            Rodas4 on the index-1 DAE.
        max_steps : int
        first_step : float, optional
        callbacks : sequence of callables ``cb(t, fields)``, optional
            Called at each output with ``point_fields`` of the output state.

        Returns
        -------
        MorphoelasticResult

        Raises
        ------
        InvertedElementError
            When an element turns inside out (at the initial state or an output).
        IntegrationError
            On a step-size collapse, a singular Jacobian or too many steps (``.partial``).
        """
        if solver not in ("auto", "rodas4"):
            raise ValueError(f"solver: expected 'auto' or 'rodas4', got {solver!r}")
        t0, t1 = validation.time_span(t_span)
        t_eval = validation.output_times(t_eval, t0, t1)
        max_steps = validation.integer("max_steps", max_steps, minimum=1)
        callbacks = list(callbacks or [])
        start = time.perf_counter()
        y = self.initial_state(p0=p0, G0=G0, t=t0)
        y, _ = self._newton(y, t=t0, what="initial state")
        w0 = y[self.o_w:self.o_G]
        wscale = float(np.mean(np.abs(w0))) if w0.size else 1.0
        rtol, atol = validation.tolerances(rtol, atol, wscale)
        stepper = _Rodas(self, y, t0, rtol=rtol, atol=atol, p0=y[self.o_p:self.o_w])
        rec = _Recorder(self, t_eval, callbacks)
        t = t0
        while rec.i < t_eval.size and t_eval[rec.i] <= t:
            rec.record(t, y, stepper)
        h = first_step if first_step is not None else stepper.initial_step(t1 - t0)
        h_min = 1e-13 * max(t1 - t0, abs(t1))
        last_rejected = False
        while t < t1:
            if stepper.c["steps"] >= max_steps:
                raise IntegrationError(f"integration stopped at t={t:.6g}: max_steps="
                                       f"{max_steps} reached", partial=rec.result(stepper,
                                                                                  False))
            if h < h_min:
                raise IntegrationError(f"integration stopped at t={t:.6g}: step size "
                                       f"collapsed below {h_min:.3g}"
                                       + stepper.diagnosis(), partial=rec.result(stepper,
                                                                                 False))
            final = t + h >= t1
            if final:
                h = t1 - t
            ok, err, y_new = stepper.try_step(t, h)
            accepted, h_next = RK.step_decision(h, err, ok, last_rejected, 0.0)
            if not accepted:
                stepper.c["rejected_steps"] += 1
                h = h_next
                last_rejected = True
                continue
            t_new = t1 if final else t + h
            stepper.accept(t_new, y_new)
            while rec.i < t_eval.size and t_eval[rec.i] <= t_new:
                rec.record_between(t, t_new, stepper)
            t, h = t_new, h_next
            last_rejected = False
        stepper.c["run_seconds"] = time.perf_counter() - start
        return rec.result(stepper, True)


class _Jacobian:
    """``dF/dy`` in blocks: ``Jxx`` over ``x = (u~, p, w)`` (sparse), the ledger's row over
    ``x``, and per quadrature point the couplings of ``G`` with the element's displacement
    functions (``KuG`` (N, n_ld, n_gc): mechanics rows; ``GGu`` (N, n_gc, n_ld) and ``GGG``
    (N, n_gc, n_gc): growth rows). The growth block is block-diagonal, so the stage solves
    eliminate it point by point (:meth:`stage`)."""

    def __init__(self, model, Jxx, e_row, KuG, GGu, GGG):
        self.m, self.Jxx, self.e_row = model, Jxx, e_row
        self.KuG, self.GGu, self.GGG = KuG, GGu, GGG

    def __getitem__(self, key):   # the algebraic block for Newton: J[:na, :na]
        return self.Jxx[key]

    def __matmul__(self, v):
        m, d = self.m, self.m.disc
        nx = m.o_G
        vx, vg = v[:nx], v[m.o_G:m.o_e].reshape(d.N, d.n_gc)
        out = np.zeros(m.n_y)
        out[:nx] = self.Jxx @ vx
        out[:m.o_p] += m.PT @ d.scatter_u(np.einsum("nam,nm->na", self.KuG, vg))
        ue = d.gather_u(m.P @ vx[:m.o_p])
        out[m.o_G:m.o_e] = (np.einsum("nma,na->nm", self.GGu, ue)
                            + np.einsum("nmk,nk->nm", self.GGG, vg)).ravel()
        out[m.o_e] = self.e_row @ vx
        return out

    def full(self):
        """The whole Jacobian as one sparse matrix (n_y, n_y) (for checks and peers)."""
        m, d = self.m, self.m.disc
        N, ng, nld = d.N, d.n_gc, d.n_ld
        gidx = np.arange(N)[:, None] * ng + np.arange(ng)[None, :]          # (N, ng)
        urows = d.gather_u(np.arange(d.n_u))                                  # (N, nld)
        nG = N * ng
        KuG = sp.coo_matrix((self.KuG.ravel(), (np.repeat(urows[:, :, None], ng, 2).ravel(),
                                                 np.repeat(gidx[:, None, :], nld, 1).ravel())),
                            shape=(d.n_u, nG)).tocsr()
        GGu = sp.coo_matrix((self.GGu.ravel(), (np.repeat(gidx[:, :, None], nld, 2).ravel(),
                                                 np.repeat(urows[:, None, :], ng, 1).ravel())),
                            shape=(nG, d.n_u)).tocsr()
        GGG = sp.coo_matrix((self.GGG.ravel(), (np.repeat(gidx[:, :, None], ng, 2).ravel(),
                                                 np.repeat(gidx[:, None, :], ng, 1).ravel())),
                            shape=(nG, nG)).tocsr()
        nx = m.o_G
        pad_u = sp.csr_matrix((nx - m.o_p, nG))
        return sp.bmat([
            [self.Jxx, sp.vstack([m.PT @ KuG, pad_u]), None],
            [sp.hstack([GGu @ m.P, sp.csr_matrix((nG, nx - m.o_p))]), GGG, None],
            [sp.csr_matrix(self.e_row[None, :]), sp.csr_matrix((1, nG)), sp.csr_matrix((1, 1))],
        ], format="csr")

    def stage(self, sigma):
        """The factorised stage matrix ``sigma M - J``: a solver of ``(sigma M - J) K = R``."""
        return _Stage(self, sigma)


class _Stage:
    def __init__(self, jac, sigma):
        m, d = jac.m, jac.m.disc
        self.j, self.sigma = jac, sigma
        eye = np.eye(d.n_gc)
        self.Sgg_inv = np.linalg.inv(sigma * eye[None] - jac.GGG)       # (N, n_gc, n_gc)
        C = np.einsum("nam,nmk,nkb->nab", jac.KuG, self.Sgg_inv, jac.GGu, optimize=True)
        Cx = m.PT @ d.element_matrix(C) @ m.P
        nx = m.o_G
        Mx = sp.diags(sigma * m.mass[:nx])
        Cpad = sp.block_diag((Cx, sp.csr_matrix((nx - m.o_p, nx - m.o_p))))
        S = (Mx - jac.Jxx - Cpad).tocsc()
        # the water contents' block is sigma 1: eliminate it too, which puts the Darcy
        # stiffness / sigma on the turgor's diagonal (a regularised saddle point, structurally
        # symmetric: minimum degree on A + A^T with diagonal pivoting, 3x less fill than
        # COLAMD's unsymmetric ordering)
        nup = m.o_w
        self.Suw = S[:nup, nup:].tocsr()
        self.Swup = S[nup:, :nup].tocsr()
        Sred = (S[:nup, :nup] - (self.Suw @ self.Swup) / sigma).tocsc()
        self.lu = spla.splu(Sred, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.01,
                            options=dict(SymmetricMode=True))

    def solve(self, R):
        j, m, d = self.j, self.j.m, self.j.m.disc
        nx = m.o_G
        Rg = R[m.o_G:m.o_e].reshape(d.N, d.n_gc)
        zg = np.einsum("nmk,nk->nm", self.Sgg_inv, Rg)
        rx = R[:nx].copy()
        rx[:m.o_p] += m.PT @ d.scatter_u(np.einsum("nam,nm->na", j.KuG, zg))
        nup = m.o_w
        Kx = np.empty(nx)
        Kx[:nup] = self.lu.solve(rx[:nup] - self.Suw @ rx[nup:] / self.sigma)
        Kx[nup:] = (rx[nup:] - self.Swup @ Kx[:nup]) / self.sigma
        ue = d.gather_u(m.P @ Kx[:m.o_p])
        Kg = np.einsum("nmk,nk->nm", self.Sgg_inv, Rg + np.einsum("nma,na->nm", j.GGu, ue))
        out = np.empty(m.n_y)
        out[:nx] = Kx
        out[m.o_G:m.o_e] = Kg.ravel()
        out[m.o_e] = (R[m.o_e] + j.e_row @ Kx) / self.sigma
        return out


class _Rodas:
    """Rodas4 steps of ``M y' = F(y)`` with the exact sparse Jacobian (one LU per step)."""

    def __init__(self, model, y, t, *, rtol, atol, p0):
        self.m = model
        self.y = y.copy()
        self.t = t
        self.rtol, self.atol = rtol, atol
        self.c = dict(steps=0, rejected_steps=0, jacobian_evaluations=0, factorisations=0,
                      linear_solves=0, rhs_evaluations=0, newton_iterations=0)
        self.F0, _ = model.residual(self.y, t=t)
        self.c["rhs_evaluations"] += 1
        self.diff = model.mass > 0
        m = model
        self.L = float(np.ptp(m.mesh.p, axis=1).max())
        mu = float(np.mean(m.par["mu"]))
        self.p_scale = max(mu, float(np.max(np.abs(p0))) if p0.size else 0.0)
        self.Jm = None
        self.prev = None

    def scale(self, y0, y1):
        m = self.m
        r, a = self.rtol, self.atol
        s = np.empty(m.n_y)
        big = np.maximum(np.abs(y0), np.abs(y1))
        s[:m.o_p] = 1e-3 * r * self.L + r * big[:m.o_p]
        s[m.o_p:m.o_w] = 1e-3 * r * self.p_scale + r * big[m.o_p:m.o_w]
        s[m.o_w:m.o_G] = a + r * big[m.o_w:m.o_G]
        s[m.o_G:m.o_e] = 1e-3 * r + r * big[m.o_G:m.o_e]
        s[m.o_e] = np.inf
        return s

    def initial_step(self, span):
        """``0.01 |y|/|y'|`` in the scaled max norm of the differential unknowns."""
        sc = self.scale(self.y, self.y)
        d = self.diff & np.isfinite(sc)
        d0 = np.max(np.abs(self.y[d]) / sc[d]) if d.any() else 0.0
        d1 = np.max(np.abs(self.F0[d]) / sc[d]) if d.any() else 0.0
        if d1 <= 1e-300 or d0 <= 1e-300:
            return 0.1 * span
        return float(min(0.1 * span, 0.01 * d0 / d1))

    def try_step(self, t, h):
        m = self.m
        A, C, Mw, gamma = RK.RODAS_A, RK.RODAS_C, RK.RODAS_M, RK.RODAS_GAMMA
        ns = Mw.size
        y0 = self.y
        if self.Jm is None:
            _, _, self.Jm = m.residual(y0, t=t, jacobian=True)
            self.c["jacobian_evaluations"] += 1
        sigma = 1.0 / (h * gamma)
        try:
            lu = self.Jm.stage(sigma)
        except RuntimeError:
            return False, np.inf, None
        self.c["factorisations"] += 1
        K = np.empty((ns, m.n_y))
        d = self.diff
        for s in range(ns):
            if s == 0:
                R = self.F0.copy()
            else:
                Y = y0 + A[s, :s] @ K[:s]
                R, ev = m.residual(Y, t=t + h * float(np.sum(A[s, :s])))
                self.c["rhs_evaluations"] += 1
                if not np.all(ev["J"] > 0):
                    return False, np.inf, None
                R[d] += ((C[s, :s] / h) @ K[:s])[d]
            K[s] = lu.solve(R)
            self.c["linear_solves"] += 1
        if not np.all(np.isfinite(K)):
            return False, np.inf, None
        y1 = y0 + Mw @ K
        scaled = np.abs(K[ns - 1]) / self.scale(y0, y1)
        err = float(np.max(scaled))
        self.worst = int(np.argmax(scaled))
        return True, err, y1

    def accept(self, t_new, y1):
        m = self.m
        self.prev = (self.t, self.y, self.F0)
        self.y = y1
        self.t = t_new
        self.F0, ev = m.residual(y1, t=t_new)
        self.c["rhs_evaluations"] += 1
        self.c["steps"] += 1
        self.Jm = None

    def diagnosis(self):
        Fv, ev = self.m.residual(self.y, t=self.t)
        msg = self.m._inverted(ev["J"], self.t)
        return f"; {msg}" if msg else ""


class _Recorder:
    def __init__(self, model, t_eval, callbacks):
        self.m = model
        self.t_eval = t_eval
        self.callbacks = callbacks
        self.i = 0
        self.rows = []
        self.total0 = None
        self.vol_err = 0.0
        self.min_J = np.inf
        self.y_last = None

    def record_between(self, t0, t1, st):
        m = self.m
        t = self.t_eval[self.i]
        y_prev, F_prev = st.prev[1], st.prev[2]
        y1, F1 = st.y, st.F0
        if t == t1:
            z = y1.copy()
        else:
            h = t1 - t0
            th = (t - t0) / h
            h00 = 2 * th ** 3 - 3 * th ** 2 + 1
            h10 = th ** 3 - 2 * th ** 2 + th
            h01 = -2 * th ** 3 + 3 * th ** 2
            h11 = th ** 3 - th ** 2
            z = (1 - th) * y_prev + th * y1
            d = m.mass > 0
            z[d] = (h00 * y_prev[d] + h10 * h * F_prev[d] + h01 * y1[d] + h11 * h * F1[d])
        self.record(t, z, st)

    def record(self, t, y, st):
        m = self.m
        z, its = m._newton(y, t=t, what=f"output at t={t:.6g}")
        st.c["newton_iterations"] += its
        f = m.point_fields(z)
        d = m.disc
        nv = m.mesh.nvertices
        u = f["u"]
        disp = np.stack([u[d.bu.nodal_dofs[c]] for c in range(m.dim)], axis=1)[:nv]
        p = z[m.o_p:m.o_w][:nv]
        Gm = d._per_element(f["G"]) / d.n_q
        Tm = d._per_element(f["T"]) / d.n_q
        volume = float(np.sum(f["w"] * f["J"]))
        W, _ = d.water_content(u)
        water = float(z[m.o_w:m.o_G].sum() + W[m.dry].sum())
        exch_dry = float(W[m.dry].sum())
        if self.total0 is None:
            self.total0 = water
            self.w0 = float(z[m.o_w:m.o_G].sum())
            self.e0 = float(z[m.o_e])
            self.dry0 = exch_dry
        exchanged = float(z[m.o_e] - self.e0) + (exch_dry - self.dry0)
        self.vol_err = max(self.vol_err, abs(volume - water) / self.total0)
        self.min_J = min(self.min_J, float(f["J"].min()))
        self.rows.append((t, disp, p, Gm, Tm, volume, water, exchanged))
        self.y_last = z
        for cb in self.callbacks:
            cb(t, f)
        self.i += 1

    def result(self, st, success):
        m = self.m
        if not self.rows:
            return None
        cols = list(zip(*self.rows))
        stats = dict(st.c)
        y = st.y
        w_now = float(y[m.o_w:m.o_G].sum())
        ledger = float(y[m.o_e] - self.e0)
        stats.update(
            water_balance_error=(w_now - self.w0 - ledger) / self.total0,
            volume_error=self.vol_err, min_J=self.min_J, unknowns=int(m.n_y),
            exchanged_volume=float(cols[7][-1]),
            method="Rodas4 (index-1 DAE, singular mass matrix, exact Jacobian)",
            mode=m.mode)
        return MorphoelasticResult(
            t=np.array(cols[0]), displacement=np.array(cols[1]), pressure=np.array(cols[2]),
            growth=np.array(cols[3]), stress=np.array(cols[4]), volume=np.array(cols[5]),
            water=np.array(cols[6]), exchanged=np.array(cols[7]), mesh=m.mesh, mode=m.mode,
            final_state=self.y_last, stats=stats, success=success,
            message="reached the end of t_span" if success else "stopped")
