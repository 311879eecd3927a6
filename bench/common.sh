# Sourced by every bench script: the repository paths, the shared knobs' defaults, and the CGAL
# meshes from Debian's libcgal-demo.
BENCH=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(dirname "$BENCH")
JOBS=${JOBS:-2}
THREADS=${THREADS:-2}
mkdir -p "$BENCH/results"

# cgal_mesh NAME DIR: extracts data/meshes/NAME.off into DIR unless it is there.
cgal_mesh() {
  [ -f "$2/$1.off" ] || tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$2" \
    --strip-components=2 "data/meshes/$1.off"
}
