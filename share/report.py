#!/usr/bin/python3
"""Plots of an amflow run folder or comparison folder (called by `amflow report`).

Run folder (has run.db): for every recorded series one PNG of its fields over
time; the EE reference (dashed) against the measured EE (solid) per axis, like
the paper's Fig. 4, when an `*.ee_target` and an `*ee_pose` series are
recorded; the base tilt sqrt(roll^2 + pitch^2) of every BaseState series; a
histogram of every `*.solve_time` series; the trajectories of every
BaseState series overlaid (top view and height), e.g. an estimate against
ground truth; and each estimate's position and tilt error against the
ground truth over time (paired by stamp). Comparison folder (has
compare.json): the metrics per variant with 95% intervals, and the run plots
of the first seed of each variant overlaid.

The series' axes carry the units and frames of run.db's `columns` table (from
each message type's fields(), docs/pipelines.md); a run.db written before
that table existed gets the bare field names.
"""
import json
import math
import os
import sqlite3
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


class Columns(dict):
    """A series' columns by name ("t" first), and `units`: per column its
    (unit, frame) from run.db's `columns` table, or None for a run.db
    without one."""
    units = None


def load_series(db_path):
    con = sqlite3.connect(db_path)
    has_units = con.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'columns'").fetchone()
    out = {}
    for topic, typ, table, _rows, cols in con.execute("SELECT topic, type, table_name, rows, columns FROM series"):
        cols = json.loads(cols)
        data = con.execute('SELECT * FROM "%s" ORDER BY rowid' % table.replace('"', '""')).fetchall()
        columns = Columns(t=[r[0] for r in data])
        for i, c in enumerate(cols):
            columns[c] = [r[i + 1] if r[i + 1] is not None else float("nan") for r in data]
        if has_units:
            columns.units = {c: (u or "", f or "") for c, u, f in con.execute(
                "SELECT column_name, unit, frame FROM columns WHERE table_name = ?", (table,))}
        out[topic] = (typ, columns)
    con.close()
    return out


def axis_label(name, fields, units):
    """The y label of a field group: 'p [m] (world)', 'orientation [-] (world_R_ee)'
    (unit "1": dimensionless), 'value' where no unit is known; the bare name
    when `units` is None (a run.db without units)."""
    if units is None:
        return name
    us = sorted({units.get(f, ("", ""))[0] for f in fields})
    frames = sorted({units.get(f, ("", ""))[1] for f in fields} - {""})
    label = name
    if us != [""]:
        label += " [%s]" % ", ".join("-" if u == "1" else (u or "?") for u in us)
    if frames:
        label += " (%s)" % ", ".join(frames)
    return label


def _save(fig, out_dir, name):
    """Lays out, writes out_dir/name and closes the figure; returns the path."""
    fig.tight_layout()
    path = os.path.join(out_dir, name)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def groups(columns):
    """Field groups: 'p.x','p.y','p.z' -> 'p'; 'q_ref[0]'... -> 'q_ref'."""
    g = {}
    for c in columns:
        if c == "t":
            continue
        base = c.split("[")[0].split(".")[0]
        g.setdefault(base, []).append(c)
    return g


def safe(name):
    return "".join(ch if ch.isalnum() or ch in "._-" else "_" for ch in name)


def plot_series(topic, typ, cols, out_dir):
    g = groups(cols)
    n = len(g)
    if n == 0 or not cols["t"]:
        return None
    fig, axes = plt.subplots(n, 1, figsize=(8, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for ax, (name, fields) in zip(axes[:, 0], g.items()):
        for f in fields:
            ax.plot(cols["t"], cols[f], label=f, lw=1)
        ax.set_ylabel(axis_label(name, fields, getattr(cols, "units", None)), fontsize=8)
        ax.grid(alpha=0.3)
        if len(fields) > 1:
            ax.legend(fontsize=7, loc="upper right", ncol=min(4, len(fields)))
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle("%s (%s)" % (topic, typ), fontsize=10)
    return _save(fig, out_dir, "series_%s.png" % safe(topic))


def find_pair(series):
    ref = next((t for t in series if t.endswith(".ee_target")), None)
    meas = next((t for t in series if t.endswith("ee_pose") and t != ref), None)
    return ref, meas


def plot_ee_tracking(runs, out_dir, title):
    """runs: list of (label, series). Reference dashed, measured solid, per axis."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
    drawn = False
    for k, (label, series) in enumerate(runs):
        ref, meas = find_pair(series)
        if not ref or not meas:
            continue
        colour = "C%d" % k
        _, r = series[ref]
        _, m = series[meas]
        for ax, axis in zip(axes, "xyz"):
            ax.plot(m["t"], m["position." + axis], color=colour, lw=1.2, label="%s measured" % label)
            ax.plot(r["t"], r["position." + axis], color=colour, lw=1.2, ls="--", label="%s reference" % label)
            ax.set_ylabel("EE %s [m]" % axis)
            ax.grid(alpha=0.3)
        drawn = True
    if not drawn:
        plt.close(fig)
        return None
    axes[0].legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    return _save(fig, out_dir, "ee_tracking.png")


def plot_tilt(runs, out_dir):
    fig, ax = plt.subplots(figsize=(8, 3))
    drawn = False
    for k, (label, series) in enumerate(runs):
        # Colour per run, line style per series: truth solid, estimates dashed.
        topics = sorted((t for t, (typ, c) in series.items() if typ == "amflow.msgs.BaseState" and "eta.x" in c),
                        key=lambda t: (0 if "ground_truth" in t else 1, t))
        for j, topic in enumerate(topics):
            c = series[topic][1]
            tilt = [math.degrees(math.hypot(a, b)) for a, b in zip(c["eta.x"], c["eta.y"])]
            style = ["-", "--", ":", "-."][j % 4]
            ax.plot(c["t"], tilt, color="C%d" % k, ls=style, lw=1, label="%s %s" % (label, topic))
            drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.set_ylabel("tilt sqrt(roll^2+pitch^2) [deg]")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, out_dir, "base_tilt.png")


def plot_solve_times(runs, out_dir):
    fig, ax = plt.subplots(figsize=(8, 3))
    drawn = False
    for k, (label, series) in enumerate(runs):
        for topic, (_typ, c) in series.items():
            if topic.endswith(".solve_time") and c["t"]:
                us = [v * 1e6 for v in c["value"] if v == v]
                ax.hist(us, bins=60, alpha=0.5, color="C%d" % k, label="%s %s" % (label, topic))
                drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("solve time [us]")
    ax.set_ylabel("steps")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, out_dir, "solve_times.png")


def plot_trajectories(runs, out_dir):
    """Every BaseState series (estimates, ground truth, references): x-y top view and z over time."""
    fig, (ax_xy, ax_z) = plt.subplots(1, 2, figsize=(11, 4.6), gridspec_kw={"width_ratios": [1.2, 1]})
    drawn = 0
    for k, (label, series) in enumerate(runs):
        for j, (topic, (typ, c)) in enumerate(series.items()):
            if typ != "amflow.msgs.BaseState" or "p.x" not in c or not c["t"]:
                continue
            name = ("%s %s" % (label, topic)).strip()
            style = "--" if "ground_truth" in topic else "-"
            colour = "C%d" % (drawn % 10)
            ax_xy.plot(c["p.x"], c["p.y"], style, color=colour, lw=1.1, label=name)
            ax_z.plot(c["t"], c["p.z"], style, color=colour, lw=1.1, label=name)
            drawn += 1
    if drawn < 1:
        plt.close(fig)
        return None
    ax_xy.set_xlabel("x [m]")
    ax_xy.set_ylabel("y [m]")
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.grid(alpha=0.3)
    ax_xy.legend(fontsize=7, loc="best")
    ax_z.set_xlabel("t [s]")
    ax_z.set_ylabel("z [m]")
    ax_z.grid(alpha=0.3)
    fig.suptitle("base trajectories (ground truth dashed)", fontsize=10)
    return _save(fig, out_dir, "trajectories.png")


def _body_z(roll, pitch, yaw):
    """The body z axis in the world, of ZYX angles."""
    x, y = math.cos(roll) * math.sin(pitch), -math.sin(roll)
    return (math.cos(yaw) * x - math.sin(yaw) * y, math.sin(yaw) * x + math.cos(yaw) * y,
            math.cos(roll) * math.cos(pitch))


def plot_estimate_errors(runs, out_dir):
    """|p_est - p_gt| and the angle between the estimated and true body z axes over time."""
    fig, (ax_p, ax_t) = plt.subplots(2, 1, figsize=(8, 4.6), sharex=True)
    drawn = False
    for k, (label, series) in enumerate(runs):
        gt = next((c for t, (typ, c) in series.items() if typ == "amflow.msgs.BaseState" and "ground_truth" in t), None)
        if gt is None or not gt["t"]:
            continue
        for topic, (typ, c) in series.items():
            # Estimates: BaseState series other than the truth and the references.
            if typ != "amflow.msgs.BaseState" or "ground_truth" in topic or "reference" in topic or not c["t"]:
                continue
            ts, ep, et = [], [], []
            j = 0
            for i, t in enumerate(c["t"]):
                while j + 1 < len(gt["t"]) and abs(gt["t"][j + 1] - t) <= abs(gt["t"][j] - t):
                    j += 1
                dp = math.dist((c["p.x"][i], c["p.y"][i], c["p.z"][i]), (gt["p.x"][j], gt["p.y"][j], gt["p.z"][j]))
                a = _body_z(c["eta.x"][i], c["eta.y"][i], c["eta.z"][i])
                b = _body_z(gt["eta.x"][j], gt["eta.y"][j], gt["eta.z"][j])
                dot = max(-1.0, min(1.0, sum(x * y for x, y in zip(a, b))))
                ts.append(t)
                ep.append(100.0 * dp)
                et.append(math.degrees(math.acos(dot)))
            name = ("%s %s" % (label, topic)).strip()
            ax_p.plot(ts, ep, color="C%d" % k, lw=1, label=name)
            ax_t.plot(ts, et, color="C%d" % k, lw=1, label=name)
            drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax_p.set_ylabel("position error [cm]")
    ax_t.set_ylabel("roll/pitch error [deg]")
    ax_t.set_xlabel("t [s]")
    for ax in (ax_p, ax_t):
        ax.grid(alpha=0.3)
    ax_p.legend(fontsize=7)
    fig.suptitle("estimate against ground truth", fontsize=10)
    return _save(fig, out_dir, "estimate_errors.png")


def report_run(run_dir):
    out = os.path.join(run_dir, "plots")
    os.makedirs(out, exist_ok=True)
    series = load_series(os.path.join(run_dir, "run.db"))
    made = [plot_series(t, typ, c, out) for t, (typ, c) in series.items()]
    runs = [("", series)]
    made += [plot_ee_tracking(runs, out, "EE tracking: reference dashed, measured solid"),
             plot_tilt(runs, out), plot_solve_times(runs, out), plot_trajectories(runs, out),
             plot_estimate_errors(runs, out)]
    return [m for m in made if m]


def report_compare(cmp_dir):
    out = os.path.join(cmp_dir, "plots")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(cmp_dir, "compare.json")) as f:
        cmp = json.load(f)
    made = []
    variants = cmp["variants"]
    metrics = [k for k in variants[0]["metrics"] if not k.startswith("engine.")]
    if metrics:
        fig, axes = plt.subplots(len(metrics), 1, figsize=(7, 1.6 * len(metrics) + 0.6), squeeze=False)
        for ax, key in zip(axes[:, 0], metrics):
            names, means, lo, hi = [], [], [], []
            for v in variants:
                s = v["metrics"].get(key, {})
                mean = s.get("mean")
                ci = s.get("ci95") or [None, None]
                if mean is None:
                    continue
                names.append(v["name"])
                means.append(mean)
                lo.append(mean - (ci[0] if ci[0] is not None else mean))
                hi.append((ci[1] if ci[1] is not None else mean) - mean)
            ax.barh(names, means, xerr=[lo, hi], color=["C%d" % i for i in range(len(names))], alpha=0.8)
            ax.set_title(key, fontsize=9)
            ax.grid(alpha=0.3, axis="x")
        fig.suptitle("%s: mean and 95%% interval over %d seeds" % (cmp["name"], len(cmp["seeds"])), fontsize=10)
        made.append(_save(fig, out, "metrics.png"))
    runs = []
    for v in variants:
        first = v["runs"][0]["dir"]
        db = os.path.join(cmp_dir, first, "run.db")
        if os.path.exists(db):
            runs.append((v["name"], load_series(db)))
    if runs:
        made += [plot_ee_tracking(runs, out, "EE tracking, seed %d: reference dashed, measured solid" % cmp["seeds"][0]),
                 plot_tilt(runs, out), plot_solve_times(runs, out)]
    return [m for m in made if m]


def main():
    if len(sys.argv) != 2:
        print("usage: report.py RUN_OR_COMPARE_DIR", file=sys.stderr)
        return 2
    d = sys.argv[1]
    if os.path.exists(os.path.join(d, "compare.json")):
        made = report_compare(d)
    elif os.path.exists(os.path.join(d, "run.db")):
        made = report_run(d)
    else:
        print("error: %s is neither a run folder (run.db) nor a comparison folder (compare.json)" % d, file=sys.stderr)
        return 2
    for m in made:
        print(m)
    table = paper_table(d)
    if table:
        print(table)
    return 0


def paper_table(d):
    """The paper's Table I (paper_table.py) when the runs carry the task's
    metrics; also written to plots/paper_table.md."""
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path.insert(0, here)
    try:
        import paper_table as pt
    except ImportError:
        return None
    runs = [d]
    if os.path.exists(os.path.join(d, "compare.json")):
        with open(os.path.join(d, "compare.json")) as f:
            c = json.load(f)
        runs = [os.path.join(d, v["runs"][0]["dir"]) for v in c["variants"] if v["runs"]]
    for r in runs:
        try:
            m = pt.metrics(r)
        except (OSError, ValueError):
            return None
        if not all(k in m for k in ("success", "norm_ee_error", "max_tilt_deg")):
            return None
    import io
    import contextlib
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        pt.main([d])
    text = buf.getvalue()
    os.makedirs(os.path.join(d, "plots"), exist_ok=True)
    with open(os.path.join(d, "plots", "paper_table.md"), "w") as f:
        f.write(text)
    return "\nthe paper's Table I (plots/paper_table.md):\n" + text.rstrip()


if __name__ == "__main__":
    sys.exit(main())
