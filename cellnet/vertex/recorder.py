"""The outputs of a vertex run, recorded at the output times on the equilibrium manifold."""

from __future__ import annotations

import numpy as np

from cellnet.numerics import loop as RK
from cellnet.tissue import IntegrationError

from . import _kernels as VK
from .result import LossOfStability, VertexResult
from .stepper import _newton


class _Recorder:
    """Output rows (Newton-polished onto the equilibrium manifold) and the callbacks."""

    def __init__(self, model, asm, t_eval, fixed_step=0.0):
        self.t_eval = t_eval
        self.fixed_step = float(fixed_step or 0.0)  # outputs inside fixed steps are clipped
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
            # volumes and rest lengths stay physical (RK.bounded_output)
            RK.bounded_output(y0[a.oV:], y1[a.oV:], t0, t1, t, out, self.fixed_step)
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
