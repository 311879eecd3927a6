#!/usr/bin/env bash
# Output guard for refactors: voxelizes and rasterizes a fixed set of meshes, scenes, targets,
# options and formats with a build's CLI and prints one "sha256  case" line per output file.
# Two builds that must behave the same print the same lines:
#   scripts/output-digest.sh build-old > old.txt; scripts/output-digest.sh build-new > new.txt
#   diff old.txt new.txt
# .vdb files carry a random UUID: their digest is taken with the UUID blanked. TIFF and EXR store
# the time of writing, so the 2D outputs are .txt and .png.
# Usage: scripts/output-digest.sh [BUILD_DIR] [WORK_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
work=${2:-$(mktemp -d)}
cli=$build/client/topovox
data=$build/testdata
[ -x "$cli" ] || { echo "output-digest: $cli is missing (build first)" >&2; exit 2; }
[ -f "$data/bunny00.off" ] || { echo "output-digest: $data/bunny00.off is missing (configure the tests)" >&2; exit 2; }
# A work directory this script made before is emptied; any other must be empty or absent.
if [ -f "$work/.output-digest" ]; then rm -rf "$work"; fi
if [ -d "$work" ] && [ -n "$(ls -A "$work")" ]; then
  echo "output-digest: $work is not empty" >&2
  exit 2
fi
mkdir -p "$work"
touch "$work/.output-digest"
src=$(pwd)

# A mixed scene: analytic primitives, 1D curves, tubes, a subdivision cage, instances.
cat > "$work/tet.off" <<'MESH'
OFF
4 4 0
0 0 0
0.5 0 0
0 0.5 0
0 0 0.5
3 0 2 1
3 0 1 3
3 0 3 2
3 1 2 3
MESH
cat > "$work/mixed.json" <<'JSON'
{"geometry": [
  {"type": "sphere", "radius": 0.45, "center": [0, 0, 0]},
  {"type": "torus", "major_radius": 0.5, "minor_radius": 0.12, "center": [1.4, 0, 0],
   "transform": [1, 0.3, 0, 0,  0, 1, 0.2, 0,  0, 0, 1.2, 0.1]},
  {"type": "capsule", "radius": 0.15, "length": 0.7, "center": [0, 1.3, 0],
   "transform": {"rotate": [40, 0, 30]}},
  {"type": "box", "size": [0.4, 0.5, 0.3], "center": [-1.3, 0, 0.2]},
  {"type": "curves", "name": "hair", "basis": "bezier", "dimension": 1,
   "points": [[-1.5, -1.2, -0.5, 0.03], [-1, -0.6, 0.4, 0.03], [-0.4, -1.4, 0.6, 0.03],
              [0.1, -1, 0.2, 0.03], [0.5, -0.7, -0.2, 0.03], [0.9, -1.5, 0.3, 0.03],
              [1.6, -1.1, 0.5, 0.03]]},
  {"type": "curves", "name": "wire", "basis": "linear",
   "points": [[-1.6, 1.6, -0.6, 0.0005], [0, 1.8, 0.6, 0.0005], [1.6, 1.5, -0.4, 0.0005]]},
  {"type": "curves", "name": "rope", "basis": "catmull-rom", "dimension": 2,
   "points": [[0.6, 0.4, -0.9, 0.016], [1, 0.9, -0.6, 0.018], [1.5, 0.6, -0.2, 0.016],
              [1.9, 1.2, 0.2, 0.015], [2.2, 0.8, 0.6, 0.016]]},
  {"type": "subdivision", "level_per_voxel": 1.5, "boundary": "pin-corners",
   "positions": [[0, 0, 0], [0.6, 0, 0], [0.6, 0.6, 0], [0, 0.6, 0],
                 [0, 0, 0.6], [0.6, 0, 0.6], [0.6, 0.6, 0.6], [0, 0.6, 0.6]],
   "faces": [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]],
   "creases": [[0, 1, "inf"], [1, 2, 2.5]], "corners": [[6, "inf"]],
   "transform": {"translate": [-0.3, -0.3, -1.4], "rotate": [0, 0, 20]}},
  {"type": "instances", "path": "tet.off",
   "transforms": [{"translate": [1.2, -0.4, 0.8]}, {"translate": [-0.8, 0.5, 0.9], "scale": 0.8},
                  [0, -1, 0, -0.2,  1, 0, 0, -0.6,  0, 0, 1, 0.9]]}
]}
JSON
# Analytic only (every target, center and fill apply).
cat > "$work/analytic.json" <<'JSON'
{"geometry": [
  {"type": "sphere", "radius": 0.45, "center": [0, 0, 0]},
  {"type": "ellipsoid", "radii": [0.5, 0.3, 0.2], "center": [1.2, 0.1, 0],
   "transform": {"rotate": [10, 20, 30]}},
  {"type": "cylinder", "radius": 0.2, "height": 0.8, "center": [-1, 0, 0]},
  {"type": "cone", "radius": 0.3, "height": 0.6, "center": [0, 1, 0]},
  {"type": "torus", "major_radius": 0.4, "minor_radius": 0.1, "center": [0, -1, 0]}
]}
JSON
# Curves only, 1D.
cat > "$work/hair.json" <<'JSON'
{"geometry": [
  {"type": "curves", "basis": "bspline",
   "points": [[0, 0, 0, 0.001], [1, 0.2, 0.1, 0.001], [1.5, 1, 0.4, 0.001], [1, 1.6, 0.8, 0.001],
              [0.2, 1.4, 1.2, 0.001], [0, 0.5, 1.5, 0.001]]},
  {"type": "curves", "basis": "hermite",
   "points": [[0, 0, 1, 0.001], [1, 1, 0, 0.001]], "tangents": [[2, 0, 0, 0], [0, 2, 0, 0]]}
]}
JSON
cat > "$work/drawing.svg" <<'SVG'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100">
  <path d="M 10 10 C 20 80 80 20 90 90" stroke="black" fill="none"/>
  <circle cx="50" cy="50" r="30" fill="#ff8000" stroke="none"/>
  <path d="M 5 95 Q 50 0 95 95 Z" fill="blue" fill-rule="evenodd" stroke="red" stroke-width="3"/>
  <rect x="20" y="20" width="30" height="15" rx="4" fill="green"/>
</svg>
SVG

run() {  # run NAME ARGS...: one CLI run; its outputs are NAME.*
  local name=$1
  shift
  if ! "$cli" "$@" --quiet >"$work/$name.log" 2>&1; then
    echo "FAILED  $name: $* (see $work/$name.log)"
    return
  fi
}

bunny=$data/bunny00.off
fandisk=$data/fandisk.off
targets=(crosshair diagonals edges single-diagonal tunnel-free-18 tunnel-free-26 foam cover center)
for t in "${targets[@]}"; do
  run "bunny-$t" voxelize "$bunny" -r 96 --target "$t" -o "$work/bunny-$t.ijk" -o "$work/bunny-$t.ply"
  run "fandisk-$t" voxelize "$fandisk" -r 64 --target "$t" -o "$work/fandisk-$t.ijk"
done
for t in crosshair diagonals single-diagonal tunnel-free-26 foam; do
  run "bunny-embree-$t" voxelize "$bunny" -r 80 --target "$t" --engine embree -o "$work/bunny-embree-$t.ijk"
done
run bunny-short voxelize "$bunny" -r 48 --rays short -o "$work/bunny-short.ijk"
run bunny-fill voxelize "$bunny" -r 80 --fill -o "$work/bunny-fill.ijk" -o "$work/bunny-fill.binvox"
run bunny-vote voxelize "$bunny" -r 80 --target center --solid-vote -o "$work/bunny-vote.ijk"
run bunny-tile8 voxelize "$bunny" -r 70 --tile 8 -o "$work/bunny-tile8.ijk"
run bunny-tile64-t1 voxelize "$bunny" -r 200 --tile 64 --threads 1 -o "$work/bunny-tile64-t1.ijk"
run bunny-formats voxelize "$bunny" -r 300 -o "$work/bunny-formats.binvox" -o "$work/bunny-formats.vox" \
  -o "$work/bunny-formats.ply" -o "$work/bunny-formats.png" -o "$work/bunny-formats.vdb"
run bunny-explicit voxelize "$bunny" --origin -0.05 -0.05 -0.05 --dims 40 50 60 --voxel-size 0.004 \
  -o "$work/bunny-explicit.ijk"
run bunny-vsize voxelize "$bunny" --voxel-size 0.01 --padding 3 -o "$work/bunny-vsize.ijk"
for t in crosshair tunnel-free-26 edges; do
  run "mixed-$t" voxelize "$work/mixed.json" -r 72 --target "$t" -o "$work/mixed-$t.ijk"
done
run mixed-sheets voxelize "$work/hair.json" -r 64 --target sheets -o "$work/mixed-sheets.ijk"
run mixed-faces voxelize "$work/hair.json" -r 64 --target faces -o "$work/mixed-faces.ijk"
for t in crosshair diagonals foam center; do
  run "analytic-$t" voxelize "$work/analytic.json" -r 64 --target "$t" -o "$work/analytic-$t.ijk"
done
run analytic-fill voxelize "$work/analytic.json" -r 64 --fill -o "$work/analytic-fill.ijk"
run analytic-embree voxelize "$work/analytic.json" -r 64 --engine embree --target diagonals \
  -o "$work/analytic-embree.ijk"
for t in crosshair-2d cross-diagonal diamond square single-diagonal-2d foam-2d tunnel-free-8 center; do
  run "raster-$t" rasterize "$work/drawing.svg" --size 160x120 --target "$t" -o "$work/raster-$t.txt" \
    -o "$work/raster-$t.png"
done
run raster-color rasterize "$work/drawing.svg" --size 200 --color -o "$work/raster-color.txt" \
  -o "$work/raster-color.png"

cd "$work"
for f in $(ls | grep -v -e '\.log$' -e '\.json$' -e '\.svg$' -e '^tet.off$' | sort); do
  if [[ $f == *.vdb ]]; then
    # OpenVDB writes a random UUID (36 ASCII characters) after the header: blank it.
    python3 - "$f" <<'PY'
import re, sys, hashlib
b = open(sys.argv[1], 'rb').read()
b = re.sub(rb'[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}', b'U' * 36, b, count=1)
print(hashlib.sha256(b).hexdigest() + '  ' + sys.argv[1])
PY
  else
    sha256sum "$f"
  fi
done
