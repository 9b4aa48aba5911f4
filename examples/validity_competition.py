"""Validity of the continuum picture for the hydraulic competition problem (paper Sec. 3.2).

Runs the cellnet chain (cells of length h = l/L_h) and the continuum closed forms on the same
scene (stiffness step eta at s = 0 on a cell face, bulk source k, no-flux ends), writes
``competition_table.csv``, ``competition_orders.csv``, ``competition_profiles.png`` and
``competition_convergence.png`` into the output folder, and prints the fitted orders.

    python examples/validity_competition.py [OUT_DIR] [--quick]
"""
import sys

from homogenisation.compare import run_validity_study


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    out_dir = args[0] if args else "validity_competition"
    res = run_validity_study("competition", out_dir=out_dir, quick="--quick" in argv)
    print(f"{'eta':>5} {'h':>8} {'err_max':>10} {'L_c':>9} {'L_c cont':>9} "
          f"{'q+':>9} {'q+ exact':>9} {'sqrt(m+)':>9} {'amplif.':>8}")
    for r in res["rows"]:
        print(f"{r['eta']:5.2f} {r['h']:8.5f} {r['err_max']:10.3e} {r['L_c']:9.5f} "
              f"{r['L_c_cont']:9.5f} {r['q_plus']:9.5f} {r['q_plus_exact']:9.5f} "
              f"{r['q_plus_cont']:9.5f} {r['amplification']:8.4f}")
    for o in res["orders"]:
        print(f"eta = {o['eta']}: fitted order of the max pressure error {o['order_err_max']:.2f}"
              f" (step on a cell centre: {o.get('order_err_max_centre', float('nan')):.2f})")
    print("files:", *res["files"], sep="\n  ")


if __name__ == "__main__":
    main(sys.argv[1:])
