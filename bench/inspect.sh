#!/usr/bin/env bash
# topovox inspect (issue 16): whole-process wall time, best of $REPS on $THREADS threads, of
# `topovox inspect MESH` against `topovox voxelize MESH --resolution 512 --target center` (the
# solid the report is about) measured in the same run, on bunny00, fandisk and bunny00 split
# 1-to-16 (1.2 M triangles, closed). Prints a Markdown table.
#
# usage: bench/inspect.sh  (BUILD_DIR: a Release tree with topovox and topovox_split_mesh, default
#   build; REPS 3; THREADS 2)
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
REPS=${REPS:-3}
TOPOVOX=$BUILD_DIR/client/topovox
SPLIT=$BUILD_DIR/bench/topovox_split_mesh
for tool in "$TOPOVOX" "$SPLIT"; do
  [ -x "$tool" ] || { echo "inspect.sh: $tool is missing (build it in $BUILD_DIR)" >&2; exit 2; }
done
TMP=$(mktemp -d /tmp/topovox-inspect-bench.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
cgal_mesh bunny00 "$TMP"
cgal_mesh fandisk "$TMP"
"$SPLIT" "$TMP/bunny00.off" "$TMP/bunny16.ply" --times 2 >/dev/null

# best CMD...: the fastest wall time of $REPS runs, in seconds.
best() {
  local b= s t0
  for _ in $(seq "$REPS"); do
    t0=$(date +%s.%N)
    "$@" >/dev/null
    s=$(echo "$(date +%s.%N) - $t0" | bc)
    if [ -z "$b" ] || awk -v a="$s" -v b="$b" 'BEGIN { exit !(a < b) }'; then b=$s; fi
  done
  echo "$b"
}

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| mesh | triangles | inspect s | exact tests | voxelize center 512 s | inspect / voxelize |"
echo "|---|---:|---:|---:|---:|---:|"
for mesh in bunny00.off fandisk.off bunny16.ply; do
  read -r tris tests < <("$TOPOVOX" inspect "$TMP/$mesh" --json --threads "$THREADS" |
    /usr/bin/python3 -c 'import json,sys; m=json.load(sys.stdin)["meshes"][0]; print(m["triangles"], m["self_intersections"]["exact_tests"])')
  i=$(best "$TOPOVOX" inspect "$TMP/$mesh" --threads "$THREADS")
  v=$(best "$TOPOVOX" voxelize "$TMP/$mesh" --resolution 512 --target center --threads "$THREADS" \
    --quiet -o "$TMP/out.binvox")
  printf '| %s | %s | %.3f | %s | %.3f | %.2fx |\n' "$mesh" "$tris" "$i" "$tests" "$v" \
    "$(echo "$i / $v" | bc -l)"
done
