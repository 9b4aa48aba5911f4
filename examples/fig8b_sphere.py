"""Fig. 8(b) of the paper: growth of a hollow sphere, with the drop in outer pressure.

What the panel shows: a thick spherical shell fed with water and osmolytes from its inner
face (Dirichlet psi(a) = psi_a, pi(a) = pi_a) and exchanging water at its outer face
(psi_r(b) = k_b (psi_ev - psi_b), eqn sphere-bc) grows; as it grows the turgor drops in the
regions far from the central source, most at the outer face.

Parameters (caption of Fig. 8): A = 0.03, B = 0.1, pi_a = 0.2, k_b = 0.5, psi_ev = 0,
alpha* = 1, lambda = 1 (mu = 1), D_os v_o = 1 (our D), tau_r = tau_theta = 1 (Sec. 5).
Not given in the paper and assumed here: psi_a = 0 (so p(a) = pi_a = 0.2), the initial state
(ungrown shell in elastic equilibrium with the source: uniform swelling at p = 0.2) and the
time span (t in [0, 80] tau, over which the outer radius grows ~18-fold to ~1.9 L_h).
With psi_ev = psi_a = 0 the outer face *takes up* water once psi_b < 0 (it never transpires);
the figure prints the sign of the outer-face flow.

Left: cross-sections (half shells, to scale) coloured by turgor p at four times.  Middle: p
against the current radius r at increasing times.  Right: turgor at the outer (and inner) cell
and the osmotic pressure at the outer face against time.
Usage: python fig8b_sphere.py [--out DIR] [--N 24] [--t1 80] [--quick]   (--quick: N = 8 cells,
t in [0, 20], as the tests run it)
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import cm, colors  # noqa: E402

from continuum.sphere import Sphere  # noqa: E402


def main(argv=None):
    """Draw the figure; return its key numbers (a flat dict, checked by the tests)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                  "output"))
    ap.add_argument("--N", type=int, default=24, help="material cells")
    ap.add_argument("--t1", type=float, default=80.0, help="end time (tau)")
    ap.add_argument("--quick", action="store_true", help="N = 8 cells, t in [0, 20]")
    args = ap.parse_args(argv)
    N, t1 = (8, 20.0) if args.quick else (args.N, args.t1)
    os.makedirs(args.out, exist_ok=True)
    sph = Sphere(0.03, 0.1, pi_a=0.2, psi_a=0.0, k_b=0.5, psi_ev=0.0, alpha_star=1.0, lam=1.0,
                 D=1.0)
    t = np.linspace(0.0, t1, 81)
    res = sph.simulate((0.0, t1), N=N, t_eval=t)
    flow_out = np.gradient(res.water_out, res.t)
    print(f"{sph}\nN = {N}: {res.stats['steps']} Rodas4 steps of the DAE, "
          f"{res.stats['nfev']} rhs evaluations, {res.stats['elapsed']:.1f} s")
    print(f"b: {res.outer_radius[0]:.4f} -> {res.outer_radius[-1]:.4f}; outer p: "
          f"{res.outer_pressure[0]:.4f} -> {res.outer_pressure[-1]:.4f}")
    print(f"water balance error {res.water_balance_error():.1e} (face flows), "
          f"{res.stats['water_balance_error']:.1e} (the loop's ledger); osmolyte balance "
          f"error (quasi-steady defect) {res.osmolyte_balance_error():.1e}")
    print(f"outer-face outflow at t1: {flow_out[-1]:+.3e} (negative: uptake)")
    numbers = {"b(0)": float(res.outer_radius[0]), "b(t1)": float(res.outer_radius[-1]),
               "outer p(0)": float(res.outer_pressure[0]),
               "outer p(t1)": float(res.outer_pressure[-1]),
               "inner p(t1)": float(res.p[-1, 0]), "outer pi(t1)": float(res.pi[-1, -1]),
               "outer-face outflow(t1)": float(flow_out[-1]),
               "water_balance_error": float(res.water_balance_error()),
               "water_ledger_error": float(res.stats["water_balance_error"])}

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6), gridspec_kw=dict(width_ratios=[1.2, 1, 1]))
    norm = colors.Normalize(res.p.min(), res.p.max())
    cmap = cm.viridis
    snaps = [0, 26, 53, 80]
    x0 = 0.0
    th = np.linspace(0, np.pi, 80)
    for i in snaps:
        rf = res.r_faces[i]
        for k in range(rf.size - 1):
            xs = np.concatenate([rf[k] * np.cos(th), rf[k + 1] * np.cos(th[::-1])])
            ys = np.concatenate([rf[k] * np.sin(th), rf[k + 1] * np.sin(th[::-1])])
            col = cmap(norm(res.p[i, k]))
            ax[0].fill(x0 + rf[-1] + xs, ys, facecolor=col, edgecolor=col, lw=0.4)
        ax[0].text(x0 + rf[-1], -0.08 - 0.1 * (snaps.index(i) % 2), f"t={res.t[i]:.0f}",
                   ha="center", fontsize=8)
        x0 += 2 * rf[-1] + 0.15
    ax[0].set_aspect("equal")
    ax[0].set_ylim(-0.3, None)
    ax[0].axis("off")
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax[0], orientation="horizontal",
                 fraction=0.05, pad=0.02, label="turgor p")
    tc = cm.plasma(np.linspace(0, 0.9, 9))
    for c, i in zip(tc, range(0, 81, 10)):
        ax[1].plot(res.r[i], res.p[i], "-", color=c, label=f"t = {res.t[i]:.0f}")
    ax[1].set_xlabel("current radius r")
    ax[1].set_ylabel("turgor p")
    ax[1].legend(fontsize=7, ncol=2)
    ax[2].plot(res.t, res.outer_pressure, "k-", label="p, outer cell")
    ax[2].plot(res.t, res.p[:, 0], "k--", label="p, inner cell")
    ax[2].plot(res.t, res.pi[:, -1], "b-", label="pi, outer cell")
    ax[2].set_xlabel("time t")
    ax[2].set_ylabel("pressure")
    ax2 = ax[2].twinx()
    ax2.semilogy(res.t, res.outer_radius, "r:", label="b(t)")
    ax2.set_ylabel("outer radius b", color="r")
    ax[2].legend(fontsize=8, loc="lower left")
    fig.suptitle("Fig. 8(b): growth of a hollow sphere (A=0.03, B=0.1, pi_a=0.2, k_b=0.5, "
                 "psi_ev=0, alpha*=1, lambda=1, D=1; psi_a=0 assumed)", fontsize=10)
    fig.tight_layout()
    path = os.path.join(args.out, "fig8b_sphere.png")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    print("wrote", path)
    return numbers


if __name__ == "__main__":
    main()
