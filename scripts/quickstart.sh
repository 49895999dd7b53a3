#!/usr/bin/env bash
# The README's first command: install, build, and run amflow's main job.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
BUILD_DIR=${AMFLOW_BUILD_DIR:-build}
PIPELINE=${1:-pipelines/track_indoor.yaml}
echo
echo "== amflow run $PIPELINE"
"$BUILD_DIR/bin/amflow" run "$PIPELINE" --plots
