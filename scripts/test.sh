#!/usr/bin/env bash
# The README's second command (and CI's): install, build, run every test.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
bash scripts/build.sh
BUILD_DIR=${AMFLOW_BUILD_DIR:-build}
built=$(date +%s)
ctest --test-dir "$BUILD_DIR" -j "${AMFLOW_JOBS:-$(nproc)}" --output-on-failure --timeout 900
end=$(date +%s)
echo "build: $((built - start)) s, tests: $((end - built)) s"
