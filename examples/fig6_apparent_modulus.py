"""Fig. 6 of the paper: apparent axial modulus M_z / M_z^0 of the residually stressed stem.

M_z from eqn effective-stiffness with the corrected incremental moduli (docs/theory/errata.rst),
M_z^0 = 3 pi mu a^2 (current radius a).  The level set M_z = M_z^0 is drawn where it exists;
the ratio against the reference radius, M_z/(3 pi mu A^2), is shown beside it.
Usage: python fig6_apparent_modulus.py [--out DIR] [--n 41] [--quick]   (--quick: a 9 x 9 map in
one process, as the tests run it)
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from continuum.cylinder import steady_map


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
    ratio_ref = m.M_z_ratio * (m.a / A[None, :]) ** 2
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for a, f, title in [(ax[0], m.M_z_ratio, r"$M_z/(3\pi\mu a^2)$"),
                        (ax[1], ratio_ref, r"$M_z/(3\pi\mu A^2)$")]:
        cs = a.contourf(A, D, f, 30, cmap="viridis")
        fig.colorbar(cs, ax=a)
        if np.nanmin(f) < 1 < np.nanmax(f):
            a.contour(A, D, f, [1.0], colors="w", linestyles="--")
        a.contour(A, D, m.delta_T_z, [0.0], colors="k", linestyles="-.")
        a.set_xlabel("A"); a.set_ylabel(r"$\Delta\tau$"); a.set_title(title)
    fig.tight_layout()
    path = os.path.join(args.out, "fig6_apparent_modulus.png")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"M_z/M_z^0 in [{np.nanmin(m.M_z_ratio):.4f}, {np.nanmax(m.M_z_ratio):.4f}]")
    print("wrote", path)
    return {"M_z/M_z0 min": float(np.nanmin(m.M_z_ratio)),
            "M_z/M_z0 max": float(np.nanmax(m.M_z_ratio)),
            "M_z/M_z0 at A=0.2 dtau=0": float(m.M_z_ratio[0, 0]),
            "M_z/M_z0 at A=8 dtau=4": float(m.M_z_ratio[-1, -1]),
            "M_z/(3 pi mu A^2) max": float(np.nanmax(ratio_ref))}


if __name__ == "__main__":
    main()
