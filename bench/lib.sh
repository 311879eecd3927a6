# Shared by the bench scripts (sourced): the paths, bunny00 from Debian's libcgal-demo, and the
# best-of-$REPS engine time of one topovox configuration.
# shellcheck source=bench/common.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
BUILD_DIR=${BUILD_DIR:-$ROOT/build-bench}
REPS=${REPS:-3}
TOPOVOX=$BUILD_DIR/client/topovox
WORK=$ROOT/bench/work
mkdir -p "$WORK"
cgal_mesh bunny00 "$WORK"
[ -x "$TOPOVOX" ] || { echo "$(basename "$0"): build first (bench/run.sh builds $BUILD_DIR)" >&2; exit 2; }

# best INPUT ARGS...: prints "seconds voxels engine" of the fastest of $REPS runs (2 threads) of
# `topovox voxelize INPUT ARGS...` (engine seconds from --stats-json), written to
# $WORK/$BEST_OUTPUT (default best.ijk; a .vdb stays small for big solids).
best() {
  local input=$1 b= v s e bv be
  shift
  for _ in $(seq "$REPS"); do
    "$TOPOVOX" voxelize "$input" -o "$WORK/${BEST_OUTPUT:-best.ijk}" --threads 2 --quiet \
      --stats-json "$WORK/best.json" "$@"
    read -r v s e < <(/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["voxels"], d["engine_seconds"], d["engine"])' "$WORK/best.json")
    if [ -z "$b" ] || awk -v a="$s" -v b="$b" 'BEGIN { exit !(a < b) }'; then b=$s bv=$v be=$e; fi
  done
  echo "$b $bv $be"
}
