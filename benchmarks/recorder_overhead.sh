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
exec bash benchmarks/main_job_pair.sh "${1:-build}" "${2:-7}" "${3:-1}" "--record-at-end" "" \
  "record at end" "streaming (default)"
