#!/usr/bin/python3
"""share/report.py's series plots label their axes with the units and frames
of run.db's `columns` table: on a synthetic run.db with one, every y label of
every series_*.png has its unit; on one without (an older run.db), the bare
field names. Needs matplotlib (Debian's python3-matplotlib)."""
import json
import os
import sqlite3
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "share"))
try:
    import report  # noqa: E402
except ImportError as e:  # no matplotlib: skipped (ctest's SKIP_RETURN_CODE)
    print("skipped:", e)
    sys.exit(77)


def check(cond, what):
    if not cond:
        print("FAILED:", what)
        sys.exit(1)


# (topic, type, [(column, unit, frame)]) as amflow writes them.
SERIES = [
    ("est.state", "amflow.msgs.BaseState",
     [("p.x", "m", "world"), ("p.y", "m", "world"), ("p.z", "m", "world"),
      ("eta.x", "rad", "world_R_body"), ("eta.y", "rad", "world_R_body"), ("eta.z", "rad", "world_R_body"),
      ("flags", "1", "")]),
    ("sim.ee_pose", "amflow.msgs.Pose",
     [("position.x", "m", "parent"), ("orientation.w", "1", "parent_R_child")]),
    ("ctl.command", "amflow.msgs.WholeBodyCommand",
     [("tau.x", "N m", "body"), ("q_ref[0]", "rad", ""), ("q_ref[1]", "rad", "")]),
    ("lio.degeneracy", "amflow.msgs.Scalar", [("value", "", "")]),
]


def make_db(path, with_units):
    con = sqlite3.connect(path)
    con.execute("CREATE TABLE series (topic TEXT PRIMARY KEY, type TEXT, table_name TEXT, rows INTEGER, "
                "columns TEXT)")
    if with_units:
        con.execute("CREATE TABLE columns (table_name TEXT, column_name TEXT, unit TEXT, frame TEXT, "
                    "PRIMARY KEY (table_name, column_name))")
    for topic, typ, cols in SERIES:
        table = "ts:" + topic
        names = [c for c, _, _ in cols]
        con.execute("INSERT INTO series VALUES (?, ?, ?, ?, ?)", (topic, typ, table, 3, json.dumps(names)))
        con.execute('CREATE TABLE "%s" (t REAL, %s)' % (table, ", ".join('"%s" REAL' % c for c in names)))
        for k in range(3):
            con.execute('INSERT INTO "%s" VALUES (%s)' % (table, ", ".join("?" * (len(names) + 1))),
                        [0.1 * k] + [float(k + i) for i in range(len(names))])
        if with_units:
            for c, u, f in cols:
                con.execute("INSERT INTO columns VALUES (?, ?, ?, ?)", (table, c, u, f))
    con.commit()
    con.close()


def labels_of_run(run_dir):
    """Runs report_run, keeping each series figure's y labels by file name."""
    seen = {}
    save = report._save

    def keep(fig, out_dir, name):
        if name.startswith("series_"):
            seen[name] = [ax.get_ylabel() for ax in fig.axes]
        return save(fig, out_dir, name)

    report._save = keep
    try:
        made = report.report_run(run_dir)
    finally:
        report._save = save
    for name in seen:
        check(os.path.join(run_dir, "plots", name) in made, "%s written" % name)
    return seen


def main():
    with tempfile.TemporaryDirectory() as tmp:
        new, old = os.path.join(tmp, "new"), os.path.join(tmp, "old")
        os.makedirs(new)
        os.makedirs(old)
        make_db(os.path.join(new, "run.db"), True)
        make_db(os.path.join(old, "run.db"), False)

        got = labels_of_run(new)
        want = {
            "series_est.state.png": ["p [m] (world)", "eta [rad] (world_R_body)", "flags [-]"],
            "series_sim.ee_pose.png": ["position [m] (parent)", "orientation [-] (parent_R_child)"],
            "series_ctl.command.png": ["tau [N m] (body)", "q_ref [rad]"],
            "series_lio.degeneracy.png": ["value"],  # a Scalar whose port declares no unit
        }
        check(got == want, "labels with units: %s" % got)

        got = labels_of_run(old)
        want = {
            "series_est.state.png": ["p", "eta", "flags"],
            "series_sim.ee_pose.png": ["position", "orientation"],
            "series_ctl.command.png": ["tau", "q_ref"],
            "series_lio.degeneracy.png": ["value"],
        }
        check(got == want, "bare names for a run.db without units: %s" % got)

        check(report.axis_label("f", ["f.x", "f.y"], {"f.x": ("N", "world"), "f.y": ("N", "world")}) == "f [N] (world)",
              "one unit, one frame")
        check(report.axis_label("v", ["v[0]"], None) == "v", "no units table")
    print("report.py labels: ok")


if __name__ == "__main__":
    main()
