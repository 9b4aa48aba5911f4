"""One run of :meth:`cellnet.vertex.VertexTissue.simulate`: the initial equilibrium, the
stepper between output times, division, and the outputs."""

from __future__ import annotations

import time

import numpy as np

from cellnet.numerics import loop as RK
from cellnet.tissue import IntegrationError

from .assembly import _SingularJacobian
from .division import _divide_cells
from .recorder import _Recorder
from .result import LossOfStability
from .stepper import _diagnose, _instability, _newton, _pressure_guess, _Rodas


_SOLVER_NAMES = dict(
    superlu="sparse LU (SuperLU) of the stage matrix, (V, L) eliminated with fixed "
            "osmolytes, METIS ordering once per topology",
    superlu_full="sparse LU (SuperLU) of the whole stage matrix, METIS ordering once per "
                 "topology",
    ldl="LDL^T of the stage matrix's symmetric saddle-point part ((V, L) eliminated, "
        "rigid motions as an augmented Lagrangian, METIS ordering and analysis once per "
        "topology), iterative refinement for the rest; SuperLU where a pivot is too small")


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
                             solve_seconds=0.0, refinement_solves=0)
        self.rec = _Recorder(model, asm, run.t_eval, run.fixed_step)
        self._initial_equilibrium(asm, y)
        self.division = model.division
        self.model, self.asm, self.y0 = model, asm, y
        self.stepper = _Rodas(asm, y, rtol=run.rtol, atol=run.atol, counters=self.counters,
                              solver=run.solver)
        self.total0 = float(y[asm.oV:asm.oV + nc].sum())
        self.birth = V0.copy()
        self.ledger = dict(exchanged=0.0, step_residual=0.0)  # segments before divisions
        self.extra = dict(
            compile_seconds=compile_seconds,
            method="Rodas4 (index-1 DAE, singular mass matrix)",
            linear_solver=_SOLVER_NAMES[self.stepper.solver],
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
                              counters=self.counters, solver=self.run.solver)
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
        result = rec.result(counters, self.extra, success=True,
                            message="reached the end of t_span")
        from cellnet.numerics.integrate import unphysical_output

        bad = unphysical_output(result.t, volume=result.volume,
                                rest_length=result.rest_length)
        if bad is not None:  # never reported as a success (the outputs stay positive)
            result.success = False
            result.message = f"the output left the physical domain: {bad}"
            raise IntegrationError(result.message, partial=result)
        return result
