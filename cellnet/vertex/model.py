"""A 2D vertex model of a growing tissue whose walls are shared and elastic.

The network model (:class:`cellnet.Tissue`) gives every cell its own grown volume and turgor
``p = E (V/G - 1)``; here the walls are shared, so a cell's pressure depends on its
neighbours. Cells are prisms of unit thickness: areas are volumes, wall lengths are wall areas.

The model
---------
State: vertex positions ``x_a``, the rest length ``L_w`` of every wall and the water volume
``V_i`` of every cell (osmolyte amounts are constant when conserved).

- Walls are elastic: strain ``e_w = l_w(x)/L_w - 1``, tension ``T_w = Y_w e_w`` (``Y_w`` a
  modulus per unit thickness, force/length), energy ``W = sum_w Y_w L_w e_w^2 / 2``.
- Mechanics is quasi-static and water is incompressible: ``x`` and the pressures ``p_i``
  satisfy ``dW/dx - sum_i p_i dA_i/dx = 0`` at every vertex and ``A_i(x) = V_i``; the pressures
  are the Lagrange multipliers of the area constraints, so ``p_i = dW_eq/dV_i`` at fixed rest
  lengths. The three rigid motions are removed by two linear constraints on the vertex
  centroid and one on the rotation relative to the initial configuration (their multipliers
  vanish at equilibrium, the internal forces having no net force or torque).
- Water: ``dV_i/dt = sum_j kappa_w l_w (psi_j - psi_i) + sum_outer kappa_out,i l_w
  (psi_out,i - psi_i) + k_i V_i (psi*_i - psi_i)``, ``psi = p - pi``, through the *current*
  wall lengths ``l_w``.
- Growth: ``dL_w/dt = (L_w/tau_w) max(e_w - e*_w, 0)`` (Lockhart's law on the wall strain),
  an exact ramp.

It is an index-1 differential-algebraic system ``M y' = F(y)``: differential ``(V, L)``,
algebraic ``(x, p)``, whose algebraic Jacobian ``[[H, -B^T], [B, 0]]`` (``H`` the Hessian of
``W - p.A``, ``B = dA/dx``) is nonsingular while every wall is in tension. It is integrated as
such by Rodas4 with the singular mass matrix (the tableau of :mod:`cellnet.numerics._kernels`, shared
with the network model), one sparse LU factorisation (SuperLU) of the stage matrix per step
(with fixed osmolytes the diagonal ``(V, L)`` block is eliminated first), on a pattern and a
fill-reducing ordering (METIS nested dissection) computed once per topology, the analytic
Jacobian assembled by the compiled kernels of :mod:`cellnet.vertex._kernels`. No
Newton iteration sits inside the time step; Newton is used only for the consistent initial
state and to put each output exactly on the equilibrium manifold.

Division
--------
Optional (``division=True``): Errera's rule, see :class:`VertexTissue`.

Stability
---------
A polygon of elastic walls with a fixed area is a mechanism at zero tension (an isolated
hexagon keeps two shear modes), so a run starts pressurised: rest lengths ``l/(1 + strain0)``
below the geometry's wall lengths. A wall whose tension vanishes (buckling: the model does not
hold walls in compression), a cell that folds over, or a singular Jacobian stops the run with
:class:`cellnet.IntegrationError` naming the wall or cell and the time; ``.partial`` holds the
outputs computed before.

Mapping to the network model
----------------------------
A regular honeycomb of side ``a`` carries the wall stress ``T/(sqrt(3) a)`` (isotropic), equal
to the turgor inside: ``T = sqrt(3) a p`` and, for small strains, ``p = Y eps_A/(2 sqrt(3) a)``
with the areal strain ``eps_A``. A uniform honeycomb thus behaves as the network model with
``E = Y/(2 sqrt(3) a)``, ``tau = tau_w`` and ``eps* = 2 e*``, up to terms of the order of the
strain (:func:`network_parameters`). Its outer walls carry half the tension of the inner ones
(they bound one cell, an inner wall two), so a free honeycomb stays regular when the outer
walls have half the modulus of the inner ones (``outer_wall_factor=0.5``).

Units: any consistent set (reference: um, s, MPa). ``Y`` in force per unit thickness
(pressure x length), pressures in pressure, ``tau`` in time, ``kappa`` in length/(time
pressure) per unit wall area (here per unit wall length, unit thickness), ``k`` in
1/(time pressure).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cellnet.numerics import _kernels as RK
from . import _kernels as VK
from cellnet.numerics import validation
from cellnet.numerics._ldl import fill_reducing_order
from cellnet.tissue import IntegrationError

OSMOLYTE_MODES = ("fixed", "conserved")


# -- the cell complex ----------------------------------------------------------------------
@dataclass(frozen=True)
class _Complex:
    """The arrays of a 2D cell complex the model needs, checked once."""

    vertices: np.ndarray       # (nv, 2)
    wall_vertices: np.ndarray  # (nw, 2) int
    wall_cells: np.ndarray     # (nw, 2) int, -1 = outside
    ptr: np.ndarray            # (nc + 1,) start of each cell's cycle in cyc
    cyc: np.ndarray            # counter-clockwise vertex cycles, concatenated
    cyc_walls: np.ndarray      # wall j of a cell joins cyc[j] and cyc[j + 1]

    @property
    def n_vertices(self):
        return self.vertices.shape[0]

    @property
    def n_walls(self):
        return self.wall_vertices.shape[0]

    @property
    def n_cells(self):
        return self.ptr.size - 1


def _as_complex(geometry):
    """Accept a ``CellComplex`` (or a ``CellNetwork`` carrying one) and check it."""
    name = "geometry"
    if hasattr(geometry, "edges") and not hasattr(geometry, "wall_vertices"):  # a network
        if getattr(geometry, "geometry", None) is None:
            raise ValueError(f"{name}: this CellNetwork has no cell complex (built from a "
                             "graph); the vertex model needs vertices and walls")
        geometry = geometry.geometry
    for attr in ("vertices", "wall_vertices", "wall_cells", "cell_vertices", "cell_walls"):
        if not hasattr(geometry, attr):
            raise ValueError(f"{name}: expected a 2D cell complex (cellnet.CellComplex), "
                             f"missing {attr!r}")
    if getattr(geometry, "dim", 2) != 2:
        raise ValueError(f"{name}: the vertex model is 2D, got dim={geometry.dim}")
    if getattr(geometry, "periodic", False):
        raise ValueError(f"{name}: periodic complexes are not supported (the box would be a "
                         "mechanical unknown); use a bounded tissue")
    X = np.array(geometry.vertices, dtype=float)
    wv = np.array(geometry.wall_vertices, dtype=np.int64)
    wc = np.array(geometry.wall_cells, dtype=np.int64)
    if X.ndim != 2 or X.shape[1] != 2 or not np.all(np.isfinite(X)):
        raise ValueError(f"{name}: vertices must be a finite (nv, 2) array, got shape {X.shape}")
    nv = X.shape[0]
    if wv.ndim != 2 or wv.shape[1] != 2 or wc.shape != wv.shape:
        raise ValueError(f"{name}: wall_vertices and wall_cells must both be (nw, 2), got "
                         f"{wv.shape} and {wc.shape}")
    cells_v = [np.asarray(c, dtype=np.int64) for c in geometry.cell_vertices]
    cells_w = [np.asarray(c, dtype=np.int64) for c in geometry.cell_walls]
    nc, nw = len(cells_v), wv.shape[0]
    if nc == 0:
        raise ValueError(f"{name}: has no cells")
    if len(cells_w) != nc:
        raise ValueError(f"{name}: cell_vertices and cell_walls list different numbers of "
                         f"cells ({nc} and {len(cells_w)})")
    if wv.size and (wv.min() < 0 or wv.max() >= nv):
        raise ValueError(f"{name}: wall_vertices refers to a vertex outside 0..{nv - 1}")
    if wc.size and (wc.min() < -1 or wc.max() >= nc):
        raise ValueError(f"{name}: wall_cells refers to a cell outside -1..{nc - 1}")
    if np.any(wv[:, 0] == wv[:, 1]):
        raise ValueError(f"{name}: wall {int(np.flatnonzero(wv[:, 0] == wv[:, 1])[0])} joins "
                         "a vertex to itself")
    for i, (cv, cw) in enumerate(zip(cells_v, cells_w)):
        if cv.size < 3 or cw.size != cv.size:
            raise ValueError(f"{name}: cell {i} needs a cycle of >= 3 vertices and as many "
                             f"walls (got {cv.size} and {cw.size})")
        if cw.min() < 0 or cw.max() >= nw:
            raise ValueError(f"{name}: cell {i} lists a wall outside 0..{nw - 1}")
        ends = np.sort(np.stack([cv, np.roll(cv, -1)], axis=1), axis=1)
        if not np.array_equal(np.sort(wv[cw], axis=1), ends):
            raise ValueError(f"{name}: cell {i}: wall j must join cell_vertices[j] and [j+1]")
        if not np.all((wc[cw] == i).any(axis=1)):
            raise ValueError(f"{name}: cell {i} lists a wall whose wall_cells omit it")
        rel = X[cv] - X[cv[0]]
        area = 0.5 * np.sum(rel[:, 0] * np.roll(rel[:, 1], -1) - np.roll(rel[:, 0], -1)
                            * rel[:, 1])
        if not area > 0:
            raise ValueError(f"{name}: cell {i} has area {area:.3g}: its vertex cycle must be "
                             "counter-clockwise")
    ptr = np.zeros(nc + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([c.size for c in cells_v])
    X.setflags(write=False)
    return _Complex(X, wv, wc, ptr, np.concatenate(cells_v), np.concatenate(cells_w))


def _cell_centroids(X, ptr, cyc):
    """Area centroids of the cells, ``(nc, 2)``."""
    nc = ptr.size - 1
    out = np.empty((nc, 2))
    for i in range(nc):
        P = X[cyc[ptr[i]:ptr[i + 1]]]
        Q = np.roll(P, -1, axis=0)
        o = P[0]
        cr = (P[:, 0] - o[0]) * (Q[:, 1] - o[1]) - (Q[:, 0] - o[0]) * (P[:, 1] - o[1])
        A = 0.5 * cr.sum()
        out[i] = o + ((P - o + Q - o) * cr[:, None]).sum(axis=0) / (6.0 * A)
    return out


# -- results -------------------------------------------------------------------------------
@dataclass
class VertexResult:
    """Trajectory of a :meth:`VertexTissue.simulate` run (time-first arrays).

    Attributes
    ----------
    t : ndarray (n_t,)
        Output times (time).
    vertices : ndarray (n_t, n_vertices, 2)
        Vertex positions (length), on the equilibrium manifold (Newton-polished).
    volume, pressure, water_potential, osmotic_pressure : ndarray (n_t, n_cells)
        Water volumes (length^2, unit thickness) and pressures (pressure).
    rest_length, wall_length, wall_strain, tension : ndarray (n_t, n_walls)
        Rest lengths and current lengths (length), elastic strains ``l/L - 1`` (-) and
        tensions ``Y e`` (force per unit thickness).
    stats : dict
        ``steps``, ``rejected_steps``, ``factorisations``, ``linear_solves``,
        ``rhs_evaluations``, ``jacobian_evaluations``, ``newton_iterations`` (initial state
        and output polishing), ``exchanged_volume``, ``water_balance_error`` (relative),
        ``equilibrium_residual`` (largest scaled residual at an output, after polishing),
        ``step_residual`` (largest scaled residual of the integrator's own state after an
        accepted step: the DAE's local error in the constraints), ``method``,
        ``linear_solver``, ``compile_seconds``, ``run_seconds``, ``unknowns``, and the split
        of the run time (seconds): ``analysis_seconds`` (pattern and ordering, once per
        topology), ``assembly_seconds`` (Jacobians and stage matrices),
        ``factor_seconds`` (numeric LU of the stage matrices), ``solve_seconds``.
    success : bool
    message : str
    cell_vertices : list of int arrays
        Each cell's counter-clockwise vertex cycle (indices into ``vertices``); after
        divisions, one such list per output time.
    n_cells : ndarray (n_t,) of int
        Number of cells at each output (changes with division; the fields are then lists of
        per-output arrays, as in :class:`cellnet.TissueResult`).
    wall_vertices : (n_walls, 2) int array
        The two vertices of each wall (indices into ``vertices``); after divisions, one such
        array per output time.
    topology : ndarray (n_t,) of int
        The topology of each output, numbered from 0 (a new one after each division): the
        outputs with the same number share their cells, walls and vertex numbering.
    """

    t: np.ndarray
    vertices: np.ndarray
    volume: np.ndarray
    pressure: np.ndarray
    water_potential: np.ndarray
    osmotic_pressure: np.ndarray
    rest_length: np.ndarray
    wall_length: np.ndarray
    wall_strain: np.ndarray
    tension: np.ndarray
    stats: dict = field(default_factory=dict)
    success: bool = True
    message: str = ""
    cell_vertices: list = field(default_factory=list)
    n_cells: np.ndarray = None
    wall_vertices: object = None
    topology: np.ndarray = None

    @property
    def divided(self):
        """True when cells divided during the run (the fields are then per-output lists)."""
        if self.topology is not None:  # a result read back may lack volume, never topology
            return bool(np.unique(self.topology).size > 1)
        return isinstance(self.volume, list)

    def polygons(self, i):
        """The cells at output ``i`` as a list of ``(m_c, 2)`` vertex arrays (for drawing,
        e.g. with ``matplotlib.collections.PolyCollection``)."""
        X = self.vertices[i]
        cycles = self.cell_vertices[i] if self.divided else self.cell_vertices
        return [X[c] for c in cycles]

    def walls(self, i):
        """The walls at output ``i`` as segments, ``(n_walls, 2, 2)`` (end points)."""
        wv = self.wall_vertices[i] if self.divided else self.wall_vertices
        return np.asarray(self.vertices[i])[np.asarray(wv)]


class LossOfStability(IntegrationError):
    """The tissue left the stable regime: a wall lost its tension, a cell folded, or the
    equilibrium Jacobian became singular. ``.partial`` holds the result so far."""


_COMPILED = {}


def _warm_up():
    """Compile (or load from the numba cache) the kernels once per process; return seconds."""
    if "vertex" in _COMPILED:
        return 0.0
    start = time.perf_counter()
    square = _complex_from_polygons([np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0],
                                               [0.0, 1.0]])])
    VertexTissue(square, k=1.0, psi_star=1.0).simulate((0.0, 1e-2), t_eval=[1e-2],
                                                       _warm=True)
    _COMPILED["vertex"] = time.perf_counter() - start
    return _COMPILED["vertex"]


def network_parameters(Y, tau, e_star, side):
    """Network-model parameters equivalent to a uniform honeycomb of side ``side``.

    Returns ``dict(E=Y/(2 sqrt(3) side), tau=tau, eps_star=2 e_star)`` (valid to first order
    in the strain; see the module notes).
    """
    return dict(E=Y / (2.0 * np.sqrt(3.0) * side), tau=tau, eps_star=2.0 * e_star)


# -- the model -----------------------------------------------------------------------------
class VertexTissue:
    """A 2D vertex tissue with shared elastic walls exchanging water (see the module notes).

    Parameters
    ----------
    geometry : CellComplex or CellNetwork
        A 2D bounded cell complex (``vertices``, ``wall_vertices``, ``wall_cells``,
        ``cell_vertices`` counter-clockwise, ``cell_walls``), or a network carrying one as
        ``.geometry``. Its cell areas are the initial water volumes.
    Y : float, array or callable
        Wall modulus (force per unit thickness), ``> 0``. Per wall ``(n_walls,)``, per cell
        ``(n_cells,)`` (an inner wall takes the mean of its two cells, an outer wall its
        cell's value), or a callable of wall midpoints ``(n_walls, 2) -> (n_walls,)``.
    tau : float, array or callable
        Wall synthesis time (time), ``> 0``, ``inf`` for no growth; per wall, per cell (an
        inner wall takes the mean of the two rates ``1/tau``) or a callable of wall midpoints.
    e_star : float, array or callable
        Wall strain threshold of growth (-), ``>= 0``; per wall, per cell (mean) or callable.
    kappa : float, array or callable
        Conductance of an inner wall per unit length (length/(time pressure)), ``>= 0``; per
        wall ``(n_walls,)`` (values on outer walls are not used) or a callable of midpoints.
    kappa_outer : float, array or callable
        Conductance per unit length of a cell's outer walls to the outside, ``>= 0``, per cell
        ``(n_cells,)`` or a callable of cell centroids (as ``Tissue``).
    psi_outer : float, array or callable
        Water potential outside (pressure), per cell.
    k : float, array or callable
        Bulk (vascular) exchange rate (1/(time pressure)), ``>= 0``, per cell.
    psi_star : float, array or callable
        Water potential of the bulk source (pressure), per cell.
    pi : float, array or callable
        Osmotic pressure (pressure), ``>= 0``, per cell; with ``osmolytes="conserved"`` the
        initial one, ``pi_i = n_i / V_i`` after.
    osmolytes : {"fixed", "conserved"}
    outer_wall_factor : float
        Multiplies ``Y`` on the outer walls (``> 0``); ``0.5`` makes a free regular honeycomb
        an exact equilibrium (an outer wall is one cell's wall, an inner wall two).
    division : bool
        A cell whose water volume reaches twice its birth volume (the initial one, or its
        volume when it was born) divides at the end of that step by the shortest straight cut
        through its area centroid (Errera's rule, :func:`errera_cut`). The two walls the cut
        crosses are split at the new vertices (each piece keeps the wall's parameters and its
        strain); the new wall between the daughters gets the mean modulus, growth rate
        ``1/tau``, threshold and conductance of the mother's walls, and their mean strain.
        Water and conserved osmolytes are shared in proportion to the daughters' areas (the
        total is unchanged); the daughters inherit the mother's per-cell parameters; the
        equilibrium is solved again before the run goes on. Results then hold one array per
        output time (:attr:`VertexResult.divided`).
    """

    def __init__(self, geometry, *, Y=1.0, tau=1.0, e_star=0.0, kappa=1.0, kappa_outer=0.0,
                 psi_outer=0.0, k=0.0, psi_star=0.0, pi=0.0, osmolytes="fixed",
                 outer_wall_factor=1.0, division=False):
        if osmolytes not in OSMOLYTE_MODES:
            raise ValueError(f"osmolytes: expected one of {OSMOLYTE_MODES}, got {osmolytes!r}")
        if not isinstance(division, (bool, np.bool_)):
            raise ValueError(f"division: expected True or False, got {division!r}")
        cx = _as_complex(geometry)
        self.complex = cx
        nc, nw = cx.n_cells, cx.n_walls
        X = cx.vertices
        self._geometry_arrays()
        factor = validation.positive("outer_wall_factor", outer_wall_factor)
        Yw = self._per_wall("Y", Y, lower=0.0, strict=True)
        per_wall = dict(
            Y=np.where(self.inner, Yw, factor * Yw),
            tau=self._per_wall("tau", tau, lower=0.0, strict=True, allow_inf=True,
                               transform=lambda v: 1.0 / v),
            e_star=self._per_wall("e_star", e_star, lower=0.0),
            kappa=validation.per_item("kappa", kappa, nw,
                                      self.wall_midpoint if callable(kappa) else None,
                                      lower=0.0))
        cells = self.cell_centroid
        per_cell = dict(
            kappa_outer=validation.per_item("kappa_outer", kappa_outer, nc, cells, lower=0.0),
            psi_outer=validation.per_item("psi_outer", psi_outer, nc, cells),
            k=validation.per_item("k", k, nc, cells, lower=0.0),
            psi_star=validation.per_item("psi_star", psi_star, nc, cells),
            pi=validation.per_item("pi", pi, nc, cells, lower=0.0,
                                   strict=(osmolytes == "conserved")))
        self.division = bool(division)
        self._build(cx, osmolytes=osmolytes, outer_wall_factor=factor, per_wall=per_wall,
                    per_cell=per_cell)

    def _geometry_arrays(self):
        cx = self.complex
        X = cx.vertices
        self.cell_centroid = _cell_centroids(X, cx.ptr, cx.cyc)
        self.wall_midpoint = 0.5 * (X[cx.wall_vertices[:, 0]] + X[cx.wall_vertices[:, 1]])
        self.inner = (cx.wall_cells >= 0).all(axis=1)

    def _build(self, cx, *, osmolytes, outer_wall_factor, per_wall, per_cell):
        """Set the model's arrays from checked per-wall and per-cell values (also used for
        the tissue after a division, without checking again)."""
        if getattr(self, "complex", None) is not cx:
            self.complex = cx if isinstance(cx, _Complex) else _as_complex(cx)
            self._geometry_arrays()
            self.division = True
        cx = self.complex
        nc = cx.n_cells
        self.osmolytes = osmolytes
        self.outer_wall_factor = outer_wall_factor
        for key, value in per_wall.items():
            setattr(self, key, np.ascontiguousarray(value, dtype=float))
        for key, value in per_cell.items():
            setattr(self, key, np.ascontiguousarray(value, dtype=float))
        own = np.where(cx.wall_cells[:, 0] >= 0, cx.wall_cells[:, 0], cx.wall_cells[:, 1])
        # per-wall conductance per unit length and outside potential, as the kernels take them
        self._cw = np.where(self.inner, self.kappa, self.kappa_outer[own])
        self._psiw = np.where(self.inner, 0.0, self.psi_outer[own])
        self.volume = np.bincount(np.repeat(np.arange(nc), np.diff(cx.ptr)),
                                  _corner_cross(cx.vertices, cx.ptr, cx.cyc),
                                  minlength=nc) * 0.5

    def _per_wall(self, name, value, *, lower, strict=False, allow_inf=False,
                  transform=None):
        """A wall parameter from a scalar, a per-wall or per-cell array, or a callable."""
        cx = self.complex
        nw, nc = cx.n_walls, cx.n_cells
        if callable(value):
            return validation.per_item(name, value, nw, self.wall_midpoint, lower=lower,
                                       strict=strict, allow_inf=allow_inf)
        arr = np.asarray(value, dtype=float) if not isinstance(value, (str, bytes)) else None
        if arr is not None and arr.ndim == 1 and arr.size == nc and nc != nw:
            per_cell = validation.per_item(name, arr, nc, None, lower=lower, strict=strict,
                                           allow_inf=allow_inf)
            t = transform or (lambda v: v)
            wc = cx.wall_cells
            a = t(per_cell[np.maximum(wc, 0)])
            both = (wc >= 0).all(axis=1)
            own = np.where(wc[:, 0] >= 0, a[:, 0], a[:, 1])
            mixed = np.where(both, 0.5 * (a[:, 0] + a[:, 1]), own)
            with np.errstate(divide="ignore"):  # a zero rate is an infinite time
                return 1.0 / mixed if transform is not None else mixed
        if arr is not None and arr.ndim == 1 and arr.size == nc == nw:
            raise ValueError(f"{name}: an array of length {nc} is ambiguous here (as many "
                             "walls as cells); give a callable or a per-wall array via "
                             "np.broadcast_to")
        return validation.per_item(name, value, nw, None, lower=lower, strict=strict,
                                   allow_inf=allow_inf)

    # -- assembly ---------------------------------------------------------------------------
    def _args(self, osm):
        cx = self.complex
        return (cx.n_vertices, cx.n_cells, cx.wall_vertices, cx.wall_cells, cx.ptr, cx.cyc,
                self.Y, 1.0 / self.tau, self.e_star, self._cw, self._psiw, self.k,
                self.psi_star, osm, self.osmolytes == "conserved")

    def _setup(self, X_ref, osm):
        """Arrays of one run: the rigid-motion constraint and the Jacobian's CSC pattern."""
        cx = self.complex
        nv, nc, nw = cx.n_vertices, cx.n_cells, cx.n_walls
        # pin the vertex nearest the centroid and the direction of the one farthest from it
        # (sparse constraints keep the LU's fill low); outputs are then moved back rigidly
        # onto the reference (:func:`_align`), so the choice never shows
        centre = X_ref.mean(axis=0)
        a0 = int(np.argmin(np.hypot(*(X_ref - centre).T)))
        a1 = int(np.argmax(np.hypot(*(X_ref - X_ref[a0]).T)))
        d = X_ref[a1] - X_ref[a0]
        n = np.array([-d[1], d[0]]) / np.hypot(*d)
        cidx = np.array([[2 * a0, 2 * a0], [2 * a0 + 1, 2 * a0 + 1], [2 * a1, 2 * a1 + 1]],
                        dtype=np.int64)
        cval = np.array([[1.0, 0.0], [0.0, 1.0], [n[0], n[1]]])
        r0 = np.array([X_ref[a0, 0], X_ref[a0, 1], float(n @ X_ref[a1])])
        return _Assembly(self._args(osm), cidx, cval, r0, nv, nc, nw, cx.cyc.size,
                         X_ref.copy())

    def _osmolyte_values(self, V):
        return self.pi * V if self.osmolytes == "conserved" else self.pi.copy()

    # -- equilibrium ------------------------------------------------------------------------
    def equilibrium(self, V, L, *, x0=None, tol=1e-11, max_iterations=50):
        """Vertex positions and pressures in equilibrium with volumes ``V`` and rest lengths ``L``.

        Parameters
        ----------
        V : (n_cells,) array
            Water volumes (length^2).
        L : (n_walls,) array
            Rest lengths (length).
        x0 : (n_vertices, 2) array, optional
            Starting positions; default the geometry's vertices. The result is placed
            rigidly onto them: the same vertex centroid, the best-fitting rotation.
        tol : float
            Convergence threshold on the scaled residual.

        Returns
        -------
        positions : ndarray (n_vertices, 2)
        pressures : ndarray (n_cells,)

        Raises
        ------
        LossOfStability
            When Newton's method fails: no equilibrium with every wall in tension nearby.
        """
        cx = self.complex
        nc, nw, nv = cx.n_cells, cx.n_walls, cx.n_vertices
        V = validation.per_item("V", V, nc, None, lower=0.0, strict=True)
        L = validation.per_item("L", L, nw, None, lower=0.0, strict=True)
        X0 = cx.vertices if x0 is None else np.asarray(x0, dtype=float)
        if X0.shape != (nv, 2) or not np.all(np.isfinite(X0)):
            raise ValueError(f"x0: expected a finite ({nv}, 2) array, got shape {X0.shape}")
        asm = self._setup(X0, self._osmolyte_values(V))
        y = asm.state(X0, np.zeros(nc), V, L)
        y[asm.oP:asm.oP + nc] = _pressure_guess(asm, y)
        _newton(asm, y, tol=tol, max_iterations=max_iterations, t=None, where="equilibrium")
        return asm.aligned(y), y[asm.oP:asm.oP + nc].copy()

    # -- runs ---------------------------------------------------------------------------------
    def simulate(self, t_span, *, strain0=0.05, t_eval=None, rtol=1e-6, atol=None,
                 max_steps=100_000, first_step=None, fixed_step=None, callbacks=None,
                 _warm=False):
        """Integrate the tissue with Rodas4 on the index-1 DAE.

        Parameters
        ----------
        t_span : (float, float)
            Start and end time (time).
        strain0 : float or (n_walls,) array
            Initial wall strain: rest lengths are ``l/(1 + strain0)`` of the geometry's wall
            lengths, the water volumes the geometry's cell areas; the initial positions and
            pressures are then solved for (consistent initial state). ``> 0`` in practice: at
            zero tension a tissue is a mechanism.
        t_eval : array, optional
            Sorted output times inside ``t_span``; default 101 uniform times.
        rtol, atol : float
            Relative and absolute (volume) tolerances of the local error, max norm. ``atol``
            defaults to ``1e-3 rtol`` times the mean cell volume; rest lengths and positions use
            the matching length ``atol sqrt(...)`` floor, positions are measured against the
            mean wall length (so the control is invariant under rigid motions).
        max_steps : int
            Accepted steps allowed.
        first_step : float, optional
            First step size (time); default Hairer's estimate on ``(V, L)``.
        fixed_step : float, optional
            Steps of exactly this size without error control (convergence studies).
        callbacks : sequence of callables, optional
            Each called as ``cb(t, state)`` at every output time, ``state`` a dict of the
            current arrays (``vertices``, ``volume``, ``pressure``, ``rest_length``,
            ``wall_strain``; read only). One that raises stops the run with
            :class:`IntegrationError` (the exception chained) carrying the partial result.

        Returns
        -------
        VertexResult

        Raises
        ------
        LossOfStability
            A wall lost its tension, a cell folded over or the Jacobian became singular; the
            message names the wall or cell and the time.
        IntegrationError
            Step-size collapse, too many steps, or a callback that raised.
        """
        run = self._run_arguments(t_span, strain0, t_eval, rtol, atol, max_steps,
                                  first_step, fixed_step, callbacks)
        compile_seconds = 0.0 if _warm else _warm_up()
        return _Run(self, run, compile_seconds).integrate()

    def _run_arguments(self, t_span, strain0, t_eval, rtol, atol, max_steps, first_step,
                       fixed_step, callbacks):
        """The checked arguments of :meth:`simulate` (errors name the argument)."""
        t0, t1 = validation.time_span(t_span)
        strain = validation.per_item("strain0", strain0, self.complex.n_walls, None,
                                     lower=-1.0, strict=True)
        rtol, atol = validation.tolerances(rtol, atol, np.mean(self.volume))
        callbacks = tuple(() if callbacks is None else callbacks)
        for i, cb in enumerate(callbacks):
            if not callable(cb):
                raise ValueError(f"callbacks: item {i} is not callable ({cb!r})")
        return SimpleNamespace(
            t0=t0, t1=t1, t_eval=validation.output_times(t_eval, t0, t1), strain=strain,
            rtol=rtol, atol=atol,
            max_steps=validation.integer("max_steps", max_steps, minimum=1),
            callbacks=callbacks,
            fixed_step=None if fixed_step is None else validation.positive("fixed_step",
                                                                           fixed_step),
            first_step=None if first_step is None else validation.positive("first_step",
                                                                           first_step))


class _Run:
    """One run of :meth:`VertexTissue.simulate`: the stepper, the outputs, the tissue of the
    current segment (a new one after each division) and the water balance across them."""

    def __init__(self, model, run, compile_seconds):
        self.run = run
        self.start = time.perf_counter()
        cx = model.complex
        nc = cx.n_cells
        X = cx.vertices
        V0 = model.volume.copy()
        l0 = np.hypot(*(X[cx.wall_vertices[:, 1]] - X[cx.wall_vertices[:, 0]]).T)
        self.osm = model._osmolyte_values(V0)
        asm = model._setup(X, self.osm)
        y = asm.state(X, np.zeros(nc), V0, l0 / (1.0 + run.strain))
        y[asm.oP:asm.oP + nc] = _pressure_guess(asm, y)
        self.counters = dict(steps=0, rejected_steps=0, factorisations=0, linear_solves=0,
                             rhs_evaluations=0, jacobian_evaluations=0, newton_iterations=0,
                             divisions=0, assembly_seconds=0.0, factor_seconds=0.0,
                             solve_seconds=0.0)
        self.rec = _Recorder(model, asm, run.t_eval)
        self._initial_equilibrium(asm, y)
        self.division = model.division
        self.model, self.asm, self.y0 = model, asm, y
        self.stepper = _Rodas(asm, y, rtol=run.rtol, atol=run.atol, counters=self.counters)
        self.total0 = float(y[asm.oV:asm.oV + nc].sum())
        self.birth = V0.copy()
        self.ledger = dict(exchanged=0.0, step_residual=0.0)  # segments before divisions
        self.extra = dict(
            compile_seconds=compile_seconds,
            method="Rodas4 (index-1 DAE, singular mass matrix)",
            linear_solver="sparse LU (SuperLU) of the stage matrix, (V, L) eliminated with "
                          "fixed osmolytes, METIS ordering once per topology",
            unknowns=asm.N, rtol=run.rtol, atol=run.atol)

    def _initial_equilibrium(self, asm, y):
        t0 = self.run.t0
        try:
            self.counters["newton_iterations"] += _newton(
                asm, y, tol=1e-11, max_iterations=50, t=t0, where="initial equilibrium")
            problem = _instability(asm, y)
            if problem is not None:
                raise LossOfStability(f"initial equilibrium at t={t0:.6g}: {problem}")
        except LossOfStability as exc:
            exc.partial = self.rec.result(self.counters, {}, success=False, message=str(exc))
            raise

    def balance(self):
        """Exchanged water, constraint residual and water balance over all segments."""
        stepper = self.stepper
        b = stepper.balance(self.total0)
        b["exchanged_volume"] += self.ledger["exchanged"]
        b["step_residual"] = max(b["step_residual"], self.ledger["step_residual"])
        a = stepper.asm
        total = float(stepper.y[a.oV:a.oV + a.nc].sum())
        b["water_balance_error"] = (total - self.total0 - b["exchanged_volume"]) / self.total0
        return b

    def fail(self, exc_type, message, cause=None):
        """Stop with ``exc_type`` carrying the partial result."""
        self.extra.update(run_seconds=time.perf_counter() - self.start)
        self.extra.update(self.balance())
        res = self.rec.result(self.counters, self.extra, success=False, message=message)
        err = exc_type(message, partial=res)
        if cause is not None:
            raise err from cause
        raise err

    def _confirm_instability(self, y_new, t_new):
        """Stop if ``y_new`` is unstable, confirmed on the exact equilibrium of its
        ``(V, L)`` (the integrator's state is only near the manifold)."""
        asm = self.asm
        problem = _instability(asm, y_new)
        if problem is None:
            return
        try:
            z = y_new.copy()
            self.counters["newton_iterations"] += _newton(
                asm, z, tol=1e-11, max_iterations=20, t=t_new, where="step check")
            problem = _instability(asm, z)
        except LossOfStability as exc:
            problem = str(exc)
        if problem is not None:
            self.fail(LossOfStability, f"loss of stability at t={t_new:.6g}: {problem}")

    def _divide_due(self, t):
        """Divide the cells that have doubled their birth volume; a new segment."""
        stepper, asm = self.stepper, self.asm
        V_now = stepper.y[asm.oV:asm.oV + asm.nc]
        due = np.flatnonzero(V_now >= 2.0 * self.birth)
        if not due.size:
            return
        self.ledger["exchanged"] += stepper.exchanged
        self.ledger["step_residual"] = max(self.ledger["step_residual"], stepper.step_residual)
        try:
            self.model, self.asm, y, self.osm, self.birth = _divide_cells(
                self.model, asm, stepper.y, self.osm, self.birth, due, t)
        except LossOfStability as exc:
            self.fail(LossOfStability, str(exc))
        self.counters["divisions"] += int(due.size)
        self.stepper = _Rodas(self.asm, y, rtol=self.run.rtol, atol=self.run.atol,
                              counters=self.counters)
        self.rec.set_segment(self.model, self.asm)

    def _first_step(self):
        run = self.run
        h = run.first_step if run.first_step is not None else self.stepper.initial_step(
            run.t1 - run.t0)
        return run.fixed_step if run.fixed_step is not None else h

    def integrate(self):
        """Step from ``t0`` to ``t1``, recording the outputs; the :class:`VertexResult`."""
        run, counters, rec = self.run, self.counters, self.rec
        t0, t1, t_eval = run.t0, run.t1, run.t_eval
        t = t0
        while rec.i_out < t_eval.size and t_eval[rec.i_out] <= t:  # outputs at the start
            rec.record_exact(t, self.y0, counters, run.callbacks, self.fail)
        h = self._first_step()
        h_min = min(1e-13 * max(t1 - t0, abs(t1)), 0.5 * h)
        last_rejected = False
        while t < t1:
            if counters["steps"] >= run.max_steps:
                self.fail(IntegrationError, f"integration stopped at t={t:.6g}: max_steps="
                          f"{run.max_steps} reached")
            if h < h_min:
                self.fail(IntegrationError, f"integration stopped at t={t:.6g}: step size "
                          f"collapsed below {h_min:.3g}; {_diagnose(self.asm, self.stepper.y)}")
            final = t + h >= t1
            if final:
                h = t1 - t
            try:
                ok, err, y_new = self.stepper.try_step(h)
            except _SingularJacobian:
                self.fail(LossOfStability, f"singular Jacobian at t={t:.6g}: "
                          f"{_diagnose(self.asm, self.stepper.y)}")
            accepted, h_next = RK.step_decision(h, err, ok, last_rejected,
                                                run.fixed_step or 0.0)
            if not accepted:
                counters["rejected_steps"] += 1
                h = h_next
                last_rejected = True
                continue
            t_new = t1 if final else t + h
            self._confirm_instability(y_new, t_new)
            self.stepper.accept(y_new)
            counters["steps"] += 1
            while rec.i_out < t_eval.size and t_eval[rec.i_out] <= t_new:
                rec.record_interpolated(t, t_new, self.stepper, counters, run.callbacks,
                                        self.fail)
            t, h = t_new, h_next
            last_rejected = False
            if self.division and t < t1:
                self._divide_due(t)
        self.extra.update(run_seconds=time.perf_counter() - self.start)
        self.extra.update(self.balance())
        self.extra.update(unknowns=self.asm.N)
        return rec.result(counters, self.extra, success=True,
                          message="reached the end of t_span")


def _corner_cross(X, ptr, cyc):
    """Shoelace terms of every corner, relative to each cell's first vertex."""
    nc = ptr.size - 1
    m = np.diff(ptr)
    cell = np.repeat(np.arange(nc), m)
    local = np.arange(cyc.size) - ptr[cell]
    nxt = cyc[ptr[cell] + (local + 1) % m[cell]]
    o = X[cyc[ptr[:-1]]][cell]
    a, b = X[cyc] - o, X[nxt] - o
    return a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]


class _SingularJacobian(Exception):
    pass


class _Assembly:
    """Residual and sparse Jacobian of one run, with the CSC pattern computed once."""

    def __init__(self, args, cidx, cval, r0, nv, nc, nw, n_corners, X_ref):
        self.args = args
        self.cidx, self.cval, self.r0 = cidx, cval, r0
        self.X_ref = X_ref
        self.length = float(np.mean(np.hypot(*(X_ref[args[2][:, 1]] - X_ref[args[2][:, 0]]).T)))
        self.nv, self.nc, self.nw = nv, nc, nw
        self.oP, self.oM, self.oV, self.oL = (int(v) for v in VK.offsets(nv, nc))
        self.N = self.oL + nw
        self.na = self.oV  # algebraic unknowns come first
        self.F = np.empty(self.N)
        self.psi = np.empty(nc)
        self.dpsi = np.empty(nc)
        nt = VK.n_triplets(nv, nc, nw, n_corners)
        self.rows = np.empty(nt, dtype=np.int64)
        self.cols = np.empty(nt, dtype=np.int64)
        self.vals = np.empty(nt)
        self.mass = np.empty(nt)
        self._map = None
        self._stages = {}

    def stages(self, reduce):
        """The :class:`_StagePattern` of this topology (built on first use)."""
        key = bool(reduce)
        if key not in self._stages:
            if self._map is None:  # the pattern only: any state with positive lengths
                self.jacobian(self.state(self.X_ref, np.zeros(self.nc), np.ones(self.nc),
                                         np.ones(self.nw)))
            self._stages[key] = _StagePattern(self, key)
        return self._stages[key]

    def state(self, X, p, V, L):
        y = np.zeros(self.N)
        y[:2 * self.nv] = X.ravel()
        y[self.oP:self.oP + self.nc] = p
        y[self.oV:self.oV + self.nc] = V
        y[self.oL:] = L
        return y

    def residual(self, y, out=None):
        """``(F, exchange rate)``; ``F`` is a fresh array unless ``out`` is given."""
        out = np.empty(self.N) if out is None else out
        ex = VK.residual(y, *self.args, self.cidx, self.cval, self.r0, out, self.psi, self.dpsi)
        return out, ex

    def jacobian(self, y):
        """``(J, M)`` in one CSC pattern (``M`` the mass matrix, data only changes in ``J``)."""
        VK.jacobian_triplets(y, *self.args, self.cidx, self.cval, self.rows, self.cols, self.vals,
                             self.mass, self.psi, self.dpsi)
        if self._map is None:
            key = self.cols * self.N + self.rows
            uniq, inv = np.unique(key, return_inverse=True)
            self._map = inv
            self._indices = (uniq % self.N).astype(np.int32)
            self._indptr = np.searchsorted(uniq // self.N, np.arange(self.N + 1)).astype(
                np.int32)
            self._nnz = uniq.size
            self._mass_data = np.bincount(inv, weights=self.mass, minlength=uniq.size)
            self._cols_csc = np.repeat(np.arange(self.N), np.diff(self._indptr))
            rows = self._indices
            self._water_entries = np.flatnonzero((rows >= self.oV) & (rows < self.oV + self.nc))
        data = np.bincount(self._map, weights=self.vals, minlength=self._nnz)
        return data

    def matrix(self, data):
        return sp.csc_matrix((data, self._indices, self._indptr), shape=(self.N, self.N))

    def scales(self, y):
        """Scales of the residual rows (force, area, rigid) for convergence tests."""
        e = np.empty(self.nw)
        VK.wall_strain(y, self.nv, self.nc, self.args[2], e)
        T = np.abs(self.args[6] * e)
        f = max(float(T.max()), 1e-300)
        V = y[self.oV:self.oV + self.nc]
        return f, V

    def scaled_residual(self, y, F=None):
        """Largest residual of the algebraic equations, forces relative to the largest tension
        and areas relative to the cell's volume (dimensionless)."""
        if F is None:
            F, _ = self.residual(y)
        f, V = self.scales(y)
        r_force = np.max(np.abs(F[:2 * self.nv])) / f
        r_area = np.max(np.abs(F[self.oP:self.oP + self.nc]) / V)
        r_rigid = np.max(np.abs(F[self.oM:self.oM + 3])) / self.length
        return float(max(r_force, r_area, r_rigid))

    def aligned(self, y):
        """Vertex positions of ``y`` moved rigidly onto the reference configuration: the
        same vertex centroid and the rotation that best fits it (Procrustes), ``(nv, 2)``."""
        return _align(y[:2 * self.nv].reshape(self.nv, 2), self.X_ref)


class _StagePattern:
    """The Rodas stage matrices ``S = sigma M - J`` of one topology, on a fixed pattern.

    Everything that depends only on the topology is done once (per tissue, so again after a
    division): the pattern of the matrix that is factorised, a fill-reducing ordering of it
    (METIS nested dissection, :func:`cellnet.numerics._ldl.fill_reducing_order`) and the maps that
    scatter the Jacobian's values into it in that order. Each step then only fills values
    and runs SuperLU's numeric factorisation with the ``NATURAL`` (given) column order.

    With ``reduce`` (fixed osmolytes: the ``(V, L)`` block of ``S`` is diagonal) that block
    is eliminated and the Schur complement ``R = S_aa - S_ad S_dd^-1 S_da`` on the algebraic
    unknowns is factorised, about 40 % fewer unknowns than ``S``; ``k_a`` is solved from it
    and ``k_d = S_dd^-1 (b_d - S_da k_a)``. Without it the whole ``S`` is factorised. The
    Newton iterations of the equilibrium use the algebraic block ``-J_aa`` on the same
    pattern (the elimination terms set to zero).
    """

    def __init__(self, asm, reduce):
        t = time.perf_counter()
        N, na = asm.N, asm.na
        indptr, indices = asm._indptr, asm._indices
        col = np.repeat(np.arange(N), np.diff(indptr))
        row = indices.astype(np.int64)
        self.N, self.reduce = N, reduce
        n = na if reduce else N
        self.n = n
        keep = (row < n) & (col < n)
        self.e_direct = np.flatnonzero(keep)
        pr, pc = [row[keep]], [col[keep]]
        if reduce:
            # the diagonal of S_dd, and the entries of S_ad (column k >= na) and S_da (row k)
            diag = np.flatnonzero((row == col) & (row >= na))
            self.e_diag = diag[np.argsort(row[diag])]
            if self.e_diag.size != N - na:
                raise RuntimeError("_StagePattern: internal error, missing (V, L) diagonal")
            ad = np.flatnonzero((row < na) & (col >= na))
            da = np.flatnonzero((row >= na) & (col < na))
            self.S_ad = (ad, row[ad], col[ad] - na)
            self.S_da = (da, row[da] - na, col[da])
            # products S_ad[r, k] S_da[k, c] for every k: all pairs of one k's column/row
            by_k_ad = np.argsort(col[ad], kind="stable")
            by_k_da = np.argsort(row[da], kind="stable")
            k_ad = col[ad][by_k_ad] - na
            k_da = row[da][by_k_da] - na
            cnt_ad = np.bincount(k_ad, minlength=N - na)
            cnt_da = np.bincount(k_da, minlength=N - na)
            st_ad = np.concatenate([[0], np.cumsum(cnt_ad)])
            st_da = np.concatenate([[0], np.cumsum(cnt_da)])
            kk = np.repeat(np.arange(N - na), cnt_ad * cnt_da)
            # within each k: index i over its ad entries, j over its da entries
            local = np.arange(kk.size) - np.repeat(np.concatenate(
                [[0], np.cumsum(cnt_ad * cnt_da)])[:-1], cnt_ad * cnt_da)
            nda = cnt_da[kk]
            i_ad = ad[by_k_ad][st_ad[kk] + local // np.maximum(nda, 1)]
            j_da = da[by_k_da][st_da[kk] + local % np.maximum(nda, 1)]
            self.prod = (i_ad, kk, j_da)
            pr.append(row[i_ad])
            pc.append(col[j_da])
        pr, pc = np.concatenate(pr), np.concatenate(pc)
        key = pc * n + pr
        uniq, inv = np.unique(key, return_inverse=True)
        pattern = sp.csc_matrix((np.ones(uniq.size), (uniq % n, uniq // n)), shape=(n, n))
        self.perm = fill_reducing_order(pattern)
        iperm = np.empty(n, dtype=np.int64)
        iperm[self.perm] = np.arange(n)
        # the same entries in the permuted matrix, CSC order
        pkey = iperm[uniq // n] * n + iperm[uniq % n]
        order = np.argsort(pkey)
        where = np.empty(uniq.size, dtype=np.int64)
        where[order] = np.arange(uniq.size)
        pk = pkey[order]
        self.indices = (pk % n).astype(np.int32)
        self.indptr = np.searchsorted(pk // n, np.arange(n + 1)).astype(np.int32)
        self.nnz = uniq.size
        pos = where[inv]
        self.pos_direct = pos[:self.e_direct.size]
        self.pos_prod = pos[self.e_direct.size:]
        self.analysis_seconds = time.perf_counter() - t

    def _lu(self, data, counters):
        t = time.perf_counter()
        M = sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))
        try:
            lu = spla.splu(M, permc_spec="NATURAL", diag_pivot_thresh=0.1)
        finally:
            if counters is not None:
                counters["factor_seconds"] += time.perf_counter() - t
        return lu

    def stage(self, S, counters=None):
        """Factorise the stage matrix with CSC values ``S`` (the assembly's pattern)."""
        t = time.perf_counter()
        data = np.bincount(self.pos_direct, S[self.e_direct], minlength=self.nnz)
        d_inv = None
        if self.reduce:
            d = S[self.e_diag]
            if not np.all(np.abs(d) > 1e-8 * np.abs(d).max()):
                raise _NoElimination()
            d_inv = 1.0 / d
            i_ad, kk, j_da = self.prod
            data -= np.bincount(self.pos_prod, S[i_ad] * d_inv[kk] * S[j_da],
                                minlength=self.nnz)
        if counters is not None:
            counters["assembly_seconds"] += time.perf_counter() - t
        return _StageLU(self, self._lu(data, counters), S, d_inv, counters)

    def newton(self, J):
        """Factorise ``-J_aa`` (reduced pattern only) for the equilibrium's Newton step."""
        data = np.bincount(self.pos_direct, -J[self.e_direct], minlength=self.nnz)
        return _StageLU(self, self._lu(data, None), None, None, None)


class _NoElimination(Exception):
    """The (V, L) diagonal has no safe pivot: factorise the whole stage matrix instead."""


class _StageLU:
    """Solves with one factorised stage matrix (see :class:`_StagePattern`)."""

    def __init__(self, pattern, lu, S, d_inv, counters):
        self.p, self.lu, self.d_inv, self.c = pattern, lu, d_inv, counters
        if d_inv is not None:
            n, N = pattern.n, pattern.N
            e, r, k = pattern.S_ad
            self.S_ad = sp.csr_matrix((S[e], (r, k)), shape=(n, N - n))
            e, k, c = pattern.S_da
            self.S_da = sp.csr_matrix((S[e], (k, c)), shape=(N - n, n))

    def _solve_perm(self, b):
        perm = self.p.perm
        x = np.empty_like(b)
        x[perm] = self.lu.solve(b[perm])
        return x

    def solve(self, b):
        t = time.perf_counter()
        if self.d_inv is None:
            x = self._solve_perm(b)
        else:
            n = self.p.n
            b_d = b[n:]
            k_a = self._solve_perm(b[:n] - self.S_ad @ (self.d_inv * b_d))
            x = np.concatenate([k_a, self.d_inv * (b_d - self.S_da @ k_a)])
        if self.c is not None:
            self.c["solve_seconds"] += time.perf_counter() - t
        return x


def _factor(M):
    """Sparse LU of a KKT-type matrix (zero diagonal blocks): minimum-degree ordering on
    ``A^T + A`` with threshold pivoting, which keeps the fill near 60 per unknown on
    honeycombs where the default column ordering gives twice that."""
    return spla.splu(M.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1)


def _align(X, X_ref):
    """``X`` translated and rotated onto ``X_ref``: equal centroids and
    ``sum_a (X_ref,a - c_ref) x R (X_a - c) = 0`` (the least-squares rotation)."""
    c, c_ref = X.mean(axis=0), X_ref.mean(axis=0)
    d, r = X - c, X_ref - c_ref
    cross = float(np.sum(r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0]))
    dot = float(np.sum(r * d))
    th = np.arctan2(-cross, dot)
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return c_ref + d @ R.T


def _pressure_guess(asm, y):
    """Least-squares pressures balancing the wall tensions at the given positions."""
    F, _ = asm.residual(y)
    data = asm.jacobian(y)
    J = asm.matrix(data).tocsr()
    B_T = J[:2 * asm.nv, asm.oP:asm.oP + asm.nc]
    # forces = elastic + B^T p: choose p minimising |elastic + B^T p|, from the normal
    # equations (B B^T is a small SPD matrix; B has full row rank, one row per cell)
    elastic = F[:2 * asm.nv] - B_T @ y[asm.oP:asm.oP + asm.nc]
    normal = (B_T.T @ B_T).tocsc()
    return spla.splu(normal, permc_spec="MMD_AT_PLUS_A").solve(-(B_T.T @ elastic))


def _newton(asm, y, *, tol, max_iterations, t, where):
    """Solve the algebraic equations for ``(x, p, mu)`` at fixed ``(V, L)``, in place.

    Damped Newton (halving until the scaled residual decreases). Returns the iterations.
    """
    na = asm.na
    r = asm.scaled_residual(y)
    when = "" if t is None else f" at t={t:.6g}"
    for it in range(1, max_iterations + 1):
        if r < tol:
            return it - 1
        F, _ = asm.residual(y)
        try:
            dz = asm.stages(True).newton(asm.jacobian(y)).solve(F[:na])
        except RuntimeError:
            raise LossOfStability(f"{where}{when}: singular equilibrium Jacobian; "
                                  f"{_diagnose(asm, y)}") from None
        if not np.all(np.isfinite(dz)):
            raise LossOfStability(f"{where}{when}: singular equilibrium Jacobian; "
                                  f"{_diagnose(asm, y)}")
        step = 1.0
        while True:
            z = y.copy()
            z[:na] += step * dz
            rz = asm.scaled_residual(z) if _geometry_ok(asm, z) else np.inf
            if rz < r or step < 1e-3:
                break
            step *= 0.5
        if not np.isfinite(rz):
            raise LossOfStability(f"{where}{when}: Newton left the admissible shapes; "
                                  f"{_diagnose(asm, y)}")
        y[:na] = z[:na]
        r = rz
    if r < tol:
        return max_iterations
    raise LossOfStability(f"{where}{when}: Newton did not converge in {max_iterations} "
                          f"iterations (scaled residual {r:.3e}); {_diagnose(asm, y)}")


def _geometry_ok(asm, y):
    X = y[:2 * asm.nv]
    if not np.all(np.isfinite(X)):
        return False
    wv = asm.args[2]
    d = X.reshape(-1, 2)[wv[:, 1]] - X.reshape(-1, 2)[wv[:, 0]]
    return bool(np.all(np.hypot(d[:, 0], d[:, 1]) > 0))


def _wall_text(asm, w):
    wv, wc = asm.args[2], asm.args[3]
    cells = [int(c) for c in wc[w] if c >= 0]
    between = (f"between cells {cells[0]} and {cells[1]}" if len(cells) == 2
               else f"outer wall of cell {cells[0]}")
    return f"wall {w} (vertices {wv[w, 0]}-{wv[w, 1]}, {between})"


def _instability(asm, y):
    """A sentence naming what makes ``y`` unstable (a slack wall, a folded cell), or None."""
    e = np.empty(asm.nw)
    VK.wall_strain(y, asm.nv, asm.nc, asm.args[2], e)
    w = int(np.argmin(e))
    if not e[w] > 0:
        return (f"{_wall_text(asm, w)} lost its tension (strain {e[w]:.3g}): the walls "
                "of this model bear no compression")
    cell, worst = VK.worst_corner(y, asm.args[4], asm.args[5])
    if not worst > 0:
        return f"cell {cell} folded over (a corner triangle of signed area {worst:.3g} " \
               "relative to the cell)"
    return None


def _diagnose(asm, y):
    """What the state looks like where a run or a solve stopped."""
    problem = _instability(asm, y)
    if problem is not None:
        return problem
    e = np.empty(asm.nw)
    VK.wall_strain(y, asm.nv, asm.nc, asm.args[2], e)
    w = int(np.argmin(e))
    return (f"every wall is in tension (least strained: {_wall_text(asm, w)}, strain "
            f"{e[w]:.3g}); the equilibrium is near a bifurcation")


class _Rodas:
    """Rodas4 steps of ``M y' = F(y)`` with the full sparse Jacobian (one LU per step)."""

    def __init__(self, asm, y, *, rtol, atol, counters):
        self.asm = asm
        self.y = y.copy()
        self.rtol, self.atol = rtol, atol
        self.c = counters
        self.F0, self.ex0 = asm.residual(self.y)
        self.c["rhs_evaluations"] += 1
        self.data = None  # Jacobian at self.y, reused after a rejection
        self.exchanged = 0.0
        nc, nw = asm.nc, asm.nw
        V, L = y[asm.oV:asm.oV + nc], y[asm.oL:]
        self.length = float(np.mean(L))
        # floors of the error scale: volumes atol, lengths the matching length, pressures
        # 1e-3 rtol of the initial pressure scale, positions rtol of the mean wall length
        self.atol_L = atol * self.length / float(np.mean(V))
        self.atol_p = None
        self.diff = np.zeros(asm.N, dtype=bool)
        self.diff[asm.oV:] = True
        self.step_residual = 0.0
        # with fixed osmolytes the (V, L) block of the stage matrix is diagonal: it is
        # eliminated before the LU (about 40 % fewer unknowns, 1.7x faster at 4e3 cells)
        self.reduce = not asm.args[14]

    def _factor_stage(self, S):
        a = self.asm
        if self.reduce:
            try:
                return a.stages(True).stage(S, self.c)
            except _NoElimination:
                pass
        return a.stages(False).stage(S, self.c)

    def initial_step(self, span):
        a = self.asm
        d = self.diff
        scale = self._scale(self.y, self.y)
        d0 = np.max(np.abs(self.y[d]) / scale[d])
        d1 = np.max(np.abs(self.F0[d]) / scale[d])
        if d1 <= 1e-300:
            return 0.1 * span
        return float(min(0.1 * span, 0.01 * d0 / d1))

    def _scale(self, y0, y1):
        a = self.asm
        s = np.empty(a.N)
        nc = a.nc
        p0 = np.abs(y0[a.oP:a.oP + nc])
        if self.atol_p is None:
            self.atol_p = 1e-3 * max(float(p0.max()), 1e-300)
        s[:2 * a.nv] = self.rtol * self.length + self.atol_L
        s[a.oP:a.oP + nc] = self.atol_p + self.rtol * np.maximum(p0, np.abs(y1[a.oP:a.oP + nc]))
        s[a.oM:a.oM + 3] = np.inf  # multipliers of the rigid constraints: zero, not controlled
        s[a.oV:a.oV + nc] = self.atol + self.rtol * np.maximum(
            np.abs(y0[a.oV:a.oV + nc]), np.abs(y1[a.oV:a.oV + nc]))
        s[a.oL:] = self.atol_L + self.rtol * np.maximum(np.abs(y0[a.oL:]), np.abs(y1[a.oL:]))
        return s

    def try_step(self, h):
        """One Rodas4 step of size ``h`` from ``self.y``: ``(physical, err, y1)``."""
        a = self.asm
        A, C, Mw, gamma = RK.RODAS_A, RK.RODAS_C, RK.RODAS_M, RK.RODAS_GAMMA
        ns = Mw.size
        y0 = self.y
        if self.data is None:
            t = time.perf_counter()
            self.data = a.jacobian(y0)
            self.c["jacobian_evaluations"] += 1
            # gradient of the exchange rate: the column sums of the water rows
            self.grad_ex = np.bincount(a._cols_csc[a._water_entries],
                                       self.data[a._water_entries], minlength=a.N)
            self.c["assembly_seconds"] += time.perf_counter() - t
        sigma = 1.0 / (h * gamma)
        try:
            lu = self._factor_stage(sigma * a._mass_data - self.data)
        except RuntimeError:
            raise _SingularJacobian() from None
        self.c["factorisations"] += 1
        K = np.empty((ns, a.N))
        ex = np.empty(ns)
        d = self.diff
        for s in range(ns):
            if s == 0:
                R = self.F0.copy()
                ex[0] = self.ex0
            else:
                Y = y0 + A[s, :s] @ K[:s]
                if not _admissible(a, Y):
                    return False, np.inf, None
                R, ex[s] = a.residual(Y)
                self.c["rhs_evaluations"] += 1
                R[d] += ((C[s, :s] / h) @ K[:s])[d]
            K[s] = lu.solve(R)
            self.c["linear_solves"] += 1
        if not np.all(np.isfinite(K)):
            return False, np.inf, None
        y1 = y0 + Mw @ K
        if not _admissible(a, y1):
            return False, np.inf, None
        scaled = np.abs(K[ns - 1]) / self._scale(y0, y1)
        # positions: the length of each vertex's error vector, so that the control does not
        # depend on the orientation of the tissue
        ex_v = K[ns - 1, :2 * a.nv].reshape(a.nv, 2)
        scaled[:2 * a.nv] = np.repeat(np.hypot(ex_v[:, 0], ex_v[:, 1]), 2) / (
            self.rtol * self.length + self.atol_L)
        err = float(np.max(scaled))
        # water exchanged in this step, from the stage recursion of the summed water rows:
        # sigma sum(K_V,s) = E(Y_s) + grad E . K_s + sum_j C_sj sum(K_V,j) / h
        sums = np.empty(ns)
        for s in range(ns):
            sums[s] = (ex[s] + self.grad_ex @ K[s] + (C[s, :s] / h) @ sums[:s]) / sigma
        self._pending_exchange = float(Mw @ sums)
        self.h = h
        return True, err, y1

    def accept(self, y1):
        a = self.asm
        self.y_prev, self.F_prev = self.y, self.F0
        self.y = y1
        self.F0, self.ex0 = a.residual(y1)
        self.c["rhs_evaluations"] += 1
        self.step_residual = max(self.step_residual, a.scaled_residual(y1, self.F0))
        self.data = None
        self.exchanged += self._pending_exchange

    def balance(self, total0):
        a = self.asm
        total = float(self.y[a.oV:a.oV + a.nc].sum())
        return dict(exchanged_volume=self.exchanged, step_residual=self.step_residual,
                    water_balance_error=(total - total0 - self.exchanged) / total0)


def _admissible(asm, y):
    """Positive volumes and rest lengths, finite values."""
    if not np.all(np.isfinite(y[asm.oV:])):
        return False
    return bool(np.all(y[asm.oV:] > 0.0) and _geometry_ok(asm, y))


class _Recorder:
    """Output rows (Newton-polished onto the equilibrium manifold) and the callbacks."""

    def __init__(self, model, asm, t_eval):
        self.t_eval = t_eval
        self.segments = []
        self.set_segment(model, asm)
        self.i_out = 0
        self.rows = []
        self.residual = 0.0

    def set_segment(self, model, asm):
        """Outputs from now on belong to this tissue (a new one after each division)."""
        self.model, self.asm = model, asm
        self.segments.append((model, asm))

    def _emit(self, t, y, counters, callbacks, fail):
        a = self.asm
        z = y.copy()
        try:
            counters["newton_iterations"] += _newton(a, z, tol=1e-11, max_iterations=20,
                                                     t=t, where="output equilibrium")
        except LossOfStability as exc:
            fail(LossOfStability, str(exc))
        self.residual = max(self.residual, a.scaled_residual(z))
        z[:2 * a.nv] = a.aligned(z).ravel()
        self.rows.append((t, z, len(self.segments) - 1))
        self.i_out += 1
        if callbacks:
            state = self._state(z)
            for cb in callbacks:
                try:
                    cb(t, state)
                except Exception as exc:  # the callback asked to stop: keep what we have
                    fail(IntegrationError, f"callback {cb!r} raised at t={t:.6g}: {exc!r}",
                         cause=exc)

    def record_exact(self, t, y, counters, callbacks, fail):
        self._emit(t, y, counters, callbacks, fail)

    def record_interpolated(self, t0, t1, stepper, counters, callbacks, fail):
        """Output inside the last step: Hermite for ``(V, L)``, then exact equilibrium."""
        a = self.asm
        t = self.t_eval[self.i_out]
        y0, y1 = stepper.y_prev, stepper.y
        if t == t1:
            z = y1.copy()
        else:
            th = (t - t0) / (t1 - t0)
            z = (1.0 - th) * y0 + th * y1  # algebraic start: linear, then Newton
            out = np.empty(a.N - a.oV)
            RK.hermite(t0, t1, y0[a.oV:], stepper.F_prev[a.oV:], y1[a.oV:],
                       stepper.F0[a.oV:], t, out)
            z[a.oV:] = out
        self._emit(t, z, counters, callbacks, fail)

    def _state(self, z):
        a = self.asm
        nv, nc = a.nv, a.nc
        e = np.empty(a.nw)
        VK.wall_strain(z, nv, nc, a.args[2], e)
        state = dict(vertices=z[:2 * nv].reshape(nv, 2), volume=z[a.oV:a.oV + nc],
                     pressure=z[a.oP:a.oP + nc], rest_length=z[a.oL:], wall_strain=e)
        for v in state.values():
            v.setflags(write=False)
        return state

    def _arrays(self, rows, seg):
        """Time-first arrays of the rows of one segment (one topology)."""
        m, a = self.segments[seg]
        nv, nc = a.nv, a.nc
        n_t = len(rows)
        Z = np.array([z for _, z, _ in rows]).reshape(n_t, a.N)
        X = Z[:, :2 * nv].reshape(n_t, nv, 2)
        p = Z[:, a.oP:a.oP + nc]
        V = Z[:, a.oV:a.oV + nc]
        L = Z[:, a.oL:]
        wv = m.complex.wall_vertices
        d = X[:, wv[:, 1]] - X[:, wv[:, 0]]
        length = np.hypot(d[..., 0], d[..., 1])
        strain = length / L - 1.0
        osm = a.args[13]
        pi = osm / V if m.osmolytes == "conserved" else np.broadcast_to(osm, V.shape).copy()
        return dict(vertices=X, volume=V, pressure=p, water_potential=p - pi,
                    osmotic_pressure=pi, rest_length=L, wall_length=length,
                    wall_strain=strain, tension=m.Y * strain)

    def result(self, counters, extra, *, success, message):
        t = np.array([r[0] for r in self.rows], dtype=float)
        used = sorted({r[2] for r in self.rows}) or [len(self.segments) - 1]
        cycles = [np.split(m.complex.cyc, m.complex.ptr[1:-1]) for m, _ in self.segments]
        stats = dict(counters)
        stats.update(extra)
        stats.update(equilibrium_residual=self.residual, analysis_seconds=sum(
            p.analysis_seconds for _, a in self.segments for p in a._stages.values()))
        walls = [m.complex.wall_vertices for m, _ in self.segments]
        number = {seg: k for k, seg in enumerate(used)}
        index = np.array([number[r[2]] for r in self.rows], dtype=np.int64)
        if len(used) == 1:
            fields = self._arrays(self.rows, used[0])
            topo, wv = cycles[used[0]], walls[used[0]]
            n_cells = np.full(t.size, self.segments[used[0]][1].nc, dtype=np.int64)
        else:  # cells divided: one array per output time, and each output's cycles
            fields = {}
            for seg in used:
                part = self._arrays([r for r in self.rows if r[2] == seg], seg)
                for key, arr in part.items():
                    fields.setdefault(key, []).extend(list(arr))
            topo = [cycles[r[2]] for r in self.rows]
            wv = [walls[r[2]] for r in self.rows]
            n_cells = np.array([self.segments[r[2]][1].nc for r in self.rows], dtype=np.int64)
        return VertexResult(t=t, **fields, stats=stats, success=success, message=message,
                            cell_vertices=topo, n_cells=n_cells, wall_vertices=wv,
                            topology=index)


# -- small complexes from polygons (a single regular polygon has no lattice builder) --------
def _complex_from_polygons(polygons, tol=1e-9):
    """A :class:`cellnet.CellComplex` from counter-clockwise polygons (``(m_i, 2)`` arrays)
    that share vertices exactly where they touch (coordinates matched to ``tol`` times the
    size)."""
    from cellnet.tissues.geometry import CellComplex

    allpts = np.concatenate(polygons)
    scale = tol * max(float(np.ptp(allpts)), 1.0)
    keys, vertices = {}, []
    cell_vertices = []
    for P in polygons:
        ids = []
        for x, y in P:
            key = (round(x / scale), round(y / scale))
            if key not in keys:
                keys[key] = len(vertices)
                vertices.append((x, y))
            ids.append(keys[key])
        cell_vertices.append(ids)
    walls, wall_vertices, wall_cells = {}, [], []
    for i, cv in enumerate(cell_vertices):
        for a, b in zip(cv, np.roll(cv, -1)):
            key = (min(a, b), max(a, b))
            if key not in walls:  # oriented counter-clockwise around its first cell
                walls[key] = len(walls)
                wall_vertices.append((a, b))
                wall_cells.append([i, -1])
            else:
                wall_cells[walls[key]][1] = i
    return CellComplex(np.array(vertices), wall_vertices, wall_cells, len(polygons))


def _regular_polygon_complex(n, side=1.0, centre=(0.0, 0.0)):
    """One regular ``n``-gon of side ``side``."""
    R = side / (2.0 * np.sin(np.pi / n))
    th = 2.0 * np.pi * np.arange(n) / n
    return _complex_from_polygons([np.stack([centre[0] + R * np.cos(th),
                                             centre[1] + R * np.sin(th)], axis=1)])


# -- division (Errera's rule) -----------------------------------------------------------------
def _divide_cells(model, asm, y, osm, birth, cells, t):
    """Divide ``cells`` (indices in ``model``) one after the other; return the new tissue,
    its assembly, its consistent state (equilibrium re-solved), osmolytes and birth volumes.

    The state is first moved rigidly onto the output frame, which the new tissue then uses as
    its reference, so that the outputs stay continuous across the division.
    """
    y = y.copy()
    y[:2 * asm.nv] = asm.aligned(y).ravel()
    for i in cells:
        model, (X, p, V, L), osm, birth = _divide_cell(model, y, osm, birth, int(i))
        asm = model._setup(X, osm)
        y = asm.state(X, p, V, L)
    _newton(asm, y, tol=1e-11, max_iterations=50, t=t, where="equilibrium after division")
    problem = _instability(asm, y)
    if problem is not None:
        raise LossOfStability(f"after dividing cell(s) {list(map(int, cells))} at "
                              f"t={t:.6g}: {problem}")
    return model, asm, y, osm, birth


def _chord(P, c, theta):
    """Where the line through ``c`` in direction ``theta`` leaves the polygon ``P`` (ccw).

    Returns ``(length, (j_plus, lam_plus), (j_minus, lam_minus))``: the chord length and, on
    each side, the edge ``j`` (from ``P[j]`` to ``P[j+1]``) it crosses and the fraction along
    it; ``None`` when the line passes within ``1e-6`` of a vertex (a degenerate cut).
    """
    u = np.array([np.cos(theta), np.sin(theta)])
    Q = np.roll(P, -1, axis=0)
    E = Q - P
    # solve c + s u = P + lam E for (s, lam)
    det = E[:, 0] * u[1] - E[:, 1] * u[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = P - c
        s = (E[:, 0] * rel[:, 1] - E[:, 1] * rel[:, 0]) / det
        lam = (u[0] * rel[:, 1] - u[1] * rel[:, 0]) / det
    ok = np.isfinite(s) & (lam >= 0.0) & (lam < 1.0)
    plus = np.flatnonzero(ok & (s > 0))
    minus = np.flatnonzero(ok & (s < 0))
    if plus.size == 0 or minus.size == 0:
        return None
    jp = plus[np.argmin(s[plus])]
    jm = minus[np.argmax(s[minus])]
    if min(lam[jp], 1 - lam[jp], lam[jm], 1 - lam[jm]) < 1e-6:
        return None
    return s[jp] - s[jm], (int(jp), float(lam[jp])), (int(jm), float(lam[jm]))


def errera_cut(P):
    """The shortest straight cut through the area centroid of the polygon ``P`` (ccw,
    ``(m, 2)``): ``(length, (j1, lam1), (j2, lam2))`` as :func:`_chord` (the cut runs from
    edge ``j2`` to edge ``j1``). Searched on 360 directions, then refined by golden section."""
    c = _cell_centroids(P, np.array([0, len(P)]), np.arange(len(P)))[0]
    thetas = np.linspace(0.0, np.pi, 360, endpoint=False)
    best = None
    for th in thetas:
        r = _chord(P, c, th)
        if r is not None and (best is None or r[0] < best[1][0]):
            best = (th, r)
    th0 = best[0]
    lo, hi = th0 - np.pi / 360, th0 + np.pi / 360
    g = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(40):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        ra, rb = _chord(P, c, a), _chord(P, c, b)
        if ra is None or rb is None:
            break
        if ra[0] < rb[0]:
            hi = b
        else:
            lo = a
    r = _chord(P, c, 0.5 * (lo + hi))
    return r if r is not None and r[0] <= best[1][0] else best[1]


def _divide_cell(model, y, osm, birth, i):
    """Split cell ``i`` of ``model`` (state ``y``) by :func:`errera_cut`.

    Returns ``(new_model, y_new, osm_new, birth_new)``. The cut adds two vertices on the
    walls it crosses, splitting each into two pieces that keep its parameters and share its
    rest length in proportion to their lengths (same strain); the new wall between the
    daughters gets the mean parameters of the mother's walls and the mean strain of them.
    Water (and conserved osmolytes) are shared in proportion to the daughters' areas, so the
    total is unchanged; the daughters' birth volumes are their volumes. The vertex positions
    are not moved: the caller re-solves the equilibrium.
    """
    from cellnet.tissues.geometry import CellComplex

    cx = model.complex
    nv, nc, nw = cx.n_vertices, cx.n_cells, cx.n_walls
    oP, oM, oV, oL = (int(v) for v in VK.offsets(nv, nc))
    X = y[:2 * nv].reshape(nv, 2)
    L = y[oL:]
    cyc = cx.cyc[cx.ptr[i]:cx.ptr[i + 1]]
    cw = cx.cyc_walls[cx.ptr[i]:cx.ptr[i + 1]]
    m = cyc.size
    P = X[cyc]
    _, (j1, lam1), (j2, lam2) = errera_cut(P)
    P1 = P[j1] + lam1 * (P[(j1 + 1) % m] - P[j1])
    P2 = P[j2] + lam2 * (P[(j2 + 1) % m] - P[j2])
    n1, n2 = nv, nv + 1
    d_a, d_b = i, nc  # daughter A keeps the label: it runs n1 -> cyc[j1+1] ... cyc[j2] -> n2
    in_a = np.zeros(m, dtype=bool)  # walls of the mother (by position) that go to A
    k = (j1 + 1) % m
    while k != j2:
        in_a[k] = True
        k = (k + 1) % m
    wv = [tuple(v) for v in cx.wall_vertices]
    wc = cx.wall_cells.copy()
    strain = np.empty(nw)
    VK.wall_strain(y, nv, nc, cx.wall_vertices, strain)
    Lw = L.copy()
    per_wall = dict(Y=model.Y.copy(), tau=model.tau.copy(), e_star=model.e_star.copy(),
                    kappa=model.kappa.copy())
    new_L, new_par, new_wv, new_wc = [], {key: [] for key in per_wall}, [], []

    def relabel(w, cell):
        wc[w] = np.where(wc[w] == i, cell, wc[w])

    for pos in range(m):
        w = cw[pos]
        if pos not in (j1, j2):
            relabel(w, d_a if in_a[pos] else d_b)
    for pos, nn, lam in ((j1, n1, lam1), (j2, n2, lam2)):
        w = cw[pos]
        a, b = wv[w]
        start = cyc[pos]  # the mother's walk along this wall goes start -> end
        frac = lam if a == start else 1.0 - lam  # fraction from a to the new vertex
        # A holds the half touching cyc[j1+1] (after n1) or cyc[j2] (before n2)
        a_side_vertex = cyc[(pos + 1) % m] if pos == j1 else cyc[pos]
        piece_a_cell = d_a if a == a_side_vertex else d_b   # the piece (a, nn)
        piece_b_cell = d_b if piece_a_cell == d_a else d_a  # the piece (nn, b)
        cells = wc[w].copy()
        wv[w] = (a, nn)
        Lw_w = L[w]
        Lw[w] = Lw_w * frac
        wc[w] = np.where(cells == i, piece_a_cell, cells)
        new_wv.append((nn, b))
        new_wc.append(np.where(cells == i, piece_b_cell, cells))
        new_L.append(Lw_w * (1.0 - frac))
        for key, arr in per_wall.items():
            new_par[key].append(arr[w])
    # the new wall, counter-clockwise around A: n2 -> n1
    outer = ~model.inner[cw]
    Yw = np.where(outer, per_wall["Y"][cw] / model.outer_wall_factor, per_wall["Y"][cw])
    new_wv.append((n2, n1))
    new_wc.append(np.array([d_a, d_b]))
    length = float(np.hypot(*(P2 - P1)))
    new_L.append(length / (1.0 + float(np.mean(strain[cw]))))
    new_par["Y"].append(float(np.mean(Yw)))
    new_par["tau"].append(float(1.0 / np.mean(1.0 / per_wall["tau"][cw])))
    new_par["e_star"].append(float(np.mean(per_wall["e_star"][cw])))
    new_par["kappa"].append(float(np.mean(per_wall["kappa"][cw])))
    X_new = np.vstack([X, P1, P2])
    complex_new = CellComplex(X_new, wv + new_wv, np.vstack([wc, np.array(new_wc)]), nc + 1)
    child = VertexTissue.__new__(VertexTissue)
    per_cell = dict(kappa_outer=model.kappa_outer, psi_outer=model.psi_outer, k=model.k,
                    psi_star=model.psi_star, pi=model.pi)
    walls = {key: np.concatenate([per_wall[key], new_par[key]]) for key in per_wall}
    child._build(complex_new, osmolytes=model.osmolytes,
                 outer_wall_factor=model.outer_wall_factor,
                 per_wall=walls, per_cell={key: np.append(v, v[i]) for key, v in
                                          per_cell.items()})
    # state of the child: positions, pressures (the mother's for both), volumes, rest lengths
    A = child.volume
    V = y[oV:oV + nc]
    share = A[d_a] / (A[d_a] + A[d_b])
    V_new = np.append(V, 0.0)
    V_new[d_a], V_new[d_b] = V[i] * share, V[i] - V[i] * share
    osm_new = np.append(osm, 0.0)
    if model.osmolytes == "conserved":
        osm_new[d_a], osm_new[d_b] = osm[i] * share, osm[i] - osm[i] * share
    else:
        osm_new[d_b] = osm[i]
    birth_new = np.append(birth, 0.0)
    birth_new[d_a], birth_new[d_b] = V_new[d_a], V_new[d_b]
    p_new = np.append(y[oP:oP + nc], y[oP + i])
    L_new = np.concatenate([Lw, new_L])
    return child, (X_new, p_new, V_new, L_new), osm_new, birth_new
