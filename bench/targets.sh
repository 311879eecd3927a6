#!/usr/bin/env bash
# Every target on bunny00 at one resolution (default 512): voxels relative to cover, engine time
# (best of 3, 2 threads). Prints a Markdown table. Usage: bench/targets.sh [RES] (after a build in
# $BUILD_DIR, default build-bench).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build-bench}
RES=${1:-512}
TOPOVOX=$BUILD_DIR/client/topovox
WORK=$ROOT/bench/work
mkdir -p "$WORK"
[ -f "$WORK/bunny00.off" ] ||
  tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$WORK" --strip-components=2 data/meshes/bunny00.off
[ -x "$TOPOVOX" ] || { echo "targets.sh: build first (bench/run.sh builds $BUILD_DIR)" >&2; exit 2; }
declare -A voxels seconds engines
targets=(cover crosshair single-diagonal diagonals edges tunnel-free-18 tunnel-free-26 foam center)
for t in "${targets[@]}"; do
  best=
  for rep in 1 2 3; do
    "$TOPOVOX" voxelize "$WORK/bunny00.off" -r "$RES" -t "$t" -o "$WORK/targets.ply" --threads 2 \
      --quiet --stats-json "$WORK/targets.json"
    read -r v s e < <(/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["voxels"], d["engine_seconds"], d["engine"])' "$WORK/targets.json")
    if [ -z "$best" ] || awk -v a="$s" -v b="$best" 'BEGIN { exit !(a < b) }'; then best=$s; fi
  done
  voxels[$t]=$v seconds[$t]=$best engines[$t]=$e
done
echo "| target | engine | voxels | relative to cover | engine s |"
echo "|---|---|---:|---:|---:|"
for t in "${targets[@]}"; do
  awk -v t="$t" -v e="${engines[$t]}" -v v="${voxels[$t]}" -v c="${voxels[cover]}" -v s="${seconds[$t]}" \
    'BEGIN { printf "| `%s` | %s | %d | %.3f | %.3f |\n", t, e, v, v / c, s }'
done
