#!/usr/bin/env bash
# The README's first command: install, build, and run amflow's main job,
# peg-in-hole outdoors (Diffusion Policy + whole-body MPC + LIO, in wind).
# `--plots` draws the run's plots and prints the paper's Table I for it;
# `--video` films the episode into the run folder's video.mp4.
#   scripts/quickstart.sh [PIPELINE] [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
# Only what the main job needs (the `main_job` target: amflow and the
# plugins its pipeline names); scripts/test.sh builds the rest.
bash scripts/build.sh main_job
BUILD_DIR=${AMFLOW_BUILD_DIR:-build}
PIPELINE=${1:-pipelines/peg_in_hole_outdoor.yaml}
SEED=${2:-1}
RUN_DIR=runs/quickstart/$(basename "$PIPELINE" .yaml)-seed$SEED
echo
echo "== amflow run $PIPELINE --seed $SEED"
"$BUILD_DIR/bin/amflow" run "$PIPELINE" --seed "$SEED" --plots --video --run-dir "$RUN_DIR"
echo "(docs/results.md: the same table over 500 paired seeds indoors and outdoors)"
