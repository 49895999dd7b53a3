#!/usr/bin/env bash
# The main job's wall time with `--bag` (every recorded output and the
# sensors, images and clouds included, streamed to the bag writer process
# and written with rosbag there) against without, side by side:
# interleaved, REPEATS pairs, same seed. BAG_OPTIONS (e.g.
# "--bag-compression none") are added to the --bag runs.
#
#   benchmarks/bag_overhead.sh [BUILD_DIR] [REPEATS] [SEED]
#
# docs/benchmarks.md has the results.
set -euo pipefail
cd "$(dirname "$0")/.."
exec bash benchmarks/main_job_pair.sh "${1:-build}" "${2:-5}" "${3:-1}" "" \
  "--bag ${BAG_OPTIONS:-}" "without bag" "with --bag ${BAG_OPTIONS:-}"
