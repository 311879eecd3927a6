#!/usr/bin/env bash
# Whole-program benchmark of topovox on bunny00 (and a 1-to-16 split of it) against OpenVDB's
# meshToVolume; prints a Markdown report and writes it to bench/results/latest.md.
#
# usage: bench/run.sh            (about 5 minutes on 2 cores)
# knobs (environment): BUILD_DIR (default build-bench), JOBS (build jobs, 2), THREADS (2),
#   REPS (best of, 3), RESOLUTIONS ("256 512 1024 2048"), VDB_TIMEOUT (seconds before a
#   baseline run counts as skipped, 60), REPEAT_CAP (seconds: a run this slow is not repeated, 40)
set -euo pipefail

BENCH=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(dirname "$BENCH")
BUILD_DIR=${BUILD_DIR:-$ROOT/build-bench}
JOBS=${JOBS:-2}
THREADS=${THREADS:-2}
REPS=${REPS:-3}
RESOLUTIONS=${RESOLUTIONS:-"256 512 1024 2048"}
VDB_TIMEOUT=${VDB_TIMEOUT:-60}
REPEAT_CAP=${REPEAT_CAP:-40}
PY=/usr/bin/python3  # system python: table.py uses the standard library only

WORK=$BENCH/work
RUNS=$WORK/runs
OUT=$WORK/out
mkdir -p "$WORK" "$RUNS" "$OUT" "$BENCH/results"
rm -f "$RUNS"/*.json "$RUNS"/manifest.tsv "$RUNS"/meta.tsv

meta() { printf '%s\t%s\n' "$1" "$2" >>"$RUNS/meta.tsv"; }
meta start_date "$(date -Is)"
meta start_load "$(cut -d' ' -f1-3 /proc/loadavg)"

# --- build -----------------------------------------------------------------------------------
# Other engineers edit core/io while this runs: a failed build is retried a few times.
configure_args=(-DCMAKE_BUILD_TYPE=Release -DTOPOVOX_BUILD_BENCH=ON)
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  configure_args+=(-G Ninja -DTOPOVOX_BUILD_TESTS=OFF)
fi
for attempt in 1 2 3 4; do
  if cmake -S "$ROOT" -B "$BUILD_DIR" "${configure_args[@]}" >"$WORK/configure.log" 2>&1 &&
    cmake --build "$BUILD_DIR" -j "$JOBS" \
      --target topovox topovox_openvdb_baseline topovox_split_mesh >"$WORK/build.log" 2>&1; then
    break
  fi
  if [ "$attempt" = 4 ]; then
    echo "run.sh: build failed 4 times; see $WORK/configure.log and $WORK/build.log" >&2
    tail -30 "$WORK/build.log" >&2 || true
    exit 1
  fi
  echo "run.sh: build failed (attempt $attempt; core/io may be mid-edit), retrying in 120 s" >&2
  sleep 120
done
TOPOVOX=$BUILD_DIR/client/topovox
BASELINE=$BUILD_DIR/bench/topovox_openvdb_baseline
SPLIT=$BUILD_DIR/bench/topovox_split_mesh

# --- meshes ----------------------------------------------------------------------------------
BUNNY=$WORK/bunny00.off
BUNNY16=$WORK/bunny00_x16.ply
if [ ! -f "$BUNNY" ]; then
  tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$WORK" --strip-components=2 \
    data/meshes/bunny00.off
fi
if [ ! -f "$BUNNY16" ] || [ "$SPLIT" -nt "$BUNNY16" ] || [ "$BUNNY" -nt "$BUNNY16" ]; then
  "$SPLIT" "$BUNNY" "$BUNNY16" --times 2
fi

meta nproc "$(nproc)"
meta cpu "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
meta git_head "$(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown)"
meta threads "$THREADS"
meta reps "$REPS"
meta vdb_timeout "$VDB_TIMEOUT"
meta repeat_cap "$REPEAT_CAP"

# --- measurement -----------------------------------------------------------------------------
# best_of ID MESH RES TARGET ENGINE RAYS TIMEOUT -- COMMAND... : runs COMMAND up to REPS times
# ("{json}" in it becomes this repetition's stats file) and appends one manifest line per run:
# id mesh res target engine rays rep start end exit-status load json. table.py takes the minimum.
best_of() {
  local id=$1 mesh=$2 res=$3 target=$4 engine=$5 rays=$6 limit=$7
  shift 8
  local rep
  for ((rep = 1; rep <= REPS; rep++)); do
    local json=$RUNS/$id.$rep.json cmd=() arg
    for arg in "$@"; do cmd+=("${arg//\{json\}/$json}"); done
    local load t0 t1 rc=0
    load=$(cut -d' ' -f1 /proc/loadavg)
    t0=$(date +%s.%N)
    timeout "$limit" "${cmd[@]}" || rc=$?
    t1=$(date +%s.%N)
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$id" "$mesh" "$res" "$target" \
      "$engine" "$rays" "$rep" "$t0" "$t1" "$rc" "$load" "$json" >>"$RUNS/manifest.tsv"
    if [ "$rc" != 0 ]; then
      echo "run.sh: $id: exit status $rc$([ "$rc" = 124 ] && echo " (over $limit s: skipped)")" >&2
      break
    fi
    # A run over REPEAT_CAP seconds is not repeated: the total stays near 5 minutes.
    if awk -v a="$t0" -v b="$t1" -v cap="$REPEAT_CAP" 'BEGIN { exit !(b - a > cap) }'; then
      break
    fi
  done
}

topovox_run() {  # ID MESH-LABEL MESH RES TARGET ENGINE RAYS [OUTPUT-EXTENSION, default vdb]
  local out=$OUT/$1.${8:-vdb}
  echo "topovox $2 $5 engine $6 rays $7 at $4" >&2
  best_of "$1" "$2" "$4" "$5" "$6" "$7" 600 -- \
    "$TOPOVOX" voxelize "$3" -o "$out" --resolution "$4" --target "$5" --engine "$6" \
    --rays "$7" --threads "$THREADS" --stats-json '{json}' --quiet
}

for res in $RESOLUTIONS; do
  topovox_run "crosshair-embree-$res" bunny00 "$BUNNY" "$res" crosshair embree long
  topovox_run "crosshair-projection-$res" bunny00 "$BUNNY" "$res" crosshair projection long
  topovox_run "diagonals-embree-$res" bunny00 "$BUNNY" "$res" diagonals embree long
  topovox_run "crosshair-auto-$res" bunny00 "$BUNNY" "$res" crosshair auto long
done
for res in 256 512; do
  topovox_run "crosshair-embree-short-$res" bunny00 "$BUNNY" "$res" crosshair embree short
done
topovox_run "split-crosshair-auto-1024" bunny00x16 "$BUNNY16" 1024 crosshair auto long
# Peak RSS without OpenVDB: its library (~27 MiB resident) and BoolGrid tree dominate .vdb runs.
topovox_run "crosshair-auto-2048-ply" "bunny00 (.ply out)" "$BUNNY" 2048 crosshair auto long ply

for res in $RESOLUTIONS; do
  echo "openvdb meshToVolume at $res" >&2
  best_of "openvdb-$res" bunny00 "$res" udf openvdb - "$VDB_TIMEOUT" -- \
    "$BASELINE" "$BUNNY" --resolution "$res" --threads "$THREADS" --json '{json}' --quiet
done

meta end_date "$(date -Is)"
meta end_load "$(cut -d' ' -f1-3 /proc/loadavg)"
"$PY" "$BENCH/table.py" "$RUNS" "$BENCH/results/latest.md"
