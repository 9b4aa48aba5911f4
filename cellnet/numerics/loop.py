"""The public face of the compiled Rodas4 loop, for the models that run on it (the network
model, the rod, the field, the stem, the vertex model).

A model describes its cells to the loop as a parameter array ``P`` of shape
``(N_PARAMS, n)`` whose rows are named below (:data:`PARAMETER_ROWS`); :func:`cell_parameters`
builds one by name, so that no model writes into numbered rows itself. A model with rows of
its own appends them after ``N_PARAMS`` (``extra_rows``). The loop, its plug-in contract
(problem types and the overloads of :func:`problem_rhs`, :func:`problem_setup`,
:func:`problem_stage`; the seven rules in :mod:`cellnet.numerics._kernels`), its tableau,
counters and status codes, the network model's own kernels (its right-hand sides and
Jacobian pieces) and the stage matrices' fill-reducing order
(:func:`~cellnet.numerics._ldl.fill_reducing_order`) are re-exported here under their own
names: the private modules are the implementation, this one is what the rest of the project
imports.

:func:`warm_up` compiles (or loads from numba's cache) a kernel family once per process and
says how long it took, the ``compile_seconds`` of every run's statistics; :func:`loop_stats`
and :func:`finish_run` are the end every run on the loop shares (its counters, the check of
its outputs, the error that carries the partial result).
"""
from __future__ import annotations

import time

import numpy as np

from ._kernels import (C_EXCHANGED, C_JACOBIANS, C_REJECTED, C_RHS, C_SOLVES, C_STEPS,
                       FLUSH_TINY, N_COUNTERS, N_NJ, N_PARAMS, NJ_DV, NJ_WV, P_CE, P_E,
                       P_EPS_STAR, P_INV_TAU, P_K, P_OSM, P_PSI_E, P_PSI_STAR, RODAS_A,
                       RODAS_C, RODAS_GAMMA, RODAS_M, RODAS_STAGES, STATUS_CHECKPOINT,
                       STATUS_DIVISION, STATUS_DONE, STATUS_MAX_STEPS, STATUS_NOT_FINITE,
                       STATUS_STEP_COLLAPSE, bounded_output, chain_rhs, combine_stages,
                       growth_rate, hermite, jacobian_diagonals, network_rhs,
                       problem_interrupt, problem_rhs, problem_setup, problem_stage,
                       rodas_integrate, step_decision, stiffly_accurate_tableau,
                       water_potential)
from ._ldl import fill_reducing_order

__all__ = ["PARAMETER_ROWS", "cell_parameters", "warm_up", "warm_up_network", "loop_stats",
           "finish_run",
           "rodas_integrate", "problem_rhs", "problem_setup", "problem_stage",
           "problem_interrupt", "network_rhs", "chain_rhs", "water_potential", "growth_rate",
           "jacobian_diagonals", "step_decision", "combine_stages", "bounded_output",
           "hermite", "stiffly_accurate_tableau", "fill_reducing_order", "N_PARAMS",
           "N_COUNTERS", "N_NJ", "NJ_WV", "NJ_DV", "STATUS_DIVISION",
           "RODAS_A", "RODAS_C", "RODAS_M", "RODAS_GAMMA", "RODAS_STAGES", "FLUSH_TINY",
           "STATUS_DONE", "STATUS_STEP_COLLAPSE", "STATUS_MAX_STEPS", "STATUS_CHECKPOINT",
           "STATUS_NOT_FINITE", "C_STEPS", "C_REJECTED", "C_SOLVES", "C_RHS", "C_JACOBIANS",
           "C_EXCHANGED", "P_E", "P_INV_TAU", "P_EPS_STAR", "P_K", "P_PSI_STAR", "P_CE",
           "P_PSI_E", "P_OSM"]

#: name -> row of the parameter array (units in brackets):
#: ``E`` modulus [pressure], ``inv_tau`` 1/tau [1/time], ``eps_star`` strain threshold [-],
#: ``k`` bulk exchange rate [1/(time pressure)], ``psi_star`` bulk source potential
#: [pressure], ``outer_conductance`` ``kappa_e A_e`` [volume/(time pressure)],
#: ``outer_potential`` outside potential [pressure], ``osmotic`` the osmotic pressure (fixed
#: osmolytes) or the osmolyte amount (conserved)
PARAMETER_ROWS = {"E": P_E, "inv_tau": P_INV_TAU, "eps_star": P_EPS_STAR, "k": P_K,
                  "psi_star": P_PSI_STAR, "outer_conductance": P_CE,
                  "outer_potential": P_PSI_E, "osmotic": P_OSM}


def cell_parameters(n, *, extra_rows=0, empty=False, **rows):
    """The loop's parameter array of ``n`` cells (or nodes), rows given by name.

    Parameters
    ----------
    n : int
        Number of cells.
    extra_rows : int
        Rows of the model's own after the loop's ``N_PARAMS`` (the rod's permeability).
    empty : bool
        Leave the rows not given uninitialised (``numpy.empty``: the caller fills every row)
        instead of zero.
    **rows : float or array (n,)
        Values of the rows of :data:`PARAMETER_ROWS` (``E``, ``inv_tau``, ``eps_star``,
        ``k``, ``psi_star``, ``outer_conductance``, ``outer_potential``, ``osmotic``), each a
        number or one value per cell; the others are zero.

    Returns
    -------
    ndarray (N_PARAMS + extra_rows, n)

    Raises
    ------
    ValueError
        An unknown row name.
    """
    unknown = set(rows) - set(PARAMETER_ROWS)
    if unknown:
        raise ValueError(f"rows: unknown {sorted(unknown)} (the loop's rows: "
                         f"{', '.join(PARAMETER_ROWS)})")
    shape = (N_PARAMS + int(extra_rows), int(n))
    P = np.empty(shape) if empty else np.zeros(shape)
    for name in PARAMETER_ROWS:  # in row order
        if name in rows:
            P[PARAMETER_ROWS[name]] = rows[name]
    return P


_COMPILED = {}


def warm_up(name, compile_once):
    """Run ``compile_once()`` (a small call that compiles, or loads from numba's cache, a
    family of kernels) the first time ``name`` is asked for in this process.

    Returns
    -------
    float
        The seconds it took, 0 when ``name`` was warm already.
    """
    if name in _COMPILED:
        return 0.0
    start = time.perf_counter()
    compile_once()
    _COMPILED[name] = time.perf_counter() - start
    return _COMPILED[name]


def _network_call(chain):
    """One short run of the chain (``chain``) or general network loop: compiles every kernel
    of it (the mode switches are runtime booleans, not types, so all modes share one
    compiled specialisation)."""
    from . import integrate

    V, G = np.array([1.1, 1.05]), np.ones(2)
    P = cell_parameters(2, E=1.0, inv_tau=1.0)
    out = np.empty((1, 2))
    state = integrate.StepperState(0.0, 1e-3, 0, np.zeros(N_COUNTERS))
    if chain:
        integrate.run_chain(V.copy(), G.copy(), np.ones(1), P, False, False, 1e-2, state,
                            rtol=1e-3, atol=1e-6, h_min=1e-14, t_eval=np.array([1e-2]),
                            out_V=out, out_G=out.copy(), birth_G=G.copy(), divide=False,
                            max_steps=100)
    else:
        integrate.run_network(V.copy(), G.copy(), np.array([[0, 1]]), np.ones(1), P, False,
                              False, 1e-2, state, rtol=1e-3, atol=1e-6, h_min=1e-14,
                              t_eval=np.array([1e-2]), out_V=out, out_G=out.copy(),
                              max_steps=100)


def warm_up_network(chain=False):
    """:func:`warm_up` of the network loop (``chain``: the chain loop): the network model
    and the field share it. Returns the seconds it took, 0 when warm."""
    return warm_up("chain" if chain else "network", lambda: _network_call(chain))


def loop_stats(counters):
    """``(stats, exchanged)`` of the loop's counters: the step, rejection, solve, right-hand
    side and Jacobian counts by name (:data:`cellnet.numerics.integrate.COUNTER_NAMES`) and
    the water taken up from the outside (the ledger, a volume)."""
    from .integrate import COUNTER_NAMES

    stats = dict(zip(COUNTER_NAMES, (int(c) for c in counters[:C_EXCHANGED])))
    return stats, float(counters[C_EXCHANGED])


def finish_run(result, stopped=None, *, outputs=None, where="cell"):
    """The end of a run: a result whose outputs left the physical domain, or a run that
    ``stopped`` early (the reason in words), raises; else the result, ``"reached the end of
    t_span"``.

    Parameters
    ----------
    result
        The run's result (``t``, ``success``, ``message``; the outputs named in ``outputs``).
    stopped : str or None
        Why the run ended before ``t_end``; its message is ``stopped`` itself.
    outputs : dict, optional
        ``name -> array (n_t, n)`` of outputs that must stay positive and finite
        (:func:`cellnet.numerics.integrate.unphysical_output`, naming the ``where``).

    Raises
    ------
    IntegrationError
        With ``partial`` the result (``success`` False, ``message`` the reason).
    """
    from .errors import IntegrationError
    from .integrate import unphysical_output

    bad = None if outputs is None else unphysical_output(result.t, where=where, **outputs)
    if bad is not None:  # never reported as a success (the loop's outputs stay positive)
        stopped = f"the output left the physical domain: {bad}"
    if stopped:
        result.success = False
        result.message = stopped
        raise IntegrationError(result.message, partial=result)
    result.message = "reached the end of t_span"
    return result
