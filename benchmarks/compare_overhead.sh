#!/usr/bin/env bash
# What `amflow compare` costs per run beyond the run's own work, on this
# machine: the local executor (process start, plugin loading, provenance,
# status files) against the main job's episode, and the Slurm executor's
# per-run overhead against the local executor's on the same runs.
#
#   benchmarks/compare_overhead.sh [BUILD_DIR] [REPEATS]
#
# Needs a built tree (default build/); the Slurm part starts the one-node
# cluster of scripts/slurm_cluster.sh (root) and stops it again, and is
# skipped where that cannot start. docs/benchmarks.md has the results.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
repeats=${2:-5}
amflow="$build/bin/amflow"
tmp=$(mktemp -d)
chmod 755 "$tmp"  # munged wants its socket folder reachable by all
cluster=""
cleanup() {
  [ -z "$cluster" ] || bash scripts/slurm_cluster.sh stop "$cluster" >/dev/null 2>&1 || true
  rm -rf "$tmp"
}
trap cleanup EXIT

# shellcheck source=benchmarks/timing.sh
source benchmarks/timing.sh
# med NAME COMMAND...: median of $repeats, printed and echoed to $tmp/NAME
med() {
  local name=$1 t
  shift
  local all=()
  for _ in $(seq "$repeats"); do all+=("$(seconds "$@")"); done
  t=$(printf '%s\n' "${all[@]}" | median)
  echo "$t" > "$tmp/$name"
  printf '%-58s median %7.3f s  (%s)\n' "$name" "$t" "${all[*]}"
}

model=$(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1)
ext=$(grep -m1 '^flags' /proc/cpuinfo | tr ' ' '\n' | grep -xE 'avx|avx2|fma|avx512f|avx512bw|avx512vl' | tr '\n' ' ')
echo "machine: $model, $(nproc) CPUs, vector extensions: $ext"
echo "amflow: $("$amflow" --version | head -1)"

# 1. The main job: one episode, and the same process with nothing to run
#    (clock.duration=0.001: plugins, libtorch, the MuJoCo model, the policy's
#    checkpoint, provenance hashing, run folder), one core each.
main=pipelines/peg_in_hole_outdoor.yaml
med "main job, start-up only (clock.duration=0.001)" \
  taskset -c 0 "$amflow" run "$main" --quiet --seed 1 --set clock.duration=0.001 --run-dir "$tmp/s"
med "main job, one episode (seed 1, ends 1 s after insertion)" \
  taskset -c 0 "$amflow" run "$main" --quiet --seed 1 --run-dir "$tmp/e"
python3 - "$tmp" <<'EOF'
import sys
d = sys.argv[1]
s, e = (float(open(f"{d}/{n}").read()) for n in (
    "main job, start-up only (clock.duration=0.001)",
    "main job, one episode (seed 1, ends 1 s after insertion)"))
print(f"  start-up is {s / e:.1%} of an episode ({s:.2f} s of {e:.2f} s)")
EOF

# 2. The local executor's own cost per run: 40 runs of an (almost) empty
#    pipeline through compare, against 40 plain `amflow run`s of it.
pid=pipelines/examples/pid_mass.yaml
tiny=(--set clock.duration=0.001)
plain40() { for s in $(seq 20); do for v in soft stiff; do
  "$amflow" run "$pid" --quiet --seed "$s" --variant "$v" "${tiny[@]}" --run-dir "$tmp/p/$v$s"; done; done; }
compare40() { rm -rf "$tmp/c"; "$amflow" compare "$pid" --variants soft,stiff --seeds 20 -j 1 --no-plots "${tiny[@]}" --dir "$tmp/c"; }
med "40 tiny runs, plain amflow run, one after another" plain40
med "40 tiny runs, amflow compare -j 1" compare40
python3 - "$tmp" <<'EOF'
import sys
d = sys.argv[1]
p = float(open(f"{d}/40 tiny runs, plain amflow run, one after another").read())
c = float(open(f"{d}/40 tiny runs, amflow compare -j 1").read())
print(f"  per run: amflow run {p / 40 * 1000:.0f} ms; compare adds {(c - p) / 40 * 1000:.0f} ms "
      f"(planning, status files, summary) = {c / p:.2f}x")
EOF

# 3. Slurm: the same 40 runs as a job array on the one-node cluster, against
#    the local executor with as many runs at once as the node has CPUs.
cluster="$tmp/cluster"
if env_line=$(bash scripts/slurm_cluster.sh start "$cluster" 2>"$tmp/cluster.err"); then
  eval "$env_line"
  compare40_local() { rm -rf "$tmp/l"; "$amflow" compare "$pid" --variants soft,stiff --seeds 20 -j "$(nproc)" --no-plots "${tiny[@]}" --dir "$tmp/l"; }
  compare40_slurm() { rm -rf "$tmp/sl"; "$amflow" compare "$pid" --variants soft,stiff --seeds 20 --executor slurm --no-plots "${tiny[@]}" --dir "$tmp/sl"; }
  med "40 tiny runs, compare -j $(nproc) (local)" compare40_local
  med "40 tiny runs, compare --executor slurm" compare40_slurm
  python3 - "$tmp" "$(nproc)" <<'EOF'
import sys
d, n = sys.argv[1], sys.argv[2]
l = float(open(f"{d}/40 tiny runs, compare -j {n} (local)").read())
s = float(open(f"{d}/40 tiny runs, compare --executor slurm").read())
print(f"  Slurm adds {(s - l) / 40 * 1000:.0f} ms per run ({s:.2f} s against {l:.2f} s for 40)")
EOF
else
  echo "Slurm: skipped (the one-node cluster did not start: $(tail -1 "$tmp/cluster.err"))"
fi
