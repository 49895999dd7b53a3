#!/usr/bin/env bash
# The main job over ROS: for each seed, the main job's pipeline
# (pipelines/ros/main_job_ros.yaml) and its simulated robot
# (pipelines/ros/robot_sim.yaml) as two amflow processes in realtime mode,
# connected only through a ROS master. Prints and writes a table: insertion,
# the command's age at the simulator and the state's at the MPC (p50/p99,
# the engine's `engine.age.*` metrics), and the deadline misses: the
# simulator's (1 kHz, robot_s seconds), the MPC's (100 Hz) and each side's
# in all (the 1 kHz bridge nodes included).
#
#   scripts/ros_main_job.sh [--seeds 1-10] [--out DIR] [--amflow PATH] [--in-process]
#                           [--job PIPELINE]
#
# --job: another pipeline for the main job's side (a variant of
# main_job_ros.yaml, say).
# --in-process: the baseline, the same main job in one process in realtime
# mode (pipelines/peg_in_hole_outdoor.yaml, in-process edges, no ROS), with
# the same table.
#
# Uses the master at ROS_MASTER_URI when one answers; otherwise starts a
# private roscore (scripts/roscore.sh, port 11411) and stops it at the end.
# Resumable: a seed whose row is already in DIR/rows.tsv is not run again.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
seeds=1-10
out=$here/runs/ros_main_job
amflow=$here/build/bin/amflow
in_process=""
job=$here/pipelines/ros/main_job_ros.yaml
while [[ $# -gt 0 ]]; do
  case $1 in
    --seeds) seeds=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --amflow) amflow=$2; shift 2 ;;
    --in-process) in_process=1; shift ;;
    --job) job=$2; shift 2 ;;
    -h|--help) sed -n 2,24p "$0"; exit 0 ;;
    *) echo "unknown argument '$1' (--seeds A-B, --out DIR, --amflow PATH, --in-process, --job PIPELINE)" >&2; exit 2 ;;
  esac
done
[[ -x $amflow ]] || { echo "no amflow at $amflow (build first, or --amflow PATH)" >&2; exit 2; }
if [[ $seeds =~ ^([0-9]+)-([0-9]+)$ ]]; then
  seed_list=$(seq "${BASH_REMATCH[1]}" "${BASH_REMATCH[2]}")
elif [[ $seeds =~ ^[0-9]+(,[0-9]+)*$ ]]; then
  seed_list=${seeds//,/ }
else
  echo "--seeds '$seeds': expected A-B or A,B,C" >&2; exit 2
fi
mkdir -p "$out"

started_core=""
if [[ -z $in_process ]] && ! timeout 5 rostopic list > /dev/null 2>&1; then
  export ROS_MASTER_URI=http://127.0.0.1:11411
  "$here/scripts/roscore.sh" start "$out/roscore" 11411
  started_core=1
fi
cleanup() {
  [[ -n ${job_pid:-} ]] && kill "$job_pid" 2> /dev/null || true
  [[ -n $started_core ]] && "$here/scripts/roscore.sh" stop "$out/roscore" > /dev/null || true
}
trap cleanup EXIT

# The value of a metric in a run's metrics.json, or "-".
metric() {
  /usr/bin/python3 - "$1" "$2" << 'EOF'
import json, sys
m = json.load(open(sys.argv[1]))
m = m.get("metrics", m)
v = m.get(sys.argv[2])
print("-" if v is None else ("%.4g" % v if isinstance(v, float) else v))
EOF
}
# The sum of every engine.deadline_misses.* of a run.
misses() {
  /usr/bin/python3 - "$1" << 'EOF'
import json, sys
m = json.load(open(sys.argv[1]))
m = m.get("metrics", m)
print(int(sum(v for k, v in m.items() if k.startswith("engine.deadline_misses."))))
EOF
}
run_folder() { sed -n 's/^  run folder: //p' "$1" | tail -1; }
# One row of the table: SEED ROBOT_METRICS JOB_METRICS ROBOT_LOG JOB_MISSES
# (the simulator's side and the MPC's side; one file for both in process).
row() {
  local seed=$1 r=$2 j=$3 log=$4
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$seed" \
    "$(metric "$r" success)" "$(metric "$r" insertion_time)" "$(metric "$r" max_tilt_deg)" \
    "$(metric "$r" engine.age.sim.command.p50_ms)" "$(metric "$r" engine.age.sim.command.p99_ms)" \
    "$(metric "$j" engine.age.controller.state.p50_ms)" \
    "$(metric "$j" engine.age.controller.state.p99_ms)" \
    "$(sed -n 's/.* completed: \([0-9.]*\) s paced.*/\1/p' "$log" | head -1)" \
    "$(metric "$r" engine.deadline_misses.sim)" "$(metric "$j" engine.deadline_misses.controller)" \
    "$(misses "$r")" "$5" >> "$rows"
}

rows=$out/rows.tsv
[[ -f $rows ]] || printf 'seed\tsuccess\tinsertion_s\tmax_tilt_deg\tcmd_age_p50_ms\tcmd_age_p99_ms\tstate_age_p50_ms\tstate_age_p99_ms\trobot_s\tsim_misses\tmpc_misses\trobot_misses\tjob_misses\n' > "$rows"
for seed in $seed_list; do
  if awk -v s="$seed" 'NR > 1 && $1 == s { found = 1 } END { exit !found }' "$rows"; then
    echo "seed $seed: done before (in $rows)"; continue
  fi
  if [[ -n $in_process ]]; then
    echo "seed $seed: the main job in one process, realtime"
    "$amflow" run "$here/pipelines/peg_in_hole_outdoor.yaml" --seed "$seed" --out "$out/inproc" \
      --set clock.mode=realtime > "$out/inproc_$seed.log" 2>&1 || { cat "$out/inproc_$seed.log" >&2; exit 1; }
    rm -f MUJOCO_LOG.TXT
    m=$(run_folder "$out/inproc_$seed.log")/metrics.json
    row "$seed" "$m" "$m" "$out/inproc_$seed.log" "-"
    tail -1 "$rows"
    continue
  fi
  echo "seed $seed: main job, then robot"
  "$amflow" run "$job" --seed "$seed" --out "$out/job" \
    > "$out/job_$seed.log" 2>&1 &
  job_pid=$!
  # Wait until the job's ros_source is subscribed to the robot's IMU.
  for _ in $(seq 1 150); do
    rostopic info /robot/imu 2> /dev/null | grep -q amflow_job && break
    kill -0 "$job_pid" 2> /dev/null || { cat "$out/job_$seed.log" >&2; exit 1; }
    sleep 0.2
  done
  "$amflow" run "$here/pipelines/ros/robot_sim.yaml" --seed "$seed" --out "$out/robot" \
    > "$out/robot_$seed.log" 2>&1 || { cat "$out/robot_$seed.log" >&2; exit 1; }
  wait "$job_pid" || { cat "$out/job_$seed.log" >&2; exit 1; }
  job_pid=""
  rm -f MUJOCO_LOG.TXT
  rm_=$(run_folder "$out/robot_$seed.log")/metrics.json
  jm=$(run_folder "$out/job_$seed.log")/metrics.json
  row "$seed" "$rm_" "$jm" "$out/robot_$seed.log" "$(misses "$jm")"
  tail -1 "$rows"
done

/usr/bin/python3 - "$rows" "$out/summary.md" << 'EOF'
import sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])]
head, body = rows[0], rows[1:]
def num(x):
    try: return float(x)
    except ValueError: return None
lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
lines += ["| " + " | ".join(r) + " |" for r in body]
ok = sum(1 for r in body if num(r[1]) == 1)
p99 = [num(r[5]) for r in body if num(r[5]) is not None]
lines.append("")
lines.append("%d of %d inserted; the command's p99 age at the simulator: worst %s ms, median %s ms"
             % (ok, len(body), "%.2f" % max(p99) if p99 else "-",
                "%.2f" % sorted(p99)[len(p99) // 2] if p99 else "-"))
open(sys.argv[2], "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
EOF
echo "table: $out/summary.md"
