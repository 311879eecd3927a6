#!/usr/bin/env bash
# Service benchmark on loopback: starts topovox-server (2 engine threads), then measures
# bunny00 at 1024 across, crosshair, remote end to end (scene already uploaded) against the
# in-process engine in the same run, the time to the first chunk, and small requests (elephant,
# 5,558 triangles, by id at 128 across) per second with their p99. Prints "key value" lines and
# writes bench/results/service.md.
#
# usage: bench/service.sh      (about a minute on 2 cores)
# knobs (environment): BUILD_DIR (default build), JOBS (2), THREADS (2), REPS (5), CLIENTS (2),
#   SECONDS_SMALL (5)
set -euo pipefail

# shellcheck source=bench/common.sh
source "$(dirname "$0")/common.sh"
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
REPS=${REPS:-5}
CLIENTS=${CLIENTS:-2}
SECONDS_SMALL=${SECONDS_SMALL:-5}
WORK=$BENCH/work/service
mkdir -p "$WORK"

if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >"$WORK/configure.log"
fi
cmake --build "$BUILD_DIR" -j "$JOBS" --target topovox-server topovox_service_bench \
  >"$WORK/build.log"

for m in bunny00 elephant; do cgal_mesh "$m" "$WORK"; done

"$BUILD_DIR/server/topovox-server" --listen 127.0.0.1:0 --threads "$THREADS" --max-jobs 4 \
  --quiet >"$WORK/server.out" 2>"$WORK/server.log" &
server_pid=$!
trap 'kill "$server_pid" 2>/dev/null || true' EXIT
for _ in $(seq 100); do
  grep -q "listening on" "$WORK/server.out" 2>/dev/null && break
  sleep 0.05
done
address=$(sed -n 's/.*listening on //p' "$WORK/server.out")

"$BUILD_DIR/bench/topovox_service_bench" --server "$address" --big "$WORK/bunny00.off" \
  --small "$WORK/elephant.off" --reps "$REPS" --clients "$CLIENTS" --seconds "$SECONDS_SMALL" \
  --threads "$THREADS" | tee "$WORK/figures.txt"

kill -TERM "$server_pid"
wait "$server_pid"
trap - EXIT

get() { awk -v k="$1" '$1 == k { print $2 }' "$WORK/figures.txt"; }
{
  echo "# Service benchmark ($(date -u +%Y-%m-%d), $(nproc) cores, server and client on loopback)"
  echo
  echo "Command: \`bench/service.sh\` (THREADS=$THREADS REPS=$REPS CLIENTS=$CLIENTS)."
  echo
  echo "| figure | measured | floor |"
  echo "|---|---|---|"
  echo "| bunny00 at 1024, crosshair: in-process engine | $(get big_inprocess_ms) ms | |"
  echo "| same job remote end to end (scene uploaded) | $(get big_remote_ms) ms | |"
  echo "| ratio remote / in-process | $(get big_ratio) | <= 1.5 |"
  echo "| time to first chunk (best / median / worst of $REPS) | $(get first_chunk_ms_best) / $(get first_chunk_ms_median) / $(get first_chunk_ms_worst) ms | < 100 ms |"
  echo "| small requests (elephant, $(get small_triangles) triangles, by id, 128 across, $CLIENTS clients) | $(get small_requests_per_s) req/s | >= 200 |"
  echo "| small requests p50 / p99 / max | $(get small_p50_ms) / $(get small_p99_ms) / $(get small_max_ms) ms | p99 < 50 ms |"
} >"$BENCH/results/service.md"
echo "wrote $BENCH/results/service.md"
