"""Fig. 6 of the paper: apparent axial modulus M_z / M_z^0 of the residually stressed stem.

M_z from eqn effective-stiffness with the corrected incremental moduli (docs/theory/errata.rst),
M_z^0 = 3 pi mu a^2 (current radius a).  The level set M_z = M_z^0 is drawn where it exists;
the ratio against the reference radius, M_z/(3 pi mu A^2), is shown beside it.
Usage: python fig6_apparent_modulus.py [--out DIR]
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from continuum.cylinder import steady_map


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "output"))
    ap.add_argument("--n", type=int, default=41)
    args = ap.parse_args()
    A = np.linspace(0.2, 8.0, args.n)
    D = np.linspace(0.0, 4.0, args.n)
    m = steady_map(A, D, processes=2)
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
    print(f"M_z/M_z^0 in [{np.nanmin(m.M_z_ratio):.4f}, {np.nanmax(m.M_z_ratio):.4f}]")
    print("wrote", path)


if __name__ == "__main__":
    main()
