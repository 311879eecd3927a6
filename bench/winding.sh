#!/usr/bin/env bash
# --inside generalized (issue 16) at RES (default 1024) across, 2 threads, best of $REPS (3):
#  1. bunny00 (closed): generalized against center in the same run (floor: at most 3x);
#  2. bunny00 perforated (8 holes, w from the tree): generalized against center;
#  3. the perforated bunny split 1-to-16 (1.2M triangles, open): generalized time (floor 10 s)
#     and peak memory against the budget;
#  4. a brute-force reference (every triangle's solid angle at every centre) on small grids: the
#     voxels that differ;
#  5. 12M tiny triangles (the diplodocus perforated and split 1-to-256) at $BIG_RES (256): time,
#     peak memory against the default 8 GiB budget, and what a too-small budget (2 GiB) says (exit
#     3 naming memory_budget, refused before the tree is allocated: see the refused run's peak);
#  6. the winding tree alone on the 1.2M-triangle mesh (topovox_winding_tree_bench): build CPU
#     seconds and microseconds per evaluation.
# Debian 12 has no libigl-dev (`apt-cache show libigl-dev`: no package), so there is no libigl
# fast_winding_number to compare against; the reference is the brute force.
# Usage: bench/winding.sh [RES] (after a build in $BUILD_DIR, default build-bench).
set -euo pipefail
RES=${1:-1024}
# shellcheck source=bench/lib.sh
source "$(dirname "$0")/lib.sh"
BEST_OUTPUT=best.vdb  # a solid at 1024 is 2.5 GB of .ijk text
BIG_RES=${BIG_RES:-256}
SPLIT=$BUILD_DIR/bench/topovox_split_mesh
TREE_BENCH=$BUILD_DIR/bench/topovox_winding_tree_bench
REFERENCE=$BUILD_DIR/bench/topovox_winding_reference

# perforate IN OUT HOLES RADIUS SEED: OFF without the faces whose centroid lies within RADIUS (a
# fraction of the bounds' diagonal) of one of HOLES seeded random vertices.
perforate() {
  /usr/bin/python3 - "$@" <<'PY'
import math, random, sys
src, dst, holes, radius, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
tok = open(src).read().split()
assert tok[0] == "OFF"
nv, nf = int(tok[1]), int(tok[2])
v = [tuple(map(float, tok[4 + 3 * i: 7 + 3 * i])) for i in range(nv)]
f, p = [], 4 + 3 * nv
for _ in range(nf):
    n = int(tok[p]); f.append(tuple(map(int, tok[p + 1: p + 1 + n]))); p += 1 + n
lo = [min(c[a] for c in v) for a in range(3)]; hi = [max(c[a] for c in v) for a in range(3)]
r = radius * math.dist(lo, hi)
rng = random.Random(seed)
centres = [v[rng.randrange(nv)] for _ in range(holes)]
def kept(face):
    c = [sum(v[i][a] for i in face) / len(face) for a in range(3)]
    return all(math.dist(c, h) > r for h in centres)
f = [t for t in f if kept(t)]
with open(dst, "w") as out:
    out.write("OFF\n%d %d 0\n" % (nv, len(f)))
    out.writelines("%r %r %r\n" % c for c in v)
    out.writelines("%d %s\n" % (len(t), " ".join(map(str, t))) for t in f)
print(nf - len(f))
PY
}

# peak_mib ARGS...: runs topovox voxelize ARGS and prints its peak resident set in MiB.
peak_mib() {
  /usr/bin/python3 -c 'import resource, subprocess, sys
subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss // 1024)' "$TOPOVOX" voxelize "$@"
}

# refused ARGS...: runs topovox voxelize ARGS expecting a refusal; prints "exit peak_MiB message".
refused() {
  /usr/bin/python3 -c 'import resource, subprocess, sys
r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss // 1024, r.stderr.strip())' "$TOPOVOX" voxelize "$@"
}

removed=$(perforate "$WORK/bunny00.off" "$WORK/bunny_holes.off" 8 0.02 16)
[ -f "$WORK/bunny_holes_1m.ply" ] ||
  "$SPLIT" "$WORK/bunny_holes.off" "$WORK/bunny_holes_1m.ply" --times 2 >/dev/null
cgal_mesh diplodocus "$WORK"
if [ ! -f "$WORK/diplodocus_holes_12m.ply" ]; then
  perforate "$WORK/diplodocus.off" "$WORK/diplodocus_holes.off" 8 0.02 16 >/dev/null
  "$SPLIT" "$WORK/diplodocus_holes.off" "$WORK/diplodocus_holes_12m.ply" --times 4 >/dev/null
fi

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg); $RES across, 2 threads, best of $REPS"
echo
echo "| mesh | center s | voxels | generalized s | voxels | generalized / center |"
echo "|---|---:|---:|---:|---:|---:|"
for m in bunny00 bunny_holes; do
  read -r cs cv _ < <(best "$WORK/$m.off" -r "$RES" -t center)
  read -r gs gv _ < <(best "$WORK/$m.off" -r "$RES" -t center --inside generalized)
  awk -v m="$m" -v cs="$cs" -v cv="$cv" -v gs="$gs" -v gv="$gv" \
    'BEGIN { printf "| %s | %.3f | %d | %.3f | %d | %.2fx |\n", m, cs, cv, gs, gv, gs / cs }'
done
echo
echo "bunny_holes: $removed of 75408 faces removed (8 holes)."
echo
read -r gs gv _ < <(REPS=1 best "$WORK/bunny_holes_1m.ply" -r "$RES" -t center --inside generalized)
mib=$(peak_mib "$WORK/bunny_holes_1m.ply" -o "$WORK/best.vdb" -r "$RES" -t center \
  --inside generalized --threads 2 --quiet --memory-budget 4096)
echo "| open mesh | triangles | generalized s (engine) | voxels | peak RSS MiB (budget 4096) |"
echo "|---|---:|---:|---:|---:|"
echo "| bunny_holes split 1-to-16 | $((16 * (75408 - removed))) | $gs | $gv | $mib |"
echo
echo "| reference (brute force) | grid | generalized voxels | brute-force voxels | differing | generalized s | brute force s |"
echo "|---|---:|---:|---:|---:|---:|---:|"
for case in "bunny_holes.off 32" "bunny_holes.off 48"; do
  read -r file res <<<"$case"
  read -r fv bv dv fs bs < <("$REFERENCE" "$WORK/$file" "$res")
  echo "| $file | $res | $fv | $bv | $dv | $fs | $bs |"
done
echo
big_triangles=$(sed -n 's/^element face //p' "$WORK/diplodocus_holes_12m.ply" | head -1)
read -r bs bv _ < <(REPS=1 best "$WORK/diplodocus_holes_12m.ply" -r "$BIG_RES" -t center --inside generalized)
big_mib=$(peak_mib "$WORK/diplodocus_holes_12m.ply" -o "$WORK/best.vdb" -r "$BIG_RES" -t center \
  --inside generalized --threads 2 --quiet --memory-budget 8192)
read -r code small_mib message < <(refused "$WORK/diplodocus_holes_12m.ply" -o "$WORK/best.vdb" \
  -r "$BIG_RES" -t center --inside generalized --threads 2 --quiet --memory-budget 2048)
echo "| tiny triangles | triangles | grid | generalized s (engine) | voxels | peak RSS MiB (budget 8192) | budget 2048: exit, peak RSS MiB |"
echo "|---|---:|---:|---:|---:|---:|---|"
echo "| diplodocus perforated, split 1-to-256 | $big_triangles | $BIG_RES | $bs | $bv | $big_mib | $code, $small_mib |"
echo
echo "budget 2048: $message"
echo
echo "winding tree alone (1.2M triangles, 1024, 100000 queries on one thread): $("$TREE_BENCH" "$WORK/bunny_holes_1m.ply" 1024 100000)"
