#!/usr/bin/python3
"""ATE of a TUM trajectory against a reference, as `evo_ape tum REF EST` computes it.

    /usr/bin/python3 share/tum_ate.py REF.tum EST.tum [--max-diff 0.01]

evo is not in Debian's archive; this re-implements what its default APE does
(no alignment, translation part, RMSE), from evo's documented behaviour:
the shorter trajectory's stamps are each paired with the nearest stamp of
the longer one, kept if they differ by at most max_diff (0.01 s); the error
of a pair is the distance between the two positions. Prints the RMSE, mean,
max and the number of pairs; `--json` prints them as JSON.
"""
import json
import sys

import numpy as np


def read_tum(path):
    rows = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            v = line.split()
            if len(v) != 8:
                sys.exit("%s:%d: expected 8 numbers (t x y z qx qy qz qw), got %d" % (path, n, len(v)))
            rows.append([float(x) for x in v])
    if not rows:
        sys.exit("%s: no poses" % path)
    a = np.array(rows)
    return a[:, 0], a[:, 1:4]


def ate(ref_path, est_path, max_diff=0.01):
    t_ref, p_ref = read_tum(ref_path)
    t_est, p_est = read_tum(est_path)
    # pair the shorter trajectory's stamps with the longer one's
    ref_longer = len(t_ref) > len(t_est)
    t_short, t_long = (t_est, t_ref) if ref_longer else (t_ref, t_est)
    idx_short, idx_long = [], []
    for i, t in enumerate(t_short):
        j = int(np.argmin(np.abs(t_long - t)))
        if abs(t_long[j] - t) <= max_diff:
            idx_short.append(i)
            idx_long.append(j)
    if not idx_short:
        sys.exit("no stamps of %s and %s within %g s of each other" % (ref_path, est_path, max_diff))
    if ref_longer:
        ref, est = p_ref[idx_long], p_est[idx_short]
    else:
        ref, est = p_ref[idx_short], p_est[idx_long]
    e = np.linalg.norm(ref - est, axis=1)
    return {"rmse": float(np.sqrt(np.mean(e ** 2))), "mean": float(np.mean(e)),
            "max": float(np.max(e)), "pairs": len(e)}


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    max_diff = 0.01
    if "--max-diff" in sys.argv:
        max_diff = float(sys.argv[sys.argv.index("--max-diff") + 1])
        args.remove(sys.argv[sys.argv.index("--max-diff") + 1])
    if len(args) != 2:
        sys.exit(__doc__)
    r = ate(args[0], args[1], max_diff)
    if "--json" in sys.argv:
        print(json.dumps(r))
    else:
        print("ATE (translation, no alignment): RMSE %.6f m, mean %.6f m, max %.6f m, %d pairs" %
              (r["rmse"], r["mean"], r["max"], r["pairs"]))
