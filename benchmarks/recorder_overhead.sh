#!/usr/bin/env bash
# The main job's wall time with run.db written while the run goes (the
# flight recorder, the default) against run.db written once at the end
# (--record-at-end, how amflow recorded before), side by side: the two are
# interleaved, REPEATS pairs, on the same seed, and the medians compared.
#
#   benchmarks/recorder_overhead.sh [BUILD_DIR] [REPEATS] [SEED]
#
# docs/benchmarks.md has the results.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
repeats=${2:-7}
seed=${3:-1}
amflow="$build/bin/amflow"
pipeline=pipelines/peg_in_hole_outdoor.yaml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
now() { date +%s.%N; }
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
seconds() {
  local t0 t1
  t0=$(now)
  "$@" >/dev/null 2>&1
  t1=$(now)
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.4f\n", b - a }'
}
lscpu | awk -F: '/Model name/ {gsub(/^ +/, "", $2); print "cpu: " $2}'
grep -o -w 'avx2\|avx512f' /proc/cpuinfo | sort -u | tr '\n' ' ' | sed 's/^/vector: /'; echo
"$amflow" run "$pipeline" --seed "$seed" -q --out "$tmp/warm" >/dev/null 2>&1  # page cache
for i in $(seq "$repeats"); do
  seconds "$amflow" run "$pipeline" --seed "$seed" -q --out "$tmp/s$i" >>"$tmp/stream"
  seconds "$amflow" run "$pipeline" --seed "$seed" -q --record-at-end --out "$tmp/e$i" >>"$tmp/end"
done
s=$(median <"$tmp/stream")
e=$(median <"$tmp/end")
echo "streaming (default): median $s s of $repeats: $(tr '\n' ' ' <"$tmp/stream")"
echo "record at end:       median $e s of $repeats: $(tr '\n' ' ' <"$tmp/end")"
awk -v s="$s" -v e="$e" 'BEGIN { printf "streaming / at end: %.3f\n", s / e }'
# The recorder's own counters, from the last streaming run's log.
grep -h "run.db:" "$tmp"/s"$repeats"/*/*/log.txt | tail -1
