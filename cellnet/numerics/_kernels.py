"""Numba kernels of the cell-network model (:doc:`/theory/network`) and of its Rosenbrock integrator.

Every function here takes arrays and scalars only and is compiled with ``cache=True`` so that
a second process recompiles nothing. Each kernel has a plain-numpy twin in
:mod:`cellnet.numerics._reference`; the tests check them against each other.

State
-----
Cell ``i`` carries its volume ``V_i`` and grown volume ``G_i``; the stretch is
``a_i = V_i / G_i``, the strain ``eps_i = a_i - 1``, the turgor ``p_i = E_i eps_i``, the
osmotic pressure ``pi_i`` (fixed, or ``n_i / V_i`` for a conserved osmolyte amount ``n_i``) and
the water potential ``psi_i = p_i - pi_i``.

Right-hand side
---------------
``dV_i/dt = sum_j c_ij (psi_j - psi_i) + k_i V_i (psi*_i - psi_i) + ce_i (psie_i - psi_i)``
``dG_i/dt = G_i g(a_i)``, with ``g = (eps - eps*)_+ / tau`` (linear) or
``g = (a^2 - a*^2)_+ / (2 tau)`` (Green strain), ``a* = 1 + eps*``.

The per-cell parameters travel as one ``(N_PARAMS, n)`` array ``P`` whose rows are named by
the ``P_*`` constants below.

Linear algebra of one Rosenbrock stage
--------------------------------------
A stage solves ``(sigma I - J) K = R`` with ``sigma = 1/(h gamma)``. The grown volumes only
couple locally, so ``K_G`` is eliminated cell by cell; what is left for ``K_V`` becomes, in the
pressure-like variable ``x = W K_V``, the symmetric positive-definite system
``(diag(s) - L) x = b`` with ``L`` the conductance-weighted graph Laplacian
(see :func:`stage_coefficients`). For a chain ``L`` is tridiagonal.

The chain loop
--------------
At a million cells a chain step costs what its memory traffic costs, so
:func:`chain_integrate` streams the cells few times: one setup sweep (:func:`chain_setup`:
Jacobian pieces, stage coefficients and Thomas factors), two sweeps per stage
(:func:`chain_stage`), one combination and error sweep (:func:`combine_stages`) and one
right-hand side at the accepted state. A parameter row equal in every cell is read at one
index (:func:`parameter_steps`), and the exchange terms are skipped when no cell exchanges
water with the outside (:func:`has_exchange`).

Plugging a model into the loop
------------------------------
:func:`rodas_integrate` is the one compiled Rodas4 loop; a model and its stage solver plug
into it as a *problem*, as a solver class plugs into scipy's ``OdeSolver``. The rules:

1. A problem is a ``collections.namedtuple`` type of its own (:data:`ChainProblem`,
   :data:`NetworkProblem`, :data:`NetworkAMGProblem`, ``continuum._rod_kernels.RodProblem``)
   whose fields are arrays and scalars only, allocated once by the caller (no allocation
   per step or stage). numba compiles one specialisation of the loop per problem type, so a
   run compiles nothing of the others.
2. The type is registered by overloads of :func:`problem_rhs`, :func:`problem_setup` and
   :func:`problem_stage` (and of :func:`problem_interrupt` when its setup can refuse for a
   reason the caller must handle; the default never interrupts), each selected by the
   problem's ``instance_class`` at typing time and written with
   ``jit_options={"cache": True}``; they may live in the model's own module (the rod's do).
3. The state is two arrays ``V, G`` of one length; the loop owns them between calls and
   ``combine_stages`` rejects a step whose new values are not positive and finite.
4. ``problem_rhs(problem, V, G, fV, fG)`` writes ``f(V, G)`` into ``fV, fG`` and returns the
   water taken up from the outside per unit time (the ledger's flux); it changes nothing
   else the loop reads.
5. ``problem_setup(problem, V, G, sigma)`` evaluates the Jacobian at ``(V, G)`` and
   factorises (or prepares) the stage matrix ``sigma I - J`` with ``sigma = 1/(h gamma)``; it
   returns False to have the step retried four times shorter, and then
   ``problem_interrupt(problem)`` may return a ``STATUS_*`` code that ends the call instead
   (e.g. ``STATUS_AMG_REBUILD``).
6. ``problem_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage)``
   forms the stage value ``Y_s = y0 + sum_j A_sj K_j`` in ``YV, YG`` (stage 0: ``y0`` and
   ``f(y0) = fV0, fG0``), its right-hand side ``f(Y_s) + sum_j C_sj K_j / h``, solves the
   stage system and writes ``KV[s], KG[s]``; it returns ``(ok, flux, lin)``: ``ok`` False
   for a stage value outside the model's domain (the step is retried shorter), ``flux`` the
   exchange flux at ``Y_s`` (``s > 0``) and ``lin`` the exchange part of ``J K_s``; with
   ``keep_stage`` (the last stage of a stiffly accurate tableau) ``YV, YG`` must hold ``Y_s``
   on return.
7. Error control, step decision, dense output, the water ledger, divisions and checkpoints
   belong to the loop; a problem never sees accepted or rejected steps.
"""
from collections import namedtuple

import numpy as np
from numba import njit
from numba.extending import overload

from ._amg import amg_update, pcg
from ._ldl import (TICK_FACTOR, TICK_LOOP, TICK_RHS, TICK_SETUP, TICK_SOLVE, TICK_STAGE,
                   cycle_counter, stage_factor, stage_solve)

# Floating-point licences for the hot sweeps: reassociation lets reductions vectorise;
# NaN/inf semantics are kept (no "nnan"/"ninf") so that the finiteness checks stay valid.
FASTMATH = {"reassoc", "contract", "arcp", "nsz"}

# rows of the parameter array P (n_params, n_cells)
P_E = 0          # elastic modulus E_i                      [pressure]
P_INV_TAU = 1    # 1 / tau_i, wall synthesis rate             [1/time]
P_EPS_STAR = 2   # strain threshold eps*_i                    [-]
P_K = 3          # bulk (vascular) exchange rate k_i          [1/(time pressure)]
P_PSI_STAR = 4   # bulk source water potential psi*_i         [pressure]
P_CE = 5         # outer wall conductance ce_i = kappa_e A_e  [volume/(time pressure)]
P_PSI_E = 6      # outside water potential psi^e_i            [pressure]
P_OSM = 7        # osmotic pressure pi_i (fixed) or osmolyte amount n_i (conserved)
N_PARAMS = 8

# Rodas4 (Hairer & Wanner, Solving ODEs II, Sec. IV.7), in the form
#   (1/(h gamma) - J) K_i = f(y0 + sum_j A_ij K_j) + sum_j C_ij K_j / h,
#   y1 = y0 + sum_j M_j K_j, error estimate K_6 (embedded order 3). Stiffly accurate, L-stable.
RODAS_GAMMA = 0.25
RODAS_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1.544, 0.0, 0.0, 0.0, 0.0],
    [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0],
    [3.314825187068521, 2.896124015972201, 0.9986419139977817, 0.0, 0.0],
    [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 0.0],
    [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0],
])
RODAS_C = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [-5.6688, 0.0, 0.0, 0.0, 0.0],
    [-2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0],
    [-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0.0, 0.0],
    [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160, 0.0],
    [8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136,
     -6.058818238834054],
])
RODAS_M = np.array([1.221224509226641, 6.019134481288629, 12.53708332932087,
                    -0.6878860361058950, 1.0, 1.0])
RODAS_STAGES = 6
RODAS_ERROR_ORDER = 3  # order of the embedded solution; the controller uses 1/(q+1)

# Magnitude below which the Thomas recurrences flush a value to zero. A disturbance decaying
# along a chain with nothing else to feed the far field (no exchange) otherwise underflows
# into subnormal numbers and, with a pivot ratio above 1/2, stays at the smallest one for the
# rest of the chain; each subnormal operation takes a ~100-cycle microcode assist on x86
# (measured: 1e5 cells, no exchange, 8x slower per step). 1e-280 is far below the round-off
# of any volume in any unit system.
FLUSH_TINY = 1e-280

# entries of the counters array of the time loops (COUNTER_NAMES in cellnet.numerics.integrate)
C_STEPS = 0        # accepted steps
C_REJECTED = 1     # rejected steps (error too large, non-physical stage, bad coefficients)
C_SOLVES = 2       # stage solves
C_RHS = 3          # right-hand side evaluations
C_JACOBIANS = 4    # Jacobian evaluations (one per tried step)
C_EXCHANGED = 5    # water taken up from the outside so far (volume), the ledger
N_COUNTERS = 6

# Rows of the Jacobian-pieces array ``jac`` and the stage-coefficients array ``coef``. The
# chain and the network paths lay them out differently (the chain keeps only what its fused
# sweeps read again, and stores 1/W instead of W), so each path has its own names:
#
#   array   path     row  name        holds
#   jac     network  0    NJ_WV       wV = dpsi/dV                       [pressure/volume]
#   jac     network  1    NJ_WG       wG = dpsi/dG                       [pressure/volume]
#   jac     network  2    NJ_DV       dV, exchange part of d(dV/dt)/dV    [1/time]
#   jac     network  3    NJ_DG       dG, exchange part of d(dV/dt)/dG    [1/time]
#   jac     network  4    NJ_GV       gV = d(dG/dt)/dV                   [1/time]
#   jac     network  5    NJ_GG       gG = d(dG/dt)/dG                   [1/time]
#   jac     chain    0    J_WG        wG (as NJ_WG)
#   jac     chain    1    J_DV        dV (as NJ_DV; 0 without exchange)
#   jac     chain    2    J_DG        dG (as NJ_DG; 0 without exchange)
#   coef    network  0    NCF_INV     1/(sigma - gG)                     [time]
#   coef    network  1    NCF_M       m = gV/(sigma - gG)                [-]
#   coef    network  2    NCF_W       W = wV + wG m                      [pressure/volume]
#   coef    network  3    NCF_S       s = (sigma - dV - dG m)/W          [volume/(time pressure)]
#   coef    chain    0    CF_INV      1/(sigma - gG) (as NCF_INV)
#   coef    chain    1    CF_M        m (as NCF_M)
#   coef    chain    2    CF_INV_W    1/W
NJ_WV = 0
NJ_WG = 1
NJ_DV = 2
NJ_DG = 3
NJ_GV = 4
NJ_GG = 5
N_NJ = 6
J_WG = 0
J_DV = 1
J_DG = 2
N_J = 3
NCF_INV = 0
NCF_M = 1
NCF_W = 2
NCF_S = 3
N_NCF = 4
CF_INV = 0
CF_M = 1
CF_INV_W = 2
N_CF = 3

# status codes of the compiled time loop
STATUS_DONE = 0
STATUS_DIVISION = 1      # a cell reached twice its birth size: the caller divides it
STATUS_STEP_COLLAPSE = 2  # the step size fell below the floor
STATUS_MAX_STEPS = 3
STATUS_CHECKPOINT = 4      # checkpoint_steps accepted steps done: the caller saves a checkpoint
STATUS_NOT_FINITE = 5      # an accepted step's exchange flux or ledger overflowed: the state
                           # has left the finite floats (the step is not taken)
STATUS_AMG_REBUILD = 6     # the AMG hierarchy no longer fits the stage matrix: the caller
                           # rebuilds it and resumes from the returned state
STATUS_SOLVE_FAILED = 7    # an AMG-preconditioned CG solve did not converge (the caller raises)


@njit(cache=True)
def growth_rate(a, eps_star, inv_tau, green):
    """Specific growth rate ``g(a)`` and its derivative ``dg/da`` (exact ramp).

    Parameters
    ----------
    a : float
        Elastic stretch ``V/G`` (-).
    eps_star : float
        Strain threshold (-).
    inv_tau : float
        ``1/tau`` (1/time).
    green : bool
        Green-strain law ``(a^2 - a*^2)_+/(2 tau)`` instead of ``(a - 1 - eps*)_+/tau``.

    Returns
    -------
    g, dg : float
        Rate (1/time) and its derivative with respect to ``a`` (1/time); at the kink the
        derivative of the inactive branch (0) is used.
    """
    if green:
        a_star = 1.0 + eps_star
        x = a * a - a_star * a_star
        if x > 0.0:
            return 0.5 * x * inv_tau, a * inv_tau
        return 0.0, 0.0
    x = a - 1.0 - eps_star
    if x > 0.0:
        return x * inv_tau, inv_tau
    return 0.0, 0.0


@njit(cache=True)
def water_potential(V, G, P, osm_conserved, psi):
    """Fill ``psi`` with ``p - pi`` for every cell (pressure units)."""
    for i in range(V.size):
        p = P[P_E, i] * (V[i] / G[i] - 1.0)
        if osm_conserved:
            psi[i] = p - P[P_OSM, i] / V[i]
        else:
            psi[i] = p - P[P_OSM, i]


@njit(cache=True)
def cell_exchange(P, i, V_i, psi_i):
    """Water taken up by cell ``i`` from the outside (volume/time): bulk plus outer walls."""
    return (P[P_K, i] * V_i * (P[P_PSI_STAR, i] - psi_i)
            + P[P_CE, i] * (P[P_PSI_E, i] - psi_i))


@njit(cache=True)
def network_rhs(V, G, edges, cond, P, osm_conserved, green, fV, fG, psi):
    """Right-hand side on a general network (walls listed in ``edges``).

    Parameters
    ----------
    V, G : (n,) arrays
        Volumes and grown volumes (volume).
    edges : (m, 2) int array
        Cell pairs sharing a wall.
    cond : (m,) array
        Wall conductances ``c = kappa A`` (volume / (time pressure)).
    P : (N_PARAMS, n) array
        Per-cell parameters, rows ``P_*``.
    osm_conserved, green : bool
        Osmolyte mode and growth law.
    fV, fG, psi : (n,) arrays
        Outputs: ``dV/dt``, ``dG/dt`` (volume/time) and the water potential (pressure).

    Returns
    -------
    float
        Total exchange flux with the outside (volume/time), for the water ledger.
    """
    n = V.size
    water_potential(V, G, P, osm_conserved, psi)
    exchange = 0.0
    for i in range(n):
        q = cell_exchange(P, i, V[i], psi[i])
        exchange += q
        fV[i] = q
        g, _ = growth_rate(V[i] / G[i], P[P_EPS_STAR, i], P[P_INV_TAU, i], green)
        fG[i] = G[i] * g
    for b in range(edges.shape[0]):
        i = edges[b, 0]
        j = edges[b, 1]
        flow = cond[b] * (psi[j] - psi[i])
        fV[i] += flow
        fV[j] -= flow
    return exchange


@njit(cache=True, fastmath=FASTMATH)
def chain_rhs(V, G, cond, P, osm_conserved, green, fV, fG, psi):
    """Right-hand side on a chain: wall ``b`` joins cells ``b`` and ``b + 1``.

    Same arguments as :func:`network_rhs` without ``edges``; ``cond`` has ``n - 1`` entries.
    """
    n = V.size
    water_potential(V, G, P, osm_conserved, psi)
    exchange = 0.0
    for i in range(n):
        q = cell_exchange(P, i, V[i], psi[i])
        exchange += q
        flow = q
        if i > 0:
            flow += cond[i - 1] * (psi[i - 1] - psi[i])
        if i < n - 1:
            flow += cond[i] * (psi[i + 1] - psi[i])
        fV[i] = flow
        g, _ = growth_rate(V[i] / G[i], P[P_EPS_STAR, i], P[P_INV_TAU, i], green)
        fG[i] = G[i] * g
    return exchange


@njit(cache=True, fastmath=FASTMATH)
def jacobian_diagonals(V, G, P, osm_conserved, green, jac):
    """The local pieces of the Jacobian, one column per cell.

    With ``L`` the conductance Laplacian, the Jacobian of the model is
    ``J_VV = L diag(wV) + diag(dV)``, ``J_VG = L diag(wG) + diag(dG)``,
    ``J_GV = diag(gV)``, ``J_GG = diag(gG)``. Fills ``jac`` (N_NJ, n) with rows (``NJ_*``)
    ``wV = dpsi/dV``, ``wG = dpsi/dG``, ``dV``, ``dG`` (exchange terms), ``gV``, ``gG``.
    """
    for i in range(V.size):
        E = P[P_E, i]
        Gi = G[i]
        a = V[i] / Gi
        wV = E / Gi
        p = E * (a - 1.0)
        if osm_conserved:
            wV += P[P_OSM, i] / (V[i] * V[i])
            psi = p - P[P_OSM, i] / V[i]
        else:
            psi = p - P[P_OSM, i]
        wG = -E * a / Gi
        kb = P[P_K, i]
        out = kb * V[i] + P[P_CE, i]
        g, dg = growth_rate(a, P[P_EPS_STAR, i], P[P_INV_TAU, i], green)
        jac[NJ_WV, i] = wV
        jac[NJ_WG, i] = wG
        jac[NJ_DV, i] = kb * (P[P_PSI_STAR, i] - psi) - out * wV
        jac[NJ_DG, i] = -out * wG
        jac[NJ_GV, i] = dg
        jac[NJ_GG, i] = g - a * dg


@njit(cache=True, fastmath=FASTMATH)
def reduced_coefficients(sigma, wV, wG, dV, dG, gV, gG):
    """One cell's coefficients of the reduced stage system (see :func:`stage_coefficients`).

    Returns ``(1/(sigma - gG), m, W, s, ok)`` from the cell's Jacobian pieces; ``ok`` is
    False when ``1/(sigma - gG)``, ``W`` or ``s`` is not positive.
    """
    inv = 1.0 / (sigma - gG)
    m = gV * inv
    W = wV + wG * m
    s = (sigma - (dV + dG * m)) / W
    return inv, m, W, s, (inv > 0.0 and W > 0.0 and s > 0.0)


@njit(cache=True, fastmath=FASTMATH)
def stage_coefficients(jac, sigma, coef):
    """Per-cell coefficients of the reduced stage system for ``sigma = 1/(h gamma)``.

    Eliminating ``K_G = (R_G + gV K_V)/(sigma - gG)`` leaves
    ``(sigma - D) K_V - L (W K_V) = R_V + L(wG Q) + dG Q`` with ``Q = R_G/(sigma - gG)``,
    ``m = gV/(sigma - gG)``, ``W = wV + wG m``, ``D = dV + dG m``. In ``x = W K_V`` the matrix is
    ``diag(s) - L`` with ``s = (sigma - D)/W``, symmetric positive definite when ``s > 0``.
    Fills ``coef`` (N_NCF, n) with rows (``NCF_*``) ``1/(sigma - gG)``, ``m``, ``W``, ``s``.

    Returns
    -------
    bool
        False when some ``s <= 0`` or ``W <= 0`` (the step is too long for the growth
        nonlinearity, or the exchange is destabilising): the caller shortens the step.
    """
    ok = True
    for i in range(jac.shape[1]):
        inv, m, W, s, good = reduced_coefficients(sigma, jac[NJ_WV, i], jac[NJ_WG, i],
                                                  jac[NJ_DV, i], jac[NJ_DG, i],
                                                  jac[NJ_GV, i], jac[NJ_GG, i])
        ok = ok and good
        coef[NCF_INV, i] = inv
        coef[NCF_M, i] = m
        coef[NCF_W, i] = W
        coef[NCF_S, i] = s
    return ok


@njit(cache=True, fastmath=FASTMATH)
def has_exchange(P):
    """True when some cell exchanges water with the outside (bulk ``k`` or outer wall ``ce``).

    Without exchange the stage sweeps skip those terms and never read their parameter rows.
    """
    for i in range(P.shape[1]):
        if P[P_K, i] != 0.0 or P[P_CE, i] != 0.0:
            return True
    return False


@njit(cache=True)
def parameter_steps(P):
    """Per-row index step into ``P``: 0 for a row equal in every cell, 1 otherwise.

    The chain sweeps read row ``r`` at cell ``i`` as ``P[r, i * step[r]]``: a uniform row is
    then one value that stays in cache instead of a stream, with no branch. At a million
    cells memory traffic, not arithmetic, sets the cost of a step.
    """
    step = np.ones(P.shape[0], dtype=np.int64)
    for r in range(P.shape[0]):
        same = True
        for i in range(1, P.shape[1]):
            if P[r, i] != P[r, 0]:
                same = False
                break
        if same:
            step[r] = 0
    return step


@njit(cache=True, fastmath=FASTMATH)
def chain_setup(V, G, cond, P, pstep, osm_conserved, green, exchange, sigma, jac, coef,
                diag_inv, upper):
    """Jacobian pieces, reduced stage coefficients and Thomas factorisation, in one sweep.

    The chain's counterpart of :func:`jacobian_diagonals`, :func:`stage_coefficients` and the
    LU factorisation of ``diag(s) - L`` (diagonal ``s_i + c_{i-1} + c_i``, off-diagonals
    ``-c_i``), fused so that a step reads the state and the parameters once.

    Fills ``jac`` (N_J, n) with rows (``J_*``) ``wG = dpsi/dG``, ``dV``, ``dG`` (the exchange
    parts of the Jacobian, zero when ``exchange`` is false), ``coef`` (N_CF, n) with rows
    (``CF_*``) ``1/(sigma - gG)``, ``m`` and ``1/W`` (see :func:`stage_coefficients`), the
    inverse pivots
    ``diag_inv`` and the normalised super-diagonal ``upper``. ``pstep`` is the
    output of :func:`parameter_steps`.

    Returns
    -------
    bool
        False when some ``s <= 0`` or ``W <= 0``: the caller shortens the step.
    """
    n = V.size
    ok = True
    prev_upper = 0.0
    for i in range(n):
        E = P[P_E, i * pstep[P_E]]
        inv_G = 1.0 / G[i]
        a = V[i] * inv_G
        wV = E * inv_G
        wG = -E * a * inv_G
        dV = 0.0
        dG = 0.0
        osm = P[P_OSM, i * pstep[P_OSM]]
        if osm_conserved:
            wV += osm / (V[i] * V[i])
        if exchange:
            p = E * (a - 1.0)
            psi = p - (osm / V[i] if osm_conserved else osm)
            kb = P[P_K, i * pstep[P_K]]
            out = kb * V[i] + P[P_CE, i * pstep[P_CE]]
            dV = kb * (P[P_PSI_STAR, i * pstep[P_PSI_STAR]] - psi) - out * wV
            dG = -out * wG
        g, dg = growth_rate(a, P[P_EPS_STAR, i * pstep[P_EPS_STAR]],
                            P[P_INV_TAU, i * pstep[P_INV_TAU]], green)
        inv, m, W, s, good = reduced_coefficients(sigma, wV, wG, dV, dG, dg, g - a * dg)
        ok = ok and good
        inv_W = 1.0 / W
        jac[J_WG, i] = wG
        jac[J_DV, i] = dV
        jac[J_DG, i] = dG
        coef[CF_INV, i] = inv
        coef[CF_M, i] = m
        coef[CF_INV_W, i] = inv_W
        d = s
        if i > 0:
            d += cond[i - 1] * (1.0 + prev_upper)  # d_i - c_{i-1}^2 / pivot_{i-1}
        if i < n - 1:
            d += cond[i]
        inv_d = 1.0 / d
        diag_inv[i] = inv_d
        if i < n - 1:
            prev_upper = -cond[i] * inv_d
            upper[i] = prev_upper
    return ok


@njit(cache=True, fastmath=FASTMATH)
def chain_stage(s, V, G, KV, KG, fV0, fG0, cond, P, pstep, osm_conserved, green, exchange,
                jac, coef, diag_inv, upper, A, C, h, Q, x, YV, YG, keep_stage):
    """One Rodas4 stage on a chain in two sweeps (with :func:`chain_setup`'s factorisation).

    Computes the stage value ``Y_s = y0 + sum_j A_sj K_j``, its right-hand side
    ``R_s = f(Y_s) + sum_j C_sj K_j / h`` (stage 0: ``f(y0)`` from ``fV0, fG0``) and solves
    ``(sigma - J) K_s = R_s``, writing ``KV[s], KG[s]``. The forward sweep computes cell
    ``j``'s stage value, water potential, the local part of ``R_V`` (exchange and C-terms) and
    ``Q_j = R_G,j/(sigma - gG_j)``, which is what cell ``j - 1`` still lacked: it then
    assembles ``b = R_V + dG Q + L (wG Q)`` for cell ``j - 1`` and runs its forward Thomas
    elimination. The backward sweep substitutes back ``K_V = x/W``, ``K_G = Q + m K_V``.
    With ``keep_stage`` the stage value is kept in ``YV, YG``; ``pstep`` is the output
    of :func:`parameter_steps`.

    The cell-local work is written out in the loop, not called: a call passing the arrays
    costs reference-count updates per cell that numba does not always remove (measured 7x).

    Returns
    -------
    ok : bool
        False if a stage volume is not positive (the caller shortens the step).
    exchange_flux : float
        Exchange flux with the outside at the stage value (volume/time; 0 at stage 0).
    exchange_lin : float
        ``sum_i dV_i KV_si + dG_i KG_si``, the exchange part of ``J K_s`` (for the ledger).
    """
    n = V.size
    inv_h = 1.0 / h
    # cell j - 1 ("_c"), its left neighbour ("_p") and cell j ("_n")
    psi_p = 0.0
    u_p = 0.0
    psi_c = 0.0
    u_c = 0.0
    rv_c = 0.0
    q_c = 0.0
    Q_c = 0.0
    psi_n = 0.0
    u_n = 0.0
    rv_n = 0.0
    q_n = 0.0
    Q_n = 0.0
    y_prev = 0.0
    flux = 0.0
    for j in range(n + 1):
        if j < n:
            if s == 0:
                psi_n = 0.0  # stage 0's fluxes are already in fV0
                rv_n = fV0[j]
                rg = fG0[j]
            else:
                yv = V[j]
                yg = G[j]
                rv = 0.0
                rg = 0.0
                for k in range(s):
                    kv = KV[k, j]
                    kg = KG[k, j]
                    yv += A[s, k] * kv
                    yg += A[s, k] * kg
                    rv += C[s, k] * kv
                    rg += C[s, k] * kg
                if not (yv > 0.0 and yg > 0.0):
                    return False, 0.0, 0.0
                if keep_stage:
                    YV[j] = yv
                    YG[j] = yg
                a = yv / yg
                osm = P[P_OSM, j * pstep[P_OSM]]
                psi_n = (P[P_E, j * pstep[P_E]] * (a - 1.0)
                         - (osm / yv if osm_conserved else osm))
                q_n = 0.0
                if exchange:
                    q_n = (P[P_K, j * pstep[P_K]] * yv
                           * (P[P_PSI_STAR, j * pstep[P_PSI_STAR]] - psi_n)
                           + P[P_CE, j * pstep[P_CE]]
                           * (P[P_PSI_E, j * pstep[P_PSI_E]] - psi_n))
                g, _ = growth_rate(a, P[P_EPS_STAR, j * pstep[P_EPS_STAR]],
                                   P[P_INV_TAU, j * pstep[P_INV_TAU]], green)
                rv_n = q_n + rv * inv_h
                rg = yg * g + rg * inv_h
            Q_n = rg * coef[CF_INV, j]
            u_n = jac[J_WG, j] * Q_n
        if j > 0:
            i = j - 1
            b = rv_c + jac[J_DG, i] * Q_c
            if i > 0:
                b += cond[i - 1] * (psi_p - psi_c + u_p - u_c + y_prev)
            if j < n:
                b += cond[i] * (psi_n - psi_c + u_n - u_c)
            y_prev = b * diag_inv[i]
            if abs(y_prev) < FLUSH_TINY:  # no subnormal arithmetic (see FLUSH_TINY)
                y_prev = 0.0
            x[i] = y_prev
            Q[i] = Q_c
            flux += q_c
            psi_p = psi_c
            u_p = u_c
        psi_c = psi_n
        u_c = u_n
        rv_c = rv_n
        q_c = q_n
        Q_c = Q_n
    KVs = KV[s]
    KGs = KG[s]
    nxt = 0.0
    lin = 0.0
    for i in range(n - 1, -1, -1):
        xi = x[i]
        if i < n - 1:
            xi -= upper[i] * nxt
            if abs(xi) < FLUSH_TINY:
                xi = 0.0
        nxt = xi
        kv = xi * coef[CF_INV_W, i]
        kg = Q[i] + coef[CF_M, i] * kv
        KVs[i] = kv
        KGs[i] = kg
        if exchange:
            lin += jac[J_DV, i] * kv + jac[J_DG, i] * kg
    return True, flux, lin


@njit(cache=True)
def stage_rhs_reduce(jac, coef, RV, RG, Q, b):
    """First half of a stage solve: ``Q = R_G/(sigma - gG)`` and ``b = R_V + dG Q``.

    The caller adds ``L (wG Q)`` to ``b`` (it owns the Laplacian).
    """
    for i in range(RV.size):
        q = RG[i] * coef[NCF_INV, i]
        Q[i] = q
        b[i] = RV[i] + jac[NJ_DG, i] * q


@njit(cache=True)
def stage_back_substitute(coef, Q, x, KV, KG):
    """Second half of a stage solve: ``K_V = x/W``, ``K_G = Q + m K_V``."""
    for i in range(x.size):
        kv = x[i] / coef[NCF_W, i]
        KV[i] = kv
        KG[i] = Q[i] + coef[NCF_M, i] * kv


@njit(cache=True)
def hermite(t0, t1, y0, f0, y1, f1, t, out):
    """Cubic Hermite interpolation of one step at time ``t`` into ``out``."""
    h = t1 - t0
    th = (t - t0) / h
    h00 = (1.0 + 2.0 * th) * (1.0 - th) ** 2
    h10 = th * (1.0 - th) ** 2
    h01 = th * th * (3.0 - 2.0 * th)
    h11 = th * th * (th - 1.0)
    for i in range(y0.size):
        out[i] = h00 * y0[i] + h * h10 * f0[i] + h01 * y1[i] + h * h11 * f1[i]


@njit(cache=True)
def keep_positive(y0, y1, t0, t1, t, out):
    """Where the interpolant ``out`` of a volume at ``t`` in ``[t0, t1]`` is not positive and
    finite, the linear interpolant of the step's ends instead (positive, since both ends passed
    the step's physical check): the dense output never leaves the physical domain (a cubic
    between two small positive volumes can dip below zero when the step is long)."""
    th = (t - t0) / (t1 - t0)
    for i in range(out.size):
        if not out[i] > 0.0 or not np.isfinite(out[i]):
            out[i] = (1.0 - th) * y0[i] + th * y1[i]


@njit(cache=True)
def bounded_output(y0, y1, t0, t1, t, out, fixed_step):
    """The dense output of a volume kept physical: with ``fixed_step > 0`` (no error control
    checks the step, which may be far longer than the fastest relaxation, so that the cubic's
    end slopes overshoot) the Hermite value is clipped into the range of the step's ends
    (:func:`monotone_between`: exact at the ends, positive between); adaptive outputs fall
    back to the linear interpolant only where the cubic is not positive (:func:`keep_positive`).
    """
    if fixed_step > 0.0:
        monotone_between(y0, y1, out)
    else:
        keep_positive(y0, y1, t0, t1, t, out)


@njit(cache=True)
def next_step_size(h, err, accepted_last_rejected):
    """Elementary step-size controller for an order-3 error estimate.

    Returns the new step; growth is capped at 5x, and at 1x right after a rejection.
    """
    if err == 0.0:
        fac = 5.0
    else:
        fac = 0.9 * err ** (-1.0 / (RODAS_ERROR_ORDER + 1))
    fac_max = 1.0 if accepted_last_rejected else 5.0
    return h * min(fac_max, max(0.2, fac))


@njit(cache=True)
def step_decision(h, err, physical, last_rejected, fixed_step):
    """Accept or reject a tried step, and the step to use next: ``(accepted, h_next)``.

    A step that left the physical domain (``physical`` false: a non-positive or non-finite
    volume) is retried at a quarter of its size; with ``fixed_step > 0`` every other step is
    accepted and followed by ``fixed_step``; otherwise the scaled error ``err`` decides and
    :func:`next_step_size` gives the next step either way. Shared by the compiled chain and
    rod loops and the network loop.
    """
    if not physical:
        return False, h * 0.25
    if fixed_step > 0.0:
        return True, fixed_step
    return err <= 1.0, next_step_size(h, err, last_rejected)


@njit(cache=True)
def stiffly_accurate_tableau(A, M):
    """True when ``M`` equals the last row of ``A`` plus the last stage: ``y1 = Y_last + K_last``."""
    ns = M.size
    if M[ns - 1] != 1.0:
        return False
    for j in range(ns - 1):
        if M[j] != A[ns - 1, j]:
            return False
    return True


@njit(cache=True, fastmath=FASTMATH)
def combine_stages(V, G, KV, KG, M, YV, YG, stiffly_accurate, rtol, atol, V1, G1,
                   monotone_G=False):
    """The new state ``y1 = y0 + sum_j M_j K_j`` and the scaled max-norm of the error estimate.

    For a stiffly accurate tableau ``y1 = Y_last + K_last`` from the kept last stage value,
    so the earlier stages are not read again (otherwise ``YV, YG`` are not used). The error
    estimate is the last stage ``K``, measured in the max-norm of the scaled local error
    ``|e| / (atol + rtol max(|y0|, |y1|))``: the max norm, not scipy's RMS, so that an error
    localised at one interface of a long chain is not diluted by the number of cells.
    Returns ``(physical, err)``: ``physical`` is False when some new volume is not positive
    or not finite.

    With ``monotone_G`` (the time loops) the new grown volume is kept at or above the old
    one: ``dG/dt = G g(a)`` with ``g >= 0``
    never shrinks it, but a step across the growth threshold mixes stages above and below it
    and the combination can come out below ``G`` by the local error; the output would then
    show a decrease the growth law forbids. The error estimate is unchanged.
    """
    ns = M.size
    physical = True
    worst = 0.0
    KVl = KV[ns - 1]
    KGl = KG[ns - 1]
    for i in range(V.size):
        if stiffly_accurate:
            v1 = YV[i] + KVl[i]
            g1 = YG[i] + KGl[i]
        else:
            v1 = V[i]
            g1 = G[i]
            for j in range(ns):
                v1 += M[j] * KV[j, i]
                g1 += M[j] * KG[j, i]
        if monotone_G and g1 < G[i]:
            g1 = G[i]  # the growth law never shrinks G (see the docstring)
        V1[i] = v1
        G1[i] = g1
        if not (v1 > 0.0 and g1 > 0.0 and np.isfinite(v1) and np.isfinite(g1)):
            physical = False
        e = abs(KVl[i]) / (atol + rtol * max(abs(V[i]), abs(v1)))
        if e > worst:
            worst = e
        e = abs(KGl[i]) / (atol + rtol * max(abs(G[i]), abs(g1)))
        if e > worst:
            worst = e
    return physical, worst


# ------------------------------------------------------------------------------------------
# The one Rodas4 time loop and the problems it advances
# ------------------------------------------------------------------------------------------

#: Chain problem: the arrays :func:`chain_setup` and :func:`chain_stage` work on.
ChainProblem = namedtuple("ChainProblem", [
    "cond", "P", "pstep", "osm_conserved", "green", "exchange", "jac", "coef", "diag_inv",
    "upper", "Q", "x", "psi"])

#: General network problem: walls listed in ``edges``, stage systems solved by the sparse
#: LDL^T of :mod:`cellnet.numerics._ldl` (ordering and symbolic analysis done once, by the caller).
NetworkProblem = namedtuple("NetworkProblem", [
    "edges", "cond", "P", "osm_conserved", "green", "jac", "coef", "psi", "RV", "RG", "Q",
    "b", "x", "perm", "Ap", "Ai", "Ax", "diag_pos", "degree", "Lp", "Li", "Lx", "Rp", "Rc",
    "Rpos", "D", "Dinv", "fwork", "work", "sup_ptr", "rows_ptr", "rows", "vals_ptr",
    "col_super", "amap", "X", "imap", "head", "nxt", "lpos", "buf1", "buf2", "buf3", "ticks",
    "pivot"])

#: General network problem whose stage systems are solved by CG preconditioned by a compiled
#: smoothed-aggregation V-cycle (:mod:`cellnet.numerics._amg`; hierarchy built by the caller). ``info``
#: (int64): ``[flag (AMG_*), CG iterations, solves, most iterations of one solve]``;
#: ``finfo``: ``[min s, max diagonal, residual bound of this step, drift factor c,
#: sum of s_ref]``.
NetworkAMGProblem = namedtuple("NetworkAMGProblem", [
    "edges", "cond", "P", "osm_conserved", "green", "jac", "coef", "psi", "RV", "RG", "Q",
    "u", "b", "x", "cg_work", "rtol", "atol", "eta", "maxiter", "drift", "info", "finfo",
    "lv_n", "a_ip", "a_dat", "A_ptr", "A_ind", "A_dat", "A_L", "A_S", "A_diag", "degree",
    "p_ip", "p_dat", "P_ptr", "P_ind", "P_dat", "v_off", "X", "Bv", "Rv", "chol", "order"])
AMG_OK = 0
AMG_REBUILD = 1
AMG_FAILED = 2


def problem_rhs(problem, V, G, fV, fG):
    """``f(V, G)`` into ``fV, fG``; returns the exchange flux (compiled: see the overload)."""
    raise NotImplementedError("compiled only")


def problem_setup(problem, V, G, sigma):
    """Jacobian and factorisation of one step; False to shorten it (compiled only)."""
    raise NotImplementedError("compiled only")


def problem_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
    """One stage solve: ``(ok, exchange flux, exchange part of J K_s)`` (compiled only)."""
    raise NotImplementedError("compiled only")


def _is(problem, cls):
    return getattr(problem, "instance_class", None) is cls


@overload(problem_rhs, jit_options={"cache": True})
def _problem_rhs(problem, V, G, fV, fG):
    if _is(problem, ChainProblem):
        def impl(problem, V, G, fV, fG):
            return chain_rhs(V, G, problem.cond, problem.P, problem.osm_conserved,
                             problem.green, fV, fG, problem.psi)
        return impl
    if _is(problem, NetworkProblem):
        def impl(problem, V, G, fV, fG):
            return network_rhs(V, G, problem.edges, problem.cond, problem.P,
                               problem.osm_conserved, problem.green, fV, fG, problem.psi)
        return impl
    if _is(problem, NetworkAMGProblem):
        def impl(problem, V, G, fV, fG):
            return network_rhs(V, G, problem.edges, problem.cond, problem.P,
                               problem.osm_conserved, problem.green, fV, fG, problem.psi)
        return impl
    return None


@overload(problem_setup, jit_options={"cache": True})
def _problem_setup(problem, V, G, sigma):
    if _is(problem, ChainProblem):
        def impl(problem, V, G, sigma):
            p = problem
            return chain_setup(V, G, p.cond, p.P, p.pstep, p.osm_conserved, p.green,
                               p.exchange, sigma, p.jac, p.coef, p.diag_inv, p.upper)
        return impl
    if _is(problem, NetworkProblem):
        def impl(problem, V, G, sigma):
            return network_setup(problem, V, G, sigma)
        return impl
    if _is(problem, NetworkAMGProblem):
        def impl(problem, V, G, sigma):
            return network_amg_setup(problem, V, G, sigma)
        return impl
    return None


@overload(problem_stage, jit_options={"cache": True})
def _problem_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
    if _is(problem, ChainProblem):
        def impl(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
            p = problem
            return chain_stage(s, V, G, KV, KG, fV0, fG0, p.cond, p.P, p.pstep,
                               p.osm_conserved, p.green, p.exchange, p.jac, p.coef,
                               p.diag_inv, p.upper, A, C, h, p.Q, p.x, YV, YG, keep_stage)
        return impl
    if _is(problem, NetworkProblem):
        def impl(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
            return network_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG)
        return impl
    if _is(problem, NetworkAMGProblem):
        def impl(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG, keep_stage):
            return network_amg_stage(problem, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG)
        return impl
    return None


def problem_interrupt(problem):
    """After a refused setup: a ``STATUS_*`` to return to the caller, or ``STATUS_DONE``."""
    raise NotImplementedError("compiled only")


@overload(problem_interrupt, jit_options={"cache": True})
def _problem_interrupt(problem):
    if _is(problem, NetworkAMGProblem):
        def impl(problem):
            flag = problem.info[0]
            if flag == AMG_REBUILD:
                return STATUS_AMG_REBUILD
            if flag == AMG_FAILED:
                return STATUS_SOLVE_FAILED
            return STATUS_DONE
        return impl

    def impl(problem):  # direct solvers never interrupt the loop
        return STATUS_DONE
    return impl


@njit(cache=True)
def rodas_integrate(problem, V, G, t, t_end, h, rtol, atol, h_min, t_eval, i_out, out_V,
                    out_G, birth_G, divide, max_steps, counters, A, C, M, gamma, fixed_step,
                    checkpoint_steps):
    """The adaptive Rodas4 time loop, compiled, for any problem with a stage solver.

    The tableau ``A, C, M, gamma``, the error control (:func:`combine_stages`), the step
    decision (:func:`step_decision`), the dense output (:func:`hermite`) and the water
    ledger are written once here; the model supplies, through ``problem`` (a
    :data:`ChainProblem` or :data:`NetworkProblem`), its right-hand side
    (:func:`problem_rhs`), its per-step Jacobian and factorisation (:func:`problem_setup`)
    and its stage solve (:func:`problem_stage`). numba compiles one specialisation per
    problem type, so a chain run compiles nothing of the network path.

    Advances ``V, G`` (modified in place) from ``t`` towards ``t_end``, writing the state at
    ``t_eval[i_out:]`` into ``out_V, out_G`` rows ``i_out...`` by Hermite interpolation
    (volumes kept physical by :func:`bounded_output`: a fixed step, which no error control
    checks, can be long enough for the cubic between two small volumes to dip below zero).

    Parameters
    ----------
    counters : (N_COUNTERS,) float array
        Accumulated in place, indexed by the ``C_*`` constants: steps, rejected steps,
        linear solves, rhs evaluations, Jacobian evaluations, water exchanged with the
        outside (volume).
    fixed_step : float
        When > 0, steps of exactly this size with no error control (for convergence
        studies); otherwise adaptive.
    checkpoint_steps : int
        When > 0, return ``STATUS_CHECKPOINT`` after every accepted step whose global count
        ``counters[C_STEPS]`` is a multiple of it. The state at such a return (``V, G, t, h``
        and the counters, right after an accepted step) is all a restart needs to continue
        bit for bit.
    birth_G, divide :
        With ``divide`` true the loop returns ``STATUS_DIVISION`` after the first accepted
        step at which some ``G_i >= 2 birth_G_i``.

    Returns
    -------
    status, t, h, i_out
        Status code (``STATUS_*``), time reached, next step size, next output index.
        ``STATUS_NOT_FINITE``: the step from ``t`` would have made the exchange flux or the
        water ledger overflow (the state has left the finite floats); ``V, G`` hold the
        last good state, at ``t``.

    Notes
    -----
    The exchanged water follows the same Rosenbrock combination as the volumes: with the
    exact Jacobian row of ``Q = int sum_i q_i dt``, ``sum_i (dV_i, dG_i)``, its stage
    increments are ``kQ_s = (rQ_s + sum_i dV_i KV_si + dG_i KG_si)/sigma``. Then
    ``sum(V) - Q`` is a linear invariant of the augmented system, kept by the scheme up to
    the round-off of the Laplacian's cancellation: the water balance the tests check.
    """
    n = V.size
    ns = M.size
    KV = np.empty((ns, n))
    KG = np.empty((ns, n))
    # the current state and its right-hand side live in (Vc, Gc, fV0, fG0); an accepted step
    # swaps them with (V1, G1, fV1, fG1) instead of copying, and the caller's V, G are
    # refreshed before every return
    Vc = V.copy()
    Gc = G.copy()
    V1 = np.empty(n)
    G1 = np.empty(n)
    fV0 = np.empty(n)
    fG0 = np.empty(n)
    fV1 = np.empty(n)
    fG1 = np.empty(n)
    YV = np.empty(n)
    YG = np.empty(n)
    kQ = np.empty(ns)
    stiffly = stiffly_accurate_tableau(A, M)

    ex0 = problem_rhs(problem, Vc, Gc, fV0, fG0)
    counters[C_RHS] += 1
    last_rejected = False
    steps = 0
    status = STATUS_DONE
    n_out = t_eval.size
    while i_out < n_out and t_eval[i_out] <= t:
        # outputs at the current time (e.g. t_eval[0] == t_span[0])
        out_V[i_out, :] = Vc
        out_G[i_out, :] = Gc
        i_out += 1
    while t < t_end:
        if steps >= max_steps:
            status = STATUS_MAX_STEPS
            break
        if h < h_min:
            status = STATUS_STEP_COLLAPSE
            break
        final = t + h >= t_end
        if final:
            h = t_end - t
        sigma = 1.0 / (h * gamma)
        counters[C_JACOBIANS] += 1
        if not problem_setup(problem, Vc, Gc, sigma):
            interrupt = problem_interrupt(problem)  # e.g. an AMG hierarchy to rebuild
            if interrupt != STATUS_DONE:
                status = interrupt
                break
            h *= 0.25
            last_rejected = True
            counters[C_REJECTED] += 1
            continue
        physical = True
        total_q = 0.0
        for s in range(ns):
            physical, flux, lin = problem_stage(problem, s, Vc, Gc, KV, KG, fV0, fG0, A, C,
                                                h, YV, YG, stiffly and s == ns - 1)
            counters[C_SOLVES] += 1
            if s > 0:
                counters[C_RHS] += 1
            if not physical:
                break
            rq = ex0 if s == 0 else flux
            for j in range(s):
                rq += C[s, j] / h * kQ[j]
            kQ[s] = (rq + lin) / sigma
            total_q += M[s] * kQ[s]
        err = 0.0
        if physical:
            physical, err = combine_stages(Vc, Gc, KV, KG, M, YV, YG, stiffly, rtol, atol,
                                          V1, G1, True)
        accepted, h_new = step_decision(h, err, physical, last_rejected, fixed_step)
        if not accepted:
            h = h_new
            last_rejected = True
            counters[C_REJECTED] += 1
            continue
        # accepted
        t_new = t_end if final else t + h
        ex1 = problem_rhs(problem, V1, G1, fV1, fG1)
        counters[C_RHS] += 1
        if not (np.isfinite(ex1) and np.isfinite(total_q + counters[C_EXCHANGED])):
            # volumes near the largest float: the exchange sum overflows first (two scalar
            # checks per step, no sweep); the last good state is kept
            status = STATUS_NOT_FINITE
            break
        ex0 = ex1
        counters[C_EXCHANGED] += total_q
        while i_out < n_out and t_eval[i_out] <= t_new:
            hermite(t, t_new, Vc, fV0, V1, fV1, t_eval[i_out], out_V[i_out])
            bounded_output(Vc, V1, t, t_new, t_eval[i_out], out_V[i_out], fixed_step)
            hermite(t, t_new, Gc, fG0, G1, fG1, t_eval[i_out], out_G[i_out])
            monotone_between(Gc, G1, out_G[i_out])
            i_out += 1
        Vc, V1 = V1, Vc
        Gc, G1 = G1, Gc
        fV0, fV1 = fV1, fV0
        fG0, fG1 = fG1, fG0
        t = t_new
        h = h_new
        steps += 1
        counters[C_STEPS] += 1
        last_rejected = False
        if divide:
            hit = False
            for i in range(n):
                if Gc[i] >= 2.0 * birth_G[i]:
                    hit = True
            if hit:
                status = STATUS_DIVISION
                break
        if (checkpoint_steps > 0 and int(counters[C_STEPS]) % checkpoint_steps == 0
                and t < t_end):
            status = STATUS_CHECKPOINT
            break
    V[:] = Vc
    G[:] = Gc
    return status, t, h, i_out


@njit(cache=True)
def chain_integrate(V, G, cond, P, osm_conserved, green, t, t_end, h, rtol, atol, h_min,
                    t_eval, i_out, out_V, out_G, birth_G, divide, max_steps, counters,
                    A, C, M, gamma, fixed_step, checkpoint_steps):
    """The whole adaptive Rodas4 time loop on a chain, compiled.

    :func:`rodas_integrate` with a :data:`ChainProblem`: a step is one fused setup sweep
    (:func:`chain_setup`), two sweeps per stage (:func:`chain_stage`), one combination sweep
    (:func:`combine_stages`) and, once accepted, one right-hand side at the new state; the
    exchange terms are skipped when no cell exchanges water with the outside
    (:func:`has_exchange`). Arguments and returns as :func:`rodas_integrate` (``cond`` has
    ``n - 1`` entries: wall ``b`` joins cells ``b`` and ``b + 1``).
    """
    n = V.size
    problem = ChainProblem(cond, P, parameter_steps(P), osm_conserved, green, has_exchange(P),
                           np.empty((N_J, n)), np.empty((N_CF, n)), np.empty(n),
                           np.empty(max(n - 1, 1)), np.empty(n), np.empty(n), np.empty(n))
    return rodas_integrate(problem, V, G, t, t_end, h, rtol, atol, h_min, t_eval, i_out,
                           out_V, out_G, birth_G, divide, max_steps, counters, A, C, M, gamma,
                           fixed_step, checkpoint_steps)


@njit(cache=True)
def monotone_between(G0, G1, out):
    """Clip an interpolated grown volume into ``[min(G0, G1), max(G0, G1)]`` per cell.

    The growth law never shrinks ``G``; the cubic Hermite interpolant between two
    non-decreasing end values can still dip below the earlier one by the local error, which
    the output would then show as a decrease. Clipping keeps the interpolant within the
    interpolation error (the end values are untouched) and the output monotone.
    """
    for i in range(out.size):
        lo = G0[i]
        hi = G1[i]
        if lo > hi:
            lo, hi = hi, lo
        if out[i] < lo:
            out[i] = lo
        elif out[i] > hi:
            out[i] = hi


@njit(cache=True)
def network_setup(p, V, G, sigma):
    """Jacobian pieces, stage coefficients and the numeric factorisation of ``diag(s) - L``.

    The ordering and the symbolic analysis are the caller's (:class:`cellnet.numerics._ldl.StageMatrix`,
    once per topology); here only the diagonal changes. Returns False when some ``s <= 0``
    or ``W <= 0`` or a pivot is not positive (the caller shortens the step); the failing
    permuted column is left in ``p.pivot[0]``.
    """
    t0 = cycle_counter()
    jacobian_diagonals(V, G, p.P, p.osm_conserved, p.green, p.jac)
    if not stage_coefficients(p.jac, sigma, p.coef):
        p.ticks[TICK_SETUP] += cycle_counter() - t0
        return False
    for i in range(V.size):
        p.Ax[p.diag_pos[i]] = p.coef[NCF_S, i] + p.degree[i]
    t1 = cycle_counter()
    p.ticks[TICK_SETUP] += t1 - t0
    bad = stage_factor(V.size, p.Ap, p.Ai, p.Ax, p.Lp, p.Li, p.Lx, p.Rp, p.Rc, p.Rpos, p.D,
                       p.Dinv, p.fwork, p.work, p.sup_ptr, p.rows_ptr, p.rows, p.vals_ptr,
                       p.col_super, p.amap, p.X, p.imap, p.head, p.nxt, p.lpos, p.buf1,
                       p.buf2, p.buf3)
    p.ticks[TICK_FACTOR] += cycle_counter() - t1
    p.pivot[0] = bad
    return bad < 0


@njit(cache=True)
def network_stage(p, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG):
    """One Rodas4 stage on a general network with the factors of :func:`network_setup`.

    Stage value ``Y_s = y0 + sum_j A_sj K_j`` (kept in ``YV, YG``), right-hand side
    ``R_s = f(Y_s) + sum_j C_sj K_j / h`` (stage 0: ``f(y0)``), reduction to
    ``(diag(s) - L) x = R_V + dG Q + L (wG Q)``, the triangular solves, and back
    substitution into ``KV[s], KG[s]``. Returns ``(ok, exchange flux at Y_s, exchange part of
    J K_s)`` like :func:`chain_stage`; ``ok`` is False for a non-positive stage volume.
    """
    t0 = cycle_counter()
    n = V.size
    RV = p.RV
    RG = p.RG
    flux = 0.0
    t_rhs = 0
    if s == 0:
        for i in range(n):
            RV[i] = fV0[i]
            RG[i] = fG0[i]
    else:
        for i in range(n):
            yv = V[i]
            yg = G[i]
            for k in range(s):
                yv += A[s, k] * KV[k, i]
                yg += A[s, k] * KG[k, i]
            if not (yv > 0.0 and yg > 0.0):
                p.ticks[TICK_STAGE] += cycle_counter() - t0
                return False, 0.0, 0.0
            YV[i] = yv
            YG[i] = yg
        t1 = cycle_counter()
        flux = network_rhs(YV, YG, p.edges, p.cond, p.P, p.osm_conserved, p.green, RV, RG,
                           p.psi)
        t_rhs = cycle_counter() - t1
        inv_h = 1.0 / h
        for i in range(n):
            rv = RV[i]
            rg = RG[i]
            for k in range(s):
                rv += C[s, k] * inv_h * KV[k, i]
                rg += C[s, k] * inv_h * KG[k, i]
            RV[i] = rv
            RG[i] = rg
    jac = p.jac
    coef = p.coef
    Q = p.Q
    b = p.b
    stage_rhs_reduce(jac, coef, RV, RG, Q, b)
    # b += L (wG Q), L the conductance Laplacian (rows sum to zero)
    for e in range(p.edges.shape[0]):
        i = p.edges[e, 0]
        j = p.edges[e, 1]
        f = p.cond[e] * (jac[NJ_WG, j] * Q[j] - jac[NJ_WG, i] * Q[i])
        b[i] += f
        b[j] -= f
    t1 = cycle_counter()
    stage_solve(n, p.perm, p.Lp, p.Li, p.Lx, p.Dinv, p.sup_ptr, p.rows_ptr, p.rows,
                p.vals_ptr, p.X, b, p.x, p.work, p.buf1, p.buf3)
    t_solve = cycle_counter() - t1
    stage_back_substitute(coef, Q, p.x, KV[s], KG[s])
    lin = 0.0
    for i in range(n):
        lin += jac[NJ_DV, i] * KV[s, i] + jac[NJ_DG, i] * KG[s, i]
    p.ticks[TICK_RHS] += t_rhs
    p.ticks[TICK_SOLVE] += t_solve
    p.ticks[TICK_STAGE] += cycle_counter() - t0 - t_rhs - t_solve
    return True, flux, lin


@njit(cache=True)
def network_integrate(V, G, edges, cond, P, osm_conserved, green, t, t_end, h, rtol, atol,
                      h_min, t_eval, i_out, out_V, out_G, max_steps, counters, A, C, M, gamma,
                      fixed_step, checkpoint_steps, perm, Ap, Ai, Ax, diag_pos, degree, Lp,
                      Li, Lx, Rp, Rc, Rpos, D, Dinv, fwork, work, sup_ptr, rows_ptr, rows,
                      vals_ptr, col_super, amap, X, imap, head, nxt, lpos, buf1, buf2, buf3,
                      ticks, pivot):
    """The Rodas4 time loop on a general network, compiled (:func:`rodas_integrate`).

    ``perm ... ticks`` are :attr:`cellnet.numerics._ldl.StageMatrix.arrays` (the ordering and
    symbolic analysis of ``diag(s) - L`` for this topology, for the supernodal or the
    up-looking kernel; ``ticks`` accumulates the cycles of each phase); ``pivot`` (1,) int receives the last
    failing permuted column of a factorisation (``-1`` if none). Arguments and returns
    otherwise as :func:`rodas_integrate`.
    """
    n = V.size
    problem = NetworkProblem(edges, cond, P, osm_conserved, green, np.empty((N_NJ, n)),
                             np.empty((N_NCF, n)), np.empty(n), np.empty(n), np.empty(n),
                             np.empty(n), np.empty(n), np.empty(n), perm, Ap, Ai, Ax,
                             diag_pos, degree, Lp, Li, Lx, Rp, Rc, Rpos, D, Dinv, fwork, work,
                             sup_ptr, rows_ptr, rows, vals_ptr, col_super, amap, X, imap,
                             head, nxt, lpos, buf1, buf2, buf3, ticks, pivot)
    t0 = cycle_counter()
    out = rodas_integrate(problem, V, G, t, t_end, h, rtol, atol, h_min, t_eval, i_out,
                          out_V, out_G, V, False, max_steps, counters, A, C, M, gamma,
                          fixed_step, checkpoint_steps)
    ticks[TICK_LOOP] += cycle_counter() - t0
    return out


@njit(cache=True)
def _stage_exchange(jac, KV, KG, ex_stage, fV0, V, G, P, M, C, h, sigma, osm_conserved):
    """Water exchanged with the outside over one accepted step (volume).

    Integrates ``dQ/dt = sum_i q_i(V, G)`` (``q`` the exchange part of ``dV/dt``) with the
    same Rodas4 stages: the exact Jacobian row of ``Q`` is ``sum_i (dV_i, dG_i)``, so the
    stage increments are ``kQ_s = (rQ_s + sum_i dV_i KV_si + dG_i KG_si)/sigma``. Then
    ``sum(V) - Q`` is a linear invariant of the augmented system, kept by the scheme up to
    the round-off of the Laplacian's cancellation: the water balance the tests check.
    """
    ns = M.size
    n = V.size
    kQ = np.empty(ns)
    total = 0.0
    for s in range(ns):
        if s == 0:
            rq = 0.0
            for i in range(n):
                psi = P[P_E, i] * (V[i] / G[i] - 1.0)
                if osm_conserved:
                    psi -= P[P_OSM, i] / V[i]
                else:
                    psi -= P[P_OSM, i]
                rq += cell_exchange(P, i, V[i], psi)
        else:
            rq = ex_stage[s]
            for j in range(s):
                rq += C[s, j] / h * kQ[j]
        lin = 0.0
        for i in range(n):
            lin += jac[NJ_DV, i] * KV[s, i] + jac[NJ_DG, i] * KG[s, i]
        kQ[s] = (rq + lin) / sigma
        total += M[s] * kQ[s]
    return total


# ------------------------------------------------------------------------------------------
# General network with AMG-preconditioned CG stage solves (cellnet.numerics._amg)
# ------------------------------------------------------------------------------------------

@njit(cache=True)
def network_amg_setup(p, V, G, sigma):
    """Jacobian pieces, stage coefficients, the V-cycle's operators and the solve tolerance.

    Returns False (the loop shortens the step) when some ``s <= 0`` or ``W <= 0``, and also
    (setting ``p.info[0]``, which the loop returns as a status) when the hierarchy no longer
    fits: the drift factor ``c = sum(s)/sum(s_ref)`` outside ``[1/drift, drift]`` or a
    coarsest level that is not positive definite (``AMG_REBUILD``), or when the last solve
    failed (``AMG_FAILED``, set by :func:`network_amg_stage`).

    The residual bound (``finfo[2]``): a stage solve's error ``dx`` moves ``K_V = x/W`` by
    ``dx/W`` and ``K_G`` by ``m dx/W``; with ``max|dx| <= max|r|/min(s)`` (see
    :func:`cellnet.numerics._amg.pcg`) the bound ``max|r| <= eta min(s) min_i w_i``,
    ``w_i = W_i min(atol + rtol |V_i|, (atol + rtol |G_i|)/|m_i|)``, keeps every stage's
    error below ``eta`` of the error control's unit in every cell.
    """
    if p.info[0] != AMG_OK:
        return False
    jacobian_diagonals(V, G, p.P, p.osm_conserved, p.green, p.jac)
    if not stage_coefficients(p.jac, sigma, p.coef):
        return False
    n = V.size
    total = 0.0
    smin = np.inf
    dmax = 0.0
    wmin = np.inf
    for k in range(n):  # the hierarchy's degree is in its own numbering (p.order)
        dmax = max(dmax, p.coef[NCF_S, p.order[k]] + p.degree[k])
    for i in range(n):
        si = p.coef[NCF_S, i]
        total += si
        smin = min(smin, si)
        W = p.coef[NCF_W, i]
        w = W * (p.atol + p.rtol * abs(V[i]))
        m = abs(p.coef[NCF_M, i])
        if m > 0.0:
            w = min(w, W * (p.atol + p.rtol * abs(G[i])) / m)
        wmin = min(wmin, w)
    c = total / p.finfo[4]
    if not (c <= p.drift and c * p.drift >= 1.0):
        p.info[0] = AMG_REBUILD
        return False
    if not amg_update(p.coef[NCF_S], c, p.lv_n, p.a_ip, p.a_dat, p.A_ptr, p.A_ind, p.A_dat,
                      p.A_L, p.A_S, p.A_diag, p.degree, p.p_ip, p.p_dat, p.P_ptr, p.P_ind,
                      p.P_dat, p.v_off, p.X, p.Bv, p.Rv, p.chol, p.order):
        p.info[0] = AMG_REBUILD
        return False
    p.finfo[0] = smin
    p.finfo[1] = dmax
    p.finfo[2] = p.eta * smin * wmin
    p.finfo[3] = c
    return True


@njit(cache=True)
def _combine_into(base, coeff, scale, K, s, out):
    """``out = base + scale sum_{k<s} coeff[k] K[k]``; ``base`` may be ``out`` itself."""
    for i in range(out.size):
        acc = 0.0
        for k in range(s):
            acc += coeff[k] * K[k, i]
        out[i] = base[i] + scale * acc


@njit(cache=True)
def network_amg_stage(p, s, V, G, KV, KG, fV0, fG0, A, C, h, YV, YG):
    """One Rodas4 stage on a general network, the stage system solved by AMG-preconditioned CG.

    The same stage as :func:`network_stage` (stage value, right-hand side, reduction to
    ``(diag(s) - L) x = b``, back substitution) with :func:`cellnet.numerics._amg.pcg` for the solve,
    to the residual bound of :func:`network_amg_setup` (floored at what double precision can
    reach, ``16 eps max(diag) max|b| / min(s)``). A solve that does not converge within
    ``p.maxiter`` iterations sets ``p.info[0] = AMG_FAILED`` and returns ``ok = False``: the
    loop rejects the step and, at the next setup, returns ``STATUS_SOLVE_FAILED``.
    """
    n = V.size
    RV = p.RV
    RG = p.RG
    flux = 0.0
    if s == 0:
        RV[:] = fV0
        RG[:] = fG0
    else:
        _combine_into(V, A[s], 1.0, KV, s, YV)
        _combine_into(G, A[s], 1.0, KG, s, YG)
        for i in range(n):
            if not (YV[i] > 0.0 and YG[i] > 0.0):
                return False, 0.0, 0.0
        flux = network_rhs(YV, YG, p.edges, p.cond, p.P, p.osm_conserved, p.green, RV, RG,
                           p.psi)
        _combine_into(RV, C[s], 1.0 / h, KV, s, RV)
        _combine_into(RG, C[s], 1.0 / h, KG, s, RG)
    jac = p.jac
    Q = p.Q
    b = p.b
    u = p.u
    stage_rhs_reduce(jac, p.coef, RV, RG, Q, b)
    # b += L (wG Q) with -L the fine level's Laplacian part (CSR rows of the V-cycle, in
    # the hierarchy's numbering: row k is cell p.order[k])
    for i in range(n):
        u[i] = jac[NJ_WG, i] * Q[i]
    order = p.order
    bmax = 0.0
    for k in range(n):
        i = order[k]
        acc = b[i]
        for q in range(p.A_ptr[k], p.A_ptr[k + 1]):
            acc -= p.A_L[q] * u[order[p.A_ind[q]]]
        b[i] = acc
        bmax = max(bmax, abs(acc))
    tol = max(p.finfo[2], 16.0 * 2.220446049250313e-16 * p.finfo[1] * bmax / p.finfo[0])
    it = pcg(b, p.x, tol, p.maxiter, p.cg_work, p.lv_n, p.a_ip, p.a_dat, p.A_ptr, p.A_ind,
             p.A_dat, p.A_L, p.A_S, p.A_diag, p.degree, p.p_ip, p.p_dat, p.P_ptr, p.P_ind,
             p.P_dat, p.v_off, p.X, p.Bv, p.Rv, p.chol, p.order)
    p.info[2] += 1
    if it < 0:
        p.info[0] = AMG_FAILED
        p.info[1] += p.maxiter
        return False, 0.0, 0.0
    p.info[1] += it
    p.info[3] = max(p.info[3], it)
    stage_back_substitute(p.coef, Q, p.x, KV[s], KG[s])
    return True, flux, _exchange_part(jac, KV[s], KG[s])


@njit(cache=True)
def _exchange_part(jac, kv, kg):
    """``sum_i dV_i kv_i + dG_i kg_i``: the exchange part of ``J K`` for one stage (ledger)."""
    acc = 0.0
    for i in range(kv.size):
        acc += jac[NJ_DV, i] * kv[i] + jac[NJ_DG, i] * kg[i]
    return acc


@njit(cache=True)
def network_amg_integrate(V, G, edges, cond, P, osm_conserved, green, t, t_end, h, rtol, atol,
                          h_min, t_eval, i_out, out_V, out_G, max_steps, counters, A, C, M,
                          gamma, fixed_step, checkpoint_steps, coef, eta, maxiter, drift, info,
                          finfo, lv_n, a_ip, a_dat, A_ptr, A_ind, A_dat, A_L, A_S, A_diag,
                          degree, p_ip, p_dat, P_ptr, P_ind, P_dat, v_off, X, Bv, Rv, chol,
                          order):
    """The Rodas4 time loop on a general network with AMG-preconditioned CG, compiled.

    :func:`rodas_integrate` with a :data:`NetworkAMGProblem`. ``coef`` (N_NCF, n) is the
    caller's (after a ``STATUS_AMG_REBUILD`` return its row ``NCF_S`` holds the shift the
    new hierarchy is to be built for); ``eta, maxiter, drift`` the solve fraction, the CG
    iteration limit and the hierarchy's drift limit; ``info, finfo`` as in
    :data:`NetworkAMGProblem`; ``lv_n ... order`` are :attr:`cellnet.numerics._amg.Hierarchy.arrays`.
    Arguments and returns otherwise as :func:`rodas_integrate`.
    """
    n = V.size
    problem = NetworkAMGProblem(edges, cond, P, osm_conserved, green, np.empty((N_NJ, n)),
                                coef, np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                                np.empty(n), np.empty(n), np.empty(n), np.empty((6, n)), rtol,
                                atol, eta, maxiter, drift, info, finfo, lv_n, a_ip, a_dat,
                                A_ptr, A_ind, A_dat, A_L, A_S, A_diag, degree, p_ip, p_dat,
                                P_ptr, P_ind, P_dat, v_off, X, Bv, Rv, chol, order)
    return rodas_integrate(problem, V, G, t, t_end, h, rtol, atol, h_min, t_eval, i_out,
                           out_V, out_G, V, False, max_steps, counters, A, C, M, gamma,
                           fixed_step, checkpoint_steps)
