"""Fig. 5 of the paper: steady stem maps over (A, dtau) and profiles of cases 1-3.

(a) T_z(A) - T_z(0) with the negative-central-pressure boundary (eqn cylindre-inequality, solid)
and the level set T_z(A) = T_z(0) (dash-dot); (b) zeta_dot; (c) mean pressure; (d) profiles.
Parameters p_a = 0.3, lam = mu = 1, alpha* = 1.
Usage: python fig5_steady_cylinder_maps.py [--out DIR] [--n 41] [--quick]   (--quick: a 9 x 9
map in one process, as the tests run it)
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from continuum.cylinder import Cylinder, steady_map


def main(argv=None):
    """Draw the figure; return its key numbers (a flat dict, checked by the tests)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "output"))
    ap.add_argument("--n", type=int, default=41, help="map points per axis")
    ap.add_argument("--quick", action="store_true", help="a 9 x 9 map in one process")
    args = ap.parse_args(argv)
    n = 9 if args.quick else args.n
    A = np.linspace(0.2, 8.0, n)
    D = np.linspace(0.0, 4.0, n)
    m = steady_map(A, D, processes=1 if args.quick else 2)
    print(f"map {n}x{n}: {m.elapsed:.2f} s, {len(m.messages)} failed points")
    numbers = {"failed points": len(m.messages)}
    for name in ("delta_T_z", "zeta_dot", "mean_pressure", "inequality"):
        field = getattr(m, name)   # (dtau, A): rows follow dtau
        numbers.update({f"{name} min": float(np.nanmin(field)),
                        f"{name} max": float(np.nanmax(field)),
                        f"{name} at A=8 dtau=4": float(field[-1, -1])})
    cases = {1: (4.0, 0.0), 2: (1.5, 3.0), 3: (6.0, 3.0)}
    fig, ax = plt.subplots(2, 2, figsize=(11, 9))
    for k, (f, title) in enumerate([(m.delta_T_z, r"(a) $T_z(A)-T_z(0)$"),
                                    (m.zeta_dot, r"(b) $\dot\zeta$"),
                                    (m.mean_pressure, r"(c) mean pressure")]):
        a = ax.flat[k]
        cs = a.contourf(A, D, f, 30, cmap="RdBu_r" if k == 0 else "viridis")
        fig.colorbar(cs, ax=a)
        a.contour(A, D, m.inequality, [0.0], colors="k", linewidths=2)
        a.contour(A, D, m.delta_T_z, [0.0], colors="k", linestyles="-.")
        for c, (Ac, Dc) in cases.items():
            a.annotate(str(c), (Ac, Dc), color="w", weight="bold", ha="center")
        a.set_xlabel("A"); a.set_ylabel(r"$\Delta\tau$"); a.set_title(title)
    a = ax.flat[3]
    for c, (Ac, Dc) in cases.items():
        s = Cylinder(Ac, Dc).steady()
        numbers.update({f"case {c} zeta_dot": float(s.zeta_dot),
                        f"case {c} T_z(A)-T_z(0)": float(s.delta_T_z),
                        f"case {c} mean pressure": float(s.mean_pressure)})
        x = s.R / s.A
        l, = a.plot(x, s.T_z, "-", label=f"{c}: $T_z$")
        a.plot(x, s.t_z, "--", color=l.get_color(), label=f"{c}: $t_z$")
        a.plot(x, s.p, "-.", color=l.get_color(), label=f"{c}: $p$")
    a.axhline(0, color="0.7", lw=0.5)
    a.set_xlabel("R/A"); a.legend(fontsize=7, ncol=3); a.set_title("(d) profiles")
    fig.tight_layout()
    path = os.path.join(args.out, "fig5_steady_cylinder_maps.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("wrote", path)
    return numbers


if __name__ == "__main__":
    main()
