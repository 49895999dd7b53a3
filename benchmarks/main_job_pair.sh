#!/usr/bin/env bash
# The main job's wall time under two sets of `amflow run` options, side by
# side: interleaved, REPEATS pairs, on the same seed, medians compared.
#
#   benchmarks/main_job_pair.sh BUILD_DIR REPEATS SEED "A OPTIONS" "B OPTIONS" [A_NAME B_NAME]
#
# recorder_overhead.sh and video_overhead.sh call it; docs/benchmarks.md has
# the results. Prints the CPU and its vector extensions first.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$1 repeats=$2 seed=$3 a_opts=$4 b_opts=$5
a_name=${6:-A} b_name=${7:-B}
amflow="$build/bin/amflow"
pipeline=pipelines/peg_in_hole_outdoor.yaml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=benchmarks/timing.sh
source benchmarks/timing.sh
lscpu | awk -F: '/Model name/ {gsub(/^ +/, "", $2); print "cpu: " $2}'
grep -o -w 'avx2\|avx512f' /proc/cpuinfo | sort -u | tr '\n' ' ' | sed 's/^/vector: /'; echo
"$amflow" run "$pipeline" --seed "$seed" -q --out "$tmp/warm" >/dev/null 2>&1  # page cache
for i in $(seq "$repeats"); do
  # shellcheck disable=SC2086
  seconds "$amflow" run "$pipeline" --seed "$seed" -q $a_opts --out "$tmp/a$i" >>"$tmp/a"
  # shellcheck disable=SC2086
  seconds "$amflow" run "$pipeline" --seed "$seed" -q $b_opts --out "$tmp/b$i" >>"$tmp/b"
done
a=$(median <"$tmp/a")
b=$(median <"$tmp/b")
printf '%-22s median %s s of %s: %s\n' "$a_name:" "$a" "$repeats" "$(tr '\n' ' ' <"$tmp/a")"
printf '%-22s median %s s of %s: %s\n' "$b_name:" "$b" "$repeats" "$(tr '\n' ' ' <"$tmp/b")"
awk -v a="$a" -v b="$b" -v an="$a_name" -v bn="$b_name" 'BEGIN { printf "%s / %s: %.3f\n", bn, an, b / a }'
# What the last B run's log says about itself (run.db's counters, the video's, the bag's).
grep -h "run.db:\|video:\|bag: /" "$tmp"/b"$repeats"/*/*/log.txt | tail -2 || true
