#!/usr/bin/env python3
"""share/paper_table.py on synthetic run and comparison folders: the row's
environment, estimator and controller come from the resolved pipeline, the
success count and its Wilson interval, means and medians from metrics.json."""
import json
import os
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "share"))
import paper_table as pt  # noqa: E402

PIPELINE = """amflow: 1
nodes:
  sim:
    type: mujoco_sim
    params:
      world: "outdoor_field"
  estimator:
    type: lio_estimator
    params:
      gravity: 9.81
  controller:
    type: wbmpc
"""


def make_run(d, success, rho, tilt, t):
    os.makedirs(d)
    with open(os.path.join(d, "pipeline.yaml"), "w") as f:
        f.write(PIPELINE)
    with open(os.path.join(d, "metrics.json"), "w") as f:
        json.dump({"metrics": {"success": success, "norm_ee_error": rho, "max_tilt_deg": tilt,
                               "insertion_time": t}}, f)


def check(cond, what):
    if not cond:
        print("FAILED:", what)
        sys.exit(1)


with tempfile.TemporaryDirectory() as tmp:
    cmp = os.path.join(tmp, "cmp")
    for i, (s, rho, tilt) in enumerate([(1, 0.01, 2.0), (1, 0.02, 3.0), (1, 0.03, 4.0), (0, 0.04, 50.0)]):
        make_run(os.path.join(cmp, "mpc_lio", "seed%d" % (i + 1)), s, rho, tilt, 5.0 + i)
    with open(os.path.join(cmp, "compare.json"), "w") as f:
        json.dump({"variants": [{"name": "mpc_lio", "runs": []}]}, f)
    row = pt.row(sorted(os.path.join(cmp, "mpc_lio", s) for s in os.listdir(os.path.join(cmp, "mpc_lio"))), "mpc_lio")
    print(row)
    check("| outdoor (field, wind) | LIO | MPC | 4 |" in row, "environment, estimator, controller, trials")
    # Wilson 95% for 3/4: [0.301, 0.954].
    check("3/4 (75%, 95% CI 30–95%)" in row, "success with its Wilson interval")
    check("0.0250 ± 0.0129 (median 0.0250)" in row, "rho_ee mean, sd, median")
    check("(median 3.50)" in row, "tilt median (robust to the one flip)")
    check("6.00 ± 1.00" in row, "insertion time of the successes only")
    lo, hi = pt.wilson(0, 50)
    check(lo == 0.0 and abs(hi - 0.0713) < 1e-3, "Wilson upper bound for 0/50")
print("ok")
