#!/usr/bin/env bash
# An analytic sphere against a 100,350-triangle UV sphere of the same radius, at RES (default
# 1024) across, best of $REPS (default 3) engine times on 2 threads, for a few targets; prints a
# Markdown table with the ratio analytic / tessellated of the same run (issue floor: 2x).
# Usage: bench/analytic.sh [RES] (after a build in $BUILD_DIR, default build-bench).
set -euo pipefail
RES=${1:-1024}
# shellcheck source=bench/lib.sh
source "$(dirname "$0")/lib.sh"
/usr/bin/python3 - "$WORK/sphere100k.off" <<'PY'
import math, sys
sl, st = 225, 224  # 2 * 225 * 223 = 100,350 triangles
v = [(0.0, 0.0, 1.0)]
for i in range(1, st):
    th = math.pi * i / st
    for j in range(sl):
        ph = 2 * math.pi * j / sl
        v.append((math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)))
v.append((0.0, 0.0, -1.0))
f = [(0, 1 + j, 1 + (j + 1) % sl) for j in range(sl)]
for i in range(st - 2):
    for j in range(sl):
        a, b = 1 + i * sl + j, 1 + i * sl + (j + 1) % sl
        f += [(a, a + sl, b + sl), (a, b + sl, b)]
last = len(v) - 1
f += [(last, 1 + (st - 2) * sl + (j + 1) % sl, 1 + (st - 2) * sl + j) for j in range(sl)]
with open(sys.argv[1], "w") as out:
    out.write("OFF\n%d %d 0\n" % (len(v), len(f)))
    out.writelines("%.9f %.9f %.9f\n" % p for p in v)
    out.writelines("3 %d %d %d\n" % t for t in f)
PY
echo '{"geometry": [{"type": "sphere", "name": "analytic sphere", "radius": 1.0}]}' >"$WORK/sphere.json"
echo "sphere at $RES across, 2 threads, best of $REPS"
echo
echo "| target | tessellated (100,350 triangles) s | voxels | analytic s | voxels | analytic / tessellated |"
echo "|---|---:|---:|---:|---:|---:|"
for t in crosshair diagonals tunnel-free-26 center; do
  read -r ts tv _ < <(best "$WORK/sphere100k.off" -r "$RES" -t "$t")
  read -r as av _ < <(best "$WORK/sphere.json" -r "$RES" -t "$t")
  awk -v t="$t" -v ts="$ts" -v tv="$tv" -v as="$as" -v av="$av" \
    'BEGIN { printf "| `%s` | %.3f | %d | %.3f | %d | %.2fx |\n", t, ts, tv, as, av, as / ts }'
done
