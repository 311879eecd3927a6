#!/usr/bin/env bash
# The Embree engine against the projection engine: bunny00 crosshair at RESOLUTIONS (default 512
# 1024 2048) with --engine embree and --engine projection, engine seconds from --stats-json, best
# of $REPS (default 3) each on 2 threads, the two engines' runs interleaved so that both see the
# same machine load; the ratio is embree / projection (issue 14 floor: at most 2x at 1024).
# With BASE_BUILD_DIR (another build, say main's), also the geometry only Embree handles, before
# (BASE_BUILD_DIR) and after (BUILD_DIR) in the same run: a Catmull-Clark surface on CGAL's
# eight.off cage and 2,000 Bezier hairs as tubes, crosshair at SCENE_RES (default 512), and
# bunny00 at 1024, each best of $REPS, runs interleaved.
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
run() { run_on "$TOPOVOX" "$WORK/bunny00.off" "$1" "$2"; }

# faster A B: whether A < B.
faster() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a < b) }'; }

echo "bunny00 crosshair, $THREADS threads, best of $REPS, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| resolution | voxels | embree engine s | embree setup s | projection engine s | embree / projection |"
echo "|---:|---:|---:|---:|---:|---:|"
for res in $RESOLUTIONS; do
  be= bs= bp= ve= vp=
  for _ in $(seq "$REPS"); do
    read -r e s ve < <(run embree "$res")
    read -r p _ vp < <(run projection "$res")
    if [ -z "$be" ] || faster "$e" "$be"; then be=$e bs=$s; fi
    if [ -z "$bp" ] || faster "$p" "$bp"; then bp=$p; fi
  done
  [ "$ve" = "$vp" ] || { echo "embree.sh: $ve voxels with embree, $vp with projection at $res" >&2; exit 1; }
  awk -v r="$res" -v v="$ve" -v e="$be" -v s="$bs" -v p="$bp" \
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
# 2,000 hairs of 4 Bezier segments, radius 0.004, as tubes (dimension 2).
random.seed(7)
pts = []
for h in range(2000):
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
json.dump({"geometry": [{"type": "curves", "basis": "bezier", "dimension": 2,
                         "points": [c + [0.004] for s in pts for c in s],
                         "segments": [13 * i + 3 * k for i in range(len(pts)) for k in range(4)]}]},
          open(sys.argv[3], "w"))
PY
echo
echo "Before ($BASE_BUILD_DIR) and after ($BUILD_DIR), --engine embree, crosshair, best of $REPS"
echo
echo "| input | resolution | voxels | before engine s | after engine s | after / before |"
echo "|---|---:|---:|---:|---:|---:|"
for case in "bunny00:$WORK/bunny00.off:1024" "subdivision:$WORK/subdivision.json:$SCENE_RES" \
  "tubes:$WORK/tubes.json:$SCENE_RES"; do
  IFS=: read -r name input res <<<"$case"
  bb= ba= vb= va=
  for _ in $(seq "$REPS"); do
    read -r b _ vb < <(run_on "$BASE" "$input" embree "$res")
    read -r a _ va < <(run_on "$TOPOVOX" "$input" embree "$res")
    if [ -z "$bb" ] || faster "$b" "$bb"; then bb=$b; fi
    if [ -z "$ba" ] || faster "$a" "$ba"; then ba=$a; fi
  done
  [ "$vb" = "$va" ] || { echo "embree.sh: $name: $vb voxels before, $va after" >&2; exit 1; }
  awk -v n="$name" -v r="$res" -v v="$va" -v b="$bb" -v a="$ba" \
    'BEGIN { printf "| %s | %d | %d | %.3f | %.3f | %.2fx |\n", n, r, v, b, a, a / b }'
done
