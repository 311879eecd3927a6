#!/usr/bin/env bash
# Export: bunny00 crosshair at each resolution (default 1024 2048 4096 8192) on 2 threads, written
# as .vdb and as .ijk (the baseline: the CLI needs an output), whole-process wall time and peak RSS
# from /usr/bin/time -v, engine and write seconds from --stats-json, file bytes per voxel; the
# best (lowest wall) of 3 runs up to 2048, of $BIG_REPS (default 1) above. Prints a markdown table
# and the issue 14 floors (writing at 2048 <= 0.3x engine; at 4096 and 8192 whole <= 2x engine;
# peak RSS at 4096 <= 2x the .ijk run, at 8192 <= 1 GiB; file at 8192 <= 2 bytes per voxel).
# Usage: BUILD_DIR=build bench/export.sh [RES...]; extra voxelize flags in $EXTRA (e.g.
# EXTRA="--attributes normal").
set -euo pipefail
# shellcheck source=bench/lib.sh
source "$(dirname "$0")/lib.sh"
BIG_REPS=${BIG_REPS:-1}
[ $# -gt 0 ] || set -- 1024 2048 4096 8192
# shellcheck disable=SC2206
EXTRA_ARGS=(${EXTRA:-})

# run RES EXT: one run; prints "wall engine write rss_kib bytes voxels".
run() {
  local out="$WORK/export.$2" json="$WORK/export.json" log="$WORK/export.time"
  rm -f "$out"
  /usr/bin/time -v "$TOPOVOX" voxelize "$WORK/bunny00.off" -r "$1" -t crosshair --threads "$THREADS" \
    --quiet -o "$out" --stats-json "$json" "${EXTRA_ARGS[@]}" 2>"$log"
  local wall rss
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, t, ":"); s = 0;
    for (i = 1; i <= n; ++i) s = s * 60 + t[i]; print s }' "$log")
  rss=$(awk -F': ' '/Maximum resident set size/ { print $2 }' "$log")
  read -r engine write voxels < <(/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1]));
print(d["engine_seconds"], d["write_seconds"], d["voxels"])' "$json")
  echo "$wall $engine $write $rss $(stat -c %s "$out") $voxels"
  rm -f "$out"
}

# best RES EXT: the run of lowest wall time among the repetitions.
best() {
  local reps=$REPS b= line
  [ "$1" -gt 2048 ] && reps=$BIG_REPS
  for _ in $(seq "$reps"); do
    line=$(run "$1" "$2")
    if [ -z "$b" ] || awk -v a="${line%% *}" -v b="${b%% *}" 'BEGIN { exit !(a < b) }'; then b=$line; fi
  done
  echo "$b"
}

echo "bunny00 crosshair, $THREADS threads, ${EXTRA:-one bit}; load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| res | out | voxels | wall s | engine s | write s | write/engine | wall/engine | peak MiB | peak/.ijk | bytes/voxel |"
echo "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for res in "$@"; do
  read -r iw ie iwr irss ib iv < <(best "$res" ijk)
  read -r vw ve vwr vrss vb vv < <(best "$res" vdb)
  awk -v r="$res" -v w="$iw" -v e="$ie" -v wr="$iwr" -v m="$irss" -v b="$ib" -v v="$iv" 'BEGIN {
    printf "| %d | .ijk | %d | %.3f | %.3f | %.3f | %.2f | %.2f | %.0f | 1.00 | %.2f |\n",
      r, v, w, e, wr, wr / e, w / e, m / 1024, b / v }'
  awk -v r="$res" -v w="$vw" -v e="$ve" -v wr="$vwr" -v m="$vrss" -v im="$irss" -v b="$vb" -v v="$vv" 'BEGIN {
    printf "| %d | .vdb | %d | %.3f | %.3f | %.3f | %.2f | %.2f | %.0f | %.2f | %.2f |\n",
      r, v, w, e, wr, wr / e, w / e, m / 1024, m / im, b / v }'
done
