#!/usr/bin/env bash
# Builds the server tests (and the server) with ThreadSanitizer (clang) and runs them: the
# service's own threads (job slots, streams, drain, the scene cache, uploads) checked for data
# races. Not part of scripts/test.sh (it doubles the CI time; see README "Tests").
# usage: scripts/tsan.sh [BUILD_DIR] [ctest args...]   (default build-tsan)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${1:-$ROOT/build-tsan}
shift || true
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ \
  -DTOPOVOX_TSAN=ON -DTOPOVOX_WERROR=ON -DTOPOVOX_BUILD_BENCH=OFF "${launcher[@]}" >/dev/null
cmake --build "$BUILD" -j "${JOBS:-$(($(nproc) + 1))}" --target server_tests topovox-server topovox
export TSAN_OPTIONS="suppressions=$ROOT/tests/tsan.supp halt_on_error=0 second_deadlock_stack=1 ${TSAN_OPTIONS:-}"
ctest --test-dir "$BUILD" -L server --output-on-failure -j "$(nproc)" "$@"
