#!/usr/bin/env bash
# Configures and builds topovox. Usage: scripts/build.sh [BUILD_DIR] [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build}
shift || true
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "$@"
else
  cmake -S . -B "$build_dir" "$@" >/dev/null
fi
# One compile more than there are cores (at most 8 cores counted: a big TU takes 1.5 GB): a job
# waiting on the disk leaves no core idle, and on a machine shared with other work the build
# keeps its share. TOPOVOX_JOBS overrides.
cores=$(nproc)
[ "$cores" -gt 8 ] && cores=8
cmake --build "$build_dir" -j "${TOPOVOX_JOBS:-$((cores + 1))}"
