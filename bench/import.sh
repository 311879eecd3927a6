#!/usr/bin/env bash
# Import benchmark (issue 14): bunny00 and its 1-to-16 split converted to OBJ and STL (binary and
# ASCII) in a temporary directory, then `topovox voxelize X -r 1024` whole-process wall time and
# peak RSS (/usr/bin/time -v), best of 3 on 2 threads, OFF/PLY against OBJ against STL in the same
# run, with `-o out.vdb` and `-o out.ijk`; OpenVDB meshToVolume on the same OBJ (the
# cuda_voxelizer stand-in: no CUDA toolchain here); and the in-process load time of Assimp and
# Debian's tinyobjloader on the same files against topovox's load_seconds. Prints a Markdown report.
#
# usage: bench/import.sh  (BUILD_DIR: a Release tree with topovox, topovox_split_mesh and
#   topovox_openvdb_baseline built, default build; REPS 3; THREADS 2; RES 1024; KEEP_DIR: make
#   the meshes there and keep them; MESHES_ONLY=1: stop after making them; BEFORE_DIR: a
#   Release tree of the commit to compare with, default /work/main/build, for the GLB rows;
#   GLB_ONLY=1: only the GLB rows and the GLB loads in process)
#
# GLB rows: `topovox voxelize X.glb` whole process and load_seconds with BEFORE_DIR's topovox
# (Assimp's glTF reader before gltf18), this tree's (topovox's glTF reader) and this tree's with
# TOPOVOX_ASSIMP=1 (Assimp in the same binary), one after the other in the same run.
set -euo pipefail
BENCH=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(dirname "$BENCH")
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
REPS=${REPS:-3}
THREADS=${THREADS:-2}
RES=${RES:-1024}
TOPOVOX=$BUILD_DIR/client/topovox
SPLIT=$BUILD_DIR/bench/topovox_split_mesh
BASELINE=$BUILD_DIR/bench/topovox_openvdb_baseline
PY=/usr/bin/python3
for tool in "$TOPOVOX" "$SPLIT" "$BASELINE"; do
  [ -x "$tool" ] || { echo "import.sh: $tool is missing (build it in $BUILD_DIR)" >&2; exit 2; }
done
if [ -n "${KEEP_DIR:-}" ]; then  # keep the converted meshes there (and reuse them)
  TMP=$KEEP_DIR
  mkdir -p "$TMP"
else
  TMP=$(mktemp -d /tmp/topovox-import-bench.XXXXXX)
  trap 'rm -rf "$TMP"' EXIT
fi
MESHES_ONLY=${MESHES_ONLY:-}
GLB_ONLY=${GLB_ONLY:-}
BEFORE_DIR=${BEFORE_DIR:-/work/main/build}

# --- meshes ----------------------------------------------------------------------------------
tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$TMP" --strip-components=2 \
  data/meshes/bunny00.off
"$SPLIT" "$TMP/bunny00.off" "$TMP/split.ply" --times 2 >/dev/null
# OBJ ("%.6g" coordinates, as exporters write them), binary and ASCII STL of each.
"$PY" - "$TMP" <<'EOF'
import struct, sys
tmp = sys.argv[1]

def read_off(path):
    words = open(path).read().split()
    i = 1 if words[0] == "OFF" else 0
    nv, nf = int(words[i]), int(words[i + 1])
    i += 3
    v = [tuple(map(float, words[i + 3 * k:i + 3 * k + 3])) for k in range(nv)]
    i += 3 * nv
    f = []
    for _ in range(nf):
        n = int(words[i])
        f.append(tuple(map(int, words[i + 1:i + 1 + n])))
        i += n + 1
    return v, f

def read_binary_ply(path):
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().split("\n")
    nv = next(int(l.split()[2]) for l in header if l.startswith("element vertex"))
    nf = next(int(l.split()[2]) for l in header if l.startswith("element face"))
    v = list(struct.iter_unpack("<3f", data[end:end + 12 * nv]))
    f = [t[1:] for t in struct.iter_unpack("<B3i", data[end + 12 * nv:end + 12 * nv + 13 * nf])]
    return v, f

def write(name, v, f):
    with open(f"{tmp}/{name}.obj", "w") as o:
        o.write("".join("v %.6g %.6g %.6g\n" % p for p in v))
        o.write("".join("f %d %d %d\n" % (a + 1, b + 1, c + 1) for a, b, c in f))
    with open(f"{tmp}/{name}.stl", "wb") as o:
        o.write(b"\0" * 80 + struct.pack("<I", len(f)))
        o.write(b"".join(struct.pack("<12fH", 0, 0, 0, *v[a], *v[b], *v[c], 0) for a, b, c in f))
    with open(f"{tmp}/{name}_ascii.stl", "w") as o:
        o.write("solid %s\n" % name)
        for a, b, c in f:
            o.write(" facet normal 0 0 0\n  outer loop\n")
            for p in (v[a], v[b], v[c]):
                o.write("   vertex %.6g %.6g %.6g\n" % p)
            o.write("  endloop\n endfacet\n")
        o.write("endsolid %s\n" % name)

def write_glb(name, v, f):
    import json
    pos = b"".join(struct.pack("<3f", *p) for p in v)
    idx = b"".join(struct.pack("<3I", *t) for t in f)
    lo = [min(p[a] for p in v) for a in range(3)]
    hi = [max(p[a] for p in v) for a in range(3)]
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
           "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
           "accessors": [
               {"bufferView": 0, "componentType": 5126, "count": len(v), "type": "VEC3",
                "min": lo, "max": hi},
               {"bufferView": 1, "componentType": 5125, "count": 3 * len(f), "type": "SCALAR"}],
           "bufferViews": [{"buffer": 0, "byteLength": len(pos)},
                           {"buffer": 0, "byteOffset": len(pos), "byteLength": len(idx)}],
           "buffers": [{"byteLength": len(pos) + len(idx)}]}
    j = json.dumps(doc).encode()
    j += b" " * (-len(j) % 4)
    b = pos + idx
    with open(f"{tmp}/{name}.glb", "wb") as o:
        o.write(struct.pack("<3I", 0x46546C67, 2, 12 + 8 + len(j) + 8 + len(b)))
        o.write(struct.pack("<2I", len(j), 0x4E4F534A) + j)
        o.write(struct.pack("<2I", len(b), 0x004E4942) + b)

for name, mesh in (("bunny00", read_off(f"{tmp}/bunny00.off")),
                   ("split", read_binary_ply(f"{tmp}/split.ply"))):
    write(name, *mesh)
    write_glb(name, *mesh)

EOF

[ -z "$MESHES_ONLY" ] || exit 0

# --- in-process load: Assimp (today's OBJ/STL path) and tinyobjloader on the same files ------
LOADERS=
if [ -f /usr/include/tiny_obj_loader.h ] && [ -f /usr/include/tiny_gltf.h ]; then
  cat >"$TMP/load_time.cpp" <<'EOF'
// Best wall seconds of N loads of a mesh into flat positions and triangle indices, as a Mesh
// holds them: with tinyobjloader (OBJ, triangulated) or with Assimp and the steps topovox used
// before (triangulation, node transforms baked in), or tinygltf (GLB, its one position accessor
// and uint32 indices, as the file made here has them). usage: load_time tinyobj|tinygltf|assimp
// FILE N
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <tiny_gltf.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

static size_t tinyobj_load(const char* path) {
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, tinyobj::ObjReaderConfig())) std::exit(1);
  std::vector<float> positions(reader.GetAttrib().vertices);
  std::vector<unsigned> indices;
  for (const auto& shape : reader.GetShapes())
    for (const auto& i : shape.mesh.indices) indices.push_back(unsigned(i.vertex_index));
  return indices.size() / 3;
}

static size_t tinygltf_load(const char* path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  if (!loader.LoadBinaryFromFile(&model, &err, &warn, path)) std::exit(1);
  std::vector<float> positions;
  std::vector<unsigned> indices;
  for (const auto& mesh : model.meshes)
    for (const auto& prim : mesh.primitives) {
      const auto view = [&](int accessor) {
        const tinygltf::Accessor& a = model.accessors[size_t(accessor)];
        const tinygltf::BufferView& v = model.bufferViews[size_t(a.bufferView)];
        return std::pair(model.buffers[size_t(v.buffer)].data.data() + v.byteOffset + a.byteOffset,
                         a.count);
      };
      const unsigned base = unsigned(positions.size() / 3);
      const auto [p, n] = view(prim.attributes.at("POSITION"));
      positions.insert(positions.end(), reinterpret_cast<const float*>(p),
                       reinterpret_cast<const float*>(p) + 3 * n);
      const auto [q, m] = view(prim.indices);
      for (size_t i = 0; i < m; ++i) indices.push_back(base + reinterpret_cast<const unsigned*>(q)[i]);
    }
  return indices.size() / 3;
}

static size_t assimp_load(const char* path) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_PreTransformVertices);
  if (!scene) std::exit(1);
  std::vector<float> positions;
  std::vector<unsigned> indices;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const unsigned base = unsigned(positions.size() / 3);
    positions.insert(positions.end(), &mesh->mVertices[0].x,
                     &mesh->mVertices[0].x + 3 * size_t(mesh->mNumVertices));
    for (unsigned f = 0; f < mesh->mNumFaces; ++f)
      for (unsigned c = 0; c < mesh->mFaces[f].mNumIndices; ++c)
        indices.push_back(base + mesh->mFaces[f].mIndices[c]);
  }
  return indices.size() / 3;
}

int main(int argc, char** argv) {
  if (argc != 4) return 2;
  const std::string how = argv[1];
  double best = 1e9;
  size_t triangles = 0;
  for (int rep = 0; rep < std::atoi(argv[3]); ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    triangles = how == "tinyobj"    ? tinyobj_load(argv[2])
                : how == "tinygltf" ? tinygltf_load(argv[2])
                                    : assimp_load(argv[2]);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("%.4f %zu\n", best, triangles);
}
EOF
  if g++ -std=c++20 -O3 -DNDEBUG "$TMP/load_time.cpp" -o "$TMP/load_time" -ltinyobjloader \
    -ltinygltf -lassimp 2>"$TMP/load_time_build.log"; then
    LOADERS=$TMP/load_time
  fi
fi

# --- measurement -----------------------------------------------------------------------------
# run INPUT OUT-EXT: "wall_s peak_mib load_s engine_s" of the best (by wall time) of REPS runs.
run() {
  local input=$1 ext=$2 best= line
  for _ in $(seq "$REPS"); do
    /usr/bin/time -v "${TOOL:-$TOPOVOX}" voxelize "$input" -r "$RES" -o "$TMP/out.$ext" \
      --threads "$THREADS" --quiet --stats-json "$TMP/stats.json" 2>"$TMP/time.txt"
    line=$("$PY" - "$TMP/time.txt" "$TMP/stats.json" <<'EOF'
import json, re, sys
t = open(sys.argv[1]).read()
m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (?:(\d+):)?(\d+):([\d.]+)", t)
wall = int(m.group(1) or 0) * 3600 + int(m.group(2)) * 60 + float(m.group(3))
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
s = json.load(open(sys.argv[2]))
print("%.3f %.0f %.3f %.3f" % (wall, rss, s["load_seconds"], s["engine_seconds"]))
EOF
)
    if [ -z "$best" ] || awk -v a="${line%% *}" -v b="${best%% *}" 'BEGIN { exit !(a < b) }'; then
      best=$line
    fi
  done
  echo "$best"
}
baseline() {  # INPUT: "wall_s peak_mib" of meshToVolume, best of REPS
  local best= line
  for _ in $(seq "$REPS"); do
    /usr/bin/time -v "$BASELINE" "$1" --resolution "$RES" --threads "$THREADS" --quiet \
      2>"$TMP/time.txt" >/dev/null
    line=$("$PY" -c '
import re, sys
t = open(sys.argv[1]).read()
m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (?:(\d+):)?(\d+):([\d.]+)", t)
wall = int(m.group(1) or 0) * 3600 + int(m.group(2)) * 60 + float(m.group(3))
print("%.3f %.0f" % (wall, int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024))' "$TMP/time.txt")
    if [ -z "$best" ] || awk -v a="${line%% *}" -v b="${best%% *}" 'BEGIN { exit !(a < b) }'; then
      best=$line
    fi
  done
  echo "$best"
}

echo "# Import benchmark ($(date -u '+%Y-%m-%d %H:%M UTC'), load $(cut -d' ' -f1-3 /proc/loadavg))"
echo
echo "\`bench/import.sh\`: \`topovox voxelize X -r $RES -o out.EXT --threads $THREADS\`, best of $REPS;"
echo "ratios against the first row of each mesh (OFF for bunny00, binary PLY for the split)."
echo
# glb_row MESH LABEL TOOL [VAR=VALUE]: one row of the GLB table, best of REPS; the ratios are
# against the mesh's first row (GLB_REF_WALL, GLB_REF_LOAD: set by it).
glb_row() {
  local mesh=$1 label=$2 tool=$3 wall rss load engine
  read -r wall rss load engine < <(
    [ -z "${4:-}" ] || export "${4?}"
    TOOL=$tool run "$TMP/$mesh.glb" ijk
  )
  [ -n "$GLB_REF_WALL" ] || { GLB_REF_WALL=$wall; GLB_REF_LOAD=$load; }
  printf '| %s.glb | %s | %s | %.2fx | %s | %s | %.2fx | %s |\n' "$mesh" "$label" "$wall" \
    "$(awk -v a="$wall" -v b="$GLB_REF_WALL" 'BEGIN { print a / b }')" "$rss" "$load" \
    "$(awk -v a="$load" -v b="$GLB_REF_LOAD" 'BEGIN { print (b > 0 ? a / b : 0) }')" "$engine"
}
if [ -x "$BEFORE_DIR/client/topovox" ]; then
  before=$(git -C "$BEFORE_DIR" rev-parse --short HEAD 2>/dev/null || echo "?")
  echo "## GLB: before ($BEFORE_DIR, $before: Assimp) and after (topovox's glTF reader), -o out.ijk"
  echo
  echo "Each row best of $REPS, the rows one after the other; ratios against the mesh's *before* row."
  echo
  echo "| mesh | reader | whole s | ratio | peak RSS MiB | load s | load ratio | engine s |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|"
  for mesh in bunny00 split; do
    GLB_REF_WALL=
    glb_row "$mesh" "before ($before, Assimp)" "$BEFORE_DIR/client/topovox"
    glb_row "$mesh" "after: topovox's reader" "$TOPOVOX"
    glb_row "$mesh" "after, TOPOVOX_ASSIMP=1" "$TOPOVOX" TOPOVOX_ASSIMP=1
  done
  echo
  echo "Load after the GLB rows: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo
fi

for ext in vdb ijk; do
  [ -z "$GLB_ONLY" ] || break
  echo "## -o out.$ext"
  echo
  echo "| mesh | input | whole s | ratio | peak RSS MiB | load s | engine s |"
  echo "|---|---|---:|---:|---:|---:|---:|"
  for mesh in bunny00 split; do
    first=$([ "$mesh" = bunny00 ] && echo off || echo ply)
    ref=
    for input in "$mesh.$first" "$mesh.obj" "$mesh.stl" "${mesh}_ascii.stl"; do
      read -r wall rss load engine < <(run "$TMP/$input" "$ext")
      [ -n "$ref" ] || ref=$wall
      printf '| %s | %s | %s | %.2fx | %s | %s | %s |\n' "$mesh" "$input" "$wall" \
        "$(awk -v a="$wall" -v b="$ref" 'BEGIN { print a / b }')" "$rss" "$load" "$engine"
    done
  done
  echo
done

if [ -z "$GLB_ONLY" ]; then
echo "## OpenVDB meshToVolume on the same OBJ (cuda_voxelizer stand-in; no CUDA toolchain here)"
echo
echo "| mesh | meshToVolume whole s | peak MiB | topovox OBJ .vdb whole s | meshToVolume / topovox |"
echo "|---|---:|---:|---:|---:|"
for mesh in bunny00 split; do
  read -r bw brss < <(baseline "$TMP/$mesh.obj")
  read -r tw _ < <(run "$TMP/$mesh.obj" vdb)
  printf '| %s | %s | %s | %s | %.1fx |\n' "$mesh" "$bw" "$brss" "$tw" \
    "$(awk -v a="$bw" -v b="$tw" 'BEGIN { print a / b }')"
done
echo

fi

if [ -n "$LOADERS" ]; then
  echo "## Load in process: Assimp (today's OBJ/STL path), tinyobjloader / tinygltf (1 thread), topovox"
  echo
  echo "topovox: \`load_seconds\` of \`--stats-json\` (read and validated), best of $REPS, at 1 and"
  echo "$THREADS threads. Assimp and tinyobjloader: into flat positions and indices, best of $REPS."
  echo
  echo "(.glb: topovox's own glTF reader since gltf18; the tiny* column is tinygltf there.)"
  echo
  echo "| file | Assimp s | tinyobjloader/tinygltf s | topovox s (1 thread) | topovox s ($THREADS threads) | Assimp / topovox | tiny* / topovox |"
  echo "|---|---:|---:|---:|---:|---:|---:|"
  inputs="bunny00.obj split.obj bunny00.stl split.stl bunny00.glb split.glb"
  [ -z "$GLB_ONLY" ] || inputs="bunny00.glb split.glb"
  declare -A assimp_of tiny_of  # the GLB rows again in the warm table below
  for input in $inputs; do
    read -r assimp _ < <("$LOADERS" assimp "$TMP/$input" "$REPS")
    tiny=-
    case $input in
      *.obj) read -r tiny _ < <("$LOADERS" tinyobj "$TMP/$input" "$REPS") ;;
      *.glb) read -r tiny _ < <("$LOADERS" tinygltf "$TMP/$input" "$REPS") ;;
    esac
    assimp_of[$input]=$assimp tiny_of[$input]=$tiny
    ours=()
    for threads in 1 "$THREADS"; do
      best=
      for _ in $(seq "$REPS"); do
        read -r _ _ load _ < <(REPS=1 THREADS=$threads run "$TMP/$input" ijk)
        if [ -z "$best" ] || awk -v a="$load" -v b="$best" 'BEGIN { exit !(a < b) }'; then best=$load; fi
      done
      ours+=("$best")
    done
    printf '| %s | %s | %s | %s | %s | %.1fx | %s |\n' "$input" "$assimp" "$tiny" "${ours[0]}" \
      "${ours[1]}" "$(awk -v a="$assimp" -v b="${ours[1]}" 'BEGIN { print a / b }')" \
      "$([ "$tiny" = - ] && echo - || awk -v a="$tiny" -v b="${ours[1]}" 'BEGIN { printf "%.1fx", a / b }')"
  done
else
  echo "(no in-process loaders: apt-get install libtinyobjloader-dev libtinygltf-dev; see $TMP/load_time_build.log)"
fi

# --- in process, warm: topovox's load_mesh on the GLB files against Assimp and tinygltf ------
cat >"$TMP/load_topovox.cpp" <<'EOF'
// Best wall seconds of N io::load_mesh calls (read and validated; TOPOVOX_ASSIMP=1: through
// Assimp), in one process, on THREADS oneTBB threads. usage: load_topovox FILE N THREADS
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "topovox/io/mesh_io.h"

int main(int argc, char** argv) {
  if (argc != 4) return 2;
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::atoi(argv[3]));
  double best = 1e9;
  size_t triangles = 0;
  for (int rep = 0; rep < std::atoi(argv[2]); ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    triangles = topovox::io::load_mesh(argv[1]).triangle_count();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("%.4f %zu\n", best, triangles);
}
EOF
if [ -n "$LOADERS" ] && g++ -std=c++20 -O3 -DNDEBUG -I"$ROOT/core/include" -I"$ROOT/core/io/include" \
  "$TMP/load_topovox.cpp" -o "$TMP/load_topovox" "$BUILD_DIR/core/io/libtopovox_io.a" \
  "$BUILD_DIR/core/libtopovox_core.a" -lassimp -ltbb -ltinyxml2 -lblosc -lembree3 -ldl \
  2>"$TMP/load_topovox_build.log"; then
  echo
  echo "## GLB load in process, warm (best of $REPS in one process): Assimp, tinygltf, topovox"
  echo
  echo "topovox: \`io::load_mesh\` (read and validated) at $THREADS threads, and the same call with"
  echo "TOPOVOX_ASSIMP=1; Assimp and tinygltf as in the table above (1 thread, no validation)."
  echo
  echo "| file | Assimp s | tinygltf s | topovox load_mesh s | load_mesh, TOPOVOX_ASSIMP=1 s | Assimp / topovox | tinygltf / topovox |"
  echo "|---|---:|---:|---:|---:|---:|---:|"
  for input in bunny00.glb split.glb; do
    assimp=${assimp_of[$input]} tiny=${tiny_of[$input]}
    read -r ours _ < <("$TMP/load_topovox" "$TMP/$input" "$REPS" "$THREADS")
    read -r forced _ < <(TOPOVOX_ASSIMP=1 "$TMP/load_topovox" "$TMP/$input" "$REPS" "$THREADS")
    printf '| %s | %s | %s | %s | %s | %.1fx | %.1fx |\n' "$input" "$assimp" "$tiny" "$ours" \
      "$forced" "$(awk -v a="$assimp" -v b="$ours" 'BEGIN { print a / b }')" \
      "$(awk -v a="$tiny" -v b="$ours" 'BEGIN { print a / b }')"
  done
fi
echo
echo "Load at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
