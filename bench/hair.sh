#!/usr/bin/env bash
# Hair: N (default 10,000) random Bezier curves of 4 segments each, voxelized as centre lines with
# the sheets and faces targets at RES (default 1024) across; best of $REPS (default 3) engine
# times on 2 threads (issue floor: sheets under 1 s), with crosshair on bunny00 at the same
# resolution in the same run as a reference. Usage: bench/hair.sh [RES] [N]
set -euo pipefail
RES=${1:-1024}
N=${2:-10000}
# shellcheck source=bench/lib.sh
source "$(dirname "$0")/lib.sh"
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
echo "$N Bezier hairs (4 segments each) at $RES across, 2 threads, best of $REPS"
echo
echo "| input | target | engine s | voxels |"
echo "|---|---|---:|---:|"
for t in sheets faces; do
  read -r s v _ < <(best "$WORK/hair.json" -r "$RES" -t "$t")
  echo "| hair | \`$t\` | $s | $v |"
done
read -r s v _ < <(best "$WORK/bunny00.off" -r "$RES" -t crosshair)
echo "| bunny00 (reference) | \`crosshair\` | $s | $v |"
