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

# start_server NAME [FLAGS...]: a topovox-server of $BUILD_DIR on a free loopback port, its output
# in $WORK/NAME.out and .log, its pid in $WORK/NAME.pid (callers run it as $(start_server ...), a
# subshell, so a shell variable would not reach them; stop_servers kills them all); prints the
# address once the server says it listens (10 s at most).
start_server() {
  local name=$1
  shift
  "$BUILD_DIR/server/topovox-server" --listen 127.0.0.1:0 --threads "$THREADS" --max-jobs 4 \
    --max-queued 256 --quiet "$@" >"$WORK/$name.out" 2>"$WORK/$name.log" &
  echo $! >"$WORK/$name.pid"
  for _ in $(seq 200); do
    grep -q "listening on" "$WORK/$name.out" 2>/dev/null && break
    sleep 0.05
  done
  sed -n 's/.*listening on //p' "$WORK/$name.out"
}

# stop_servers: kills every server start_server started in $WORK (scripts trap it on EXIT).
stop_servers() {
  local f
  for f in "$WORK"/*.pid; do
    [ -f "$f" ] || continue
    kill "$(cat "$f")" 2>/dev/null || true
    rm -f "$f"
  done
}
