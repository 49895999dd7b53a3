#!/usr/bin/env bash
# Installs what is missing, then configures and builds amflow in ./build
# (or $AMFLOW_BUILD_DIR). Incremental and ccache-backed: a second run only
# rebuilds what changed. CI (CI=true) turns warnings into errors.
#   scripts/build.sh [TARGET...]   only those targets (quickstart: main_job),
#                                  and then only the `main` package set
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -gt 0 ]; then bash scripts/install_deps.sh "${AMFLOW_DEPS:-main}"; else bash scripts/install_deps.sh; fi

BUILD_DIR=${AMFLOW_BUILD_DIR:-build}
JOBS=${AMFLOW_JOBS:-$(nproc)}
WERROR=OFF
if [ "${CI:-}" = "true" ]; then WERROR=ON; fi

cmake -S . -B "$BUILD_DIR" -G Ninja \
  -DCMAKE_BUILD_TYPE=${AMFLOW_BUILD_TYPE:-RelWithDebInfo} \
  -DAMFLOW_WERROR=$WERROR
if [ $# -gt 0 ]; then
  cmake --build "$BUILD_DIR" -j "$JOBS" --target "$@"
else
  cmake --build "$BUILD_DIR" -j "$JOBS"
fi
