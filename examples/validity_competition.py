"""Validity of the continuum picture for the hydraulic competition problem (paper Sec. 3.2).

Runs the cellnet chain (cells of length h = l/L_h) and the continuum closed forms on the same
scene (stiffness step eta at s = 0 on a cell face, bulk source k, no-flux ends), writes
``competition_table.csv``, ``competition_orders.csv``, ``competition_profiles.png`` and
``competition_convergence.png`` into the output folder, and prints the fitted orders.
``err_max`` is the largest pressure error of the chain against the continuum, relative to the
continuum's pressure drop across the step.

    python examples/validity_competition.py [OUT_DIR] [--out DIR] [--quick]

The default folder is ``examples/output/validity_competition``; ``--quick`` runs three cell
sizes (``h = 1, 0.5, 0.25``) and one softening (``eta = 0.3``), as the tests run it.
"""
import argparse
import os

from homogenisation.compare import run_validity_study

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "output", "validity_competition")


def main(argv=None):
    """Run the study; return its key numbers (a flat dict, checked by the tests)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", nargs="?", default=None, help="output folder")
    ap.add_argument("--out", default=None, help="output folder (same as OUT_DIR)")
    ap.add_argument("--quick", action="store_true", help="h = 1, 0.5, 0.25 and eta = 0.3 only")
    args = ap.parse_args(argv)
    out_dir = args.out or args.out_dir or OUT
    res = run_validity_study("competition", out_dir=out_dir, quick=args.quick)
    print(f"{'eta':>5} {'h':>8} {'err_max':>10} {'L_c':>9} {'L_c cont':>9} "
          f"{'q+':>9} {'q+ exact':>9} {'sqrt(m+)':>9} {'amplif.':>8}")
    numbers = {}
    for r in res["rows"]:
        print(f"{r['eta']:5.2f} {r['h']:8.5f} {r['err_max']:10.3e} {r['L_c']:9.5f} "
              f"{r['L_c_cont']:9.5f} {r['q_plus']:9.5f} {r['q_plus_exact']:9.5f} "
              f"{r['q_plus_cont']:9.5f} {r['amplification']:8.4f}")
        tag = f"eta={r['eta']:g} h={r['h']:g}"
        numbers.update({f"{tag} err_max": float(r["err_max"]), f"{tag} L_c": float(r["L_c"]),
                        f"{tag} q_plus": float(r["q_plus"])})
    for o in res["orders"]:
        print(f"eta = {o['eta']}: fitted order of the max pressure error {o['order_err_max']:.2f}"
              f" (step on a cell centre: {o.get('order_err_max_centre', float('nan')):.2f})")
        numbers[f"eta={o['eta']:g} order_err_max"] = float(o["order_err_max"])
    print("files:", *res["files"], sep="\n  ")
    return numbers


if __name__ == "__main__":
    main()
