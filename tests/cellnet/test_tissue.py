"""The network model: conservation, accuracy, temporal order, steady states, bad input."""
import warnings

import numpy as np
import pytest

import cellnet
from cellnet.numerics import _reference as R
from cellnet.tissues.network import CellNetwork


def step_chain(n, lh_over_l, **kw):
    """Chain with a stiffness step at its middle, ``L_h/l`` set through kappa (l = E = tau = 1)."""
    net = cellnet.chain(n, 1.0)
    E = np.where(np.arange(n) < n // 2, 1.0, 0.7)
    params = dict(E=E, tau=1.0, eps_star=0.01, kappa=lh_over_l**2)
    params.update(kw)
    return cellnet.Tissue(net, **params)


# -- conservation ------------------------------------------------------------------------

@pytest.mark.parametrize("growth", ["linear", "green"])
@pytest.mark.parametrize("osmolytes", ["fixed", "conserved"])
def test_closed_chain_conserves_water_to_round_off(growth, osmolytes):
    tissue = step_chain(64, 10.0, growth=growth, osmolytes=osmolytes,
                        pi=0.2 if osmolytes == "conserved" else 0.0)
    strain0 = np.linspace(0.0, 0.1, 64)  # non-uniform start: water moves along the chain
    res = tissue.simulate((0.0, 20.0), strain0=strain0, rtol=1e-6)
    total = res.volume.sum(axis=1)
    assert np.max(np.abs(total / total[0] - 1.0)) < 1e-12
    assert np.ptp(res.pressure[-1]) > 0  # the step keeps pressures non-uniform
    assert np.all(np.diff(res.grown_volume.sum(axis=1)) >= 0)  # growth only adds


def test_closed_lattice_conserves_water_to_round_off():
    net = cellnet.square_lattice(12, 9)
    x = net.position[:, 0]
    tissue = cellnet.Tissue(net, E=np.where(x < 6, 1.0, 0.6), kappa=30.0, eps_star=0.02)
    res = tissue.simulate((0.0, 5.0), strain0=0.08 + 0.02 * np.sin(x), rtol=1e-6)
    assert res.stats["linear_solver"].startswith("sparse LU")
    total = res.volume.sum(axis=1)
    assert np.max(np.abs(total / total[0] - 1.0)) < 1e-12


def test_division_conserves_water_and_keeps_mean_length():
    tissue = step_chain(16, 3.0, k=1.0, psi_star=0.3, division=True, eps_star=0.0)
    res = tissue.simulate((0.0, 12.0), strain0=0.05, rtol=1e-7)
    assert res.stats["divisions"] > 16
    assert res.n_cells[-1] > 2 * 16
    # water balance across divisions: volume change = water taken up from outside
    assert abs(res.stats["water_balance_error"]) < 1e-12
    # each cell stays between its birth size and twice that (mean grown length bounded)
    mean_G = np.array([g.mean() for g in res.grown_volume])
    assert np.all(mean_G[len(mean_G) // 2:] < 2.0) and np.all(mean_G > 0.5)
    # division splits equally: the total grown volume is continuous through divisions
    total_G = np.array([g.sum() for g in res.grown_volume])
    assert np.all(np.diff(total_G) > 0)


@pytest.mark.parametrize("where", ["bulk", "outer"])
def test_open_network_balances_exchange(where):
    net = cellnet.square_lattice(8, 6) if where == "outer" else cellnet.chain(40)
    kw = (dict(kappa_outer=2.0, psi_outer=0.1) if where == "outer"
          else dict(k=np.linspace(0, 2, 40), psi_star=0.1))
    tissue = cellnet.Tissue(net, kappa=5.0, eps_star=0.02, **kw)
    t_eval = np.linspace(0.0, 3.0, 3001)
    res = tissue.simulate((0.0, 3.0), strain0=0.0, rtol=1e-9, t_eval=t_eval)
    dV = res.volume[-1].sum() - res.volume[0].sum()
    # the scheme's own ledger: exact up to round-off
    assert abs(dV - res.stats["exchanged_volume"]) < 1e-12 * res.volume[0].sum()
    assert abs(res.stats["water_balance_error"]) < 1e-12
    # an independent quadrature of the exchange flux along the trajectory
    P = tissue._parameter_array(None)
    flux = []
    for V, G in zip(res.volume, res.grown_volume):
        flux.append(R.network_rhs(V, G, net.edges, tissue.conductance, P, False, False)[3])
    from scipy.integrate import simpson
    assert simpson(flux, x=t_eval) == pytest.approx(dV, rel=1e-6)
    assert dV > 0


# -- accuracy ---------------------------------------------------------------------------

def _scipy_reference(tissue, strain0, t_end):
    from scipy.integrate import solve_ivp

    net = tissue.network
    n = net.n_cells
    V0, G0 = tissue._initial_state(strain0)
    P = tissue._parameter_array(tissue.pi * V0)
    osm = tissue.osmolytes == "conserved"
    green = tissue.growth == "green"

    def f(t, y):
        fV, fG, _, _ = R.network_rhs(y[:n], y[n:], net.edges, tissue.conductance, P, osm,
                                     green)
        return np.r_[fV, fG]

    def jac(t, y):
        return R.jacobian(y[:n], y[n:], net.edges, tissue.conductance, P, osm, green)

    sol = solve_ivp(f, (0.0, t_end), np.r_[V0, G0], method="Radau", jac=jac, rtol=1e-12,
                    atol=1e-14)
    return sol.y[:n, -1], sol.y[n:, -1]


@pytest.mark.parametrize("lh_over_l", [0.1, 1.0, 10.0, 100.0, 1000.0])
def test_accurate_positive_runs_across_stiffness(lh_over_l):
    """L_h/l from 0.1 (non-stiff) to 1000 (hydraulic rate 1e6 x growth) against scipy Radau."""
    n = 24
    tissue = step_chain(n, lh_over_l, k=0.5, psi_star=0.06)
    strain0 = 0.02 + 0.04 * (np.arange(n) % 3 == 0)
    res = tissue.simulate((0.0, 2.0), strain0=strain0, rtol=1e-8, t_eval=[0.0, 1e-4, 2.0])
    assert np.all(np.isfinite(res.volume)) and np.all(res.volume > 0)
    V_ref, G_ref = _scipy_reference(tissue, strain0, 2.0)
    assert np.max(np.abs(res.volume[-1] / V_ref - 1)) < 1e-6
    assert np.max(np.abs(res.grown_volume[-1] / G_ref - 1)) < 1e-6


EXCHANGES = {"none": dict(),
             "bulk": dict(k=1.0, psi_star=0.05),
             "outer walls": dict(kappa_outer=2.0, psi_outer=0.04)}


@pytest.mark.parametrize("growth", ["linear", "green"])
@pytest.mark.parametrize("osmolytes", ["fixed", "conserved"])
@pytest.mark.parametrize("exchange", list(EXCHANGES))
@pytest.mark.parametrize("per_cell", [False, True])
def test_chain_and_sparse_paths_agree(growth, osmolytes, exchange, per_cell):
    """The compiled chain loop (fused sweeps, skipped exchange terms, uniform rows read at one
    index) against the general network path on the same chain, in every mode."""
    n = 50
    kw = dict(EXCHANGES[exchange], growth=growth, osmolytes=osmolytes, pi=0.1)
    if per_cell:  # every parameter row varies between cells
        ramp = 1.0 + 0.1 * np.sin(np.arange(n))
        kw.update(tau=ramp, eps_star=0.01 * ramp, pi=0.1 * ramp)
        for key in ("k", "psi_star", "kappa_outer", "psi_outer"):
            if key in kw:
                kw[key] = kw[key] * ramp
    tissue = step_chain(n, 30.0, **kw)
    a = tissue.simulate((0.0, 1.0), strain0=0.05, rtol=1e-7)
    tissue.is_chain = False  # force the general path on the same chain
    b = tissue.simulate((0.0, 1.0), strain0=0.05, rtol=1e-7)
    assert a.stats["steps"] == b.stats["steps"]
    np.testing.assert_allclose(a.volume, b.volume, rtol=1e-11)
    np.testing.assert_allclose(a.grown_volume, b.grown_volume, rtol=1e-11)
    assert a.stats["exchanged_volume"] == pytest.approx(b.stats["exchanged_volume"],
                                                        rel=1e-9, abs=1e-13)
    assert abs(a.stats["water_balance_error"]) < 1e-12
    if exchange == "none":
        assert a.stats["exchanged_volume"] == 0.0


@pytest.mark.parametrize("chain", [True, False])
def test_temporal_order_is_four(chain):
    """Fixed steps, smooth regime (every cell above its threshold): global error O(h^4)."""
    tissue = step_chain(20, 5.0, k=1.0, psi_star=0.1, eps_star=0.0)
    tissue.is_chain = chain
    strain0 = 0.05 + 0.03 * np.cos(np.arange(20))
    kw = dict(strain0=strain0, t_eval=[1.0])
    ref = tissue.simulate((0.0, 1.0), fixed_step=1 / 512, **kw).volume[-1]
    errs = [np.max(np.abs(tissue.simulate((0.0, 1.0), fixed_step=1 / m, **kw).volume[-1] - ref))
            for m in (8, 16, 32)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 4.0) < 0.35), orders


def test_error_follows_tolerance():
    tissue = step_chain(30, 50.0, k=1.0, psi_star=0.06)
    ref = tissue.simulate((0.0, 1.0), strain0=0.03, rtol=1e-12, t_eval=[1.0]).volume[-1]
    errs = []
    for rtol in (1e-4, 1e-6, 1e-8):
        v = tissue.simulate((0.0, 1.0), strain0=0.03, rtol=rtol, t_eval=[1.0]).volume[-1]
        errs.append(np.max(np.abs(v / ref - 1)))
    assert errs[0] > errs[1] > errs[2]
    assert errs[1] < 1e-5


# -- steady state -----------------------------------------------------------------------

def lateral_chain(n, c_e):
    """A chain whose cells all have a lateral outer wall of area 1 (exchange everywhere)."""
    net = cellnet.chain(n)
    return CellNetwork(net.volume, net.position, net.edges, net.wall_area, net.distance,
                       outer_area=np.ones(n)), c_e


def test_steady_state_step_in_outer_potential_is_exact_discrete_solution():
    n, n0, delta = 200, 100, 0.01
    net, c_e = lateral_chain(n, 0.04)
    c = 1.0
    psi_e = np.where(np.arange(n) < n0, 0.0, delta)
    tissue = cellnet.Tissue(net, kappa=c, kappa_outer=c_e, psi_outer=psi_e, E=2.0)
    ss = tissue.steady_state()
    # exact solution of c (psi_{i+1} - 2 psi_i + psi_{i-1}) = c_e (psi_i - psi_e_i) on the
    # infinite chain: geometric decay r per cell with r + 1/r = 2 + c_e/c
    r = 1 + c_e / (2 * c) - np.sqrt((1 + c_e / (2 * c)) ** 2 - 1)
    i = np.arange(n)
    exact = np.where(i < n0, delta * r ** (n0 - i) / (1 + r),
                     delta - delta * r ** (i - n0 + 1) / (1 + r))
    np.testing.assert_allclose(ss.water_potential, exact, atol=1e-14 + delta * r ** 60)
    # per-cell decay rate: cosh(q h) = 1 + m h^2/2 with m h^2 = c_e/c (docs/theory/homogenisation.rst)
    dev = ss.water_potential[n0:n0 + 20] - delta
    q = -np.log(dev[1:] / dev[:-1])
    np.testing.assert_allclose(np.cosh(q), 1 + c_e / (2 * c), rtol=1e-10)
    assert ss.newton_iterations <= 2


def test_steady_state_bulk_exchange_solves_the_nonlinear_balance():
    tissue = step_chain(60, 4.0, k=np.linspace(0.2, 1.0, 60),
                        psi_star=np.where(np.arange(60) < 30, 0.0, 0.05), pi=0.3,
                        osmolytes="conserved")
    ss = tissue.steady_state()
    assert ss.residual < 1e-13
    # the dynamics without growth relax to it
    slow = cellnet.Tissue(tissue.network, E=tissue.E, tau=np.inf, kappa=tissue.kappa,
                          k=tissue.k, psi_star=tissue.psi_star, pi=0.3, osmolytes="conserved")
    res = slow.simulate((0.0, 400.0), rtol=1e-10, t_eval=[400.0])
    np.testing.assert_allclose(res.volume[-1], ss.volume, rtol=1e-8)


def test_steady_state_needs_exchange():
    with pytest.raises(ValueError, match="^steady_state"):
        step_chain(5, 1.0).steady_state()


# -- bad input ----------------------------------------------------------------------------

@pytest.mark.parametrize("kw,name", [
    (dict(kappa=-1.0), "kappa"),
    (dict(E=np.nan), "E"),
    (dict(E=0.0), "E"),
    (dict(tau=-2.0), "tau"),
    (dict(k=np.array([1.0, -1.0, 0.0, 0.0])), "k"),
    (dict(pi=np.ones(3)), "pi"),
    (dict(eps_star=-0.1), "eps_star"),
    (dict(kappa=np.ones(5)), "kappa"),
    (dict(psi_star=np.inf), "psi_star"),
    (dict(growth="cubic"), "growth"),
    (dict(osmolytes="dynamic"), "osmolytes"),
    (dict(kappa_outer=-1.0), "kappa_outer"),
    (dict(E=lambda x: np.ones(2)), "E"),
    (dict(membrane_kappa=0.0), "membrane_kappa"),
])
def test_bad_parameters_are_refused_by_name(kw, name):
    with pytest.raises(ValueError, match=f"^{name}"):
        cellnet.Tissue(cellnet.chain(4), **kw)


@pytest.mark.parametrize("kw,name", [
    (dict(t_span=(1.0, 0.0)), "t_span"),
    (dict(t_span=(0.0, np.nan)), "t_span"),
    (dict(t_eval=[0.5, 0.2]), "t_eval"),
    (dict(t_eval=[2.0]), "t_eval"),
    (dict(strain0=np.ones(3)), "strain0"),
    (dict(strain0=-1.5), "strain0"),
    (dict(rtol=0.0), "rtol"),
    (dict(atol=-1.0), "atol"),
])
def test_bad_run_arguments_are_refused_by_name(kw, name):
    args = dict(t_span=(0.0, 1.0))
    args.update(kw)
    t_span = args.pop("t_span")
    with pytest.raises(ValueError, match=f"^{name}"):
        cellnet.Tissue(cellnet.chain(4)).simulate(t_span, **args)


def test_bad_networks_are_refused():
    with pytest.raises(ValueError, match="^network"):
        cellnet.Tissue("not a network")
    with pytest.raises(ValueError):
        CellNetwork(np.ones(3), np.zeros((3, 1)), np.array([[0, 1]]), np.ones(1),
                    np.ones(1))  # cell 2 is disconnected
    with pytest.raises(ValueError):
        CellNetwork(np.ones(0), np.zeros((0, 1)), np.zeros((0, 2), int), np.ones(0),
                    np.ones(0))
    with pytest.raises(ValueError, match="^division"):
        cellnet.Tissue(cellnet.square_lattice(3, 3), division=True)


def test_failed_run_reports_where_and_keeps_partial_result():
    tissue = step_chain(10, 100.0, k=1.0, psi_star=0.05)
    with pytest.raises(cellnet.IntegrationError, match="t=") as info:
        tissue.simulate((0.0, 1.0), strain0=0.03, max_steps=3)
    partial = info.value.partial
    assert partial is not None and not partial.success
    assert partial.t.size >= 1 and np.all(np.isfinite(partial.volume))


def test_amg_path_matches_sparse_lu():
    """The large-network path (CG + smoothed-aggregation AMG) on a forced small case."""
    net = cellnet.hex_lattice(15, 12)
    x = net.position[:, 0]
    tissue = cellnet.Tissue(net, E=np.where(x < 7, 1.0, 0.7), kappa=50.0, kappa_outer=1.0,
                            psi_outer=0.05, eps_star=0.01)
    lu = tissue.simulate((0.0, 1.0), strain0=0.03, rtol=1e-7, t_eval=[1.0])
    amg = tissue.simulate((0.0, 1.0), strain0=0.03, rtol=1e-7, t_eval=[1.0], solver="amg")
    assert amg.stats["linear_solver"].startswith("CG")
    np.testing.assert_allclose(amg.volume, lu.volume, rtol=1e-9)
    assert abs(amg.stats["water_balance_error"]) < 1e-9


def test_voronoi_tissue_runs_on_the_sparse_path():
    net = cellnet.voronoi_tissue(60, box=(6.0, 6.0), seed=2, periodic=False)
    tissue = cellnet.Tissue(net, kappa=10.0, kappa_outer=0.5, psi_outer=0.08,
                            E=lambda p: 1.0 - 0.3 * (p[:, 0] > 3.0))
    res = tissue.simulate((0.0, 2.0), rtol=1e-6)
    assert np.all(res.volume > 0) and abs(res.stats["water_balance_error"]) < 1e-12
    # water enters through the rim: the growing tissue's volume increases
    assert res.volume[-1].sum() > res.volume[0].sum()


def test_a_chain_run_compiles_only_the_chain_kernels():
    """In a fresh process a chain simulation compiles (or loads) the compiled chain loop and
    its right-hand side, nothing of the network path, and imports no continuum solver."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import cellnet\n"
        "from numba.core.registry import CPUDispatcher\n"
        "from cellnet.numerics import _kernels as K\n"
        "cellnet.Tissue(cellnet.chain(50), E=1.0, kappa=4.0).simulate((0, 1), strain0=0.03)\n"
        "used = sorted(n for n in dir(K) if isinstance(getattr(K, n), CPUDispatcher)\n"
        "              and getattr(K, n).signatures)\n"
        "print(' '.join(used))\n"
        "print('continuum.rod' in sys.modules, 'scipy.spatial' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[0].split() == ["chain_integrate", "chain_rhs"]
    assert out[1] == "False False"
