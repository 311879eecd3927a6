#!/usr/bin/env bash
# The .png preview against the engine (issue 14's floor: at 1024, crosshair, the preview costs at
# most 0.5x the engine time of the same run): bunny00 at 256, 1024 and 2048 across, 2 threads,
# `-o out.png` against `-o out.ijk`; best of $REPS (default 3) whole-process wall time, engine and
# write seconds (--stats-json) and peak RSS. Usage: bench/preview.sh [RES...]
set -euo pipefail
# shellcheck source=bench/lib.sh
source "$(dirname "$0")/lib.sh"
RESOLUTIONS=("$@")
[ ${#RESOLUTIONS[@]} -gt 0 ] || RESOLUTIONS=(256 1024 2048)

# run RES OUTPUT: prints "wall engine write rss_mib" of the run with the fastest wall time.
run() {
  local best="" line
  for _ in $(seq "$REPS"); do
    /usr/bin/time -f '%e %M' -o "$WORK/preview.time" "$TOPOVOX" voxelize "$WORK/bunny00.off" \
      -r "$1" -t crosshair --threads "$THREADS" --quiet -o "$WORK/preview.$2" \
      --stats-json "$WORK/preview.json"
    line=$(/usr/bin/python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
wall, rss = open(sys.argv[2]).read().split()
print(wall, d["engine_seconds"], d["write_seconds"], int(rss) // 1024)' "$WORK/preview.json" "$WORK/preview.time")
    if [ -z "$best" ] || awk -v a="${line%% *}" -v b="${best%% *}" 'BEGIN { exit !(a < b) }'; then
      best=$line
    fi
  done
  echo "$best"
}

echo "bunny00, crosshair, $THREADS threads, best of $REPS; load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| across | output | whole s | engine s | write s | peak RSS MiB | write / engine | whole png / whole ijk |"
echo "|---:|---|---:|---:|---:|---:|---:|---:|"
for res in "${RESOLUTIONS[@]}"; do
  read -r iw ie iwr ir < <(run "$res" ijk)
  read -r pw pe pwr pr < <(run "$res" png)
  echo "| $res | .ijk | $iw | $ie | $iwr | $ir | $(awk -v a="$iwr" -v b="$ie" 'BEGIN { printf "%.2f", a / b }') | |"
  echo "| $res | .png | $pw | $pe | $pwr | $pr | **$(awk -v a="$pwr" -v b="$pe" 'BEGIN { printf "%.2f", a / b }')** | $(awk -v a="$pw" -v b="$iw" 'BEGIN { printf "%.2f", a / b }') |"
done
