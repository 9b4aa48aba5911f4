"""The chain's speed before and after a change, side by side in one run.

Runs :func:`cellnet.app.bench.chain_study` (the ``cellnet bench`` chain, ``L_h/l = 100``, one
tau, cellnet only) alternately from two source trees, each in its own subprocess, ``rounds``
times, and keeps each tree's best time per tolerance (the machine is shared: the ratio is
what counts). Also checks that both trees give the same volumes to the last bit.

    python benchmarks/chain_before_after.py BEFORE_TREE AFTER_TREE [--n 100000] [--rounds 2]

Writes ``benchmarks/results/chain_before_after.csv``.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

CODE = r"""
import json, sys
import numpy as np
from cellnet.app import bench
rows = bench.chain_study({n}, scipy_rtols=(), repeats={repeats})
t = bench.benchmark_tissue({n})
v = t.simulate((0.0, 1.0), rtol=1e-6, strain0=0.03, t_eval=[1.0]).volume[-1]
print("ROW" + json.dumps(dict(rows=rows, digest=float(np.sum(v * np.arange(v.size))))))
"""


def run(tree, n, repeats):
    env = {**os.environ, "PYTHONPATH": tree, "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", CODE.format(n=n, repeats=repeats)], cwd=tree,
                         env=env, capture_output=True, text=True, check=True).stdout
    return json.loads([line for line in out.splitlines() if line.startswith("ROW")][0][3:])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    best = {}
    digests = {}
    for _ in range(args.rounds):
        for label, tree in (("before", args.before), ("after", args.after)):
            res = run(os.path.abspath(tree), args.n, args.repeats)
            digests[label] = res["digest"]
            for method, rtol, err, sec, steps in res["rows"]:
                key = (label, rtol)
                if key not in best or sec < best[key][1]:
                    best[key] = (err, sec, steps)
    rows = []
    for rtol in sorted({k[1] for k in best}, reverse=True):
        b, a = best[("before", rtol)], best[("after", rtol)]
        rows.append(dict(n=args.n, rtol=rtol, error_before=b[0], error_after=a[0],
                         seconds_before=b[1], seconds_after=a[1], steps_before=b[2],
                         steps_after=a[2], after_over_before=a[1] / b[1]))
        print(rows[-1])
    print("same volumes bit for bit:", digests["before"] == digests["after"])
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                        "chain_before_after.csv")
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]) + ["bit_for_bit"])
        w.writeheader()
        for r in rows:
            w.writerow({**r, "bit_for_bit": digests["before"] == digests["after"]})


if __name__ == "__main__":
    main()
