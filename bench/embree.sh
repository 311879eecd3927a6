#!/usr/bin/env bash
# The Embree engine against the projection engine: bunny00 crosshair at RESOLUTIONS (default 512
# 1024 2048) with --engine embree and --engine projection, engine seconds from --stats-json, best
# of $REPS (default 3) each on 2 threads, the two engines' runs interleaved so that both see the
# same machine load; the ratio is embree / projection (issue 14 floor: at most 2x at 1024).
# With BASE_BUILD_DIR (another build, say main's), also the geometry only Embree handles, before
# (BASE_BUILD_DIR) and after (BUILD_DIR) in the same run: a Catmull-Clark surface on CGAL's
# eight.off cage and 400 closed Catmull-Rom loops as tubes, crosshair at SCENE_RES (default 512),
# and bunny00 at 1024, each best of $REPS, runs interleaved.
# Usage: [BUILD_DIR=build] [BASE_BUILD_DIR=...] [RESOLUTIONS="512 1024 2048"] bench/embree.sh
set -euo pipefail
# shellcheck source=bench/lib.sh
source "$(dirname "$0")/lib.sh"
RESOLUTIONS=${RESOLUTIONS:-512 1024 2048}

# run_on CLI INPUT ENGINE RES: prints "engine_seconds setup_seconds voxels" of one run.
run_on() {
  "$1" voxelize "$2" -r "$4" -t crosshair --engine "$3" -o "$WORK/embree.ijk" \
    --threads "$THREADS" --quiet --stats-json "$WORK/embree.json"
  /usr/bin/python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["engine_seconds"], d["setup_seconds"], d["voxels"])' "$WORK/embree.json"
}

# best_pair INPUT RES CLI_A ENGINE_A CLI_B ENGINE_B: $REPS interleaved runs of A and B; prints
# "A_seconds A_setup_seconds B_seconds voxels" (the fastest of each), and fails when A and B
# disagree on the voxel count.
best_pair() {
  local a= as= b= va vb x s
  for _ in $(seq "$REPS"); do
    read -r x s va < <(run_on "$3" "$1" "$4" "$2")
    if [ -z "$a" ] || awk -v p="$x" -v q="$a" 'BEGIN { exit !(p < q) }'; then a=$x as=$s; fi
    read -r x _ vb < <(run_on "$5" "$1" "$6" "$2")
    if [ -z "$b" ] || awk -v p="$x" -v q="$b" 'BEGIN { exit !(p < q) }'; then b=$x; fi
  done
  [ "$va" = "$vb" ] || { echo "embree.sh: $1 at $2: $va voxels, then $vb" >&2; exit 1; }
  echo "$a $as $b $va"
}

echo "bunny00 crosshair, $THREADS threads, best of $REPS, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| resolution | voxels | embree engine s | embree setup s | projection engine s | embree / projection |"
echo "|---:|---:|---:|---:|---:|---:|"
for res in $RESOLUTIONS; do
  read -r e s p v < <(best_pair "$WORK/bunny00.off" "$res" "$TOPOVOX" embree "$TOPOVOX" projection)
  awk -v r="$res" -v v="$v" -v e="$e" -v s="$s" -v p="$p" \
    'BEGIN { printf "| %d | %d | %.3f | %.3f | %.3f | %.2fx |\n", r, v, e, s, p, e / p }'
done

[ -n "${BASE_BUILD_DIR:-}" ] || exit 0
BASE=$BASE_BUILD_DIR/client/topovox
SCENE_RES=${SCENE_RES:-512}
cgal_mesh eight "$WORK"
/usr/bin/python3 - "$WORK/eight.off" "$WORK/subdivision.json" "$WORK/tubes.json" <<'PY'
import json, math, random, sys
# The eight.off cage (315 vertices, 634 triangles) as a Catmull-Clark surface.
tok = [t for line in open(sys.argv[1]) for t in line.split('#')[0].split()]
nv, nf = int(tok[1]), int(tok[2])
pos = [[float(tok[4 + 3 * i + k]) for k in range(3)] for i in range(nv)]
p, faces = 4 + 3 * nv, []
for _ in range(nf):
    n = int(tok[p])
    faces.append([int(x) for x in tok[p + 1:p + 1 + n]])
    p += 1 + n
json.dump({"geometry": [{"type": "subdivision", "level_per_voxel": 0.5, "positions": pos,
                         "faces": faces}]}, open(sys.argv[2], "w"))
# 400 closed loops of 8 Catmull-Rom points each (radius 0.003) on random great circles of a wobbly
# sphere: segment k of a loop starts at its point k and wraps around.
random.seed(11)
points, segments = [], []
for loop in range(400):
    axis = [random.gauss(0, 1) for _ in range(3)]
    n = math.sqrt(sum(x * x for x in axis))
    axis = [x / n for x in axis]
    u = [axis[1], -axis[0], 0] if abs(axis[2]) < 0.9 else [0, axis[2], -axis[1]]
    n = math.sqrt(sum(x * x for x in u))
    u = [x / n for x in u]
    v = [axis[1] * u[2] - axis[2] * u[1], axis[2] * u[0] - axis[0] * u[2],
         axis[0] * u[1] - axis[1] * u[0]]
    first = len(points)
    ring = []
    for k in range(8):
        a = 2 * math.pi * k / 8
        r = 1 + 0.1 * random.uniform(-1, 1)
        ring.append([r * (math.cos(a) * u[i] + math.sin(a) * v[i]) for i in range(3)] + [0.003])
    points += ring + ring[:3]  # the first three again, so that the last segments close the loop
    segments += [first + k for k in range(8)]
json.dump({"geometry": [{"type": "curves", "basis": "catmull-rom", "dimension": 2,
                         "points": points, "segments": segments}]}, open(sys.argv[3], "w"))
PY
echo
echo "Before ($BASE_BUILD_DIR) and after ($BUILD_DIR), --engine embree, crosshair, best of $REPS"
echo
echo "| input | resolution | voxels | before engine s | after engine s | after / before |"
echo "|---|---:|---:|---:|---:|---:|"
for case in "bunny00:$WORK/bunny00.off:1024" "subdivision:$WORK/subdivision.json:$SCENE_RES" \
  "tubes:$WORK/tubes.json:$SCENE_RES"; do
  IFS=: read -r name input res <<<"$case"
  read -r b _ a v < <(best_pair "$input" "$res" "$BASE" embree "$TOPOVOX" embree)
  awk -v n="$name" -v r="$res" -v v="$v" -v b="$b" -v a="$a" \
    'BEGIN { printf "| %s | %d | %d | %.3f | %.3f | %.2fx |\n", n, r, v, b, a, a / b }'
done
