#!/usr/bin/env bash
# The Embree engine against the projection engine: bunny00 crosshair at RESOLUTIONS (default 512
# 1024 2048) with --engine embree and --engine projection, engine seconds from --stats-json, best
# of $REPS (default 3) each on 2 threads, the two engines' runs interleaved so that both see the
# same machine load; the ratio is embree / projection (issue 14 floor: at most 2x at 1024).
# Usage: [BUILD_DIR=build] [RESOLUTIONS="512 1024 2048"] bench/embree.sh
set -euo pipefail
# shellcheck source=bench/lib.sh
source "$(dirname "$0")/lib.sh"
RESOLUTIONS=${RESOLUTIONS:-512 1024 2048}

# run ENGINE RES: prints "engine_seconds setup_seconds voxels" of one run.
run() {
  "$TOPOVOX" voxelize "$WORK/bunny00.off" -r "$2" -t crosshair --engine "$1" -o "$WORK/embree.ijk" \
    --threads "$THREADS" --quiet --stats-json "$WORK/embree.json"
  /usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["engine_seconds"], d["setup_seconds"], d["voxels"])' "$WORK/embree.json"
}

echo "bunny00 crosshair, $THREADS threads, best of $REPS, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| resolution | voxels | embree engine s | embree setup s | projection engine s | embree / projection |"
echo "|---:|---:|---:|---:|---:|---:|"
for res in $RESOLUTIONS; do
  be= bs= bp= ve= vp=
  for _ in $(seq "$REPS"); do
    read -r e s ve < <(run embree "$res")
    read -r p _ vp < <(run projection "$res")
    if [ -z "$be" ] || awk -v a="$e" -v b="$be" 'BEGIN { exit !(a < b) }'; then be=$e bs=$s; fi
    if [ -z "$bp" ] || awk -v a="$p" -v b="$bp" 'BEGIN { exit !(a < b) }'; then bp=$p; fi
  done
  [ "$ve" = "$vp" ] || { echo "embree.sh: $ve voxels with embree, $vp with projection at $res" >&2; exit 1; }
  awk -v r="$res" -v v="$ve" -v e="$be" -v s="$bs" -v p="$bp" \
    'BEGIN { printf "| %d | %d | %.3f | %.3f | %.3f | %.2fx |\n", r, v, e, s, p, e / p }'
done
