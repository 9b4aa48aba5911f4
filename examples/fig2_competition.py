"""Fig. 2 of the paper: hydraulic competition across a stiffness step (Sec. 3.2).

(a) normalised pressure p(s)/p*, (b) expansion rate v'(s), for k = 1, 3, 5 with eta = 0.3 and
p* - eps* = 0.05 (p* = 0.15, eps* = 0.1; the paper does not give eps* itself).  Coloured
solid lines: the first-order closed form (eqn asymptotic-pressure, continuum.asymptotics);
dashed: the K = 0 (no longitudinal flux) solution; black: the k -> 0 limit (with the missing
factor eps*, docs/theory/errata.rst) and the k -> inf limit; dots: the full nonlinear steady solution
(continuum.steady.self_similar, exact ramp) at the same eta = 0.3, for comparison.  Inset:
transition length L_c = -Delta p/(2 p'(0)) against k (the length the text describes; the
paper's literal -p'(0)/(2 Delta p) is its inverse over 4), closed form and full solution.

Usage: python examples/fig2_competition.py [--out DIR] [--quick]   (default examples/output/;
--quick: fewer full solutions in the inset, as the tests run it)
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from continuum import asymptotics as A  # noqa: E402
from continuum.rod import step_stiffness  # noqa: E402
from continuum.steady import self_similar  # noqa: E402

ETA, P_STAR, EPS_STAR = 0.3, 0.15, 0.1
KS = (1.0, 3.0, 5.0)
COLORS = ("tab:blue", "tab:orange", "tab:green")


def full_transition_length(k):
    """L_c = -Delta p/(2 p'(0)) of the full solution, Delta p between the far fields."""
    r = self_similar(step_stiffness(ETA), k=k, p_star=P_STAR, eps_star=EPS_STAR,
                     domain=(-40.0, 40.0))
    return -(r.p[0] - r.p[-1]) / (2.0 * r.pressure_gradient(0.0))


def main(argv=None):
    """Draw the figure; return its key numbers (a flat dict, checked by the tests)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                  "output"))
    ap.add_argument("--quick", action="store_true", help="fewer full solutions in the inset")
    args = ap.parse_args(argv)
    numbers = {}
    os.makedirs(args.out, exist_ok=True)
    par = dict(eta=ETA, p_star=P_STAR, eps_star=EPS_STAR)
    s = np.linspace(-6.0, 6.0, 1201)
    sl, sr = s[s < 0], s[s >= 0]
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.8))
    for k, c in zip(KS, COLORS):
        p = A.competition_asymptotic(s, k=k, **par)
        dv = A.competition_velocity_gradient(s, k=k, **par)
        p_nf, dv_nf = A.competition_no_flux(s, k=k, **par)
        ax[0].plot(s, p / P_STAR, color=c, lw=2, label=f"k = {k:g}")
        ax[0].plot(s, p_nf / P_STAR, color=c, ls="--", lw=1)
        for part in (s < 0, s >= 0):
            ax[1].plot(s[part], dv[part], color=c, lw=2)
            ax[1].plot(s[part], dv_nf[part], color=c, ls="--", lw=1)
        full = self_similar(step_stiffness(ETA), k=k, p_star=P_STAR, eps_star=EPS_STAR)
        sf = np.linspace(-6.0, 6.0, 49)
        ax[0].plot(sf, full.pressure(sf) / P_STAR, "o", ms=3, color=c, mfc="none")
        ax[1].plot(sf, full.velocity_gradient(sf), "o", ms=3, color=c, mfc="none")
        gap = float(np.max(np.abs(full.pressure(s) - p)))
        drop = float(A.pressure_drop(k=k, **par))
        residual = max(full.residual.values())
        print(f"k = {k:g}: max |p_full - p_asym| = {gap:.3e} (Delta p = {drop:.3e}); "
              f"full-solution residual {residual:.1e}; threshold crossings {full.crossings}")
        numbers.update({f"k={k:g} max|p_full-p_asym|": gap, f"k={k:g} Delta p": drop,
                        f"k={k:g} p_full(0)": float(full.pressure(np.array([0.0]))[0]),
                        f"k={k:g} residual_error": float(residual)})
    # limits
    p0k = A.competition_small_k(s, eta=ETA, eps_star=EPS_STAR)
    ax[0].plot(s, p0k / P_STAR, "k-", lw=1.2, label=r"$k\to 0$")
    ax[0].plot(s, np.ones_like(s), "k-", lw=1.2, alpha=0.6, label=r"$k\to\infty$")
    dv0 = A.competition_small_k_velocity_gradient(s, eta=ETA, eps_star=EPS_STAR)
    ax[1].plot(sl, dv0[s < 0], "k-", lw=1.2)
    ax[1].plot(sr, dv0[s >= 0], "k-", lw=1.2)
    # k -> inf: p = p*, v' = (p* - eps*) + eta p* theta(s)
    ax[1].plot(sl, np.full(sl.size, P_STAR - EPS_STAR), "k-", lw=1.2, alpha=0.6)
    ax[1].plot(sr, np.full(sr.size, P_STAR - EPS_STAR + ETA * P_STAR), "k-", lw=1.2, alpha=0.6)
    ax[0].plot([], [], "k--", lw=1, label="K = 0 (no flux)")
    ax[0].plot([], [], "ko", ms=3, mfc="none", label="full steady solution")
    ax[0].set_xlabel("s"); ax[0].set_ylabel(r"$p/p^*$"); ax[0].set_title("(a)")
    ax[1].set_xlabel("s"); ax[1].set_ylabel(r"$v'$"); ax[1].set_title("(b)")
    ax[0].legend(loc="lower left", fontsize=7)
    ax[0].set_ylim(0.1, 1.05)
    # inset: L_c(k)
    ins = ax[0].inset_axes([0.58, 0.05, 0.39, 0.3])
    kk = np.logspace(-2, 2, 81)
    Lc = [A.transition_length(k=k, p_star=P_STAR, eps_star=EPS_STAR) for k in kk]
    ins.semilogx(kk, Lc, "k-", lw=1)
    kf = np.array([0.3, 3.0] if args.quick else [0.1, 0.3, 1.0, 3.0, 10.0, 30.0])
    Lc_full = [full_transition_length(k) for k in kf]
    ins.semilogx(kf, Lc_full, "ko", ms=3, mfc="none")
    for k, L in zip(kf, Lc_full):
        numbers[f"k={k:g} L_c full"] = float(L)
        numbers[f"k={k:g} L_c closed form"] = float(
            A.transition_length(k=k, p_star=P_STAR, eps_star=EPS_STAR))
    ins.set_xlabel("k", fontsize=7, labelpad=0); ins.set_ylabel(r"$L_c$", fontsize=8)
    ins.tick_params(labelsize=7)
    fig.suptitle(rf"Hydraulic competition, $\eta$ = {ETA}, $p^*-\epsilon^*$ = "
                 f"{P_STAR - EPS_STAR:g} ($p^*$ = {P_STAR}, $\\epsilon^*$ = {EPS_STAR})")
    fig.tight_layout()
    path = os.path.join(args.out, "fig2_competition.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("wrote", path)
    return numbers


if __name__ == "__main__":
    main()
