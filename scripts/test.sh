#!/usr/bin/env bash
# The second command of the README (and all of CI): installs what is missing, builds with
# warnings as errors, checks formatting, runs every test, then builds with clang under
# AddressSanitizer + UndefinedBehaviorSanitizer and runs every test again. Prints the time of
# each stage at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${TOPOVOX_JOBS:-$(nproc)}  # tests at once (the builds run one more, scripts/build.sh)
stages=()
stage_start=$SECONDS
script_start=$SECONDS
stage() {  # stage NAME: closes the previous stage's clock and starts NAME's
  local now=$SECONDS
  [ ${#stages[@]} -gt 0 ] && stages[-1]="${stages[-1]} $((now - stage_start))"
  stage_start=$now
  [ -n "${1:-}" ] && stages+=("$1") && echo "== $1"
  return 0
}
report() {
  stage ""
  echo "== stage times (s)"
  for s in "${stages[@]}"; do printf '   %-34s %6s\n' "${s% *}" "${s##* }"; done
  printf '   %-34s %6s\n' "total" "$((SECONDS - script_start))"
}
trap report EXIT

stage "install dependencies"
./scripts/install-deps.sh
stage "release build (-Werror)"
./scripts/build.sh build-ci -DTOPOVOX_WERROR=ON
if command -v clang-format >/dev/null 2>&1; then
  stage "format check"
  cmake --build build-ci --target format-check
fi
stage "tests"
ctest --test-dir build-ci --output-on-failure -j "$jobs" --timeout 900

# clang: a fifth of the compile time of GCC at -O2 -g under the sanitizers (TopovoxFlags.cmake).
stage "sanitizer build (clang, ASan + UBSan)"
./scripts/build.sh build-asan -DCMAKE_CXX_COMPILER=clang++ -DTOPOVOX_SANITIZE=ON \
  -DTOPOVOX_WERROR=ON -DTOPOVOX_BUILD_BENCH=OFF
stage "tests under sanitizers"
ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" --timeout 1800
echo "== all tests passed"
