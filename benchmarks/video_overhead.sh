#!/usr/bin/env bash
# The main job's wall time with `--video` (the scene camera rendered at
# 20 Hz, the frames streamed to the writer process and encoded there)
# against without, side by side: interleaved, REPEATS pairs, same seed.
#
#   benchmarks/video_overhead.sh [BUILD_DIR] [REPEATS] [SEED]
#
# docs/benchmarks.md has the results.
set -euo pipefail
cd "$(dirname "$0")/.."
exec bash benchmarks/main_job_pair.sh "${1:-build}" "${2:-5}" "${3:-1}" "" "--video" \
  "without video" "with --video"
