"""Fig. 3 of the paper: tip-like steady growth (Sec. 3.3).

(a) normalised pressure p(s)/p*, (b) normalised strain eps(s)/eps*, from the apex (s = 0),
with the caption's parameters eps* = 0.1, p* = 0.095, sigma = 1, eta = 0.5 and k = 0.1 (the
caption's value) plus k = 1 and 10 (the caption says "different values of b"; we vary k, as
the inset does).  Solid: the first-order solution (continuum.asymptotics.tip_growth_asymptotic,
threshold="exact", corrected eqn tip-growth-p1), blue where eps > eps* (growth zone [0, Sigma)),
orange where purely elastic; dotted: the full nonlinear steady solution
(continuum.steady.tip_growth(method="full"), exact ramp, free boundary Sigma), same colouring;
black: the limits k -> 0 (p = eps* (1 - eta), the apex just at threshold, no growth) and
k -> inf (p = p*); dashed grey: the threshold, p = eps* f(s) in (a) and eps = eps* in (b).
Inset: tip velocity v_inf = v(Sigma) against k (first order, full, and the k >> 1 limits: the
paper's first-order formula and the exact p = p* value).

Usage: python examples/fig3_tip_growth.py [--out DIR] [--quick]   (default examples/output/;
--quick: a coarser k sweep in the inset, as the tests run it)
"""
import argparse
import os
import warnings

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from continuum import asymptotics as A  # noqa: E402
from continuum.steady import tip_growth  # noqa: E402

PAR = dict(eta=0.5, sigma=1.0, eps_star=0.1, p_star=0.095)
KS = (0.1, 1.0, 10.0)
STYLES = ("-", "-", "-")
GROW, ELASTIC = "tab:blue", "tab:orange"


def coloured(ax, s, y, growing, **kw):
    """Plot y(s) blue where growing, orange elsewhere (one line per run)."""
    g = np.asarray(growing, bool)
    for mask, col in ((g, GROW), (~g, ELASTIC)):
        yy = np.where(mask, y, np.nan)
        ax.plot(s, yy, color=col, **kw)


def main(argv=None):
    """Draw the figure; return its key numbers (a flat dict, checked by the tests)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                  "output"))
    ap.add_argument("--quick", action="store_true", help="a coarser k sweep in the inset")
    args = ap.parse_args(argv)
    numbers = {}
    os.makedirs(args.out, exist_ok=True)
    eta, sigma, es, ps = PAR["eta"], PAR["sigma"], PAR["eps_star"], PAR["p_star"]
    s = np.linspace(0.0, 8.0, 1601)
    f = 1.0 - eta * np.exp(-s / sigma)
    fig, ax = plt.subplots(1, 2, figsize=(12, 5.6))
    for k in KS:
        a = tip_growth(k=k, s=s, **PAR)                       # first order, exact threshold
        grow = s < a.Sigma
        coloured(ax[0], s, a.p / ps, grow, lw=2)
        coloured(ax[1], s, a.eps / es, grow, lw=2)
        full = tip_growth(k=k, method="full", **PAR)
        sol = full.solution
        pf = sol.pressure(s)
        coloured(ax[0], s, pf / ps, s < full.Sigma, lw=1.2, ls=":")
        coloured(ax[1], s, pf / f / es, s < full.Sigma, lw=1.2, ls=":")
        ax[0].annotate(f"k={k:g}", (0.0, a.p[0] / ps), xytext=(-4, 0), textcoords="offset points",
                       fontsize=7, ha="right", va="center")
        ax[1].plot([a.Sigma], [1.0], "k|", ms=8)
        print(f"k = {k:g}: Sigma first order {a.Sigma:.5f} (consistent={a.consistent}), full "
              f"{full.Sigma:.5f}; v_inf first order {a.v_inf:.5f}, full {full.v_inf:.5f}, "
              f"full v_far {full.v_far:.5f}; residual {max(full.residual.values()):.1e}")
        numbers.update({f"k={k:g} Sigma first order": float(a.Sigma),
                        f"k={k:g} Sigma full": float(full.Sigma),
                        f"k={k:g} v_inf first order": float(a.v_inf),
                        f"k={k:g} v_inf full": float(full.v_inf),
                        f"k={k:g} v_far full": float(full.v_far),
                        f"k={k:g} residual_error": float(max(full.residual.values()))})
    # limits
    p0 = es * (1.0 - eta)
    for y, lab in ((np.full_like(s, p0), r"$k\to 0$"), (np.full_like(s, ps), r"$k\to\infty$")):
        ax[0].plot(s, y / ps, "k-", lw=1)
        ax[1].plot(s, y / f / es, "k-", lw=1)
    ax[0].plot(s, es * f / ps, "--", color="0.5", lw=1, label=r"threshold $p=\epsilon^* f$")
    ax[1].axhline(1.0, ls="--", color="0.5", lw=1, label=r"threshold $\epsilon=\epsilon^*$")
    ax[1].plot([], [], color=GROW, lw=2, label="growing (first order)")
    ax[1].plot([], [], color=ELASTIC, lw=2, label="elastic (first order)")
    ax[1].plot([], [], color="0.3", lw=1.2, ls=":", label="full steady solution")
    ax[1].plot([], [], "k-", lw=1, label=r"limits $k\to 0$ (lower), $k\to\infty$")
    ax[1].plot([], [], "k|", ms=8, label=r"$\Sigma$ (first order)")
    for a_ in ax:
        a_.set_xlabel("s (from the apex)")
        a_.set_xlim(-0.6, 8.0)
    ax[0].set_ylabel(r"$p/p^*$"); ax[0].set_title("(a)")
    ax[1].set_ylabel(r"$\epsilon/\epsilon^*$"); ax[1].set_title("(b)")
    ax[0].set_ylim(0.25, 1.08)
    ax[0].legend(loc="upper right", fontsize=7)
    ax[1].legend(loc="upper right", fontsize=7)
    # inset: v_inf(k)
    ins = ax[0].inset_axes([0.42, 0.085, 0.55, 0.24])
    kk = np.logspace(-2, 3, 11 if args.quick else 41)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        va = [tip_growth(k=k, **PAR).v_inf for k in kk]
        vl = [tip_growth(k=k, threshold="linear", **PAR).v_inf for k in kk]
        kf = np.logspace(-2, 3, 4 if args.quick else 16)
        vf = [tip_growth(k=k, method="full", **PAR).v_inf for k in kf]
    ins.semilogx(kk, va, "k-", lw=1, label="first order")
    ins.semilogx(kk, vl, "k--", lw=0.8, label="first order, linear thr.")
    ins.semilogx(kf, vf, "ko", ms=3, mfc="none", label="full")
    _, v1 = A.tip_growth_large_k(**PAR)
    _, vx = A.tip_growth_large_k(exact=True, **PAR)
    numbers.update({"v_inf k>>1 paper": float(v1), "v_inf k>>1 exact": float(vx),
                    f"k={kf[-1]:g} v_inf full": float(vf[-1])})
    ins.axhline(v1, color="tab:red", lw=0.8, ls="-.", label=r"$k\gg1$ (paper)")
    ins.axhline(vx, color="tab:purple", lw=0.8, ls=":", label=r"$k\gg1$ ($p=p^*$ exact)")
    ins.set_xlabel("k", fontsize=7, labelpad=0); ins.set_ylabel(r"$v_\infty$", fontsize=8)
    ins.tick_params(labelsize=7)
    ins.legend(fontsize=5.5, loc="upper left")
    fig.suptitle(rf"Tip growth: $\epsilon^*$ = {es}, $p^*$ = {ps}, $\sigma$ = {sigma}, "
                 rf"$\eta$ = {eta}, k = {', '.join(f'{k:g}' for k in KS)}")
    fig.tight_layout()
    path = os.path.join(args.out, "fig3_tip_growth.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("wrote", path)
    return numbers


if __name__ == "__main__":
    main()
