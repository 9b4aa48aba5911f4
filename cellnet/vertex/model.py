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

from types import SimpleNamespace

import numpy as np

from cellnet.numerics import validation
from cellnet.numerics.integrate import vertex_stage_solver

from .assembly import _Assembly, _corner_cross
from .run import _Run
from .stepper import _newton, _pressure_guess
from .topology import _as_complex, _cell_centroids, _Complex, _complex_from_polygons

OSMOLYTE_MODES = ("fixed", "conserved")

def _warm_up():
    """Compile (or load from the numba cache) the kernels once per process; return seconds
    (:func:`cellnet.numerics.loop.warm_up`)."""
    from cellnet.numerics.loop import warm_up

    def one_square():
        square = _complex_from_polygons([np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0],
                                                   [0.0, 1.0]])])
        VertexTissue(square, k=1.0, psi_star=1.0).simulate((0.0, 1e-2), t_eval=[1e-2],
                                                           _warm=True)

    return warm_up("vertex", one_square)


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
        equilibrium is solved again before the run goes on, in tension (if the new wall at
        that strain leaves no tensile equilibrium, it is born in tension: its rest length is
        the one that gives it that strain, or 1/2 ... 2^-12 of it, at the equilibrium after
        the cut; :mod:`cellnet.vertex.division`). Results then hold one array per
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

    def _divided(self, cx, *, per_wall, per_cell):
        """The tissue after a division (:mod:`cellnet.vertex.division` returns the divided
        complex and its parameters): this model's settings on ``cx`` with the given per-wall
        and per-cell values, already checked."""
        child = object.__new__(type(self))
        child._build(cx, osmolytes=self.osmolytes, outer_wall_factor=self.outer_wall_factor,
                     per_wall=per_wall, per_cell=per_cell)
        return child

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
                 solver="auto", _warm=False):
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
        solver : {"auto", "superlu", "superlu_full", "ldl"}
            The stage solver (:data:`cellnet.numerics.integrate.VERTEX_SOLVERS`, the rule
            :func:`cellnet.numerics.integrate.vertex_stage_solver`): ``"auto"`` eliminates
            the diagonal ``(V, L)`` block with fixed osmolytes (``"superlu"``) and
            factorises the whole stage matrix with conserved ones (``"superlu_full"``, whose
            ``(V, L)`` block is not diagonal); ``"superlu"`` falls back to the whole matrix
            at a step whose diagonal has no safe pivot. ``"ldl"`` (fixed osmolytes): the
            reduced matrix's symmetric saddle-point part by an ``L D L^T`` ordered and
            analysed once per topology, the wall-length dependence of the water flux by
            iterative refinement (the same results as ``"superlu"`` to round-off).
            ``stats["linear_solver"]`` names what ran, ``stats["refinement_solves"]``
            counts the refinement's extra solves.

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
                                  first_step, fixed_step, callbacks, solver)
        compile_seconds = 0.0 if _warm else _warm_up()
        return _Run(self, run, compile_seconds).integrate()

    def _run_arguments(self, t_span, strain0, t_eval, rtol, atol, max_steps, first_step,
                       fixed_step, callbacks, solver="auto"):
        """The checked arguments of :meth:`simulate` (errors name the argument)."""
        t0, t1 = validation.time_span(t_span)
        strain = validation.per_item("strain0", strain0, self.complex.n_walls, None,
                                     lower=-1.0, strict=True)
        rtol, atol = validation.tolerances(rtol, atol, np.mean(self.volume))
        solver = vertex_stage_solver(solver, self.osmolytes == "conserved")
        callbacks = tuple(() if callbacks is None else callbacks)
        for i, cb in enumerate(callbacks):
            if not callable(cb):
                raise ValueError(f"callbacks: item {i} is not callable ({cb!r})")
        return SimpleNamespace(
            t0=t0, t1=t1, t_eval=validation.output_times(t_eval, t0, t1), strain=strain,
            rtol=rtol, atol=atol, solver=solver,
            max_steps=validation.integer("max_steps", max_steps, minimum=1),
            callbacks=callbacks,
            fixed_step=None if fixed_step is None else validation.positive("fixed_step",
                                                                           fixed_step),
            first_step=None if first_step is None else validation.positive("first_step",
                                                                           first_step))
