#!/usr/bin/env bash
# The second command of the README (and all of CI): installs what is missing, builds with
# warnings as errors, checks formatting, runs every test, then runs the tests again under
# AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
jobs=${TOPOVOX_JOBS:-2}

echo "== release build (-Werror)"
./scripts/build.sh build-ci -DTOPOVOX_WERROR=ON
if command -v clang-format >/dev/null 2>&1; then
  echo "== format check"
  cmake --build build-ci --target format-check
fi
echo "== tests"
ctest --test-dir build-ci --output-on-failure -j "$jobs" --timeout 900

echo "== sanitizer build (ASan + UBSan)"
./scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTOPOVOX_SANITIZE=ON \
  -DTOPOVOX_WERROR=ON -DTOPOVOX_BUILD_BENCH=OFF
echo "== tests under sanitizers"
ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" --timeout 1800
echo "== all tests passed"
