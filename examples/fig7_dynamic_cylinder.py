"""Fig. 7 of the paper: dynamic growth of the stem (A = 1, dtau = 1, tau_r = tau_theta = 10 tau_z).

(a) cross-sections at increasing times: turgor p (left half) and total axial stress T_z (right
half, with the level set T_z = 0 dashed); (b) the relative elongation rate zeta_dot(t).
The initial state is the steady (no radial growth) solution at A.  The paper's caption says
dtau = 1, its text dtau = 2; pass --dtau to change.
Usage: python fig7_dynamic_cylinder.py [--out DIR] [--dtau 1] [--t1 60] [--quick]   (--quick: t in
[0, 10] with 8 Chebyshev intervals, as the tests run it)
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from continuum.cylinder import Cylinder, chebyshev_coefficients
from numpy.polynomial import chebyshev as C


def main(argv=None):
    """Draw the figure; return its key numbers (a flat dict, checked by the tests)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "output"))
    ap.add_argument("--dtau", type=float, default=1.0)
    ap.add_argument("--t1", type=float, default=60.0, help="end time (tau0)")
    ap.add_argument("--quick", action="store_true", help="t in [0, 10], 8 Chebyshev intervals")
    args = ap.parse_args(argv)
    t1, N = (10.0, 8) if args.quick else (args.t1, 12)
    cyl = Cylinder(1.0, args.dtau, tau_r=10.0, tau_theta=10.0)
    # the index-1 DAE on the compiled Rodas4 loop (the default method), outputs 0.1 apart
    d = cyl.simulate((0.0, t1), N=N, t_eval=np.linspace(0, t1, int(round(10 * t1)) + 1))
    balance = d.water_balance_error()
    print(f"water balance error {balance:.2e} (the loop's ledger), axial force "
          f"{d.stats['axial_force_error']:.1e}, p(a) - p_a {d.stats['surface_pressure_error']:.1e}"
          f"; {d.stats['steps']} steps")
    numbers = {"zeta_dot(0)": float(d.zeta_dot[0]), "zeta_dot(t1)": float(d.zeta_dot[-1]),
               "a(t1)": float(d.a[-1]), "mean pressure(t1)": float(d.mean_pressure[-1]),
               "central pressure(t1)": float(d.central_pressure[-1]),
               "delta T_z(t1)": float(d.delta_T_z[-1]),
               "water_balance_error": float(balance),
               "axial_force_error": float(d.stats["axial_force_error"]),
               "surface_pressure_error": float(d.stats["surface_pressure_error"])}
    snaps = np.linspace(0, len(d.t) - 1, 5).astype(int)
    fig = plt.figure(figsize=(14, 6))
    amax = d.a[-1]
    pmin, pmax = d.p.min(), d.p.max()
    tmin, tmax = d.T_z.min(), d.T_z.max()
    th = np.linspace(0, np.pi, 60)
    for k, i in enumerate(snaps):
        a = fig.add_subplot(2, len(snaps), k + 1, aspect="equal")
        s_n = (d.R / d.R[-1]) ** 2
        Rf = np.linspace(0, 1, 60)
        x = 2 * Rf ** 2 - 1
        rr = C.chebval(x, chebyshev_coefficients(d.r[i]))
        pp = C.chebval(x, chebyshev_coefficients(d.p[i]))
        tt = C.chebval(x, chebyshev_coefficients(d.T_z[i]))
        RR, TH = np.meshgrid(rr, th)
        a.pcolormesh(-RR * np.sin(TH), RR * np.cos(TH), np.tile(pp, (th.size, 1)),
                     vmin=pmin, vmax=pmax, cmap="gray", shading="gouraud")
        a.pcolormesh(RR * np.sin(TH), RR * np.cos(TH), np.tile(tt, (th.size, 1)),
                     vmin=tmin, vmax=tmax, cmap="viridis", shading="gouraud")
        a.contour(RR * np.sin(TH), RR * np.cos(TH), np.tile(tt, (th.size, 1)), [0.0],
                  colors="w", linestyles="--")
        a.set_xlim(-amax, amax); a.set_ylim(-amax, amax); a.axis("off")
        a.set_title(f"t = {d.t[i]:.0f}")
    a = fig.add_subplot(2, 1, 2)
    a.plot(d.t, d.zeta_dot)
    a.set_xlabel(r"t / $\tau_0$"); a.set_ylabel(r"$\dot\zeta$")
    fig.tight_layout()
    path = os.path.join(args.out, "fig7_dynamic_cylinder.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("wrote", path)
    return numbers


if __name__ == "__main__":
    main()
