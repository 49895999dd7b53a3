#!/bin/sh
# Stands in for `amflow run` in the compare tests (CompareOptions::exe): the
# outcome of each run comes from the table in $AMFLOW_FAKE_TABLE, one run a
# line: VARIANT SEED EXIT METRICS, EXIT a number or "segv" (dies on SIGSEGV),
# METRICS the JSON written to metrics.json (no spaces) or "-" for none;
# EXIT "hang" sleeps (for time limits), "killparent" kills the process that
# started it (a Slurm task that dies without a status). Each run appends "VARIANT SEED" to
# $AMFLOW_FAKE_LOG when that is set.
seed="" dir="" variant=""
while [ $# -gt 0 ]; do
  case "$1" in
    --seed) seed=$2; shift ;;
    --run-dir) dir=$2; shift ;;
    --variant) variant=$2; shift ;;
  esac
  shift
done
line=$(awk -v v="$variant" -v s="$seed" '$1 == v && $2 == s { print; exit }' "$AMFLOW_FAKE_TABLE")
[ -n "$line" ] || { echo "fake run: no line for $variant seed $seed" >&2; exit 3; }
set -- $line
[ -z "${AMFLOW_FAKE_LOG:-}" ] || echo "$variant $seed" >> "$AMFLOW_FAKE_LOG"
echo "fake run of $variant, seed $seed"
[ "$4" = "-" ] || printf '%s\n' "$4" > "$dir/metrics.json"
if [ "$3" = "killparent" ]; then
  echo "fake run: killing the process that watches it"
  kill -9 "$PPID"
  exit 0
fi
if [ "$3" = "hang" ]; then
  echo "fake run: hanging"
  exec sleep 60
fi
if [ "$3" = "segv" ]; then
  echo "fake run: about to crash"
  kill -SEGV $$
fi
[ "$3" = 0 ] || echo "fake run: failing with status $3"
exit "$3"
