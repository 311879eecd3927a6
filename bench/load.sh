#!/usr/bin/env bash
# topovox-load on loopback: small / medium / large requests against one topovox-server, the
# load client's own ceiling on a trivial scene (with its CPU use), and region sharding of
# bunny00 at 2048 across 3 replicas vs 1 request on 1 replica. Writes bench/results/load.md.
#
# usage: bench/load.sh        (a few minutes on 2 cores)
# knobs (environment): BUILD_DIR (default build), JOBS (2), THREADS (2, engine threads per
#   server), SECONDS_EACH (5), REPS (2, sharding runs; best kept), RES_SHARD (2048)
set -euo pipefail

# shellcheck source=bench/common.sh
source "$(dirname "$0")/common.sh"
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
SECONDS_EACH=${SECONDS_EACH:-5}
REPS=${REPS:-2}
RES_SHARD=${RES_SHARD:-2048}
WORK=$BENCH/work/load
mkdir -p "$WORK"
cmake --build "$BUILD_DIR" -j "$JOBS" --target topovox topovox-server topovox-load >"$WORK/build.log"
for m in bunny00 elephant; do cgal_mesh "$m" "$WORK"; done

trap stop_servers EXIT
a=$(start_server s1)
b=$(start_server s2)
c=$(start_server s3)
LOAD=$BUILD_DIR/client/topovox-load
TOPOVOX=$BUILD_DIR/client/topovox

field() {  # field FILE EXPR (python over the JSON report d)
  python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print($2)" "$1"
}
run_load() {  # run_load NAME ARGS...
  local name=$1
  shift
  "$LOAD" --server "$a" --json --quiet --warmup 1 --duration "$SECONDS_EACH" "$@" >"$WORK/$name.json"
}
# p50 / p99 / max of the latency in ms
ms='"%.2f / %.2f / %.2f" % tuple(d["latencyDistribution"][i]["latency"] / 1e6 for i in (0, 2, 4))'

run_load small --mesh triangle --resolution 16 --concurrency 16
run_load medium --mesh "$WORK/elephant.off" --resolution 128 --concurrency 4
run_load large --mesh "$WORK/bunny00.off" --resolution 1024 --concurrency 2
# The client's ceiling: a trivial scene over the three replicas (round_robin).
"$LOAD" --server "$a,$b,$c" --json --quiet --warmup 1 --duration "$SECONDS_EACH" \
  --mesh triangle --resolution 8 --concurrency 24 --connections 2 >"$WORK/floor.json"

# Sharding: 1 request on 1 replica vs 3 regions on 3 replicas (best of $REPS each).
best_total() {  # ARGS: --server ... for remote runs (by id: --upload), else in-process
  local best= up=()
  [[ " $* " == *" --server "* ]] && up=(--upload)
  for _ in $(seq "$REPS"); do
    "$TOPOVOX" voxelize "$WORK/bunny00.off" --resolution "$RES_SHARD" -o "$WORK/shard.vdb" --quiet \
      --stats-json "$WORK/shard.json" "${up[@]}" "$@"
    local t
    t=$(field "$WORK/shard.json" 'd["total_seconds"]')
    if [ -z "$best" ] || awk -v x="$t" -v y="$best" 'BEGIN { exit !(x < y) }'; then best=$t; fi
  done
  echo "$best"
}
local_best=$(best_total --threads "$THREADS")
one=$(best_total --server "$a")
three=$(best_total --server "$a,$b,$c" --shards 3)
ratio=$(awk -v x="$one" -v y="$three" 'BEGIN { printf "%.2f", x / y }')

row() {  # row NAME LABEL
  local f=$WORK/$1.json
  echo "| $2 | $(field "$f" 'd["count"]') | $(field "$f" '"%.0f" % d["rps"]') | $(field "$f" "$ms") | $(field "$f" '"%.2f" % (d["timeToFirstChunk"]["latencyDistribution"][0]["latency"]/1e6)') | $(field "$f" '"%.0f" % d["chunksPerSecond"]') | $(field "$f" '"%.1f" % d["mbPerSecond"]') | $(field "$f" '"%.0f%%" % d["clientCpuPercent"]') |"
}
{
  echo "# topovox-load on loopback ($(date -u +%Y-%m-%d), $(nproc) cores: $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -1))"
  echo
  echo "Command: \`bench/load.sh\` (THREADS=$THREADS per server, ${SECONDS_EACH} s each after 1 s warm-up; server and client share the cores)."
  echo
  echo "| requests | calls | calls/s | latency p50 / p99 / max ms | first chunk p50 ms | chunks/s | MB/s | client CPU |"
  echo "|---|---|---|---|---|---|---|---|"
  row small "small: one triangle at 16 across, concurrency 16"
  row medium "medium: elephant at 128 across, concurrency 4"
  row large "large: bunny00 at 1024 across, concurrency 2"
  row floor "trivial scene at 8 across over 3 replicas (round_robin), concurrency 24 (floor >= 2,000/s)"
  echo
  echo "Sharding bunny00 at $RES_SHARD across (crosshair, by id, .vdb output; best of $REPS):"
  echo
  echo "| run | total s |"
  echo "|---|---|"
  echo "| in-process engine ($THREADS threads, same output) | $local_best |"
  echo "| 1 request on 1 replica | $one |"
  echo "| 3 regions on 3 replicas (\`--shards 3\`) | $three |"
  echo "| speed-up (1 replica / 3 replicas) | $ratio |"
  echo "| remote 1 replica / in-process | $(awk -v x="$one" -v y="$local_best" 'BEGIN { printf "%.2f", x / y }') |"
} >"$BENCH/results/load.md"
cat "$BENCH/results/load.md"
