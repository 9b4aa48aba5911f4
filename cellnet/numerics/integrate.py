"""The implicit adaptive time stepper shared by every cellnet model.

One method: Rodas4 (Hairer & Wanner, *Solving ODEs II*, Sec. IV.7), a 6-stage, order-4,
L-stable, stiffly accurate Rosenbrock method with an embedded order-3 error estimate. It is
linearly implicit (one factorisation per step, six solves, no Newton iteration), keeps the
linear water invariant to round-off, and handles ``L_h/l`` from 0.01 (non-stiff) to 1000
(hydraulic rate ``10^6`` times the growth rate).

The stage systems ``(diag(s) - L) x = b`` (see :mod:`cellnet.numerics._kernels`) are solved

- on chains by an O(n) tridiagonal (Thomas) solve;
- on any other network by a sparse LDL^T whose fill-reducing ordering (METIS nested
  dissection) and symbolic analysis are done once per topology, and whose numeric
  factorisation is redone each step (:mod:`cellnet.numerics._ldl`);
- or, where that is estimated to cost more per step (:func:`stage_solver`: large 3D
  networks and meshes, lattices whose factor fills in), by conjugate gradients
  preconditioned by a compiled V-cycle of smoothed-aggregation algebraic multigrid whose
  hierarchy pyamg builds (:mod:`cellnet.numerics._amg`), solved only as far as the error
  control needs (:data:`AMG_SOLVE_FRACTION`).

The chain, the LDL^T network and the AMG network run the same compiled time loop,
:func:`cellnet.numerics._kernels.rodas_integrate`, each with its own stage solver; the former per-step
SuperLU factorisation and the former pyamg-preconditioned scipy CG, kept as benchmark
references, run a Python loop around compiled kernels. :func:`stage_solver` is the one place
the choice is made, from each candidate's cost per step estimated on what the symbolic
analysis knows (:class:`StageCosts`); ``simulate(solver=...)`` overrides it per call.

Both return the same status codes; the caller (``Tissue.simulate``) handles division and
reporting.
"""
from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import _amg
from . import _kernels as K
from . import _ldl
from ._ldl import IndefiniteLDL  # noqa: F401  (the vertex model's stage factorisation)

#: Stage solvers of a general network (and of a field's mesh, the same matrix): both run in
#: the compiled loop, a sparse LDL^T whose nested-dissection ordering and symbolic analysis
#: are done once per topology and whose numeric factorisation is redone every step
#: (:mod:`cellnet.numerics._ldl`), or CG preconditioned by a compiled smoothed-aggregation
#: V-cycle (:mod:`cellnet.numerics._amg`). :func:`stage_solver` picks the one whose cost per
#: step, estimated from the counts below, is lower (:class:`StageCosts`). Seconds per unit
#: of work, fitted (relative least squares, within 13 % on every matrix) on the stage
#: matrices of periodic square lattices and 2D Voronoi tissues (10^4 and 10^5 cells), a cubic
#: lattice and a 3D Voronoi tissue (10^4), P1 fields on a 25^3 box and a 317^2 square (one
#: process, best of three, ``benchmarks/bench_network.py --only rule``):
#:
#: - the supernodal factorisation: ``COST_FACTOR_FLOP`` per flop ``sum_j c_j^2`` (``c_j``
#:   the nonzeros of column ``j`` of ``L``) plus ``COST_FACTOR_ENTRY`` per nonzero of ``L``
#:   (the scatter and the small blocks' overhead); the up-looking kernel (thin factors)
#:   ``COST_UPLOOKING_FLOP`` per flop;
#: - one solve (forward and backward): ``COST_SOLVE_ENTRY`` per nonzero of ``L`` (1.7-9.7
#:   ns measured, the larger values at 10^5 cells, out of cache);
#: - one CG iteration (a V-cycle with symmetric Gauss-Seidel, a product, the vector
#:   updates): ``COST_AMG_ENTRY`` per nonzero of all levels (28-57 ns measured: a cubic
#:   lattice 0.63x the fit, a 2D Voronoi tissue of 10^5 cells 1.3x), ``AMG_COMPLEXITY``
#:   times those of the fine level before the hierarchy is built (measured 1.15-1.50);
#: - one pyamg hierarchy build: ``COST_AMG_SETUP_ENTRY`` per nonzero of the fine level,
#:   ``AMG_SETUPS_PER_STEP`` builds per step (two per run of ~30 steps at the drift limit 10).
COST_FACTOR_FLOP = 2.3e-10
COST_FACTOR_ENTRY = 5.3e-8
COST_UPLOOKING_FLOP = 2.2e-9
COST_SOLVE_ENTRY = 4e-9
COST_AMG_ENTRY = 4.0e-8
COST_AMG_SETUP_ENTRY = 1.8e-6
AMG_COMPLEXITY = 1.3
AMG_SETUPS_PER_STEP = 0.07
#: CG iterations per stage solve: what AMG costs depends on the problem class (2.6 per solve
#: measured on P1 tetrahedra with anisotropic K, 2.7 on cubic lattices, 4.5-6.1 on 3D
#: Voronoi tissues, up to 14 in one solve on stiff anisotropic fields). When the direct
#: solver is cheaper than AMG at the low end of this range, or dearer than AMG at its high
#: end, the choice is made from the counts alone; in between, one probe step of the AMG path
#: measures the iterations on this problem (:func:`amg_probe`: the hierarchy it builds is
#: kept for the run).
AMG_ITERATIONS = (2.0, 12.0)
#: A run's mean CG iterations per solve over the probe step's (the probe is a step at the
#: start, where the transient is fastest): 0.65 on a cubic lattice of 4 913 cells, 0.77 on a
#: 17^3 field, 0.67 on a periodic square lattice of 10^5 cells (probe 4.0/3.0/3.83, runs
#: 2.61/2.30/2.56, one tau at rtol 1e-6).
PROBE_RUN_RATIO = 0.7
#: The stage solvers a model's ``simulate(solver=...)`` can name: ``"auto"`` applies the rule
#: of :func:`stage_solver`; ``"ldl"`` (compiled loop, sparse LDL^T) and ``"amg"`` (compiled
#: loop, AMG-preconditioned CG) force a path; ``"superlu"`` (the former per-step SuperLU
#: factorisation with a fresh MMD ordering) and ``"amg_python"`` (the former
#: pyamg-preconditioned scipy CG to 1e-12), both in the Python loop, are the benchmarks'
#: references.
NETWORK_SOLVERS = ("auto", "ldl", "amg", "superlu", "amg_python")
#: AMG-preconditioned CG (compiled, :func:`cellnet.numerics._kernels.network_amg_stage`): each stage
#: solve stops when the error it leaves in every cell's stage increment is below this fraction
#: of the error control's unit ``atol + rtol |y|`` (a bound through the residual, see
#: :func:`cellnet.numerics._kernels.network_amg_setup`). The Rodas4 combination and its error estimate
#: mix the six stages with coefficients whose sum of magnitudes times gamma is ~40, so a
#: fraction of 1e-3 leaves each step's solution and error estimate within ~4 % of the
#: tolerance: below what the controller can see (a step is accepted at err <= 1). Measured on
#: a 3D Voronoi tissue of 10^4 cells, one tau at rtol 1e-6 against the direct solver's run
#: (max relative volume error against rtol 1e-9: direct 4.7556e-8): fraction 1e-4 gives
#: 4.7555e-8 with 5.18 CG iterations per solve, 1e-3 gives 4.7517e-8 with 4.54, 1e-2 gives
#: 4.795e-8 (+0.8 %) with 3.89, the same 35 steps each; 1e-3 keeps the error that of the
#: direct solver to 0.1 % of itself. ``benchmarks/bench_network.py`` (workprecision) checks it
#: at every rtol. Each decade tighter costs ~0.6 CG iterations per solve.
AMG_SOLVE_FRACTION = 1e-3
#: CG iterations after which a stage solve counts as failed (typically 3-10 are needed); the
#: run then raises :class:`LinearSolveError`, naming the time.
AMG_MAXITER = 200
#: The AMG hierarchy is rebuilt (pyamg) when the stage matrix's diagonal shift has drifted by
#: more than this factor (``sum(s)`` against the one it was built for): its coarse levels
#: follow the shift exactly when it changes by a common factor, so only the prolongators
#: (smoothed for the old shift) age. Measured on a 3D Voronoi tissue of 10^4 cells, one tau
#: at rtol 1e-6 (38 tried steps, 228 solves): drift 2 rebuilt 14 times for 1294 CG
#: iterations, 10 five times for 1317, 1000 twice for 1918 (at most 38 in one solve).
AMG_REBUILD_DRIFT = 10.0


class LinearSolveError(RuntimeError):
    """A stage solve of the iterative (AMG-CG) path did not converge."""


#: The stage solvers of the vertex model (``VertexTissue.simulate(solver=...)``):
#: ``"superlu"`` factorises the stage matrix with its diagonal ``(V, L)`` block eliminated
#: (fixed osmolytes only), ``"superlu_full"`` the whole matrix; ``"ldl"`` (fixed osmolytes)
#: the same reduced matrix in the structure it has: an :class:`IndefiniteLDL` of its
#: symmetric saddle-point part, ordered and analysed once per topology, the unsymmetric rest
#: by iterative refinement (``cellnet.vertex.assembly._SymmetricStage``; SuperLU at a step
#: where a pivot is too small).
VERTEX_SOLVERS = ("auto", "superlu", "superlu_full", "ldl")


def vertex_stage_solver(solver, conserved):
    """The vertex model's branch of the rule: the solver a vertex tissue runs with.

    Its candidates differ only in what is factorised. With fixed osmolytes the ``(V, L)``
    block of the stage matrix is diagonal and is eliminated before the factorisation: 40 %
    fewer unknowns and less fill per unknown, so its cost per step is below the whole
    matrix's on every tissue (measured side by side: ``bench_network.py --only rule``);
    with conserved osmolytes that block is not diagonal and only the whole matrix is a
    candidate. No iterative candidate: the stage system is a saddle point (see
    ``bench_vertex.py --only structure``).
    """
    checked_solver(solver, VERTEX_SOLVERS)
    if solver in ("superlu", "ldl") and conserved:
        raise ValueError(f"solver: {solver!r} eliminates the (V, L) block, which is not "
                         "diagonal with conserved osmolytes; use 'auto' or 'superlu_full'")
    if solver != "auto":
        return solver
    return "superlu_full" if conserved else "superlu"


def checked_solver(solver, choices=NETWORK_SOLVERS):
    """``solver`` if it is one of ``choices``, else a ValueError naming the parameter."""
    if not isinstance(solver, str) or solver not in choices:
        raise ValueError(f"solver: expected one of {choices}, got {solver!r}")
    return solver


@dataclass
class StageCosts:
    """What the symbolic analysis knows of a network's stage matrix, and the cost per step
    of each stage solver estimated from it (seconds, on the fitted constants ``COST_*``).

    Attributes
    ----------
    n, nnz_A : int
        Unknowns, and nonzeros of the stage matrix ``diag(s) - L`` (both triangles).
    nnz_L, flops : float
        Nonzeros of the Cholesky factor (diagonal included) and ``sum_j c_j^2``, from the
        column counts of :func:`cellnet.numerics._ldl.factor_counts`.
    perm : (n,) int64 array
        The fill-reducing order those counts are for (:class:`cellnet.numerics._ldl.StageMatrix`
        takes it).
    """

    n: int
    nnz_A: int
    nnz_L: float
    flops: float
    perm: np.ndarray

    @property
    def fill(self):
        """Nonzeros of the factor per unknown."""
        return self.nnz_L / max(self.n, 1)

    def direct(self):
        """One numeric factorisation and six solves (s)."""
        if self.fill >= _ldl.SUPERNODAL_MIN_FILL:
            factor = COST_FACTOR_FLOP * self.flops + COST_FACTOR_ENTRY * self.nnz_L
        else:
            factor = COST_UPLOOKING_FLOP * self.flops
        return factor + K.RODAS_STAGES * COST_SOLVE_ENTRY * self.nnz_L

    def amg(self, iterations, complexity=AMG_COMPLEXITY):
        """Six CG solves of ``iterations`` each and the share of a hierarchy build (s), with
        the hierarchy's operator ``complexity`` when it is known."""
        per_iteration = COST_AMG_ENTRY * complexity * self.nnz_A
        return (K.RODAS_STAGES * iterations * per_iteration
                + AMG_SETUPS_PER_STEP * COST_AMG_SETUP_ENTRY * self.nnz_A)

    def crossover(self, complexity=AMG_COMPLEXITY):
        """CG iterations per solve at which the two paths cost the same."""
        per = K.RODAS_STAGES * COST_AMG_ENTRY * complexity * self.nnz_A
        return (self.direct() - AMG_SETUPS_PER_STEP * COST_AMG_SETUP_ENTRY * self.nnz_A) / per


_COSTS = {}  # the last topology's StageCosts, keyed like _ANALYSED


def stage_costs(edges, cond, n):
    """The :class:`StageCosts` of a topology (ordering and column counts, once per topology)."""
    key = _topology_key(edges, cond, n)
    costs = _COSTS.get(key)
    if costs is None:
        _COSTS.clear()
        perm, counts = _ldl.factor_counts(edges, cond, n)
        c = counts.astype(np.float64) - 1.0
        costs = StageCosts(int(n), int(n + 2 * np.asarray(edges).shape[0]),
                           float(counts.sum()), float(np.dot(c, c)), perm)
        _COSTS[key] = costs
    return costs


def stage_solver(costs, solver="auto", probe=None):
    """The stage solver a network (or a field's mesh) runs with: the one place the choice is made.

    Parameters
    ----------
    costs : StageCosts
        What the symbolic analysis knows (:func:`stage_costs`).
    solver : str
        The caller's (``simulate(solver=...)``, one of :data:`NETWORK_SOLVERS`); any name
        but ``"auto"`` is returned as it is.
    probe : callable, optional
        ``probe() -> (CG iterations per solve, operator complexity)`` of the AMG path on
        this problem (:func:`amg_probe`), called only when the counts alone cannot decide
        (see :data:`AMG_ITERATIONS`); without it the middle of the range is assumed.

    Returns
    -------
    choice : str
        ``"ldl"`` or ``"amg"`` with ``"auto"`` (else ``solver``).
    reason : str
        The estimates the choice rests on (empty for a forced solver).
    """
    checked_solver(solver)
    if solver != "auto":
        return solver, ""
    low, high = AMG_ITERATIONS
    direct = costs.direct()
    complexity = AMG_COMPLEXITY
    if direct <= costs.amg(low):
        iterations, how = low, "at least"
    elif direct >= costs.amg(high):
        iterations, how = high, "at most"
    elif probe is not None:
        (iterations, complexity), how = probe(), "probed"
    else:
        iterations, how = 0.5 * (low + high), "assumed"
    amg = costs.amg(iterations, complexity)
    choice = "ldl" if direct <= amg else "amg"
    reason = (f"rule: direct {1e3 * direct:.3g} ms per step against AMG {1e3 * amg:.3g} ms "
              f"at {iterations:.3g} CG iterations per solve ({how}; equal at "
              f"{costs.crossover(complexity):.3g})")
    return choice, reason


def unphysical_output(t, where="cell", **arrays):
    """The first output that leaves the physics, or None: a message naming the quantity, its
    value, the ``where`` (cell, node) and the time of the first value among ``arrays`` (each a
    ``(n_t, n)`` array or a list of rows of varying length, one per output time ``t``) that
    is not positive and finite. A run whose outputs this finds has failed (issue 23 S5: a
    volume below zero was once reported as success)."""
    for k, tk in enumerate(np.asarray(t, dtype=float)):
        for name, rows in arrays.items():
            row = np.asarray(rows[k], dtype=float)
            bad = ~(np.isfinite(row) & (row > 0.0))
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                return f"{name} = {row[i]:.4g} in {where} {i} at t = {tk:.6g}"
    return None


def water_balance(total0, total1, exchanged):
    """The relative water-balance error of a run and the volume it is relative to.

    ``error = (total1 - total0 - exchanged) / scale`` with ``scale = total0 + |exchanged|``:
    the water initially present plus the net water exchanged with the outside, i.e. what
    actually moved, so that a run whose volume grows by orders of magnitude is not judged
    by the round-off of its final volume against its initial one. Returns
    ``(error, scale)``; ``error`` is NaN when any input is not finite (the caller fails).
    """
    scale = abs(total0) + abs(exchanged)
    if not (np.isfinite(total0) and np.isfinite(total1) and np.isfinite(exchanged)
            and scale > 0):
        return float("nan"), float(scale)
    return float((total1 - total0 - exchanged) / scale), float(scale)


#: Stated in ``stats['water_balance_definition']``.
WATER_BALANCE_DEFINITION = ("(final total volume - initial total volume - exchanged volume) "
                            "/ (initial total volume + |exchanged volume|)")

COUNTER_NAMES = ("steps", "rejected_steps", "linear_solves", "rhs_evaluations",
                 "jacobian_evaluations")


@dataclass
class StepperState:
    """Mutable state of one integration, passed between restarts (divisions).

    Attributes
    ----------
    t : float
        Current time.
    h : float
        Next step size to try (time).
    i_out : int
        Index of the next output time in ``t_eval``.
    counters : ndarray (6,)
        Steps, rejected steps, linear solves, rhs evaluations, Jacobian evaluations and the
        water exchanged with the outside (volume), accumulated over restarts.
    linear_solver : str
        Set by :func:`run_network`: the stage solver of its last segment.
    """

    t: float
    h: float
    i_out: int
    counters: np.ndarray
    linear_solver: str = ""


def initial_step(V, G, fV, fG, rtol, atol, span):
    """Hairer's starting step ``0.01 ||y|| / ||f||`` in the scaled max norm, capped by the span."""
    scale_V = atol + rtol * np.abs(V)
    scale_G = atol + rtol * np.abs(G)
    d0 = max(np.max(np.abs(V) / scale_V), np.max(np.abs(G) / scale_G))
    d1 = max(np.max(np.abs(fV) / scale_V), np.max(np.abs(fG) / scale_G))
    if d1 <= 1e-300:
        return 0.1 * span
    return float(min(0.1 * span, 0.01 * d0 / d1))


def run_chain(V, G, cond, P, osm_conserved, green, t_end, state, *, rtol, atol, h_min,
              t_eval, out_V, out_G, birth_G, divide, max_steps, fixed_step=0.0,
              checkpoint_steps=0):
    """Advance a chain with the compiled loop; see :func:`cellnet.numerics._kernels.chain_integrate`."""
    status, t, h, i_out = K.chain_integrate(
        V, G, cond, P, osm_conserved, green, state.t, t_end, state.h, rtol, atol, h_min,
        t_eval, state.i_out, out_V, out_G, birth_G, divide, max_steps, state.counters,
        K.RODAS_A, K.RODAS_C, K.RODAS_M, K.RODAS_GAMMA, float(fixed_step),
        int(checkpoint_steps))
    state.t, state.h, state.i_out = t, h, i_out
    return status


class _SparseStageSolver:
    """Factorise and solve ``(diag(s) - L) x = b`` on a general network.

    The former paths, kept as the benchmarks' references: SuperLU with a fresh MMD ordering
    every step, or (``use_amg``) pyamg's hierarchy as the preconditioner of scipy's CG to
    1e-12. ``name`` says which ran.
    """

    def __init__(self, edges, cond, n, dim=2, use_amg=False):
        self.n = n
        i, j = edges[:, 0], edges[:, 1]
        lap = sp.coo_matrix((np.concatenate([cond, cond]), (np.concatenate([i, j]),
                                                            np.concatenate([j, i]))),
                            shape=(n, n)).tocsr()
        lap = lap - sp.diags(np.asarray(lap.sum(axis=1)).ravel())
        self.laplacian = lap.tocsr()            # L, rows sum to 0
        base = (-lap + sp.eye(n)).tocsc()       # pattern of diag(s) - L with a full diagonal
        base.sort_indices()
        self._base = base
        self._neg_lap_diag = -lap.diagonal()
        self._diag_pos = self._locate_diagonal(base)
        self.use_amg = bool(use_amg)
        self.lu_fill = None  # nonzeros of L + U per cell, once factorised
        self._solve = None
        self._amg = None
        self._amg_scale = 1.0
        self.amg_setups = 0

    @staticmethod
    def _locate_diagonal(m):
        pos = np.empty(m.shape[0], dtype=np.int64)
        for col in range(m.shape[0]):
            rows = m.indices[m.indptr[col]:m.indptr[col + 1]]
            pos[col] = m.indptr[col] + np.searchsorted(rows, col)
        return pos

    def factor(self, s):
        """Prepare the solve of ``(diag(s) - L) x = b`` for the current step."""
        mat = self._base.copy()
        mat.data[self._diag_pos] = self._neg_lap_diag + s
        if self.use_amg:
            csr = mat.tocsr()
            # The AMG hierarchy is only a preconditioner: CG still solves each system to
            # 1e-12, so a hierarchy built for a nearby matrix is reused until the diagonal
            # shift (which follows 1/h) has changed by more than a factor of 2.
            scale = float(np.median(s))
            if self._amg is None or abs(np.log(scale / self._amg_scale)) > np.log(2.0):
                import pyamg

                ml = pyamg.smoothed_aggregation_solver(csr, symmetry="symmetric")
                self._amg = ml.aspreconditioner(cycle="V")
                self._amg_scale = scale
                self.amg_setups += 1
            precond = self._amg

            def solve(b):
                x, info = spla.cg(csr, b, rtol=1e-12, atol=0.0, M=precond, maxiter=500)
                if info != 0:
                    raise RuntimeError(f"AMG-preconditioned CG did not converge (info={info})")
                return x

            self._solve = solve
        else:
            lu = spla.splu(mat, permc_spec="MMD_AT_PLUS_A")
            self._solve = lu.solve
            self.lu_fill = (lu.L.nnz + lu.U.nnz) / self.n

    def solve(self, b):
        return self._solve(b)

    @property
    def name(self):
        """The linear solver, for ``stats['linear_solver']``."""
        return "CG + smoothed-aggregation AMG (pyamg)" if self.use_amg else "sparse LU (SuperLU)"


_ANALYSED = {}  # the last topology's StageMatrix, keyed by a digest of its walls


def stage_matrix(edges, cond, n, perm=None):
    """The ordered and analysed stage matrix of a topology (:class:`cellnet.numerics._ldl.StageMatrix`).

    Computed once per topology: a run continued after a checkpoint, or a second run on the
    same network, reuses the last one (the key is a digest of ``edges`` and ``cond``).
    ``perm``: the fill-reducing order when it is known already (:class:`StageCosts`).
    """
    key = _topology_key(edges, cond, n)
    matrix = _ANALYSED.get(key)
    if matrix is None:
        _ANALYSED.clear()
        matrix = _ldl.StageMatrix(edges, cond, n, perm=perm)
        _ANALYSED[key] = matrix
    return matrix


_HIERARCHY = {}  # the last topology's AMG hierarchy, keyed like _ANALYSED


def _topology_key(edges, cond, n):
    digest = hashlib.blake2b(np.ascontiguousarray(edges).tobytes(), digest_size=16)
    digest.update(np.ascontiguousarray(cond, dtype=np.float64).tobytes())
    return (int(n), digest.hexdigest())


def amg_hierarchy(edges, cond, n, s=None):
    """The cached AMG hierarchy of a topology (:class:`cellnet.numerics._amg.Hierarchy`), or a new one.

    With ``s`` (the diagonal shift of the step to come) a new hierarchy is built for it and
    replaces the cached one; without, the cached one is returned (None if there is none for
    this topology). Like :func:`stage_matrix`, one topology is kept: a run continued after a
    pause (progress tracker, checkpoint) reuses the hierarchy of the run before it.
    """
    key = _topology_key(edges, cond, n)
    if s is None:
        return _HIERARCHY.get(key)
    _HIERARCHY.clear()
    hier = _amg.Hierarchy(edges, cond, n, s)
    _AMG_STATS["setups"] += 1
    _HIERARCHY[key] = hier
    return hier


def _shift_for(V, G, P, osm_conserved, green, h):
    """The diagonal shift ``s`` of a step of size ``h`` from the state ``V, G`` (positive)."""
    jac = np.empty((K.N_NJ, V.size))
    coef = np.empty((K.N_NCF, V.size))
    K.jacobian_diagonals(V, G, P, osm_conserved, green, jac)
    K.stage_coefficients(jac, 1.0 / (h * K.RODAS_GAMMA), coef)
    s = coef[K.NCF_S]
    good = s > 0
    return np.where(good, s, np.median(s[good]) if good.any() else 1.0)


def _run_network_amg(V, G, edges, cond, P, osm_conserved, green, t_end, state, *, rtol, atol,
                     h_min, t_eval, out_V, out_G, max_steps, fixed_step=0.0,
                     checkpoint_steps=0):
    """The compiled Rodas4 loop with AMG-preconditioned CG (:func:`K.network_amg_integrate`).

    The hierarchy (:func:`amg_hierarchy`) is reused from the previous call on the same
    topology; when the loop reports that it has drifted (``STATUS_AMG_REBUILD``) it is
    rebuilt for the refused step's shift and the loop resumes from the returned state. A
    stage solve that does not converge raises :class:`LinearSolveError`.
    """
    n = V.size
    edges = np.ascontiguousarray(edges, dtype=np.int64)
    hier = amg_hierarchy(edges, cond, n)
    if hier is None:
        hier = amg_hierarchy(edges, cond, n, _shift_for(V, G, P, osm_conserved, green,
                                                        state.h))
    coef = np.empty((K.N_NCF, n))
    info = np.zeros(4, dtype=np.int64)
    finfo = np.zeros(5)
    i_out = state.i_out
    steps0 = int(state.counters[K.C_STEPS])
    while True:
        info[0] = K.AMG_OK
        finfo[4] = hier.s_ref_sum
        status, t, h, i_out = K.network_amg_integrate(
            V, G, edges, cond, P, osm_conserved, green, state.t, t_end, state.h, rtol, atol,
            h_min, t_eval, i_out, out_V, out_G,
            max_steps - (int(state.counters[K.C_STEPS]) - steps0), state.counters, K.RODAS_A,
            K.RODAS_C, K.RODAS_M, K.RODAS_GAMMA, float(fixed_step), int(checkpoint_steps),
            coef, AMG_SOLVE_FRACTION, AMG_MAXITER, AMG_REBUILD_DRIFT, info, finfo,
            *hier.arrays)
        state.t, state.h = t, h
        if status == K.STATUS_SOLVE_FAILED:
            raise LinearSolveError(
                f"AMG-preconditioned CG did not converge in {AMG_MAXITER} iterations in the "
                f"step from t={t:.6g} (h={h * 4.0:.3g}): the stage matrix is too ill "
                f"conditioned for the iterative solver (force the direct one with "
                f"simulate(..., solver='ldl'))")
        if status != K.STATUS_AMG_REBUILD:
            break
        hier = amg_hierarchy(edges, cond, n, coef[K.NCF_S].copy())
    state.i_out = i_out
    _AMG_STATS["iterations"] += int(info[1])
    _AMG_STATS["solves"] += int(info[2])
    _AMG_STATS["max_iterations"] = max(_AMG_STATS["max_iterations"], int(info[3]))
    state.linear_solver = (f"CG + smoothed-aggregation AMG (pyamg): compiled V-cycle, "
                           f"{hier.levels} levels, operator complexity {hier.complexity:.2f}")
    return status


def amg_probe(V, G, edges, cond, P, osm_conserved, green, h, *, rtol, atol, h_build=None):
    """CG iterations per stage solve of the AMG path on this problem: one probe step.

    Builds the hierarchy for the shift of a step of size ``h_build`` (default ``h``) from
    ``(V, G)`` (:func:`amg_hierarchy`: it stays cached for the run that may follow) and
    takes one fixed step of size ``h`` of the compiled AMG loop on copies of the state, the
    six stage solves to the run's own stopping rule. Returns the mean iterations per solve
    expected of a run (the probe's times :data:`PROBE_RUN_RATIO`; ``AMG_MAXITER`` when a
    solve fails or the step is refused: the iterative path is then no candidate) and the
    hierarchy's operator complexity. ``h_build`` is kept within half the drift limit of
    ``h`` (:data:`AMG_REBUILD_DRIFT`), so that the probe step is not refused for drift.
    """
    n = V.size
    edges = np.ascontiguousarray(edges, dtype=np.int64)
    h_build = h if h_build is None else min(h, max(h_build, 2.0 * h / AMG_REBUILD_DRIFT))
    hier = amg_hierarchy(edges, cond, n, _shift_for(V, G, P, osm_conserved, green, h_build))
    info = np.zeros(4, dtype=np.int64)
    finfo = np.zeros(5)
    finfo[4] = hier.s_ref_sum
    empty = np.empty((0, n))
    status, t, _, _ = K.network_amg_integrate(
        V.copy(), G.copy(), edges, cond, P, osm_conserved, green, 0.0, h, h, rtol, atol,
        0.0, np.empty(0), 0, empty, empty.copy(), 1, np.zeros(K.N_COUNTERS), K.RODAS_A,
        K.RODAS_C, K.RODAS_M, K.RODAS_GAMMA, float(h), 0, np.empty((K.N_NCF, n)),
        AMG_SOLVE_FRACTION, AMG_MAXITER, AMG_REBUILD_DRIFT, info, finfo, *hier.arrays)
    if status != K.STATUS_DONE or info[2] < K.RODAS_STAGES or t < h:
        return float(AMG_MAXITER), hier.complexity
    return PROBE_RUN_RATIO * float(info[1]) / float(info[2]), hier.complexity


#: Probe steps are this share of the span still to run (at least the next step): a run of
#: one tau at rtol 1e-6 takes 25-40 steps, and CG needs more iterations on longer steps.
PROBE_SPAN = 1.0 / 30.0

_CHOICES = {}  # the rule's choice for the last topology: (solver, reason), keyed like _ANALYSED


#: Totals of the AMG path since the last reset (benchmarks read them): hierarchy setups,
#: CG iterations, stage solves and the most iterations of one solve.
_AMG_STATS = dict(setups=0, iterations=0, solves=0, max_iterations=0)


def run_network(V, G, edges, cond, P, osm_conserved, green, t_end, state, *, rtol, atol,
                h_min, t_eval, out_V, out_G, max_steps, solver="auto", fixed_step=0.0,
                checkpoint_steps=0, dim=2):
    """Advance a general network with the Rodas4 loop.

    The stage solver is chosen by :func:`stage_solver` from ``solver`` (one of
    :data:`NETWORK_SOLVERS`; ``"auto"`` the rule, ``dim`` the network's dimension): the
    sparse LDL^T of :func:`stage_matrix` and AMG-preconditioned CG run the whole loop
    compiled (:func:`cellnet.numerics._kernels.network_integrate`,
    :func:`cellnet.numerics._kernels.network_amg_integrate`); the ``"superlu"`` and
    ``"amg_python"`` references run in :func:`_run_network_python`. With ``"auto"`` the
    rule is applied once per topology, at the first call (its probe, if any, from that
    call's state), and kept like the analysis: a run paused by trackers keeps its solver.
    Returns a ``STATUS_*`` code and updates ``V, G`` and ``state`` in place;
    ``state.linear_solver`` names the solver that ran (and the rule's estimates).
    """
    n = V.size
    run = dict(rtol=rtol, atol=atol, h_min=h_min, t_eval=t_eval, out_V=out_V, out_G=out_G,
               max_steps=max_steps, fixed_step=fixed_step, checkpoint_steps=checkpoint_steps)
    choice, reason = stage_solver(None, solver) if solver != "auto" else (None, "")
    costs = None
    if choice is None:  # the rule, once per topology (a paused run keeps its solver)
        key = _topology_key(edges, cond, n)
        if key not in _CHOICES:
            costs = stage_costs(edges, cond, n)
            span = t_end - state.t
            h_probe = min(span, max(state.h, PROBE_SPAN * span))
            # the hierarchy for the first step (moved towards the probe's only as far as
            # the drift limit needs): the run starts on the hierarchy it would build itself
            probe = functools.partial(amg_probe, V, G, edges, cond, P, osm_conserved, green,
                                      h_probe, rtol=rtol, atol=atol, h_build=state.h)
            _CHOICES.clear()
            _CHOICES[key] = stage_solver(costs, "auto", probe)
        choice, reason = _CHOICES[key]
        costs = _COSTS.get(key)
    if choice == "amg":
        status = _run_network_amg(V, G, edges, cond, P, osm_conserved, green, t_end, state,
                                  **run)
        if reason:
            state.linear_solver += f"; {reason}"
        return status
    if choice in ("superlu", "amg_python"):
        reference = _SparseStageSolver(edges, cond, n, dim, use_amg=choice == "amg_python")
        return _run_network_python(V, G, edges, cond, P, osm_conserved, green, t_end, state,
                                   solver=reference, **run)
    matrix = stage_matrix(edges, cond, n, None if costs is None else costs.perm)
    pivot = np.full(1, -1, dtype=np.int64)
    status, t, h, i_out = K.network_integrate(
        V, G, np.ascontiguousarray(edges, dtype=np.int64), cond, P, osm_conserved, green,
        state.t, t_end, state.h, rtol, atol, h_min, t_eval, state.i_out, out_V, out_G,
        max_steps, state.counters, K.RODAS_A, K.RODAS_C, K.RODAS_M, K.RODAS_GAMMA,
        float(fixed_step), int(checkpoint_steps), *matrix.arrays, pivot)
    state.t, state.h, state.i_out = t, h, i_out
    state.linear_solver = (f"sparse LU, symmetric (LDL^T: nested dissection once, numeric "
                           f"refactorisation each step; fill {matrix.fill:.0f} per cell)"
                           + (f"; {reason}" if reason else ""))
    return status


def _run_network_python(V, G, edges, cond, P, osm_conserved, green, t_end, state, *, rtol, atol,
                h_min, t_eval, out_V, out_G, max_steps, solver=None, fixed_step=0.0,
                checkpoint_steps=0, dim=2):
    """The Rodas4 loop in Python around compiled kernels, for the AMG and SuperLU solvers.

    Mirrors :func:`cellnet.numerics._kernels.rodas_integrate` step for step with a
    :class:`_SparseStageSolver` (AMG-preconditioned CG, or the former per-step SuperLU
    factorisation kept as the benchmarks' reference). Returns a ``STATUS_*`` code and updates
    ``V, G`` and ``state`` in place; ``state.linear_solver`` names the solver that ran.
    """
    n = V.size
    A, C, M, gamma = K.RODAS_A, K.RODAS_C, K.RODAS_M, K.RODAS_GAMMA
    ns = M.size
    solver = solver or _SparseStageSolver(edges, cond, n, dim)
    lap = solver.laplacian
    KV = np.empty((ns, n))
    KG = np.empty((ns, n))
    fV0, fG0, psi = np.empty(n), np.empty(n), np.empty(n)
    RV, RG = np.empty(n), np.empty(n)
    Q, b = np.empty(n), np.empty(n)
    jac = np.empty((K.N_NJ, n))
    coef = np.empty((K.N_NCF, n))
    V1, G1 = np.empty(n), np.empty(n)
    ex_stage = np.zeros(ns)
    counters = state.counters
    t, h = state.t, state.h

    K.network_rhs(V, G, edges, cond, P, osm_conserved, green, fV0, fG0, psi)
    counters[3] += 1
    while state.i_out < t_eval.size and t_eval[state.i_out] <= t:
        out_V[state.i_out] = V
        out_G[state.i_out] = G
        state.i_out += 1
    last_rejected = False
    steps = 0
    status = K.STATUS_DONE
    while t < t_end:
        if steps >= max_steps:
            status = K.STATUS_MAX_STEPS
            break
        if h < h_min:
            status = K.STATUS_STEP_COLLAPSE
            break
        final = t + h >= t_end
        if final:
            h = t_end - t
        K.jacobian_diagonals(V, G, P, osm_conserved, green, jac)
        counters[4] += 1
        sigma = 1.0 / (h * gamma)
        if not K.stage_coefficients(jac, sigma, coef):
            h *= 0.25
            last_rejected = True
            counters[1] += 1
            continue
        solver.factor(coef[K.NCF_S])
        physical = True
        for s in range(ns):
            if s == 0:
                RV[:] = fV0
                RG[:] = fG0
            else:
                YV = V + A[s, :s] @ KV[:s]
                YG = G + A[s, :s] @ KG[:s]
                if not (np.all(YV > 0.0) and np.all(YG > 0.0)):
                    physical = False
                    break
                ex_stage[s] = K.network_rhs(YV, YG, edges, cond, P, osm_conserved, green,
                                            RV, RG, psi)
                counters[3] += 1
                RV += (C[s, :s] / h) @ KV[:s]
                RG += (C[s, :s] / h) @ KG[:s]
            K.stage_rhs_reduce(jac, coef, RV, RG, Q, b)
            b += lap @ (jac[K.NJ_WG] * Q)
            x = solver.solve(b)
            K.stage_back_substitute(coef, Q, x, KV[s], KG[s])
            counters[2] += 1
        err = 0.0
        if physical:
            physical, err = K.combine_stages(V, G, KV, KG, M, V, G, False, rtol, atol, V1, G1,
                                             True)
        accepted, h_new = K.step_decision(h, err, physical, last_rejected, fixed_step)
        if not accepted:
            h = h_new
            last_rejected = True
            counters[1] += 1
            continue
        t_new = t_end if final else t + h
        dq = K._stage_exchange(jac, KV, KG, ex_stage, fV0, V, G, P, M, C, h, sigma,
                               osm_conserved)
        fV, fG = np.empty(n), np.empty(n)
        ex1 = K.network_rhs(V1, G1, edges, cond, P, osm_conserved, green, fV, fG, psi)
        counters[3] += 1
        if not (np.isfinite(ex1) and np.isfinite(dq + counters[5])):
            status = K.STATUS_NOT_FINITE  # as in the compiled loop: last good state kept
            break
        counters[5] += dq
        while state.i_out < t_eval.size and t_eval[state.i_out] <= t_new:
            K.hermite(t, t_new, V, fV0, V1, fV, t_eval[state.i_out], out_V[state.i_out])
            K.bounded_output(V, V1, t, t_new, t_eval[state.i_out], out_V[state.i_out],
                             fixed_step)
            K.hermite(t, t_new, G, fG0, G1, fG, t_eval[state.i_out], out_G[state.i_out])
            K.monotone_between(G, G1, out_G[state.i_out])
            state.i_out += 1
        V[:] = V1
        G[:] = G1
        fV0, fG0 = fV, fG
        t, h = t_new, h_new
        steps += 1
        counters[0] += 1
        last_rejected = False
        if checkpoint_steps > 0 and int(counters[0]) % checkpoint_steps == 0 and t < t_end:
            status = K.STATUS_CHECKPOINT
            break
    state.t, state.h = t, h
    state.linear_solver = solver.name
    return status
