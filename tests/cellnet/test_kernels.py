"""Every numba kernel against its plain-numpy twin (cellnet.numerics._reference) on random networks."""
import numpy as np
import pytest

from cellnet.numerics import _kernels as K
from cellnet.numerics import _reference as R
from cellnet.numerics.integrate import _SparseStageSolver


def random_network(n, seed, extra=None):
    """Random connected network: a random spanning tree plus ``extra`` random walls."""
    rng = np.random.default_rng(seed)
    order = rng.permutation(n)
    edges = [(order[i], order[rng.integers(0, i)]) for i in range(1, n)]
    extra = n if extra is None else extra
    seen = {tuple(sorted(e)) for e in edges}
    while len(edges) < n - 1 + extra:
        i, j = rng.integers(0, n, 2)
        if i != j and tuple(sorted((i, j))) not in seen:
            seen.add(tuple(sorted((i, j))))
            edges.append((i, j))
    return np.array(edges, dtype=np.int64)


def random_state(n, seed, osm_conserved):
    rng = np.random.default_rng(seed)
    G = rng.uniform(0.5, 2.0, n)
    V = G * (1.0 + rng.uniform(-0.05, 0.15, n))
    P = np.empty((K.N_PARAMS, n))
    P[K.P_E] = rng.uniform(0.5, 2.0, n)
    P[K.P_INV_TAU] = rng.uniform(0.1, 2.0, n)
    P[K.P_EPS_STAR] = rng.uniform(0.0, 0.1, n)
    P[K.P_K] = rng.uniform(0.0, 1.0, n) * (rng.random(n) < 0.5)
    P[K.P_PSI_STAR] = rng.normal(0.0, 0.1, n)
    P[K.P_CE] = rng.uniform(0.0, 1.0, n) * (rng.random(n) < 0.3)
    P[K.P_PSI_E] = rng.normal(0.0, 0.1, n)
    P[K.P_OSM] = rng.uniform(0.1, 0.5, n) * (V if osm_conserved else 1.0)
    return V, G, P


CASES = [(osm, green, seed) for osm in (False, True) for green in (False, True)
         for seed in (0, 1)]


@pytest.mark.parametrize("osm,green,seed", CASES)
def test_network_rhs_matches_reference(osm, green, seed):
    n = 40
    edges = random_network(n, seed)
    cond = np.random.default_rng(seed + 7).uniform(0.1, 10.0, edges.shape[0])
    V, G, P = random_state(n, seed, osm)
    fV, fG, psi = np.empty(n), np.empty(n), np.empty(n)
    ex = K.network_rhs(V, G, edges, cond, P, osm, green, fV, fG, psi)
    rV, rG, rpsi, rex = R.network_rhs(V, G, edges, cond, P, osm, green)
    np.testing.assert_allclose(fV, rV, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(fG, rG, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(psi, rpsi, rtol=1e-13, atol=1e-15)
    assert ex == pytest.approx(rex, rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("osm,green,seed", CASES)
def test_chain_rhs_matches_network_rhs(osm, green, seed):
    n = 30
    edges = R.chain_edges(n)
    cond = np.random.default_rng(seed).uniform(0.1, 10.0, n - 1)
    V, G, P = random_state(n, seed, osm)
    out_net = [np.empty(n) for _ in range(3)]
    out_chain = [np.empty(n) for _ in range(3)]
    e1 = K.network_rhs(V, G, edges, cond, P, osm, green, *out_net)
    e2 = K.chain_rhs(V, G, cond, P, osm, green, *out_chain)
    for a, b in zip(out_net, out_chain):
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-15)
    assert e1 == pytest.approx(e2, rel=1e-13)


def _assemble_jacobian(jac, edges, cond, n):
    L = R.laplacian(edges, cond, n).toarray()
    J = np.zeros((2 * n, 2 * n))
    J[:n, :n] = L * jac[0][None, :] + np.diag(jac[2])
    J[:n, n:] = L * jac[1][None, :] + np.diag(jac[3])
    J[n:, :n] = np.diag(jac[4])
    J[n:, n:] = np.diag(jac[5])
    return J


@pytest.mark.parametrize("osm,green,seed", CASES)
def test_jacobian_matches_reference_and_finite_differences(osm, green, seed):
    n = 25
    edges = random_network(n, seed)
    cond = np.random.default_rng(seed).uniform(0.1, 10.0, edges.shape[0])
    V, G, P = random_state(n, seed, osm)
    jac = np.empty((6, n))
    K.jacobian_diagonals(V, G, P, osm, green, jac)
    J = _assemble_jacobian(jac, edges, cond, n)
    np.testing.assert_allclose(J, R.jacobian(V, G, edges, cond, P, osm, green),
                               rtol=1e-12, atol=1e-13)
    # central differences of the reference rhs (the ramp is away from its kink here)
    y = np.r_[V, G]
    eps = 1e-6
    Jfd = np.empty_like(J)
    for c in range(2 * n):
        d = np.zeros(2 * n)
        d[c] = eps
        fp = np.r_[R.network_rhs((y + d)[:n], (y + d)[n:], edges, cond, P, osm, green)[:2]]
        fm = np.r_[R.network_rhs((y - d)[:n], (y - d)[n:], edges, cond, P, osm, green)[:2]]
        Jfd[:, c] = (fp - fm) / (2 * eps)
    a = V / G
    near_kink = np.abs(a - 1.0 - P[K.P_EPS_STAR]) < 1e-4
    rows = np.r_[np.ones(n, bool), ~near_kink]
    np.testing.assert_allclose(J[rows], Jfd[rows], rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("osm,green,seed", CASES)
@pytest.mark.parametrize("sigma", [0.5, 30.0, 1e6])
def test_stage_solve_matches_dense_solve(osm, green, seed, sigma):
    """Block elimination + Thomas (chain) and + sparse LU (network) = dense (sigma - J)^-1 R."""
    n = 20
    rng = np.random.default_rng(seed + 11)
    V, G, P = random_state(n, seed, osm)
    RV, RG = rng.normal(size=n), rng.normal(size=n)
    jac = np.empty((6, n))
    coef = np.empty((4, n))
    K.jacobian_diagonals(V, G, P, osm, green, jac)
    assert K.stage_coefficients(jac, sigma, coef) or sigma < 1.0
    if not K.stage_coefficients(jac, sigma, coef):
        pytest.skip("step too long for this state: the stepper would shorten it")
    Q, b = np.empty(n), np.empty(n)
    KV, KG = np.empty(n), np.empty(n)
    # chain path: the fused setup sweep, then the two-sweep stage kernel
    cond = rng.uniform(0.1, 10.0, n - 1)
    edges = R.chain_edges(n)
    exchange = K.has_exchange(P)
    cjac, ccoef = np.empty((3, n)), np.empty((3, n))
    diag_inv, upper = np.empty(n), np.empty(n - 1)
    pstep = K.parameter_steps(P)
    assert K.chain_setup(V, G, cond, P, pstep, osm, green, exchange, sigma, cjac, ccoef,
                         diag_inv, upper)
    np.testing.assert_allclose(cjac, jac[1:4], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(ccoef[:2], coef[:2], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(1.0 / ccoef[2], coef[2], rtol=1e-13)
    KVs, KGs = np.zeros((6, n)), np.zeros((6, n))
    work = [np.empty(n) for _ in range(4)]
    ok, _, _ = K.chain_stage(0, V, G, KVs, KGs, RV, RG, cond, P, pstep, osm, green,
                             exchange, cjac,
                             ccoef, diag_inv, upper, K.RODAS_A, K.RODAS_C, 0.1, *work, False)
    assert ok
    rKV, rKG = R.stage_solve(V, G, edges, cond, P, osm, green, sigma, RV, RG)
    scale = np.max(np.abs(np.r_[rKV, rKG]))
    np.testing.assert_allclose(KVs[0], rKV, atol=1e-10 * scale)
    np.testing.assert_allclose(KGs[0], rKG, atol=1e-10 * scale)
    # a later stage: R = f(Y_s) + sum_j C_sj K_j / h with Y_s = y0 + sum_j A_sj K_j
    h = 0.05
    KVs[:2] = 1e-3 * rng.normal(size=(2, n))
    KGs[:2] = 1e-3 * rng.normal(size=(2, n))
    ok, ex, lin = K.chain_stage(2, V, G, KVs, KGs, RV, RG, cond, P, pstep, osm, green,
                                exchange,
                                cjac, ccoef, diag_inv, upper, K.RODAS_A, K.RODAS_C, h, *work,
                                True)
    YV = V + K.RODAS_A[2, :2] @ KVs[:2]
    YG = G + K.RODAS_A[2, :2] @ KGs[:2]
    np.testing.assert_allclose(work[2], YV, rtol=1e-14)  # the kept stage value
    np.testing.assert_allclose(work[3], YG, rtol=1e-14)
    fV, fG, _, rex = R.network_rhs(YV, YG, edges, cond, P, osm, green)
    rKV, rKG = R.stage_solve(V, G, edges, cond, P, osm, green, sigma,
                             fV + K.RODAS_C[2, :2] / h @ KVs[:2],
                             fG + K.RODAS_C[2, :2] / h @ KGs[:2])
    scale = np.max(np.abs(np.r_[rKV, rKG]))
    np.testing.assert_allclose(KVs[2], rKV, atol=1e-10 * scale)
    np.testing.assert_allclose(KGs[2], rKG, atol=1e-10 * scale)
    assert ex == pytest.approx(rex, rel=1e-12, abs=1e-15)
    # the exchange part of J K_s, for the water ledger
    rlin = jac[2] @ KVs[2] + jac[3] @ KGs[2]
    assert lin == pytest.approx(rlin, rel=1e-12, abs=1e-14 * scale)
    # general network path
    edges = random_network(n, seed)
    cond = rng.uniform(0.1, 10.0, edges.shape[0])
    solver = _SparseStageSolver(edges, cond, n)
    K.stage_rhs_reduce(jac, coef, RV, RG, Q, b)
    b += solver.laplacian @ (jac[1] * Q)
    solver.factor(coef[3])
    K.stage_back_substitute(coef, Q, solver.solve(b), KV, KG)
    rKV, rKG = R.stage_solve(V, G, edges, cond, P, osm, green, sigma, RV, RG)
    scale = np.max(np.abs(np.r_[rKV, rKG]))
    np.testing.assert_allclose(KV, rKV, atol=1e-10 * scale)
    np.testing.assert_allclose(KG, rKG, atol=1e-10 * scale)


def test_growth_rate_matches_reference():
    a = np.linspace(0.9, 1.3, 401)
    # off the kink: there a 1-ulp rounding difference may flip the branch legitimately
    a = a[(np.abs(a - 1.05) > 1e-12) & (np.abs(a * a - 1.05**2) > 1e-12)]
    for green in (False, True):
        g = np.array([K.growth_rate(x, 0.05, 2.0, green) for x in a])
        rg, rdg = R.growth_rate(a, 0.05, 2.0, green)
        np.testing.assert_allclose(g[:, 0], rg, rtol=1e-13, atol=1e-16)
        np.testing.assert_allclose(g[:, 1], rdg, rtol=1e-14, atol=0)
    # exact ramp: zero at and below the threshold, never smoothed
    assert K.growth_rate(1.25, 0.25, 1.0, False) == (0.0, 0.0)
    assert K.growth_rate(1.5, 0.5, 1.0, True) == (0.0, 0.0)
    assert K.growth_rate(1.0, 0.25, 1.0, False) == (0.0, 0.0)


def test_stage_combination_error_norm_and_hermite_match_reference():
    rng = np.random.default_rng(3)
    n = 50
    V, G = rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 2.0, n)
    KV, KG = 1e-3 * rng.normal(size=(6, n)), 1e-3 * rng.normal(size=(6, n))
    M = K.RODAS_M
    V1, G1 = V + M @ KV, G + M @ KG
    err = R.error_norm(KV[-1], KG[-1], V, G, V1, G1, 1e-6, 1e-9)
    # generic combination, and the stiffly accurate one from the last stage value
    YV, YG = V + K.RODAS_A[5, :5] @ KV[:5], G + K.RODAS_A[5, :5] @ KG[:5]
    assert K.stiffly_accurate_tableau(K.RODAS_A, M)
    for stiffly in (False, True):
        out_V, out_G = np.empty(n), np.empty(n)
        ok, e = K.combine_stages(V, G, KV, KG, M, YV, YG, stiffly, 1e-6, 1e-9, out_V, out_G)
        assert ok and e == pytest.approx(err, rel=1e-10)
        np.testing.assert_allclose(out_V, V1, rtol=1e-14)
        np.testing.assert_allclose(out_G, G1, rtol=1e-14)
    KV[2, 7] = -1e3  # a negative new volume: not physical
    assert not K.combine_stages(V, G, KV, KG, M, YV, YG, False, 1e-6, 1e-9, out_V, out_G)[0]
    y0, f0, y1, f1 = (rng.normal(size=n) for _ in range(4))
    out = np.empty(n)
    for t in (0.3, 0.77, 1.0):
        K.hermite(0.2, 1.0, y0, f0, y1, f1, t, out)
        np.testing.assert_allclose(out, R.hermite(0.2, 1.0, y0, f0, y1, f1, t), rtol=1e-12,
                                   atol=1e-14)


def test_rodas4_tableau_has_order_four():
    """The tableau alone, on a scalar nonlinear problem with fixed steps: order 4."""
    A, C, M, gamma = K.RODAS_A, K.RODAS_C, K.RODAS_M, K.RODAS_GAMMA

    def f(y):
        return -y * y + np.sin(y)

    def dfdy(y):
        return -2 * y + np.cos(y)

    def run(nsteps):
        y, h = 1.5, 1.0 / nsteps
        for _ in range(nsteps):
            W = 1.0 / (h * gamma) - dfdy(y)
            k = []
            for s in range(6):
                Y = y + sum(A[s, j] * k[j] for j in range(s))
                k.append((f(Y) + sum(C[s, j] / h * k[j] for j in range(s))) / W)
            y = y + sum(M[j] * k[j] for j in range(6))
        return y

    ref = run(2048)
    errs = [abs(run(n) - ref) for n in (8, 16, 32)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.3), orders


@pytest.mark.parametrize("osm", [False, True])
def test_chain_kernels_skip_absent_exchange_exactly(osm):
    """Without exchange the sweeps skip those terms; the result is what the full terms give."""
    n = 30
    V, G, P = random_state(n, 5, osm)
    P[K.P_K] = 0.0
    P[K.P_CE] = 0.0
    assert not K.has_exchange(P)
    Pk = P.copy()
    Pk[K.P_CE, 17] = 1e-300  # one outer wall, too weak to change anything: exchange is on
    assert K.has_exchange(Pk)
    cond = np.random.default_rng(5).uniform(0.1, 10.0, n - 1)
    sigma, h = 40.0, 0.1
    rng = np.random.default_rng(6)
    pstep = K.parameter_steps(P)
    results = []
    for exchange in (False, True):
        jac, coef = np.empty((3, n)), np.empty((3, n))
        diag_inv, upper = np.empty(n), np.empty(n - 1)
        assert K.chain_setup(V, G, cond, P, pstep, osm, False, exchange, sigma, jac,
                             coef, diag_inv, upper)
        KV, KG = np.zeros((6, n)), np.zeros((6, n))
        KV[:3] = 1e-3 * rng.normal(size=(3, n))
        KG[:3] = 1e-3 * rng.normal(size=(3, n))
        fV0, fG0 = rng.normal(size=n), rng.normal(size=n)
        work = [np.empty(n) for _ in range(4)]
        ok, flux, lin = K.chain_stage(3, V, G, KV, KG, fV0, fG0, cond, P, pstep, osm,
                                      False, exchange, jac, coef, diag_inv, upper, K.RODAS_A,
                                      K.RODAS_C, h, *work, False)
        assert ok and flux == 0.0 and lin == 0.0
        results.append((jac.copy(), coef.copy(), KV[3].copy(), KG[3].copy()))
        rng = np.random.default_rng(6)
    for a, b in zip(*results):
        np.testing.assert_array_equal(a, b)


def test_uniform_parameter_rows_are_read_once_and_change_nothing():
    """Rows equal in every cell are read at one index; the results are bit for bit equal."""
    n = 25
    V, G, P = random_state(n, 8, False)
    P[K.P_INV_TAU] = 0.7
    P[K.P_K] = 0.0
    P[K.P_PSI_E] = -0.1
    pstep = K.parameter_steps(P)
    expected = np.ones(K.N_PARAMS, dtype=np.int64)
    expected[[K.P_INV_TAU, K.P_K, K.P_PSI_E]] = 0
    np.testing.assert_array_equal(pstep, expected)
    cond = np.random.default_rng(8).uniform(0.1, 10.0, n - 1)
    rng = np.random.default_rng(9)
    KV0, KG0 = 1e-3 * rng.normal(size=(6, n)), 1e-3 * rng.normal(size=(6, n))
    fV0, fG0 = rng.normal(size=n), rng.normal(size=n)
    results = []
    for steps in (pstep, np.ones(K.N_PARAMS, dtype=np.int64)):
        jac, coef = np.empty((3, n)), np.empty((3, n))
        diag_inv, upper = np.empty(n), np.empty(n - 1)
        assert K.chain_setup(V, G, cond, P, steps, False, True, True, 30.0, jac, coef,
                             diag_inv, upper)
        KV, KG = KV0.copy(), KG0.copy()
        out = K.chain_stage(4, V, G, KV, KG, fV0, fG0, cond, P, steps, False, True, True,
                            jac, coef, diag_inv, upper, K.RODAS_A, K.RODAS_C, 0.05,
                            *[np.empty(n) for _ in range(4)], False)
        results.append((jac, coef, diag_inv, KV[4], KG[4], np.array(out[1:])))
    for a, b in zip(*results):
        np.testing.assert_array_equal(a, b)


def test_chain_stages_never_produce_subnormal_numbers():
    """A disturbance decaying along a chain without exchange would underflow into subnormal
    numbers that stay at the smallest one for the rest of the chain (each costs a
    ~100-cycle assist on x86: 8x slower steps); the Thomas recurrences flush them to zero."""
    import cellnet

    n = 20_000
    E = np.where(np.arange(n) < n // 2, 1.0, 0.7)
    tissue = cellnet.Tissue(cellnet.chain(n), E=E, kappa=1e4)
    V, G = tissue._initial_state(0.03)
    P = tissue._parameter_array(tissue.pi * V)
    cond = tissue.conductance
    pstep, exchange = K.parameter_steps(P), K.has_exchange(P)
    assert not exchange
    jac, coef = np.empty((3, n)), np.empty((3, n))
    diag_inv, upper = np.empty(n), np.empty(n - 1)
    assert K.chain_setup(V, G, cond, P, pstep, False, False, exchange, 400.0, jac, coef,
                         diag_inv, upper)
    fV0, fG0, psi = np.empty(n), np.empty(n), np.empty(n)
    K.chain_rhs(V, G, cond, P, False, False, fV0, fG0, psi)
    KV, KG = np.zeros((6, n)), np.zeros((6, n))
    work = [np.empty(n) for _ in range(4)]
    for s in range(6):
        assert K.chain_stage(s, V, G, KV, KG, fV0, fG0, cond, P, pstep, False, False, exchange,
                             jac, coef, diag_inv, upper, K.RODAS_A, K.RODAS_C, 0.01, *work,
                             False)[0]
    tiny = np.finfo(float).tiny
    for arr in (KV, KG, work[1]):
        assert not np.any((arr != 0.0) & (np.abs(arr) < tiny))
    # the disturbance is resolved near the step and exactly zero far from it
    assert np.abs(KV[:, n // 2 - 5:n // 2 + 5]).max() > 1e-6
    assert np.all(KV[:, :n // 4] == 0.0)
