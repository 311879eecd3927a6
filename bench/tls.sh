#!/usr/bin/env bash
# What TLS costs the service, measured in one run against a plaintext server with the same
# flags: bunny00 at 1024 across, crosshair, remote end to end (topovox voxelize --server, scene
# already uploaded, -o .vdb) and small requests per second (topovox-load, elephant by id at 128
# across, 2 clients). Runs alternate between the two servers (the pair's order swapped every
# round); best of REPS each. Certificates are made in the work directory with the openssl CLI.
# Prints the figures and writes bench/results/issue15-tls.md (floors: at most 1.2x end to end,
# 1.5x on the small-request rate).
#
# usage: bench/tls.sh        (a few minutes on 2 cores)
# knobs (environment): BUILD_DIR (default build), JOBS (2), THREADS (2), REPS (3),
#   SECONDS_SMALL (5), CLIENTS (2)
set -euo pipefail

# shellcheck source=bench/common.sh
source "$(dirname "$0")/common.sh"
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
REPS=${REPS:-3}
SECONDS_SMALL=${SECONDS_SMALL:-5}
CLIENTS=${CLIENTS:-2}
WORK=$BENCH/work/tls
mkdir -p "$WORK"
cmake --build "$BUILD_DIR" -j "$JOBS" --target topovox topovox-server topovox-load >"$WORK/build.log"
for m in bunny00 elephant; do cgal_mesh "$m" "$WORK"; done

# A CA and a server certificate for 127.0.0.1 (EC P-256, as a deployment would likely use).
(
  cd "$WORK"
  key=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
  openssl req -x509 "${key[@]}" -keyout ca.key -out ca.pem -days 2 -subj /CN=bench-ca 2>/dev/null
  openssl req "${key[@]}" -keyout server.key -out server.csr -subj /CN=bench 2>/dev/null
  echo "subjectAltName=IP:127.0.0.1" >server.ext
  openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 \
    -out server.pem -extfile server.ext 2>/dev/null
)

trap stop_servers EXIT
plain=$(start_server plain)
tls=$(start_server tls --tls-cert "$WORK/server.pem" --tls-key "$WORK/server.key")
TLS_FLAGS=(--tls-ca "$WORK/ca.pem")
TOPOVOX=$BUILD_DIR/client/topovox
LOAD=$BUILD_DIR/client/topovox-load

field() {  # field FILE EXPR (python over the JSON d)
  python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print($2)" "$1"
}
smaller() { awk -v x="$1" -v y="$2" 'BEGIN { exit !(y == "" || x < y) }'; }
larger() { awk -v x="$1" -v y="$2" 'BEGIN { exit !(y == "" || x > y) }'; }

big() {  # big ADDRESS [TLS flags]: one end-to-end run's total seconds
  local address=$1
  shift
  "$TOPOVOX" voxelize "$WORK/bunny00.off" --resolution 1024 -o "$WORK/big.vdb" --quiet --upload \
    --stats-json "$WORK/big.json" --server "$address" "$@"
  field "$WORK/big.json" 'd["total_seconds"]'
}
small() {  # small ADDRESS [TLS flags]: requests per second
  local address=$1
  shift
  "$LOAD" --server "$address" --json --quiet --warmup 1 --duration "$SECONDS_SMALL" \
    --mesh "$WORK/elephant.off" --resolution 128 --concurrency "$CLIENTS" "$@" >"$WORK/small.json"
  field "$WORK/small.json" 'd["rps"]'
}

# Warm both (the scene uploaded and cached, the connections' first handshake done).
big "$plain" >/dev/null
big "$tls" "${TLS_FLAGS[@]}" >/dev/null
big_plain= big_tls= small_plain= small_tls=
# Each kind's runs back to back, the order of the pair swapped every round so that neither side
# always follows the other (or the other kind's load).
for i in $(seq "$REPS"); do
  for side in $([ $((i % 2)) = 1 ] && echo plain tls || echo tls plain); do
    if [ "$side" = plain ]; then
      t=$(big "$plain"); smaller "$t" "$big_plain" && big_plain=$t
    else
      t=$(big "$tls" "${TLS_FLAGS[@]}"); smaller "$t" "$big_tls" && big_tls=$t
    fi
  done
done
for i in $(seq "$REPS"); do
  for side in $([ $((i % 2)) = 1 ] && echo plain tls || echo tls plain); do
    if [ "$side" = plain ]; then
      r=$(small "$plain"); larger "$r" "$small_plain" && small_plain=$r
    else
      r=$(small "$tls" "${TLS_FLAGS[@]}"); larger "$r" "$small_tls" && small_tls=$r
    fi
  done
done
big_ratio=$(awk -v a="$big_tls" -v b="$big_plain" 'BEGIN { printf "%.3f", a / b }')
small_ratio=$(awk -v a="$small_plain" -v b="$small_tls" 'BEGIN { printf "%.3f", a / b }')
load=$(cut -d' ' -f1-3 /proc/loadavg)
cat <<REPORT | tee "$WORK/figures.txt"
big_plain_s $big_plain
big_tls_s $big_tls
big_ratio $big_ratio
small_plain_rps $small_plain
small_tls_rps $small_tls
small_ratio $small_ratio
load_average $load
REPORT

{
  echo "# Issue 15: what TLS costs ($(date -u +%Y-%m-%d), $(nproc) cores, loopback)"
  echo
  echo "Command: \`bench/tls.sh\` (THREADS=$THREADS REPS=$REPS SECONDS_SMALL=$SECONDS_SMALL"
  echo "CLIENTS=$CLIENTS); load average at the end: $load (the machine is shared)."
  echo "Two servers with the same flags, one plaintext and one TLS (EC P-256 certificate, no"
  echo "client certificate), runs alternating (the pair's order swapped every round); best of"
  echo "$REPS each. The big job's time is the CLI's total (scene cached on the server,"
  echo "output written to .vdb); small requests are topovox-load's rate (elephant by id, 128"
  echo "across, $CLIENTS concurrent calls, ${SECONDS_SMALL} s)."
  echo
  echo "| figure | plaintext | TLS | ratio | floor |"
  echo "|---|---|---|---|---|"
  echo "| bunny00 at 1024, remote end to end | $(printf %.3f "$big_plain") s | $(printf %.3f "$big_tls") s | $big_ratio | <= 1.2 |"
  echo "| small requests | $(printf %.0f "$small_plain") req/s | $(printf %.0f "$small_tls") req/s | $small_ratio | <= 1.5 |"
} >"$BENCH/results/issue15-tls.md"
echo "wrote $BENCH/results/issue15-tls.md"
