"""The network model of Lockhart cells (:doc:`/theory/network`): parameters, validation, runs.

Cell ``i`` has volume ``V_i``, grown volume ``G_i``, stretch ``a_i = V_i/G_i``, strain
``eps_i = a_i - 1``, turgor ``p_i = E_i eps_i`` and water potential ``psi_i = p_i - pi_i``:

- growth ``dG_i/dt = G_i g(a_i)``, ``g = (eps - eps*)_+ / tau`` (``growth="linear"``) or
  ``g = (a^2 - a*^2)_+ / (2 tau)`` (``growth="green"``), exact ramp;
- water ``dV_i/dt = sum_j kappa_ij A_ij (psi_j - psi_i) + k_i V_i (psi*_i - psi_i)
  + kappa^e_i A^e_i (psi^e_i - psi_i)``;
- osmotic pressure fixed per cell (``osmolytes="fixed"``) or ``pi_i = n_i/V_i`` with the
  osmolyte amount ``n_i`` conserved (``osmolytes="conserved"``);
- optional division on chains: a cell whose grown volume reaches twice its birth value splits
  into two equal daughters (volume, grown volume and osmolytes halved), keeping the mean
  cell length constant in steady growth.

Units: any consistent set (reference: um, s, MPa). Volumes in length^dim (2D cells have unit
thickness), pressures and ``E`` in pressure, ``tau`` in time, ``kappa`` in
length/(time pressure) (per unit wall area), ``k`` in 1/(time pressure).
"""
from __future__ import annotations

import functools
import os
import time
import warnings
from dataclasses import dataclass

import numpy as np

from .numerics import loop as K
from .numerics import integrate
from .numerics import trackers
from .numerics import validation
from .numerics.files import padded_rows
from .numerics.results import RunResult
from .numerics.errors import ConservationWarning, IntegrationError
from .numerics.validation import per_item as _as_values
from .tissues.network import CellNetwork

GROWTH_LAWS = ("linear", "green")
OSMOLYTE_MODES = ("fixed", "conserved")


def _is_chain(network: CellNetwork) -> bool:
    """True for an open chain whose wall ``b`` joins cells ``b`` and ``b + 1``."""
    n = network.n_cells
    if network.dim != 1 or network.periodic or network.n_walls != n - 1:
        return False
    e = network.edges
    return bool(np.all(e[:, 0] == np.arange(n - 1)) and np.all(e[:, 1] == np.arange(1, n)))


@dataclass
class TissueResult(RunResult):
    """Trajectory of a :meth:`Tissue.simulate` run (time-first arrays).

    Attributes
    ----------
    t : ndarray (n_t,)
        Output times (time).
    volume, grown_volume, pressure, water_potential, osmotic_pressure : ndarray (n_t, n_cells)
        Cell volumes, grown volumes (volume), turgor, water potential and osmotic pressure
        (pressure). With division the cell count changes: these are then lists of
        ``(n_cells(t),)`` arrays, and ``n_cells`` gives the count at each output time.
    n_cells : ndarray (n_t,) of int
    stats : dict
        ``steps``, ``rejected_steps``, ``linear_solves``, ``rhs_evaluations``,
        ``jacobian_evaluations``, ``divisions``, ``exchanged_volume`` (water taken up from
        the outside, volume), ``water_balance_error`` (relative to
        ``water_balance_scale``, the initial total volume plus the absolute exchanged
        volume; the formula in ``water_balance_definition``), ``method``,
        ``linear_solver``, ``compile_seconds``, ``run_seconds``.
    success : bool
    message : str
    """

    t: np.ndarray
    volume: object
    grown_volume: object
    pressure: object
    water_potential: object
    osmotic_pressure: object
    n_cells: np.ndarray

    @property
    def strain(self):
        """Elastic strain ``V/G - 1`` (same layout as ``volume``)."""
        if isinstance(self.volume, list):
            return [v / g - 1.0 for v, g in zip(self.volume, self.grown_volume)]
        return self.volume / self.grown_volume - 1.0


@dataclass
class SteadyState:
    """Elastic steady state of :meth:`Tissue.steady_state` (arrays of shape ``(n_cells,)``)."""

    volume: np.ndarray
    pressure: np.ndarray
    water_potential: np.ndarray
    newton_iterations: int
    residual: float


def _warm_up(chain: bool) -> float:
    """Compile (or load from the numba cache) the kernels once per process; return seconds
    (:func:`cellnet.numerics.loop.warm_up_network`, shared with the field)."""
    return K.warm_up_network(chain)


class Tissue:
    """A network of Lockhart cells exchanging water (see :doc:`/theory/network`).

    Parameters
    ----------
    network : CellNetwork
        Geometry: cell volumes (the initial grown volumes), positions, walls.
    E : float, (n,) array or callable
        Elastic modulus (pressure), ``> 0``. Callables take cell positions ``(n, dim)`` and
        return ``(n,)`` (the same holds for every per-cell parameter).
    tau : float, array or callable
        Wall synthesis time (time), ``> 0``; ``inf`` switches growth off.
    eps_star : float, array or callable
        Strain threshold of growth (-), ``>= 0``.
    kappa : float, (m,) array or callable
        Wall conductance per unit wall area for the whole cell-to-cell path
        (length/(time pressure)), ``>= 0``, one value per wall; a callable receives the wall
        midpoints ``(m, dim)``.
    membrane_kappa : float, (n,) array or callable, optional
        Per-cell membrane conductance; when given, each wall's ``kappa_ij`` is the series
        value ``1/(1/kappa_i + 1/kappa_j)`` and ``kappa`` must be left at its default.
    k : float, array or callable
        Bulk (vascular) exchange rate (1/(time pressure)), ``>= 0``.
    psi_star : float, array or callable
        Water potential of the bulk source (pressure).
    pi : float, array or callable
        Osmotic pressure (pressure), ``>= 0``; with ``osmolytes="conserved"`` the initial one.
    kappa_outer : float, array or callable
        Conductance per unit area of the outer walls (``network.outer_area``) to the outside
        (length/(time pressure)), ``>= 0``.
    psi_outer : float, array or callable
        Water potential outside the outer walls (pressure).
    growth : {"linear", "green"}
        Growth law.
    osmolytes : {"fixed", "conserved"}
        Osmotic pressure fixed per cell, or ``n_i / V_i`` with ``n_i`` conserved.
    division : bool
        Cell division (chains only).
    """

    def __init__(self, network, *, E=1.0, tau=1.0, eps_star=0.0, kappa=1.0, k=0.0,
                 psi_star=0.0, pi=0.0, growth="linear", membrane_kappa=None,
                 kappa_outer=0.0, psi_outer=0.0, osmolytes="fixed", division=False):
        if not isinstance(network, CellNetwork):
            raise ValueError(f"network: expected a CellNetwork, got {type(network).__name__}")
        if not (isinstance(growth, str) and growth in GROWTH_LAWS):
            raise ValueError(f"growth: expected one of {GROWTH_LAWS}, got {growth!r}")
        if not (isinstance(osmolytes, str) and osmolytes in OSMOLYTE_MODES):
            raise ValueError(f"osmolytes: expected one of {OSMOLYTE_MODES}, got {osmolytes!r}")
        division = validation.boolean("division", division)
        self.network = network
        self.growth = growth
        self.osmolytes = osmolytes
        self.is_chain = _is_chain(network)
        if division and not self.is_chain:
            raise ValueError("division: implemented for open chains only")
        self.division = bool(division)
        n, pos = network.n_cells, network.position
        self.E = _as_values("E", E, n, pos, lower=0.0, strict=True)
        self.tau = _as_values("tau", tau, n, pos, lower=0.0, strict=True, allow_inf=True)
        self.eps_star = _as_values("eps_star", eps_star, n, pos, lower=0.0)
        self.k = _as_values("k", k, n, pos, lower=0.0)
        self.psi_star = _as_values("psi_star", psi_star, n, pos)
        self.pi = _as_values("pi", pi, n, pos, lower=0.0, strict=(osmolytes == "conserved"))
        self.kappa_outer = _as_values("kappa_outer", kappa_outer, n, pos, lower=0.0)
        self.psi_outer = _as_values("psi_outer", psi_outer, n, pos)
        m = network.n_walls
        if membrane_kappa is not None:
            if not (np.isscalar(kappa) and kappa == 1.0):
                raise ValueError("membrane_kappa: give either kappa (per wall) or "
                                 "membrane_kappa (per cell, in series), not both")
            kc = _as_values("membrane_kappa", membrane_kappa, n, pos, lower=0.0, strict=True)
            i, j = network.edges[:, 0], network.edges[:, 1]
            self.kappa = 1.0 / (1.0 / kc[i] + 1.0 / kc[j])
        else:
            mid = pos[network.edges[:, 0]] + 0.5 * network.bond_vectors()
            self.kappa = _as_values("kappa", kappa, m, mid, lower=0.0)
        self.conductance = self.kappa * network.wall_area

    # -- model arrays -------------------------------------------------------------------
    @property
    def has_exchange(self) -> bool:
        """True when water can enter or leave the network."""
        return bool(np.any(self.k > 0) or np.any(self.kappa_outer * self.network.outer_area > 0))

    def _parameter_array(self, osmolyte_amount):
        P = np.empty((K.N_PARAMS, self.network.n_cells))
        P[K.P_E] = self.E
        P[K.P_INV_TAU] = 1.0 / self.tau
        P[K.P_EPS_STAR] = self.eps_star
        P[K.P_K] = self.k
        P[K.P_PSI_STAR] = self.psi_star
        P[K.P_CE] = self.kappa_outer * self.network.outer_area
        P[K.P_PSI_E] = self.psi_outer
        P[K.P_OSM] = osmolyte_amount if self.osmolytes == "conserved" else self.pi
        return P

    def _initial_state(self, strain0):
        n = self.network.n_cells
        strain = _as_values("strain0", strain0, n, self.network.position, lower=-1.0,
                            strict=True)
        G = np.array(self.network.volume, dtype=float)
        V = G * (1.0 + strain)
        return V, G

    # -- runs -----------------------------------------------------------------------------
    def simulate(self, t_span, *, strain0=0.0, t_eval=None, rtol=1e-6, atol=None,
                 max_steps=10**6, first_step=None, fixed_step=None,
                 check_conservation=True, checkpoint=None, checkpoint_steps=100,
                 restart=None, on_checkpoint=None, callbacks=None, solver="auto"):
        """Integrate the network with the adaptive Rodas4 scheme.

        Parameters
        ----------
        t_span : (float, float)
            Start and end time (time).
        strain0 : float or (n,) array
            Initial elastic strain; the initial grown volume is ``network.volume``.
        t_eval : array, optional
            Sorted output times inside ``t_span``; default 101 uniform times.
        rtol, atol : float
            Relative and absolute (volume) tolerances of the local error, max norm over cells.
            ``atol`` defaults to ``1e-3 rtol`` times the mean cell volume.
        max_steps : int
            Accepted steps allowed (over all restarts).
        first_step : float, optional
            First step size (time); default Hairer's estimate.
        fixed_step : float, optional
            Take steps of exactly this size (time) without error control (convergence
            studies); the last step is shortened to hit ``t_span[1]``.
        checkpoint : str or os.PathLike, optional
            Write a restart checkpoint (HDF5, atomically replaced) to this file every
            ``checkpoint_steps`` accepted steps (a :class:`cellnet.numerics.trackers.CheckpointTracker`
            added to ``callbacks``).
        checkpoint_steps : int
            Accepted steps between checkpoints.
        restart : str or os.PathLike, optional
            Continue from a checkpoint written by a run of this tissue with the same
            arguments; the continued run reproduces the uninterrupted one bit for bit.
        on_checkpoint : callable, optional
            Called with the checkpoint path after each checkpoint is written.
        check_conservation : bool
            Warn (:class:`ConservationWarning`) if the final water balance is off by more than
            ``1e-9`` relative.
        callbacks : sequence of callable, optional
            Trackers (:mod:`cellnet.numerics.trackers`), each called as ``cb(t, state)`` at every output
            time (``state``: ``kind = "output"``, ``volume``, ``grown_volume``, ``steps``)
            and at pauses of the loop every ``steps`` accepted steps (the smallest ``steps``
            attribute among them; ``kind = "pause"``, also ``checkpoint``, a function
            returning the restart record). Pauses change no result bit.
        solver : {"auto", "ldl", "amg", "superlu", "amg_python"}
            The stage solver (:data:`cellnet.numerics.integrate.NETWORK_SOLVERS`).
            ``"auto"``: the tridiagonal (Thomas) solve on a chain, otherwise the rule of
            :func:`cellnet.numerics.integrate.stage_solver`. A name forces that solver, a
            chain then running as a general network (not with ``division``):
            ``"ldl"`` the sparse LDL^T, ``"amg"`` AMG-preconditioned CG (both in the
            compiled loop), ``"superlu"`` and ``"amg_python"`` the former Python-loop
            references. ``stats["linear_solver"]`` names the one that ran.

        Returns
        -------
        TissueResult

        Raises
        ------
        IntegrationError
            On a step-size collapse or too many steps, with ``.partial`` the result so far;
            also when a callback raises (chained to its exception), ``.partial`` the result
            up to the last output time it was called at.
        """
        run = self._checked_run(t_span, strain0, t_eval, rtol, atol, max_steps, first_step,
                                fixed_step, check_conservation, checkpoint, checkpoint_steps,
                                restart, on_checkpoint, callbacks, solver)
        self._set_up(run)
        status, failure = self._integrate(run)
        result = self._finish(run, status, failure)
        balance = result.stats["water_balance_error"]
        if run.check_conservation and not abs(balance) <= 1e-9:  # a NaN balance warns too
            warnings.warn(f"water balance violated: relative error {balance:.3e} "
                          f"(volume change vs exchanged water) at t={run.t1}",
                          ConservationWarning, stacklevel=2)
        return result

    def _checked_run(self, t_span, strain0, t_eval, rtol, atol, max_steps, first_step,
                     fixed_step, check_conservation, checkpoint, checkpoint_steps, restart,
                     on_checkpoint, callbacks, solver="auto"):
        """The arguments of :meth:`simulate`, checked (in their order) before any work, and
        the initial volumes: a :class:`_Run` not yet set up."""
        t0, t1 = validation.time_span(t_span)
        t_eval = validation.output_times(t_eval, t0, t1)
        V, G = self._initial_state(strain0)
        rtol, atol = validation.tolerances(rtol, atol, np.mean(G))
        max_steps = validation.integer("max_steps", max_steps, minimum=1)
        first_step = validation.optional_positive("first_step", first_step)
        fixed_step = validation.optional_positive("fixed_step", fixed_step)
        checkpoint_steps = validation.integer("checkpoint_steps", checkpoint_steps, minimum=1)
        check_conservation = validation.boolean("check_conservation", check_conservation)
        solver = integrate.checked_solver(solver)
        if self.division and solver != "auto":
            raise ValueError(f"solver: a dividing chain runs the tridiagonal solve; "
                             f"solver={solver!r} needs division=False")
        if on_checkpoint is not None and not callable(on_checkpoint):
            raise ValueError(f"on_checkpoint: expected a callable, got {on_checkpoint!r}")
        if restart is not None and not os.path.isfile(restart):
            raise ValueError(f"restart: no such checkpoint file {os.fspath(restart)!r}")
        callbacks = trackers.checked_callbacks(callbacks)
        if checkpoint is not None:
            callbacks.append(trackers.CheckpointTracker(checkpoint, checkpoint_steps,
                                                        on_checkpoint))
        return _Run(t0=t0, t1=t1, t_eval=t_eval, strain0=strain0, V=V, G=G, rtol=rtol,
                    atol=atol, max_steps=max_steps, first_step=first_step,
                    fixed_step=fixed_step, check_conservation=check_conservation,
                    restart=restart, callbacks=callbacks, solver=solver,
                    chain=self.is_chain and solver == "auto")

    def _set_up(self, run):
        """Compile the kernels, then the run's parameter array, first step, step floor and
        stepper state, or those of the checkpoint it restarts from; starts the run clock."""
        run.P = self._parameter_array(self.pi * run.V)  # conserved osmolytes: pi0 V0
        run.cond = np.ascontiguousarray(self.conductance)
        run.osm_conserved = self.osmolytes == "conserved"
        run.green = self.growth == "green"
        run.compile_seconds = _warm_up(run.chain)
        run.start = time.perf_counter()
        run.edges = np.ascontiguousarray(self.network.edges)
        run.h0 = self._first_step(run)
        run.state = integrate.StepperState(run.t0, run.h0, 0, np.zeros(6))
        # a requested tiny step is no collapse
        run.h_min = min(1e-13 * max(run.t1 - run.t0, abs(run.t1)), 0.5 * run.h0)
        run.total0 = float(run.V.sum())
        run.rows = []  # one (V, G, osmolyte row, E row) per output time written so far
        run.solver_name = "tridiagonal (compiled Thomas)" if run.chain else ""
        run.divisions = 0
        run.birth = run.G.copy()
        run.fingerprint = self._fingerprint(run.t0, run.t1, run.t_eval, run.rtol, run.atol,
                                            run.fixed_step, run.strain0)
        if run.restart is not None:
            (run.V, run.G, run.P, run.cond, run.birth, run.state, run.rows, run.divisions,
             run.total0) = _load_restart(run.restart, run.fingerprint)

    def _first_step(self, run):
        """The first step: ``fixed_step``, else ``first_step``, else Hairer's estimate from
        the initial right-hand side."""
        V, G = run.V, run.G
        fV, fG, psi = np.empty_like(V), np.empty_like(V), np.empty_like(V)
        if run.chain:  # a chain run loads the chain kernels only
            K.chain_rhs(V, G, run.cond, run.P, run.osm_conserved, run.green, fV, fG, psi)
        else:
            K.network_rhs(V, G, run.edges, run.cond, run.P, run.osm_conserved, run.green,
                          fV, fG, psi)
        if run.first_step is None:
            h0 = integrate.initial_step(V, G, fV, fG, run.rtol, run.atol, run.t1 - run.t0)
        else:
            h0 = run.first_step
        if run.fixed_step is not None:
            h0 = run.fixed_step
        return h0

    def _integrate(self, run):
        """Integrate segment after segment up to ``t1``: a segment ends at the end, at a
        failure, at a division (the chain's cells split, the next segment goes on) or at a
        pause (the callbacks are called). ``(status, failure)``, ``failure`` the
        ``(exception, rows kept)`` of a callback that raised, or None."""
        while True:
            every = trackers.pause_steps(run.callbacks)  # a progress tracker adapts its steps
            state = run.state
            first = state.i_out
            sub_t = run.t_eval[first:]  # the kernel fills rows for the outputs still to come
            out_V = np.empty((sub_t.size, run.V.size))
            out_G = np.empty((sub_t.size, run.V.size))
            local = integrate.StepperState(state.t, state.h, 0, state.counters)
            status = self._segment(run, sub_t, out_V, out_G, local, every)
            state.t, state.h, state.i_out = local.t, local.h, first + local.i_out
            # views, no copies: out_V/out_G are fresh per segment and P is replaced (not
            # modified) by a division, so the rows stay valid at no extra memory per output
            osm_row, E_row = run.P[K.P_OSM], run.P[K.P_E]
            run.rows.extend((out_V[r], out_G[r], osm_row, E_row) for r in range(local.i_out))
            failure = _notify_outputs(run.callbacks, run.t_eval, first, out_V, out_G,
                                      local.i_out, state)
            if failure is None and status == K.STATUS_CHECKPOINT:
                failure = _pause(run)
            if failure is not None:
                return status, failure
            if status == K.STATUS_DIVISION:
                run.V, run.G, run.P, run.cond, run.birth, n_div = _divide_chain(
                    run.V, run.G, run.P, run.cond, run.birth, run.osm_conserved)
                run.divisions += n_div
                continue
            if status != K.STATUS_CHECKPOINT:
                return status, None

    def _segment(self, run, sub_t, out_V, out_G, local, every):
        """One call of the compiled loop (chain or network) from ``local``; its status."""
        remaining = int(run.max_steps - run.state.counters[0])
        if run.chain:
            return integrate.run_chain(
                run.V, run.G, run.cond, run.P, run.osm_conserved, run.green, run.t1, local,
                rtol=run.rtol, atol=run.atol, h_min=run.h_min, t_eval=sub_t, out_V=out_V,
                out_G=out_G, birth_G=run.birth, divide=self.division, max_steps=remaining,
                fixed_step=run.fixed_step or 0.0, checkpoint_steps=every)
        status = integrate.run_network(
            run.V, run.G, run.edges, run.cond, run.P, run.osm_conserved, run.green, run.t1,
            local, rtol=run.rtol, atol=run.atol, h_min=run.h_min, t_eval=sub_t, out_V=out_V,
            out_G=out_G, max_steps=remaining, fixed_step=run.fixed_step or 0.0,
            checkpoint_steps=every, dim=self.network.dim, solver=run.solver)
        run.solver_name = local.linear_solver
        return status

    def _finish(self, run, status, failure):
        """The result of a run that ended with ``status``, with its statistics and water
        balance; IntegrationError (``.partial`` the result) for a callback that raised or
        a numerical failure."""
        state = run.state
        run_seconds = time.perf_counter() - run.start
        stats, exchanged = K.loop_stats(state.counters)
        with np.errstate(over="ignore", invalid="ignore"):
            balance, balance_scale = integrate.water_balance(run.total0, float(run.V.sum()),
                                                             exchanged)
        if status == K.STATUS_DONE and not np.isfinite(balance):
            status = K.STATUS_NOT_FINITE  # e.g. the total volume overflows
        stats.update(newton_iterations=0,  # Rosenbrock: linearly implicit, no Newton
                     exchanged_volume=exchanged, water_balance_error=balance,
                     water_balance_scale=balance_scale,
                     water_balance_definition=integrate.WATER_BALANCE_DEFINITION,
                     divisions=run.divisions, method="Rodas4",
                     linear_solver=run.solver_name, compile_seconds=run.compile_seconds,
                     run_seconds=run_seconds, rtol=run.rtol, atol=run.atol)
        if failure is not None:
            exc, kept = failure
            result = self._assemble(run.t_eval, run.rows[:kept], stats)
            raise trackers.stopped(exc, result.t[-1] if kept else state.t, result) from exc
        result = self._assemble(run.t_eval, run.rows, stats)
        stopped = None if status == K.STATUS_DONE else (
            f"integration stopped at t={state.t:.6g}: {_stop_reason(run, status)}")
        return K.finish_run(result, stopped, outputs=dict(volume=result.volume,
                                                          grown_volume=result.grown_volume))

    def _assemble(self, t_eval, rows, stats):
        """Turn the output rows into a result (ragged lists when cells divided)."""
        Vs = [r[0] for r in rows]
        Gs = [r[1] for r in rows]
        pis = [r[2] / r[0] if self.osmolytes == "conserved" else r[2] for r in rows]
        p = [r[3] * (r[0] / r[1] - 1.0) for r in rows]
        psi = [pp - pi for pp, pi in zip(p, pis)]
        n_cells = np.array([v.size for v in Vs], dtype=np.int64)
        t = t_eval[:len(Vs)]
        if not (self.division or len(set(n_cells.tolist())) > 1):
            n = self.network.n_cells

            def stack(arrays):
                return np.array(arrays).reshape(len(arrays), n)

            Vs, Gs, p, psi, pis = map(stack, (Vs, Gs, p, psi, pis))
        return TissueResult(t=t, volume=Vs, grown_volume=Gs, pressure=p, water_potential=psi,
                            osmotic_pressure=pis, n_cells=n_cells, stats=stats)

    def _fingerprint(self, t0, t1, t_eval, rtol, atol, fixed_step, strain0):
        """A digest of everything that determines a run, to refuse a mismatched restart."""
        import hashlib

        h = hashlib.sha256()
        for arr in (self.E, self.tau, self.eps_star, self.k, self.psi_star, self.pi,
                    self.kappa_outer, self.psi_outer, self.conductance, self.network.volume,
                    np.asarray(strain0, dtype=float), t_eval,
                    np.array([t0, t1, rtol, atol, fixed_step or 0.0])):
            h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
        h.update(f"{self.growth}|{self.osmolytes}|{self.division}".encode())
        return h.hexdigest()


    # -- steady state ---------------------------------------------------------------------
    def steady_state(self, *, grown_volume=None, tol=1e-12, max_iterations=50):
        """Elastic steady state (grown volumes fixed) by Newton's method on ``dV/dt = 0``.

        Parameters
        ----------
        grown_volume : (n,) array, optional
            Fixed grown volumes (volume); default ``network.volume``.
        tol : float
            Convergence threshold on the Newton update, relative to the volumes, ``> 0``.
        max_iterations : int
            Newton iterations allowed, ``>= 1``.

        Returns
        -------
        SteadyState

        Notes
        -----
        With only outer-wall exchange, fixed osmotic pressure and the linear pressure law the
        problem is linear and one Newton step is exact. A closed network has a continuum of
        elastic equilibria (any volume distribution with uniform ``psi``), so an exchange
        with the outside is required.
        """
        import scipy.sparse as sp
        import scipy.sparse.linalg as spla

        tol = validation.positive("tol", tol)
        max_iterations = validation.integer("max_iterations", max_iterations, minimum=1)
        if not self.has_exchange:
            raise ValueError("steady_state: needs exchange with the outside (k > 0 or "
                             "kappa_outer > 0 on some outer wall); a closed network has no "
                             "unique elastic equilibrium")
        n = self.network.n_cells
        G = (np.array(self.network.volume, dtype=float) if grown_volume is None else
             _as_values("grown_volume", grown_volume, n, self.network.position, lower=0.0,
                        strict=True))
        osm = self.pi * G  # conserved osmolytes: amounts set at the unstrained volume
        P = self._parameter_array(osm)
        P[K.P_INV_TAU] = 0.0  # purely elastic: no growth
        osm_conserved = self.osmolytes == "conserved"
        edges = np.ascontiguousarray(self.network.edges)
        cond = np.ascontiguousarray(self.conductance)
        lap = self.network.laplacian(cond)
        V = G.copy()
        fV, fG, psi = np.empty(n), np.empty(n), np.empty(n)
        jac = np.empty((K.N_NJ, n))
        for it in range(1, max_iterations + 1):
            K.network_rhs(V, G, edges, cond, P, osm_conserved, False, fV, fG, psi)
            K.jacobian_diagonals(V, G, P, osm_conserved, False, jac)
            J = (lap @ sp.diags(jac[K.NJ_WV]) + sp.diags(jac[K.NJ_DV])).tocsc()
            dV = spla.spsolve(J, -fV)
            step = 1.0
            while np.any(V + step * dV <= 0):  # keep volumes positive
                step *= 0.5
                if step < 1e-12:
                    raise IntegrationError(f"steady_state: Newton step at iteration {it} "
                                           "drives a volume to zero")
            V = V + step * dV
            if np.max(np.abs(step * dV) / V) < tol:
                break
        else:
            raise IntegrationError(f"steady_state: Newton did not converge in "
                                   f"{max_iterations} iterations (last relative update "
                                   f"{np.max(np.abs(dV) / V):.3e})")
        K.network_rhs(V, G, edges, cond, P, osm_conserved, False, fV, fG, psi)
        p = self.E * (V / G - 1.0)
        return SteadyState(volume=V, pressure=p, water_potential=psi.copy(),
                           newton_iterations=it,
                           residual=float(np.max(np.abs(fV))))


@dataclass
class _Run:
    """One :meth:`Tissue.simulate` run: its checked arguments and initial volumes, then (from
    ``Tissue._set_up``) the arrays and stepper state that the segments advance."""

    t0: float
    t1: float
    t_eval: np.ndarray
    strain0: object
    V: np.ndarray
    G: np.ndarray
    rtol: float
    atol: float
    max_steps: int
    first_step: object
    fixed_step: object
    check_conservation: bool
    restart: object
    callbacks: list
    solver: str = "auto"
    chain: bool = False
    P: np.ndarray = None
    cond: np.ndarray = None
    edges: np.ndarray = None
    osm_conserved: bool = False
    green: bool = False
    birth: np.ndarray = None
    state: object = None
    rows: list = None
    divisions: int = 0
    total0: float = 0.0
    h0: float = 0.0
    h_min: float = 0.0
    fingerprint: str = ""
    solver_name: str = ""
    compile_seconds: float = 0.0
    start: float = 0.0


def _pause(run):
    """Call the callbacks at a pause of the loop (with the restart record of this moment);
    ``(exception, rows kept)`` of a callback that raised, or None."""
    record = functools.partial(_restart_record, run.fingerprint, run.V, run.G, run.P,
                               run.cond, run.birth, run.state, run.rows, run.divisions,
                               run.total0)
    exc = trackers.notify(run.callbacks, run.state.t,
                          _pause_state(run.V, run.G, run.state, record))
    return None if exc is None else (exc, len(run.rows))


def _stop_reason(run, status):
    """Why a run stopped with a failure ``status``, and what to do about it."""
    reason = {K.STATUS_STEP_COLLAPSE: f"step size collapsed below {run.h_min:.3g}",
              K.STATUS_MAX_STEPS: f"max_steps={run.max_steps} reached",
              K.STATUS_NOT_FINITE: "the state left the finite floats (exchange "
              "flux, water ledger or total volume overflowed); the last good state "
              "is kept"}[status]
    span = run.t1 - run.t0
    if status == K.STATUS_NOT_FINITE:
        return reason
    if span > 1e12 * run.h0:
        # not a stiff transient: a span that double-precision steps cannot cross
        # (the step floor is capped at half the first step)
        return reason + (f"; t_span is {span:.3g}, {span / run.h0:.3g} times the first step "
                         f"{run.h0:.3g}: too long to integrate (the volumes would also leave "
                         "the floating-point range long before); shorten t_span")
    return reason + "; " + _diagnose(run.V, run.G, run.P, run.osm_conserved)


def _notify_outputs(callbacks, t_eval, first, out_V, out_G, n_new, state):
    """Call the callbacks at the ``n_new`` output times of a segment that starts at output
    ``first``; ``(exception, rows kept)`` of a callback that raised, or None."""
    if not callbacks:
        return None
    steps = int(state.counters[0])
    for r in range(n_new):
        exc = trackers.notify(callbacks, float(t_eval[first + r]),
                              {"kind": "output", "volume": out_V[r], "grown_volume": out_G[r],
                               "steps": steps})
        if exc is not None:
            return exc, first + r + 1
    return None


def _pause_state(V, G, state, record):
    """The ``state`` of a pause: current arrays, accepted steps, the restart record."""
    return {"kind": "pause", "volume": V, "grown_volume": G,
            "steps": int(state.counters[0]), "checkpoint": record}


def _restart_record(fingerprint, V, G, P, cond, birth, state, rows, divisions, total0):
    """Everything :func:`_load_restart` needs to continue a run exactly where it stopped:
    ``(arrays, attributes)`` for :func:`cellnet.numerics.trackers.save_checkpoint`."""
    arrays = dict(V=V, G=G, P=P, cond=cond, birth=birth, counters=state.counters,
                  n_rows=np.array([r[0].size for r in rows], dtype=np.int64))
    for k, name in enumerate(("rows_V", "rows_G", "rows_osm", "rows_E")):
        arrays[name] = padded_rows([r[k] for r in rows]) if rows else np.zeros((0, V.size))
    attrs = dict(fingerprint=fingerprint, t=state.t, h=state.h, i_out=state.i_out,
                 divisions=divisions, total0=total0)
    return arrays, attrs


def _load_restart(path, fingerprint):
    try:
        arrays, attrs = trackers.load_checkpoint(path)
        attrs["fingerprint"], arrays["counters"]
    except (OSError, KeyError) as exc:  # not HDF5, or HDF5 without a checkpoint's contents
        raise ValueError(f"restart: {os.fspath(path)!r} is not a cellnet checkpoint "
                         f"({type(exc).__name__}: {exc})") from exc
    if attrs["fingerprint"] != fingerprint:
        raise ValueError(f"restart: {path} was written by a run with other parameters or "
                         "arguments; it cannot be continued by this one")
    state = integrate.StepperState(attrs["t"], attrs["h"], attrs["i_out"],
                                   arrays["counters"].copy())
    rows = [tuple(arrays[name][r, :m] for name in ("rows_V", "rows_G", "rows_osm", "rows_E"))
            for r, m in enumerate(arrays["n_rows"])]  # views of the loaded arrays
    return (arrays["V"].copy(), arrays["G"].copy(), np.ascontiguousarray(arrays["P"]),
            arrays["cond"].copy(), arrays["birth"].copy(), state, rows, attrs["divisions"],
            attrs["total0"])


def _diagnose(V, G, P, osm_conserved):
    """Say what the state looks like where a run stopped (for the error message)."""
    stretch = V / G
    i = int(np.argmin(stretch))
    if stretch[i] < 0.05:
        return (f"cell {i} is driven towards zero volume (V/G = {stretch[i]:.3g}): the "
                "water potential it is pulled to lies below what its walls can reach "
                "(p >= -E in the linear law)")
    psi = np.empty_like(V)
    K.water_potential(V, G, P, osm_conserved, psi)
    j = int(np.argmax(np.abs(psi)))
    return (f"smallest stretch V/G = {stretch[i]:.4g} at cell {i}, largest |psi| = "
            f"{abs(psi[j]):.3g} at cell {j} (a stiff transient or a kink in the growth ramp "
            "that the error control cannot pass)")


def _divide_chain(V, G, P, cond, birth, osm_conserved):
    """Split every chain cell whose grown volume reached twice its birth value.

    Daughters share volume, grown volume and (conserved) osmolytes equally and inherit the
    mother's intensive parameters. The new wall between them gets the mean conductance of the
    mother's walls. An end cell's outer conductance stays with the daughter at that end; an
    interior cell's (lateral) outer conductance is shared equally.
    """
    idx = np.flatnonzero(G >= 2.0 * birth)
    n = V.size
    reps = np.ones(n, dtype=np.int64)
    reps[idx] = 2
    share = np.repeat(1.0 / reps, reps)
    V2 = np.repeat(V, reps) * share
    G2 = np.repeat(G, reps) * share
    birth2 = np.where(share < 1.0, G2, np.repeat(birth, reps))
    P2 = np.repeat(P, reps, axis=1)
    if osm_conserved:
        P2[K.P_OSM] *= share
    first = np.cumsum(reps) - reps  # index of each mother's first daughter
    for i in idx:
        ce = P[K.P_CE, i]
        if n == 1 or 0 < i < n - 1:
            P2[K.P_CE, first[i]:first[i] + 2] = 0.5 * ce
        elif i == 0:
            P2[K.P_CE, first[i] + 1] = 0.0
        else:
            P2[K.P_CE, first[i]] = 0.0
    new_cond = []
    for i in range(n):
        if reps[i] == 2:
            neighbours = [cond[b] for b in (i - 1, i) if 0 <= b < n - 1]
            new_cond.append(np.mean(neighbours) if neighbours else 1.0)
        if i < n - 1:
            new_cond.append(cond[i])
    return (V2, G2, np.ascontiguousarray(P2), np.asarray(new_cond, dtype=float), birth2,
            int(idx.size))
