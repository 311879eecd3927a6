#!/usr/bin/env bash
# Hair: N (default 10,000) random Bezier curves of 4 segments each, voxelized as centre lines with
# the sheets and faces targets at RES (default 1024) across; best of $REPS (default 3) engine
# times on 2 threads (issue floor: sheets under 1 s), with crosshair on bunny00 at the same
# resolution in the same run as a reference. Usage: bench/hair.sh [RES] [N]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build-bench}
RES=${1:-1024}
N=${2:-10000}
REPS=${REPS:-3}
TOPOVOX=$BUILD_DIR/client/topovox
WORK=$ROOT/bench/work
mkdir -p "$WORK"
[ -x "$TOPOVOX" ] || { echo "hair.sh: build first (bench/run.sh builds $BUILD_DIR)" >&2; exit 2; }
[ -f "$WORK/bunny00.off" ] ||
  tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$WORK" --strip-components=2 data/meshes/bunny00.off
/usr/bin/python3 - "$WORK/hair.json" "$N" <<'PY'
import json, math, random, sys
random.seed(7)
pts = []
for h in range(int(sys.argv[2])):
    # A strand from a random point on the unit sphere, growing outwards and drooping.
    u, v = random.uniform(-1, 1), random.uniform(0, 2 * math.pi)
    r = math.sqrt(1 - u * u)
    p = [r * math.cos(v), r * math.sin(v), u]
    d = list(p)
    strand = [list(p)]
    for k in range(12):
        d = [d[0] + random.gauss(0, 0.25), d[1] + random.gauss(0, 0.25), d[2] - 0.15 + random.gauss(0, 0.25)]
        n = math.sqrt(sum(x * x for x in d))
        d = [x / n for x in d]
        p = [p[i] + 0.05 * d[i] for i in range(3)]
        strand.append(list(p))
    pts.append(strand)
geometry = [{"type": "curves", "name": "hair", "basis": "bezier",
             "points": [c + [0.002] for s in pts for c in s],
             "segments": [13 * i + 3 * k for i in range(len(pts)) for k in range(4)]}]
json.dump({"geometry": geometry}, open(sys.argv[1], "w"))
PY
best() {
  local b= v s
  for _ in $(seq "$REPS"); do
    "$TOPOVOX" voxelize "$@" -r "$RES" -o "$WORK/hair.ijk" --threads 2 --quiet \
      --stats-json "$WORK/hair-stats.json"
    read -r v s < <(/usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["voxels"], d["engine_seconds"])' "$WORK/hair-stats.json")
    if [ -z "$b" ] || awk -v a="$s" -v b="$b" 'BEGIN { exit !(a < b) }'; then b=$s; fi
  done
  echo "$b $v"
}
echo "$N Bezier hairs (4 segments each) at $RES across, 2 threads, best of $REPS"
echo
echo "| input | target | engine s | voxels |"
echo "|---|---|---:|---:|"
for t in sheets faces; do
  read -r s v < <(best "$WORK/hair.json" -t "$t")
  echo "| hair | \`$t\` | $s | $v |"
done
read -r s v < <(best "$WORK/bunny00.off" -t crosshair)
echo "| bunny00 (reference) | \`crosshair\` | $s | $v |"
