#!/usr/bin/python3
"""The fault campaign's table (docs/reliability.md) from a comparison folder
of pipelines/faults_outdoor.yaml run with a controller grid axis:

    /usr/bin/python3 share/fault_table.py COMPARISON_FOLDER [LATER_FOLDER ...]

A later folder's variants replace the earlier ones' of the same name (a
class re-run after a fix, on the same seeds).

One row per fault class and controller: insertions (k/n, Wilson 95%) beside
the same controller's fault-free rate on the same seeds, the change and the
discordant pairs, flips (tilt over 30 degrees), episodes in which the
simulator received a non-finite or out-of-bound command, and in how many
episodes each guard fired.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from paper_table import wilson  # noqa: E402 (the same interval as the paper's table)


def values(v, key):
    m = v["metrics"].get(key)
    return m["values"] if m else None


def count_positive(v, key):
    vals = values(v, key)
    if vals is None:
        return None
    return sum(1 for x in vals if x is not None and x == x and x > 0)


GUARDS = [("controller.fallbacks", "QP fallback"),
          ("controller.guard.state.events", "state"),
          ("controller.guard.plan.events", "plan"),
          ("controller.guard.joints.events", "joints"),
          ("controller.guard.hold_seconds", "hold"),
          ("controller.guard.descend_seconds", "descend"),
          ("estimator.lidar_timeout_seconds", "LIO lidar watchdog"),
          ("estimator.imu_timeout_seconds", "LIO IMU watchdog"),
          ("estimator.imu_shocks_held", "LIO shock gate"),
          ("estimator.scans_not_mapped", "LIO post-gap settling")]


def main():
    if len(sys.argv) < 2:
        sys.exit("usage: fault_table.py COMPARISON_FOLDER [LATER_FOLDER ...]")
    variants = {}
    j = None
    for d in sys.argv[1:]:
        jd = json.load(open(os.path.join(d, "compare.json")))
        if j is not None and jd["seeds"] != j["seeds"]:
            sys.exit("%s: other seeds than %s" % (d, sys.argv[1]))
        j = j or jd
        for v in jd["variants"]:
            variants[v["name"]] = v
    controllers = []
    classes = []
    for name in variants:
        cls, _, ctrl = name.partition("+")
        if cls not in classes:
            classes.append(cls)
        if ctrl not in controllers:
            controllers.append(ctrl)
    out = ["| fault class | controller | insertions | fault-free | change (lost / gained) | flips | bad commands | guards fired (episodes) |",
           "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for ctrl in controllers:
        base = variants.get("nominal+" + ctrl)
        bs = values(base, "success") if base else None
        for cls in classes:
            v = variants.get(cls + "+" + ctrl)
            if v is None:
                continue
            s = values(v, "success") or []
            n = len(s)
            k = int(sum(1 for x in s if x == 1.0))
            lo, hi = wilson(k, n)
            row = ["`%s`" % cls, ctrl.replace("type=", ""), "%d/%d (%.0f%% [%.0f, %.0f])" % (k, n, 100.0 * k / n if n else float("nan"), 100 * lo, 100 * hi)]
            if bs and len(bs) == n:
                kb = int(sum(1 for x in bs if x == 1.0))
                lost = sum(1 for a, b in zip(bs, s) if a == 1.0 and b != 1.0)
                gained = sum(1 for a, b in zip(bs, s) if a != 1.0 and b == 1.0)
                row += ["%d/%d" % (kb, n), "%+.0f pts (%d / %d)" % (100.0 * (k - kb) / n, lost, gained) if cls != "nominal" else "—"]
            else:
                row += ["—", "—"]
            flips = count_positive(v, "flipped")
            bad = count_positive(v, "sim.bad_commands")
            row += ["—" if flips is None else str(flips), "—" if bad is None else str(bad)]
            fired = []
            for key, label in GUARDS:
                c = count_positive(v, key)
                if c:
                    fired.append("%s %d" % (label, c))
            row.append(", ".join(fired) if fired else "none")
            out.append("| " + " | ".join(row) + " |")
    failed = j.get("failed_runs", [])
    text = "\n".join(out) + "\n\n%d seeds (%s to %s); %d failed runs.\n" % (
        len(j["seeds"]), j["seeds"][0], j["seeds"][-1], len(failed))
    print(text)


if __name__ == "__main__":
    sys.exit(main())
