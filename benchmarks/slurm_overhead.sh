#!/usr/bin/env bash
# What a Slurm job costs on the one-node cluster (scripts/slurm_cluster.sh),
# against running the same work locally. Needs SLURM_CONF of a running
# cluster. Prints one line per measurement; docs/benchmarks.md has the results.
#
#   benchmarks/slurm_overhead.sh [REPEATS]
set -euo pipefail
: "${SLURM_CONF:?run: eval \"\$(scripts/slurm_cluster.sh start DIR)\"}"
repeats=${1:-5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

now() { date +%s.%N; }

# Until every task of job $1 is in a final state; polls every 50 ms.
wait_done() {
  local out
  while :; do
    out=$(squeue -r -t all -h -j "$1" -O 'State:|' 2>/dev/null) || { sleep 0.05; continue; }
    [ -n "$out" ] && ! grep -qvE '^(COMPLETED|FAILED|CANCELLED|TIMEOUT)' <<<"$out" && return 0
    sleep 0.05
  done
}

measure() {  # measure NAME COMMAND...: median of $repeats runs, in seconds
  local name=$1 t0 t1
  shift
  local times=()
  for _ in $(seq "$repeats"); do
    t0=$(now)
    "$@"
    t1=$(now)
    times+=("$(echo "$t1 - $t0" | bc)")
  done
  printf '%-40s median %6.3f s  (runs: %s)\n' "$name" \
    "$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')" \
    "${times[*]}"
}

array20() { wait_done "$(sbatch --parsable --array=0-19 -o /dev/null -D "$tmp" --wrap true)"; }
single() { wait_done "$(sbatch --parsable -o /dev/null -D "$tmp" --wrap true)"; }
local20() { for _ in $(seq 20); do bash -c true; done; }
srun1() { srun -Q true; }

echo "node: $(sinfo -h -N -o '%N %c CPUs %T')"
echo "SchedulerParameters: $(scontrol show config | sed -n 's/^SchedulerParameters *= *//p')"
measure "20 x true, local (bash -c)" local20
measure "20 x true, sbatch --array=0-19" array20
measure "1 x true, sbatch" single
measure "1 x true, srun" srun1
