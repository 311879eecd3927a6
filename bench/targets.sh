#!/usr/bin/env bash
# Every target on bunny00 at one resolution (default 1024): voxels relative to cover, engine time
# (best of $REPS, default 3, on 2 threads) of the auto engine and of the Embree engine, and each
# time as a ratio to the Embree crosshair time measured in the same run (the issue's floors: 3x
# for every target, 6x for foam, 2x for center fill). Prints a Markdown table.
# Usage: bench/targets.sh [RES] (after a build in $BUILD_DIR, default build-bench).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build-bench}
RES=${1:-1024}
REPS=${REPS:-3}
TOPOVOX=$BUILD_DIR/client/topovox
WORK=$ROOT/bench/work
mkdir -p "$WORK"
[ -f "$WORK/bunny00.off" ] ||
  tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$WORK" --strip-components=2 data/meshes/bunny00.off
[ -x "$TOPOVOX" ] || { echo "targets.sh: build first (bench/run.sh builds $BUILD_DIR)" >&2; exit 2; }

# best NAME ARGS...: best-of-REPS engine time of one configuration into voxels/seconds/engines.
declare -A voxels seconds engines
best() {
  local name=$1 b= v s e
  shift
  for _ in $(seq "$REPS"); do
    "$TOPOVOX" voxelize "$WORK/bunny00.off" -r "$RES" -o "$WORK/targets.ijk" --threads 2 --quiet \
      --stats-json "$WORK/targets.json" "$@"
    read -r v s e < <(/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["voxels"], d["engine_seconds"], d["engine"])' "$WORK/targets.json")
    if [ -z "$b" ] || awk -v a="$s" -v b="$b" 'BEGIN { exit !(a < b) }'; then b=$s; fi
  done
  case $name in cover) e="cover (exact box overlap)" ;; center) e="center (winding)" ;; esac
  voxels[$name]=$v seconds[$name]=$b engines[$name]=$e
}

targets=(cover crosshair single-diagonal diagonals edges tunnel-free-18 tunnel-free-26 foam center)
best baseline -t crosshair --engine embree
for t in "${targets[@]}"; do
  best "$t" -t "$t"
  case $t in cover | center) ;; *) best "$t/embree" -t "$t" --engine embree ;; esac
done
best fill -t crosshair --fill
base=${seconds[baseline]}

echo "bunny00 at $RES, 2 threads, best of $REPS; baseline: crosshair on the Embree engine, ${base} s"
echo
echo "| target | engine (auto) | voxels | relative to cover | engine s | / baseline | floor | Embree engine s | / baseline |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|"
row() {
  local name=$1 label=$2 floor=$3 es=- er=-
  if [ -n "${seconds[$name/embree]:-}" ]; then
    es=${seconds[$name/embree]}
    er=$(awk -v a="$es" -v b="$base" 'BEGIN { printf "%.2fx", a / b }')
  fi
  awk -v t="$label" -v e="${engines[$name]}" -v v="${voxels[$name]}" -v c="${voxels[cover]}" \
    -v s="${seconds[$name]}" -v b="$base" -v f="$floor" -v es="$es" -v er="$er" \
    'BEGIN { printf "| %s | %s | %d | %.3f | %.3f | %.2fx | %s | %s | %s |\n", t, e, v, v / c, s, s / b, f, es, er }'
}
for t in "${targets[@]}"; do
  case $t in
    foam) row "$t" "\`$t\`" "6x" ;;
    center) row "$t" "\`$t\` (solid)" "2x" ;;
    *) row "$t" "\`$t\`" "3x" ;;
  esac
done
row fill "\`crosshair --fill\`" "2x"
