#!/usr/bin/env python3
"""The paper's Table I (environment, success, normalised EE error rho_ee,
maximum base tilt) for amflow run folders or `amflow compare` folders.

  share/paper_table.py RUN_DIR [RUN_DIR ...]      one row per run
  share/paper_table.py COMPARE_DIR                one row per variant (N seeds):
                                                  success k/N with a 95% Wilson
                                                  interval, rho_ee and tilt mean +- sd
                                                  (median)
Reads metrics.json and the resolved pipeline.yaml of each run (the world of
node `sim`, the types of nodes `estimator` and `controller`)."""
import json
import math
import os
import re
import sys

WORLDS = {"indoor": "indoor (lab)", "outdoor_field": "outdoor (field, wind)"}
TYPES = {"mocap_estimator": "mocap", "lio_estimator": "LIO", "wbmpc": "MPC",
         "ik_controller": "IK"}


def node_field(text, node, key):
    """`key:` of node `node` in a resolved pipeline.yaml (2-space indents)."""
    m = re.search(r"^  %s:\n((?:    .*\n|      .*\n)+)" % re.escape(node), text, re.M)
    if not m:
        return "?"
    f = re.search(r"^\s+%s:\s*\"?([^\"\n]+)\"?" % re.escape(key), m.group(1), re.M)
    return f.group(1).strip() if f else "?"


def describe(run):
    with open(os.path.join(run, "pipeline.yaml")) as f:
        text = f.read()
    world = node_field(text, "sim", "world")
    est = node_field(text, "estimator", "type")
    ctl = node_field(text, "controller", "type")
    return WORLDS.get(world, world), TYPES.get(est, est), TYPES.get(ctl, ctl)


def metrics(run):
    with open(os.path.join(run, "metrics.json")) as f:
        m = json.load(f)
    return m.get("metrics", m)


def wilson(k, n, z=1.96):
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def mean_sd(xs):
    xs = [x for x in xs if x is not None and not math.isnan(x)]
    if not xs:
        return "n/a"
    mu = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - mu) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else 0.0
    if len(xs) == 1:
        return "%.4f" % mu if mu < 1 else "%.2f" % mu
    srt = sorted(xs)
    med = 0.5 * (srt[(len(srt) - 1) // 2] + srt[len(srt) // 2])
    fmt = "%.4f" if mu < 1 else "%.2f"
    return (fmt + " ± " + fmt + " (median " + fmt + ")") % (mu, sd, med)


HEAD = ("| Run | Environment | Estimator | Controller | Trials | Success | rho_ee | max tilt (deg) "
        "| insertion time (s) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |")


def row(runs, label):
    env, est, ctl = describe(runs[0])
    ms = [metrics(r) for r in runs]
    k = sum(1 for m in ms if m.get("success") == 1)
    n = len(ms)
    lo, hi = wilson(k, n)
    succ = "%d/%d" % (k, n) if n == 1 else "%d/%d (%.0f%%, 95%% CI %.0f–%.0f%%)" % (
        k, n, 100.0 * k / n, 100 * lo, 100 * hi)
    ins = [m.get("insertion_time") for m in ms if m.get("success") == 1]
    return "| %s | %s | %s | %s | %d | %s | %s | %s | %s |" % (
        label, env, est, ctl, n, succ, mean_sd([m.get("norm_ee_error") for m in ms]),
        mean_sd([m.get("max_tilt_deg") for m in ms]), mean_sd(ins))


def main(args):
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else 2
    print(HEAD)
    for a in args:
        cj = os.path.join(a, "compare.json")
        if os.path.exists(cj):
            with open(cj) as f:
                c = json.load(f)
            for v in c["variants"]:
                name = v["name"] if isinstance(v, dict) else v
                vdir = os.path.join(a, name)
                runs = sorted(os.path.join(vdir, s) for s in os.listdir(vdir)
                              if os.path.exists(os.path.join(vdir, s, "metrics.json")))
                if runs:
                    print(row(runs, name))
        elif os.path.exists(os.path.join(a, "metrics.json")):
            print(row([a], os.path.basename(os.path.normpath(a))))
        else:
            print("paper_table: %s is neither a run folder nor a comparison folder" % a,
                  file=sys.stderr)
            return 2
    print("\nPaper (Table I): indoor 5/5, rho_ee 0.102, tilt 3.32 deg; "
          "outdoor 3/3, rho_ee 0.104, tilt 1.84 deg.")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
