#!/usr/bin/env bash
# Every target on bunny00 at one resolution (default 1024): voxels relative to cover, engine time
# (best of $REPS, default 3, on 2 threads) of the auto engine and of the Embree engine, and each
# time as a ratio to the Embree crosshair time measured in the same run (the issue's floors: 3x
# for every target, 6x for foam, 2x for center fill). Prints a Markdown table.
# Usage: bench/targets.sh [RES] (after a build in $BUILD_DIR, default build-bench).
set -euo pipefail
RES=${1:-1024}
# shellcheck source=bench/lib.sh
source "$(dirname "$0")/lib.sh"

# record NAME ARGS...: the best run of one configuration into voxels/seconds/engines.
declare -A voxels seconds engines
record() {
  local name=$1 s v e
  shift
  read -r s v e < <(best "$WORK/bunny00.off" -r "$RES" "$@")
  case $name in cover) e="cover (exact box overlap)" ;; center) e="center (winding)" ;; esac
  voxels[$name]=$v seconds[$name]=$s engines[$name]=$e
}

targets=(cover crosshair single-diagonal diagonals edges tunnel-free-18 tunnel-free-26 foam center)
record baseline -t crosshair --engine embree
for t in "${targets[@]}"; do
  record "$t" -t "$t"
  case $t in cover | center) ;; *) record "$t/embree" -t "$t" --engine embree ;; esac
done
record fill -t crosshair --fill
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
