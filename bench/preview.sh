#!/usr/bin/env bash
# The .png preview against the engine (issue 14's floor: at 1024, crosshair, the preview costs at
# most 0.5x the engine time of the same run): bunny00 at 256, 1024 and 2048 across, 2 threads,
# `-o out.png` against `-o out.ijk`; best of $REPS (default 3) whole-process wall time, engine and
# write seconds (--stats-json) and peak RSS. With BEFORE_DIR=<another build> the same `.png` runs
# of that build (the baseline) are interleaved with these, round by round, so that both see the
# same machine. Usage: [BEFORE_DIR=DIR] bench/preview.sh [RES...]
set -euo pipefail
# shellcheck source=bench/lib.sh
source "$(dirname "$0")/lib.sh"
RESOLUTIONS=("$@")
[ ${#RESOLUTIONS[@]} -gt 0 ] || RESOLUTIONS=(256 1024 2048)
BEFORE=${BEFORE_DIR:+$BEFORE_DIR/client/topovox}

# once BINARY RES OUTPUT: prints "wall engine write rss_mib" of one run.
once() {
  /usr/bin/time -f '%e %M' -o "$WORK/preview.time" "$1" voxelize "$WORK/bunny00.off" \
    -r "$2" -t crosshair --threads "$THREADS" --quiet -o "$WORK/preview.$3" \
    --stats-json "$WORK/preview.json"
  /usr/bin/python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
wall, rss = open(sys.argv[2]).read().split()
print(wall, d["engine_seconds"], d["write_seconds"], int(rss) // 1024)' "$WORK/preview.json" "$WORK/preview.time"
}

# faster BEST LINE: the line with the smaller wall time (the first field).
faster() {
  if [ -z "$1" ] || awk -v a="${2%% *}" -v b="${1%% *}" 'BEGIN { exit !(a < b) }'; then
    echo "$2"
  else
    echo "$1"
  fi
}

# row RES LABEL OUTPUT "wall engine write rss" [WHOLE_IJK]: one table row.
row() {
  local w e wr r
  read -r w e wr r <<<"$4"
  local ratio whole=""
  ratio=$(awk -v a="$wr" -v b="$e" 'BEGIN { printf "%.2f", a / b }')
  [ -z "${5:-}" ] || whole=$(awk -v a="$w" -v b="$5" 'BEGIN { printf "%.2f", a / b }')
  [ "$3" = ijk ] || ratio="**$ratio**"
  printf '| %s | %s | .%s | %.2f | %.3f | %.3f | %s | %s | %s |\n' "$1" "$2" "$3" "$w" "$e" "$wr" "$r" \
    "$ratio" "$whole"
}

echo "bunny00, crosshair, $THREADS threads, best of $REPS by wall time; load average" \
  "$(cut -d' ' -f1-3 /proc/loadavg) before"
echo
echo "| across | build | output | whole s | engine s | write s | peak RSS MiB | write / engine | whole / whole ijk |"
echo "|---:|---|---|---:|---:|---:|---:|---:|---:|"
for res in "${RESOLUTIONS[@]}"; do
  ijk="" png="" before=""
  for _ in $(seq "$REPS"); do
    ijk=$(faster "$ijk" "$(once "$TOPOVOX" "$res" ijk)")
    png=$(faster "$png" "$(once "$TOPOVOX" "$res" png)")
    [ -z "$BEFORE" ] || before=$(faster "$before" "$(once "$BEFORE" "$res" png)")
  done
  row "$res" this ijk "$ijk"
  row "$res" this png "$png" "${ijk%% *}"
  [ -z "$BEFORE" ] || row "$res" before png "$before" "${ijk%% *}"
done
echo
echo "load average $(cut -d' ' -f1-3 /proc/loadavg) after"
