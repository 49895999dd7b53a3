#!/usr/bin/env bash
# Closed-loop evaluation of a policy pipeline over seeds that training did
# not use (the demonstrations use seeds 1000..1079): success rate and
# insertion times from each run's metrics.json.
#   scripts/eval_policy.sh [PIPELINE] [FIRST_SEED] [N] [extra amflow run args...]
#   scripts/eval_policy.sh pipelines/policy_handheld_indoor.yaml 1 50
set -euo pipefail
pipeline=${1:-pipelines/policy_handheld_indoor.yaml}
first=${2:-1}
n=${3:-50}
shift $(( $# < 3 ? $# : 3 ))
amflow=${AMFLOW:-build/bin/amflow}
out=${OUT:-runs/eval}
name=$(basename "$pipeline" .yaml)
ok=0
for ((s = first; s < first + n; ++s)); do
  dir="$out/$name/seed$s"
  rm -rf "$dir"
  "$amflow" run "$pipeline" --seed "$s" --run-dir "$dir" -q "$@" || true
  m="$dir/metrics.json"
  ins=$(grep -o '"sim.inserted": *[0-9.]*' "$m" | grep -o '[0-9.]*$' || echo 0)
  t=$(grep -o '"sim.insertion_time": *[-0-9.enul]*' "$m" | sed 's/.*: *//' || echo null)
  [ "${ins%.0}" = "1" ] && ok=$((ok + 1))
  echo "seed $s: inserted $ins, insertion_time $t   ($ok/$((s - first + 1)))"
done
echo "success: $ok / $n"
