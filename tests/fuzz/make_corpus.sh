#!/usr/bin/env bash
# Writes the committed seed corpus of every fuzz target into tests/fuzz/corpus/<target>/: a few
# small valid inputs of each format and a few invalid ones next to the cases the readers must
# refuse. All hand-made here (protobuf seeds from text format with protoc --encode); rerun after
# editing and commit the result. usage: tests/fuzz/make_corpus.sh
set -euo pipefail
FUZZ=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$FUZZ/../.." && pwd)
CORPUS=$FUZZ/corpus
rm -rf "$CORPUS"

# Seeds that hit a bug not fixed yet go to findings/TARGET/ instead (not replayed by CTest; move
# them into corpus/ once the fix has landed): the corpus must pass in every CI run.
FINDINGS=$FUZZ/findings
KNOWN_BUGS=()
destination() {  # TARGET NAME
  if [[ " ${KNOWN_BUGS[*]} " == *" $1/$2 "* ]]; then
    mkdir -p "$FINDINGS/$1" && echo "$FINDINGS/$1/$2"
  else
    mkdir -p "$CORPUS/$1" && echo "$CORPUS/$1/$2"
  fi
}
# seed TARGET NAME: stdin becomes the seed NAME of TARGET.
seed() {
  cat >"$(destination "$1" "$2")"
}
# pb MESSAGE TARGET NAME: the text-format message on stdin, encoded.
pb() {
  protoc --proto_path="$ROOT/proto" --encode="topovox.v1.$1" topovox/v1/voxelizer.proto \
    >"$(destination "$2" "$3")"
}

# --- mesh_off ----------------------------------------------------------------------------------
target=mesh_off
seed $target cube-quads.off <<'EOF'
OFF
8 6 12
0 0 0
1 0 0
1 1 0
0 1 0
0 0 1
1 0 1
1 1 1
0 1 1
4 0 3 2 1
4 4 5 6 7
4 0 1 5 4
4 1 2 6 5
4 2 3 7 6
4 3 0 4 7
EOF
seed $target tetra-comments-one-line-counts.off <<'EOF'
# a comment before the keyword
OFF 4 4 6
0 0 0  # trailing comment
1 0 0
0 1 0
0 0 1
3 0 2 1
3 0 1 3
3 1 2 3
3 2 0 3
EOF
seed $target coff-colours-pentagon.off <<'EOF'
COFF
5 1 0
0 0 0 255 0 0 255
2 0 0 0 255 0 255
3 2 0 0 0 255 255
1 3 0 9 9 9 255
-1 2 0 1 1 1 255
5 0 1 2 3 4 200 10 10
EOF
seed $target noff-normals.off <<'EOF'
NOFF
3 1 0
0 0 0 0 0 1
1 0 0 0 0 1
0 1 0 0 0 1
3 0 1 2
EOF
seed $target bad-index-out-of-range.off <<'EOF'
OFF
3 1 0
0 0 0
1 0 0
0 1 0
3 0 1 3
EOF
seed $target bad-counts-lie.off <<'EOF'
OFF
4000000000 2000000000 0
0 0 0
1 0 0
0 1 0
3 0 1 2
EOF
seed $target bad-nan-coordinate.off <<'EOF'
OFF
3 1 0
nan 0 0
1 0 0
0 1 1e39
3 0 1 2
EOF

# --- mesh_obj ----------------------------------------------------------------------------------
target=mesh_obj
seed $target tetra.obj <<'EOF'
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
f 1 3 2
f 1 2 4
f 2 3 4
f 3 1 4
EOF
seed $target quad-uv-normals-groups.obj <<'EOF'
o plate
g top
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl none
s 1
f 1/1/1 2/2/1 3/3/1 4/4/1
g side
f -4//1 -3//1 -2//1
l 1 2
p 3
EOF
seed $target materials-colours-negative-polygons.obj <<'EOF'
# materials (a library that is missing, a name no library defines), vertex colours, negative
# indices, convex and concave polygons, a self-intersecting one
mtllib missing.mtl
o shapes
v 0 0 0 1 0 0
v 3 0 0 0 1 0
v 3 3 0 0 0 1
v 2 3 0 0.5 0.5 0.5
v 2 1 0 1 1 0
v 1 1 0 0 1 1
v 1 3 0 1 0 1
v 0 3 0 0.25 0.5 0.75
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl red
# the U as one concave octagon, from a corner a fan gets wrong
f 3/3/1 4/4/1 5/1/1 6/2/1 7/3/1 8/4/1 1/1/1 2/2/1
usemtl undefined material
v 0 0 1
v 2 0 1
v 3 1 1
v 1 3 1
v -1 1 1
# a convex pentagon with negative indices
f -5//1 -4//1 -3//1 -2//1 -1//1
usemtl
v 4 0 0
v 6 2 0
v 8 0 0
v 8 2 0
v 6 0 0
v 4 2 0
# a bowtie hexagon (edges cross)
f -6/1 -5/2 -4/3 -3/4 -2/1 -1/2
# an L-shaped hexagon in the plane x = 5
v 5 0 0
v 5 3 0
v 5 3 1
v 5 1 1
v 5 1 3
v 5 0 3
f -5 -4 -3 -2 -1 -6
EOF
seed $target star-and-u-prism.obj <<'EOF'
# a ten-corner star (concave) and a U-shaped prism: caps as octagons, sides as quads
v 0 2 0
v -0.47 0.65 0
v -1.9 0.62 0
v -0.76 -0.25 0
v -1.18 -1.62 0
v 0 -0.8 0
v 1.18 -1.62 0
v 0.76 -0.25 0
v 1.9 0.62 0
v 0.47 0.65 0
f 1 2 3 4 5 6 7 8 9 10
v 0 0 5
v 3 0 5
v 3 3 5
v 2 3 5
v 2 1 5
v 1 1 5
v 1 3 5
v 0 3 5
v 0 0 6
v 3 0 6
v 3 3 6
v 2 3 6
v 2 1 6
v 1 1 6
v 1 3 6
v 0 3 6
f 18 17 16 15 14 13 12 11
f 21 22 23 24 25 26 19 20
f 11 12 20 19
f 12 13 21 20
f 13 14 22 21
f 14 15 23 22
f 15 16 24 23
f 16 17 25 24
f 17 18 26 25
f 18 11 19 26
EOF
seed $target bad-index.obj <<'EOF'
v 0 0 0
v 1 0 0
v 0 1 0
f 1 2 7
EOF
seed $target bad-numbers.obj <<'EOF'
v 0 0 nan
v 1e400 0 0
v 0 1 0 1
f 1 2 3
EOF

# --- mesh_ply ----------------------------------------------------------------------------------
target=mesh_ply
seed $target tetra-ascii.ply <<'EOF'
ply
format ascii 1.0
comment made for the fuzz corpus
element vertex 4
property float x
property float y
property float z
element face 4
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
0 0 1
3 0 2 1
3 0 1 3
3 1 2 3
3 2 0 3
EOF
seed $target quad-ascii-extra-properties.ply <<'EOF'
ply
format ascii 1.0
element vertex 4
property double x
property double y
property double z
property uchar red
property uchar green
property uchar blue
element face 1
property list uint8 uint32 vertex_index
property uchar flags
end_header
0 0 0 255 0 0
1 0 0 0 255 0
1 1 0 0 0 255
0 1 0 9 9 9
4 0 1 2 3 7
EOF
ply_binary_header() {  # FORMAT VERTICES FACES
  printf 'ply\nformat %s 1.0\nelement vertex %s\nproperty float x\nproperty float y\nproperty float z\nelement face %s\nproperty list uchar int vertex_indices\nend_header\n' "$1" "$2" "$3"
}
triangle_le() {  # a triangle's 3 vertices and 1 face, little endian
  printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00'
  printf '\x00\x00\x80\x3f\x00\x00\x00\x00\x00\x00\x00\x00'
  printf '\x00\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00'
  printf '\x03\x00\x00\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00'
}
{ ply_binary_header binary_little_endian 3 1; triangle_le; } | seed $target triangle-binary-le.ply
{
  ply_binary_header binary_big_endian 3 1
  printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00'
  printf '\x3f\x80\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00'
  printf '\x00\x00\x00\x00\x3f\x80\x00\x00\x00\x00\x00\x00'
  printf '\x03\x00\x00\x00\x00\x00\x00\x00\x01\x00\x00\x00\x02'
} | seed $target triangle-binary-be.ply
{ ply_binary_header binary_little_endian 50000000 50000000; triangle_le; } |
  seed $target bad-binary-counts-lie.ply
seed $target bad-list-count-255.ply <<'EOF'
ply
format ascii 1.0
element vertex 3
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
255 0 1 2
EOF

# --- mesh_stl ----------------------------------------------------------------------------------
target=mesh_stl
seed $target triangle-ascii.stl <<'EOF'
solid fuzz
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 0 0
      vertex 0 1 0
    endloop
  endfacet
  facet normal 0 -1 0
    outer loop
      vertex 0 0 0
      vertex 0 0 1
      vertex 1 0 0
    endloop
  endfacet
endsolid fuzz
EOF
stl_binary() {  # TRIANGLE_COUNT_BYTES (4, little endian): 80-byte header, the count, 1 triangle
  printf 'binary stl made for the topovox fuzz corpus%37s' ''
  printf '%b' "$1"
  printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x3f'  # normal (0, 0, 1)
  printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00'
  printf '\x00\x00\x80\x3f\x00\x00\x00\x00\x00\x00\x00\x00'
  printf '\x00\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00'
  printf '\x00\x00'
}
stl_binary '\x01\x00\x00\x00' | seed $target triangle-binary.stl
stl_binary '\xff\xff\xff\x0f' | seed $target bad-binary-count-lies.stl
seed $target tetra-ascii-named.stl <<'EOF'
solid tetra made for the topovox fuzz corpus
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 0 1 0
  vertex 1 0 0
 endloop
endfacet
facet normal 0 -1 0
 outer loop
  vertex 0 0 0
  vertex 1 0 0
  vertex 0 0 1
 endloop
endfacet
facet normal -1 0 0
 outer loop
  vertex 0 0 0
  vertex 0 0 1
  vertex 0 1 0
 endloop
endfacet
facet normal 0.577 0.577 0.577
 outer loop
  vertex 1e0 0 0
  vertex 0 +1.0 0
  vertex 0 0 1.0E+00
 endloop
endfacet
endsolid tetra made for the topovox fuzz corpus
EOF
# A tetrahedron, binary: the 4 facets packed little-endian (normal, three corners, attribute 0).
python3 - <<'PY' | seed $target tetra-binary.stl
import struct, sys
corners = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
out = bytearray(b"binary stl: a tetrahedron for the topovox fuzz corpus".ljust(80, b" "))
out += struct.pack("<I", len(faces))
for f in faces:
    out += struct.pack("<3f", 0, 0, 0)
    for c in f:
        out += struct.pack("<3f", *corners[c])
    out += struct.pack("<H", 0)
sys.stdout.buffer.write(bytes(out))
PY
seed $target bad-ascii-truncated.stl <<'EOF'
solid broken
  facet normal 0 0 1
    outer loop
      vertex 0 0 0
      vertex 1 0
EOF

# --- scene_json (cube.off and tetra.obj exist beside the scene; see scene_json_fuzz.cpp) ------
target=scene_json
seed $target meshes-and-instances.json <<'EOF'
{"geometry": [
  {"type": "mesh", "path": "cube.off", "transform": {"scale": 2}},
  {"type": "mesh", "name": "t", "path": "tetra.obj", "dimension": "auto",
   "transform": [1, 0, 0, 3, 0, 1, 0, 0, 0, 0, 1, 0]},
  {"type": "instances", "path": "tetra.obj",
   "transforms": [{"translate": [1, 0, 0]}, {"rotate": [0, 0, 90], "scale": [1, 2, 3]}]}
]}
EOF
seed $target analytic-primitives.json <<'EOF'
{"geometry": [
  {"type": "sphere", "radius": 1, "center": [0, 0, 3]},
  {"type": "ellipsoid", "radii": [1, 0.5, 0.25]},
  {"type": "box", "size": [2, 1, 1], "transform": {"rotate": [0, 30, 0]}},
  {"type": "cylinder", "radius": 0.5, "height": 2},
  {"type": "cone", "radius": 0.5, "height": 2},
  {"type": "capsule", "radius": 0.3, "length": 1.5},
  {"type": "torus", "major_radius": 1, "minor_radius": 0.2},
  {"type": "disc", "radius": 1, "normal": [0, 1, 1]},
  {"type": "points", "shape": "sphere", "points": [[0, 0, 0, 0.1], [1, 0, 0, 0.2]]}
]}
EOF
seed $target curves-grid-subdivision.json <<'EOF'
{"geometry": [
  {"type": "curves", "basis": "bezier", "points": [[0, 0, 0, 0.01], [1, 0, 0, 0.01], [1, 1, 0, 0.01], [2, 1, 0, 0.01]]},
  {"type": "curves", "shape": "ribbon", "basis": "catmull-rom",
   "points": [[0, 0, 0, 0.1], [1, 0, 0, 0.1], [2, 1, 0, 0.1], [3, 1, 0, 0.1]],
   "normals": [[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0, 1]]},
  {"type": "grid", "width": 3, "height": 2,
   "positions": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 1]]},
  {"type": "subdivision", "path": "cube.off", "creases": [[0, 1, "inf"]], "corners": [[4, 2.5]],
   "boundary": "pin-corners", "level_per_voxel": 1},
  {"type": "subdivision", "positions": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
   "faces": [[0, 1, 2, 3]]}
]}
EOF
seed $target bad-field-and-type.json <<'EOF'
{"geometry": [{"type": "torus", "major_radius": 1, "minor_radius": -0.2, "colour": 1},
              {"type": "blob"}]}
EOF
seed $target bad-number-overflow.json <<'EOF'
{"geometry": [{"type": "sphere", "radius": 1e400}]}
EOF
seed $target bad-index-beyond-32-bits.json <<'EOF'
{"geometry": [{"type": "subdivision", "positions": [[0, 0, 0], [1, 0, 0], [1, 1, 0]],
               "faces": [[0, 1, 4294967298]]}]}
EOF
seed $target bad-missing-file.json <<'EOF'
{"geometry": [{"type": "mesh", "path": "absent.off"}]}
EOF

# --- paths_svg ---------------------------------------------------------------------------------
target=paths_svg
seed $target every-path-command.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 80">
  <path id="all" d="M10 10 L20 20 H30 V30 h5 v5 l5 5 C40 50 50 50 60 40 S70 20 80 30 Q85 40 90 30 T95 20 A10 5 30 1 0 60 60 a5 5 0 0 1 10 0 Z m5 5 l1 1z"
        stroke="#f00" stroke-width="0.5" fill="none"/>
  <path d="M1,2 3,4 5-6.5e0 .5.5" stroke-linecap="round" stroke-width="3"/>
</svg>
EOF
seed $target shapes-transforms-style.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg" width="64" height="48" viewBox="-10 -10 120 90" preserveAspectRatio="none">
  <g transform="translate(5 5) rotate(10) scale(1.5 1) skewX(5) skewY(-3)">
    <rect x="1" y="2" width="30" height="20" rx="4" ry="3" style="fill: rgb(10, 20, 30); fill-rule: evenodd"/>
    <circle cx="50" cy="20" r="10" fill="blue" stroke="none"/>
    <ellipse cx="70" cy="40" rx="15" ry="5" transform="matrix(1 0.2 0 1 0 0)"/>
    <line x1="0" y1="0" x2="90" y2="70" stroke="#0f0" stroke-linecap="square" stroke-width="2"/>
    <polyline points="1,1 10,20 20,5 30,25" fill="none" stroke="black"/>
    <polygon points="40,40 60,45 50,60" display="inline" visibility="visible"/>
  </g>
  <text x="1" y="1">not drawn</text>
</svg>
EOF
seed $target bad-path-data.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg"><path id="curve" d="M 10 10 C 20 x"/></svg>
EOF
seed $target bad-huge-stroke.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg"><path d="M 1 1 C 10 50 50 10 60 40" stroke="black" stroke-width="1e300"/></svg>
EOF
seed $target bad-unclosed.svg <<'EOF'
<svg xmlns="http://www.w3.org/2000/svg"><g><rect width="5" height="5">
EOF

# --- paths_json --------------------------------------------------------------------------------
target=paths_json
seed $target readme-example.json <<'EOF'
{"viewBox": [0, 0, 100, 100],
 "paths": [{"name": "a", "d": "M 10 10 C 20 80 80 20 90 90", "stroke_width": 0.5},
           {"commands": [["M", 10, 50], ["Q", 50, 0, 90, 50], ["A", 40, 40, 0, 0, 1, 10, 50], ["Z"]],
            "fill": "evenodd", "stroke": false, "color": "#ff8000",
            "transform": [1, 0, 0, 1, 0, 5]}]}
EOF
seed $target caps-colours-lines.json <<'EOF'
{"paths": [{"commands": [["M", 1, 1], ["L", 30, 20], ["C", 40, 0, 50, 40, 60, 10]],
            "stroke_width": 4, "cap": "square", "color": [10, 20, 30, 40]},
           {"d": "M 5 40 l 10 -5 l 10 5", "cap": "round", "stroke_width": 2, "fill": "nonzero"},
           {"d": "M 0 0 H 63 V 47 H 0 Z", "fill": "nonzero", "stroke": false, "unknown": 1}]}
EOF
seed $target bad-field.json <<'EOF'
{"paths": [{"commands": [["M", 1, 1], ["L", "x", 2]]}]}
EOF
seed $target bad-both-d-and-commands.json <<'EOF'
{"paths": [{"d": "M 1 1 L 2 2", "commands": [["M", 1, 1]]}]}
EOF
seed $target bad-number-overflow.json <<'EOF'
{"paths": [{"d": "M 1 1 L 2 2", "stroke_width": 1e400}]}
EOF

# --- voxels_ijk --------------------------------------------------------------------------------
target=voxels_ijk
seed $target three-voxels.ijk <<'EOF'
# origin -1 -1 -1
# voxel_size 0.25
# dims 16 8 9
0 0 0
15 7 8
3 4 5
EOF
seed $target empty-result.ijk <<'EOF'
# a comment first
# dims 1 1 1
# voxel_size 1
# origin 0 0 0
EOF
seed $target bad-voxel-outside.ijk <<'EOF'
# origin 0 0 0
# voxel_size 1
# dims 4 4 4
1 2 4
EOF
seed $target bad-huge-dims.ijk <<'EOF'
# origin 0 0 0
# voxel_size 1e-300
# dims 9223372036854775807 1 1
0 0 0
EOF

# --- voxels_binvox (index x*D*D + z*D + y; run-length pairs of value and count) --------------
target=voxels_binvox
{
  printf '#binvox 1\ndim 4 4 4\ntranslate 0 0 0\nscale 1\ndata\n'
  printf '\x00\x05\x01\x03\x00\xff\x00\x2f\x01\x01'  # runs of 311 voxels for 64
} | seed $target bad-runs-past-the-end.binvox
{
  printf '#binvox 1\ndim 4 4 4\ntranslate -1 -2 -3\nscale 2\ndata\n'
  printf '\x00\x05\x01\x03\x00\x38'  # 5 empty, 3 set, 56 empty: 64
} | seed $target three-voxels.binvox
{
  printf '#binvox 1\r\ndim 2 2 2\r\ndata\r\n'
  printf '\x01\x08'
} | seed $target full-crlf.binvox
{
  printf '#binvox 1\ndim 2097152 2097152 2097152\ndata\n'
  printf '\x01\xff'
} | seed $target bad-huge-dim.binvox
printf '#binvox 2\ndim 1 1 1\ndata\n\x01\x01' | seed $target bad-version.binvox

# --- voxelize_request --------------------------------------------------------------------------
target=voxelize_request
pb VoxelizeRequest $target tetra-crosshair.pb <<'EOF'
scene { meshes { name: "tetra" positions: [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]
                 triangles: [0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3] } }
grid { resolution: 16 }
EOF
pb VoxelizeRequest $target quads-region-tile8-fill.pb <<'EOF'
scene { meshes { positions: [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1]
                 quads: [0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7]
                 transform { m: [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0] } } }
grid { resolution: 30 padding: 2 region { lo_x: 3 lo_y: 0 lo_z: 1 hi_x: 20 hi_y: 9 hi_z: 18 } }
target: "crosshair"
options { tile_size: 8 fill: true solid_vote: true }
EOF
pb VoxelizeRequest $target analytic-embree-diagonals.pb <<'EOF'
scene {
  analytic { kind: ANALYTIC_KIND_SPHERE a: 1 }
  analytic { kind: ANALYTIC_KIND_TORUS a: 2 b: 0.5 transform { m: [1, 0.2, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0.5] } }
  analytic { kind: ANALYTIC_KIND_CONE a: 0.5 b: 1 }
}
grid { voxel_size: 0.2 }
target: "diagonals"
options { engine: ENGINE_EMBREE tile_size: 16 }
EOF
pb VoxelizeRequest $target curves-instances-foam.pb <<'EOF'
scene {
  meshes { positions: [0, 0, 0, 1, 0, 0, 0, 1, 0] triangles: [0, 1, 2] effective_dimension: DIMENSION_CURVE }
  curves { basis: CURVE_BASIS_BEZIER points: [0, 0, 0, 0.01, 1, 0, 0, 0.01, 1, 1, 0, 0.01, 2, 1, 0, 0.01] segments: [0] }
  instances { mesh: 0 transforms { m: [] } transforms { m: [1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0] } }
}
grid { resolution: 24 }
target: "foam"
options { seed: 7 rays: RAYS_SHORT }
EOF
pb VoxelizeRequest $target subdivision-explicit-grid-cover.pb <<'EOF'
scene {
  subdivision_surfaces { positions: [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, 0.5, 1] face_sizes: [4, 3]
                         indices: [0, 1, 2, 3, 0, 1, 4] crease_edges: [0, 1] crease_weights: [inf]
                         boundary: SUBDIVISION_BOUNDARY_PIN_ALL level_per_voxel: 2 }
  meshes { positions: [0, 0, 0, 1, 0, 0, 0, 1, 0] triangles: [0, 1, 2] }
}
grid { voxel_size: 0.1 origin { x: -0.2 y: -0.2 z: -0.2 } dims: [14, 14, 13] }
target: "tunnel-free-26"
EOF
pb VoxelizeRequest $target cover-center.pb <<'EOF'
scene { meshes { positions: [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]
                 triangles: [0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3] } }
grid { resolution: 40 }
target: "cover"
options { max_chunk_bytes: 100 memory_budget_mib: 16 max_bricks: 100 }
EOF
pb VoxelizeRequest $target center-vote-box-capsule.pb <<'EOF'
scene {
  analytic { kind: ANALYTIC_KIND_BOX a: 1 b: 0.5 c: 0.7 transform { m: [0.8, -0.6, 0, 0, 0.6, 0.8, 0, 0, 0, 0, 1, 0] } }
  analytic { kind: ANALYTIC_KIND_CAPSULE a: 0.3 b: 0.6 }
}
grid { resolution: 20 padding: 0 }
target: "center"
options { solid_vote: true tile_size: 8 }
EOF
pb VoxelizeRequest $target octahedron-projection-edges.pb <<'EOF'
scene { meshes { positions: [1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1]
                 triangles: [0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5] } }
grid { resolution: 33 }
target: "edges"
options { engine: ENGINE_PROJECTION }
EOF
pb VoxelizeRequest $target ellipsoid-single-diagonal.pb <<'EOF'
scene { analytic { kind: ANALYTIC_KIND_ELLIPSOID a: 1 b: 0.5 c: 0.25 } }
grid { resolution: 28 }
target: "single-diagonal"
EOF
pb VoxelizeRequest $target curve-sheets-tunnel-free-18.pb <<'EOF'
scene { curves { basis: CURVE_BASIS_CATMULL_ROM points: [0, 0, 0, 0.3, 1, 0, 0, 0.3, 2, 1, 0, 0.3, 3, 1, 1, 0.3] segments: [0] effective_dimension: DIMENSION_SURFACE }
        curves { basis: CURVE_BASIS_LINEAR points: [0, 0, 1, 0, 3, 1, 0, 0] segments: [0] } }
grid { resolution: 24 }
target: "tunnel-free-18"
EOF
pb VoxelizeRequest $target bad-index-and-nan.pb <<'EOF'
scene { meshes { positions: [0, 0, nan, 1, 0, 0, 0, 1, 0] triangles: [0, 1, 3] } }
grid { resolution: 16 }
EOF
pb VoxelizeRequest $target bad-huge-grid.pb <<'EOF'
scene { meshes { positions: [0, 0, 0, 1e12, 0, 0, 0, 1, 0] triangles: [0, 1, 2] } }
grid { resolution: 16382 }
target: "edges"
options { tile_size: 8 }
EOF

# --- rasterize_request -------------------------------------------------------------------------
target=rasterize_request
pb RasterizeRequest $target every-kind-crosshair.pb <<'EOF'
width: 64 height: 48
paths { name: "all" contour_segments: [4] kinds: [SEGMENT_KIND_LINE, SEGMENT_KIND_QUADRATIC, SEGMENT_KIND_CUBIC, SEGMENT_KIND_CONIC]
        points: [1, 1, 30, 5, 40, 20, 50, 30, 10, 40, 60, 45, 20, 10, 5, 40, 30, 30] conic_weights: [0.7] }
EOF
pb RasterizeRequest $target fill-stroke-path-index.pb <<'EOF'
width: 40 height: 40
paths { contour_segments: [3] contour_closed: [true] kinds: [SEGMENT_KIND_LINE, SEGMENT_KIND_LINE, SEGMENT_KIND_LINE]
        points: [2, 2, 30, 4, 10, 35, 2, 2] fill: true fill_rule: FILL_RULE_EVENODD stroke: false }
paths { contour_segments: [1, 1] kinds: [SEGMENT_KIND_CUBIC, SEGMENT_KIND_LINE]
        points: [0, 0, 40, 0, 0, 40, 40, 40, 5, 20, 35, 20] stroke_width: 3 cap: LINE_CAP_ROUND }
target: "center"
options { path_index: true max_chunk_bytes: 15 }
EOF
pb RasterizeRequest $target foam-square-cap.pb <<'EOF'
width: 32 height: 32
paths { contour_segments: [2] kinds: [SEGMENT_KIND_LINE, SEGMENT_KIND_QUADRATIC]
        points: [0.5, 0.5, 31, 20, 0, 31, 16, 16] stroke_width: 1.5 cap: LINE_CAP_SQUARE }
target: "foam-2d"
options { seed: 99 }
EOF
pb RasterizeRequest $target tunnel-free-8.pb <<'EOF'
width: 16 height: 16
paths { contour_segments: [1] kinds: [SEGMENT_KIND_LINE] points: [0, 0, 16, 16] }
paths { contour_segments: [1] kinds: [SEGMENT_KIND_LINE] points: [16, 0, 0, 16] }
target: "tunnel-free-8"
EOF
pb RasterizeRequest $target arcs-diamond.pb <<'EOF'
width: 24 height: 30
paths { contour_segments: [2] contour_closed: [true] kinds: [SEGMENT_KIND_CONIC, SEGMENT_KIND_CONIC]
        points: [2, 12, 2, 2, 12, 2, 22, 2, 22, 12] conic_weights: [0.70710678, 0.70710678] }
target: "diamond"
EOF
pb RasterizeRequest $target quadratic-single-diagonal.pb <<'EOF'
width: 20 height: 8
paths { contour_segments: [1] kinds: [SEGMENT_KIND_QUADRATIC] points: [0, 8, 10, -8, 20, 8] }
target: "single-diagonal-2d"
EOF
pb RasterizeRequest $target lines-square-cross-diagonal.pb <<'EOF'
width: 12 height: 12
paths { contour_segments: [1] kinds: [SEGMENT_KIND_LINE] points: [0.5, 0.5, 11.5, 6] }
paths { contour_segments: [1] kinds: [SEGMENT_KIND_LINE] points: [3, 0, 3, 12] }
target: "square"
EOF
pb RasterizeRequest $target bad-counts.pb <<'EOF'
width: 16 height: 16
paths { contour_segments: [2] kinds: [SEGMENT_KIND_LINE] points: [0, 0, 16, 16] }
EOF
pb RasterizeRequest $target bad-huge-stroke.pb <<'EOF'
width: 64 height: 64
paths { contour_segments: [1] kinds: [SEGMENT_KIND_CUBIC] points: [1, 1, 60, 1, 1, 60, 60, 60] stroke_width: 1e20 }
EOF

# --- mesh_glb ----------------------------------------------------------------------------------
# Binary containers, written by python3 (a JSON chunk and a BIN chunk, each padded to 4 bytes).
target=mesh_glb
mkdir -p "$CORPUS/$target"
python3 - "$CORPUS/$target" <<'PYTHON'
import json, os, struct, sys
out = sys.argv[1]
def glb(doc, bin_bytes):
    text = json.dumps(doc).encode()
    text += b' ' * ((4 - len(text) % 4) % 4)
    bin_bytes += b'\0' * ((4 - len(bin_bytes) % 4) % 4)
    body = struct.pack('<II', len(text), 0x4E4F534A) + text
    if bin_bytes:
        body += struct.pack('<II', len(bin_bytes), 0x004E4942) + bin_bytes
    return struct.pack('<III', 0x46546C67, 2, 12 + len(body)) + body
positions = struct.pack('<12f', 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0)
indices = struct.pack('<6H', 0, 1, 2, 0, 2, 3)
uvs = struct.pack('<8f', 0, 0, 1, 0, 1, 1, 0, 1)
colors = struct.pack('<16B', 255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255)
data = positions + indices + uvs + colors
def square(extra_attributes=None, mode=None, node=None):
    prim = {'attributes': {'POSITION': 0}, 'indices': 1}
    if extra_attributes:
        prim['attributes'].update(extra_attributes)
    if mode is not None:
        prim['mode'] = mode
    return {
        'asset': {'version': '2.0'}, 'scene': 0, 'scenes': [{'nodes': [0]}],
        'nodes': [node or {'mesh': 0}], 'meshes': [{'primitives': [prim]}],
        'accessors': [
            {'bufferView': 0, 'componentType': 5126, 'count': 4, 'type': 'VEC3',
             'min': [0, 0, 0], 'max': [1, 1, 0]},
            {'bufferView': 1, 'componentType': 5123, 'count': 6, 'type': 'SCALAR'},
            {'bufferView': 2, 'componentType': 5126, 'count': 4, 'type': 'VEC2'},
            {'bufferView': 3, 'componentType': 5121, 'normalized': True, 'count': 4,
             'type': 'VEC4'}],
        'bufferViews': [{'buffer': 0, 'byteLength': 48},
                        {'buffer': 0, 'byteOffset': 48, 'byteLength': 12},
                        {'buffer': 0, 'byteOffset': 60, 'byteLength': 32},
                        {'buffer': 0, 'byteOffset': 92, 'byteLength': 16}],
        'buffers': [{'byteLength': len(data)}]}
def write(name, doc, bin_bytes=data):
    with open(os.path.join(out, name), 'wb') as f:
        f.write(glb(doc, bin_bytes))
write('square.glb', square())
textured = square({'TEXCOORD_0': 2, 'COLOR_0': 3})
textured['meshes'][0]['primitives'][0]['material'] = 0
textured['materials'] = [{'name': 'red', 'pbrMetallicRoughness': {
    'baseColorFactor': [1, 0.2, 0.2, 1], 'baseColorTexture': {'index': 0, 'extensions': {
        'KHR_texture_transform': {'offset': [0.5, 0], 'scale': [2, 2], 'rotation': 0.3}}}}}]
textured['textures'] = [{'source': 0}]
textured['images'] = [{'uri': 'missing.png'}]
write('square-uvs-colours-material.glb', textured)
write('square-strip-in-a-scaled-node.glb',
      square(mode=5, node={'mesh': 0, 'scale': [2, 3, 4], 'translation': [1, 0, 0]}))
tree = square()
tree['nodes'] = [{'children': [1], 'rotation': [0, 0, 0.7071068, 0.7071068]},
                 {'mesh': 0, 'matrix': [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 5, 0, 0, 1]}]
write('square-node-tree.glb', tree)
lying = square()
lying['accessors'][0]['count'] = 4000000000
write('bad-count-lies.glb', lying)
write('bad-index-out-of-range.glb', square(),
      positions + struct.pack('<6H', 0, 1, 9, 0, 2, 3) + uvs + colors)
cycle = square()
cycle['nodes'] = [{'children': [1]}, {'children': [0], 'mesh': 0}]
write('bad-node-cycle.glb', cycle)
PYTHON

echo "$(find "$CORPUS" -type f | wc -l) seed inputs, $(find "$CORPUS" -type f -exec cat {} + | wc -c) bytes in $CORPUS"
