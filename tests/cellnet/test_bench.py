"""cellnet bench: the equal-error ratio arithmetic, and a smoke run of the quick suite."""
import numpy as np
import pytest

from cellnet.app import bench


def test_equal_error_ratio_interpolates_in_log_log():
    # cellnet: error 1e-4 at 1 s, 1e-6 at 100 s (slope -1 in log-log): 1e-5 costs 10 s
    rows = [("cellnet", 1e-3, 1e-4, 1.0, 5), ("cellnet", 1e-5, 1e-6, 100.0, 50),
            ("scipy BDF", 1e-5, 1e-5, 200.0, -1), ("scipy BDF", 1e-2, 1e-2, 1.0, -1)]
    ratios = bench.equal_error_ratio(rows)
    assert len(ratios) == 1  # the scipy point outside cellnet's error range is not compared
    rtol, err, ratio = ratios[0]
    assert err == 1e-5 and ratio == pytest.approx(20.0, rel=1e-12)


def test_chain_study_errors_fall_with_tolerance_and_scipy_agrees():
    rows = bench.chain_study(400, rtols=(1e-4, 1e-7), scipy_rtols=(1e-7,), repeats=1)
    ours = [r for r in rows if r[0] == "cellnet"]
    assert ours[0][2] > ours[1][2]
    assert rows[-1][2] < 1e-5  # scipy BDF on the same ODE matches cellnet's reference


@pytest.mark.slow
def test_bench_main_runs(capsys):
    assert bench.main(["--n", "2000", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert "GB/s" in out and "streaming" in out and "start-up" in out


def test_working_set_counts_only_the_varying_parameter_rows():
    import cellnet

    uniform = cellnet.Tissue(cellnet.chain(50), E=1.0, kappa=1.0)
    assert bench.working_set(uniform) == bench.WORKING_SET
    # the benchmark chain: only E varies between cells
    assert bench.working_set(bench.benchmark_tissue(50)) == bench.WORKING_SET + 1


def test_bare_tridiagonal_solver_solves_the_chain_system():
    """The floor's solve is a real solve: with chain_setup's factors it inverts diag(s) - L."""
    from scipy.linalg import solve_banded

    from cellnet.numerics import _kernels as K

    n = 40
    rng = np.random.default_rng(2)
    s, cond = rng.uniform(0.5, 2.0, n), rng.uniform(0.1, 3.0, n - 1)
    diag_inv, upper = np.empty(n), np.empty(n - 1)
    prev_upper = 0.0
    for i in range(n):  # the factorisation chain_setup performs
        d = s[i] + (cond[i - 1] * (1.0 + prev_upper) if i > 0 else 0.0)
        d += cond[i] if i < n - 1 else 0.0
        diag_inv[i] = 1.0 / d
        if i < n - 1:
            prev_upper = upper[i] = -cond[i] / d
    b, x = rng.normal(size=n), np.empty(n)
    bench.bare_tridiagonal_solver()(diag_inv, upper, cond, b, x)
    ab = np.zeros((3, n))
    ab[0, 1:] = -cond
    ab[1] = s + np.r_[cond, 0.0] + np.r_[0.0, cond]
    ab[2, :-1] = -cond
    np.testing.assert_allclose(x, solve_banded((1, 1), ab, b), rtol=1e-12)
    assert K.RODAS_STAGES == 6  # the floor counts six solves per step
