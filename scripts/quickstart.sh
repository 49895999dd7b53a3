#!/usr/bin/env bash
# The README's first command: install, build, and run amflow's main job,
# peg-in-hole outdoors (Diffusion Policy + whole-body MPC + LIO, in wind),
# then print the paper's table for that run.
#   scripts/quickstart.sh [PIPELINE] [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
BUILD_DIR=${AMFLOW_BUILD_DIR:-build}
PIPELINE=${1:-pipelines/peg_in_hole_outdoor.yaml}
SEED=${2:-1}
RUN_DIR=runs/quickstart/$(basename "$PIPELINE" .yaml)-seed$SEED
echo
echo "== amflow run $PIPELINE --seed $SEED"
"$BUILD_DIR/bin/amflow" run "$PIPELINE" --seed "$SEED" --plots --run-dir "$RUN_DIR"
echo
echo "== the paper's Table I for this run (docs/results.md: 50 seeds each)"
python3 share/paper_table.py "$RUN_DIR"
