#!/usr/bin/env bash
# The deployment check: builds the image, runs the compose stack with TLS between clients and
# servers, voxelizes from the host and from the load client's container, compares the bytes with a
# local run, stops a server with a job in flight (the drain finishes, exit 0) and prints a summary.
#
# usage: docker/check.sh [--offline-base] [--build-dir DIR] [--keep] [--image-only | --no-build]
#   --offline-base  make debian:bookworm and debian:bookworm-slim with debootstrap (minbase, from
#                   the Debian mirror this host's apt uses) when they are not there; without it
#                   missing base images are pulled
#   --build-dir DIR the repository's build with the host client (default build; scripts/build.sh)
#   --keep          keep the work directory (certificates, outputs, logs) and print its path
#   --image-only    stop after building the image
#   --no-build      use the image topovox:VERSION as it is (to rerun the later steps)
# Needs a running Docker daemon, docker-compose (v1) and openssl. Takes ~35 min when the image is
# not cached (2 cores); not part of scripts/test.sh. Exit status: 0 when every step passed.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
VERSION=$(cat "$ROOT/VERSION")
IMAGE=topovox:$VERSION
BUILD_DIR=$ROOT/build
OFFLINE_BASE=0
KEEP=0
IMAGE_ONLY=0
NO_BUILD=0
while [ $# -gt 0 ]; do
  case $1 in
    --offline-base) OFFLINE_BASE=1 ;;
    --build-dir) BUILD_DIR=$(cd "$2" && pwd); shift ;;
    --keep) KEEP=1 ;;
    --image-only) IMAGE_ONLY=1 ;;
    --no-build) NO_BUILD=1 ;;
    -h | --help) sed -n '2,16p' "$0"; exit 0 ;;
    *) echo "check.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
TOPOVOX=$BUILD_DIR/client/topovox
if [ "$IMAGE_ONLY" = 0 ] && [ ! -x "$TOPOVOX" ]; then
  echo "check.sh: $TOPOVOX not found: build first (./scripts/build.sh $BUILD_DIR)" >&2
  exit 2
fi

WORK=$(mktemp -d /tmp/topovox-check.XXXXXX)
# The servers (uid 10001) read the certificates; the load client's container writes outputs.
chmod 755 "$WORK"
mkdir -p "$WORK/logs" "$WORK/certs" "$WORK/data" "$WORK/out"
chmod 777 "$WORK/out"
PROJECT=topovox-check-$$
COMPOSE=(docker-compose -p "$PROJECT" -f "$ROOT/docker/compose.yaml" -f "$ROOT/docker/compose.tls.yaml")
export TOPOVOX_TLS_DIR=$WORK/certs
# Any free host port, on loopback only (the stack's other ports stay inside its network).
HOST_PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export TOPOVOX_HOST_PORT=127.0.0.1:$HOST_PORT
MODEL=bunny00.off
RESOLUTION=256
# A job of several seconds on the server (the per-voxel short rays of the embree engine), so that
# SIGTERM reaches it in flight and the drain (30 s) still covers it on a loaded machine.
DRAIN_JOB=(--resolution 1024 --rays short)

cleanup() {
  "${COMPOSE[@]}" down --volumes --remove-orphans --timeout 5 >"$WORK/logs/down.log" 2>&1 || true
  if [ "$KEEP" = 1 ]; then echo "check.sh: work directory kept: $WORK"; else rm -rf "$WORK"; fi
}
trap cleanup EXIT

# --- steps: each runs in a subshell with errexit (its output in $WORK/logs/NAME.log); results
# are collected for the summary. State between steps goes through files in $WORK.
RESULTS=()
FAILED=0
now() { date +%s.%N; }
run_step() {  # run_step NAME FUNCTION [ARGS...]
  local name=$1 start rc=0 note=""
  shift
  start=$(now)
  ("$@") >"$WORK/logs/$name.log" 2>&1 &
  wait $! || rc=$?
  local took
  took=$(awk -v a="$start" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }')
  [ -f "$WORK/note" ] && note=$(cat "$WORK/note") && rm -f "$WORK/note"
  if [ "$rc" = 0 ]; then
    RESULTS+=("$(printf 'PASS  %-28s %7s s  %s' "$name" "$took" "$note")")
  else
    FAILED=$((FAILED + 1))
    RESULTS+=("$(printf 'FAIL  %-28s %7s s  %s (exit %s; log below)' "$name" "$took" "$note" "$rc")")
    echo "--- $name failed (exit $rc), end of its log:" >&2
    tail -n 25 "$WORK/logs/$name.log" >&2
  fi
  echo "${RESULTS[-1]}"
  return 0
}
note() { echo "$*" >"$WORK/note"; }
summary() {
  echo
  echo "docker/check.sh summary: $IMAGE, $(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1-3 /proc/loadavg)"
  printf '%s\n' "${RESULTS[@]}"
  echo "${#RESULTS[@]} steps, $FAILED failed"
}
finish() {  # finish: prints the summary and exits non-zero when a step failed
  summary
  [ "$FAILED" = 0 ] && exit 0
  exit 1
}
must() {  # must: the later steps need this one; stop here if it failed
  if [ "$FAILED" != 0 ]; then finish; fi
}

# --- base images
mirror() {  # the Debian mirror apt uses on this host
  cat /etc/apt/sources.list /etc/apt/sources.list.d/*.sources /etc/apt/sources.list.d/*.list 2>/dev/null |
    awk '/^URIs:/ && $2 ~ /debian\/?$/ { print $2; exit } /^deb / && $2 ~ /debian\/?$/ { print $2; exit }'
}
make_base() {  # debootstrap minbase, the host's Debian apt sources, imported as both tags
  local url dir=$WORK/rootfs f
  url=$(mirror)
  [ -n "$url" ] || { echo "no Debian mirror in /etc/apt/sources.list*"; return 1; }
  command -v debootstrap >/dev/null || { echo "debootstrap is not installed"; return 1; }
  nice -n 5 debootstrap --variant=minbase bookworm "$dir" "$url"
  rm -f "$dir/etc/apt/sources.list"
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.sources /etc/apt/sources.list.d/*.list; do
    [ -f "$f" ] && grep -q "$url" "$f" && cp "$f" "$dir$f"
  done
  rm -rf "$dir"/var/cache/apt/archives/*.deb "$dir"/var/lib/apt/lists/*
  tar -C "$dir" -c . | docker import -c 'CMD ["bash"]' - debian:bookworm
  docker tag debian:bookworm debian:bookworm-slim
  rm -rf "$dir"
}
step_base() {
  local missing=()
  for t in debian:bookworm debian:bookworm-slim; do
    docker image inspect "$t" >/dev/null 2>&1 || missing+=("$t")
  done
  if [ ${#missing[@]} = 0 ]; then
    note "local debian:bookworm and debian:bookworm-slim"
  elif [ "$OFFLINE_BASE" = 1 ]; then
    make_base
    note "made with debootstrap from $(mirror)"
  else
    for t in "${missing[@]}"; do docker pull "$t"; done
    note "pulled ${missing[*]}"
  fi
}

# --- the image
renice_builds() {  # RUN steps are dockerd's processes, not the CLI's: lower their priority too
  while :; do
    for c in $(docker ps -q); do
      docker top "$c" -eo pid 2>/dev/null | tail -n +2 | xargs -r renice -n 5 -p >/dev/null 2>&1 || true
    done
    sleep 5
  done
}
step_build() {
  renice_builds &
  local watcher=$! rc=0
  DOCKER_BUILDKIT=0 nice -n 5 docker build -f "$ROOT/docker/Dockerfile" -t "$IMAGE" "$ROOT" || rc=$?
  kill "$watcher"
  [ "$rc" = 0 ]
  note "$IMAGE, $(docker image inspect -f '{{.Size}}' "$IMAGE" | awk '{ printf "%.0f MB", $1 / 1e6 }')"
}

# --- certificates: a CA and one server certificate for every name the clients check (EC P-256)
step_certs() {
  cd "$WORK/certs"
  local key=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
  openssl req -x509 "${key[@]}" -keyout ca.key -out ca.pem -days 2 -subj /CN=topovox-check-ca
  openssl req "${key[@]}" -keyout server.key -out server.csr -subj /CN=topovox-server
  echo "subjectAltName=DNS:topovox-server,DNS:server1,DNS:server2,DNS:server3,DNS:localhost,IP:127.0.0.1" >server.ext
  openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 \
    -out server.pem -extfile server.ext
  # A CA that signed nothing here: a client trusting only it must be refused.
  openssl req -x509 "${key[@]}" -keyout other-ca.key -out other-ca.pem -days 2 -subj /CN=other-ca
  rm -f ca.key other-ca.key server.csr
  chmod 644 ./*.pem server.key  # throwaway test key; the container user (10001) reads it
  note "EC P-256, SAN topovox-server, server1..3, localhost, 127.0.0.1"
}

# --- the stack
container() { "${COMPOSE[@]}" ps -q "$1"; }
step_up() {
  "${COMPOSE[@]}" up -d --no-build server1 server2 server3
  local deadline=$((SECONDS + 180)) s all
  while :; do
    all=1
    for s in server1 server2 server3; do
      [ "$(docker inspect -f '{{.State.Health.Status}}' "$(container "$s")")" = healthy ] || all=0
    done
    [ "$all" = 1 ] && break
    [ "$SECONDS" -lt "$deadline" ] || { "${COMPOSE[@]}" ps; "${COMPOSE[@]}" logs; return 1; }
    sleep 2
  done
  for s in server1 server2 server3; do
    docker logs "$(container "$s")" 2>&1 | grep -q "topovox-server: TLS, listening on" ||
      { echo "$s does not say it serves TLS:"; docker logs "$(container "$s")"; return 1; }
    docker inspect -f '{{range .NetworkSettings.Networks}}{{.IPAddress}}{{end}}' "$(container "$s")" \
      >"$WORK/$s.ip"
  done
  note "3 replicas healthy (TLS healthcheck), each says 'TLS, listening'"
}

# --- voxelizations, each compared byte for byte with the local in-process run
step_local() {
  tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$WORK/data" --strip-components=2 \
    "data/meshes/$MODEL"
  chmod 644 "$WORK/data/$MODEL"
  "$TOPOVOX" voxelize "$WORK/data/$MODEL" --resolution "$RESOLUTION" -o "$WORK/out/local.binvox" \
    -o "$WORK/out/local.ijk" --quiet
  "$TOPOVOX" voxelize "$WORK/data/$MODEL" "${DRAIN_JOB[@]}" -o "$WORK/out/local-big.binvox" --quiet
  note "$MODEL at $RESOLUTION and ${DRAIN_JOB[*]}, in process (the reference bytes)"
}
same_as_local() {  # same_as_local PREFIX: PREFIX.binvox and PREFIX.ijk equal local's
  cmp "$WORK/out/local.binvox" "$WORK/out/$1.binvox"
  cmp "$WORK/out/local.ijk" "$WORK/out/$1.ijk"
}
step_refused() {  # a TLS server refuses plaintext and clients that do not trust its CA
  local args=(voxelize "$WORK/data/$MODEL" --resolution 16 -o "$WORK/out/refused.binvox" --quiet
              --server "127.0.0.1:$HOST_PORT" --deadline 20)
  if "$TOPOVOX" "${args[@]}"; then echo "plaintext to the TLS server succeeded"; return 1; fi
  if "$TOPOVOX" "${args[@]}" --tls-ca "$WORK/certs/other-ca.pem"; then
    echo "a client trusting another CA was served"
    return 1
  fi
  note "plaintext and a client of another CA fail"
}
step_host() {
  "$TOPOVOX" voxelize "$WORK/data/$MODEL" --resolution "$RESOLUTION" -o "$WORK/out/host.binvox" \
    -o "$WORK/out/host.ijk" --quiet --server "127.0.0.1:$HOST_PORT" --tls-ca "$WORK/certs/ca.pem"
  same_as_local host
  note "topovox --server 127.0.0.1:$HOST_PORT --tls-ca: bytes equal local's"
}
step_host_shards() {  # the host reaches the replicas on their network addresses
  local list
  list=$(for s in server1 server2 server3; do printf '%s:50051,' "$(cat "$WORK/$s.ip")"; done)
  "$TOPOVOX" voxelize "$WORK/data/$MODEL" --resolution "$RESOLUTION" \
    -o "$WORK/out/shards.binvox" -o "$WORK/out/shards.ijk" --quiet --server "${list%,}" \
    --shards 3 --tls-ca "$WORK/certs/ca.pem" --tls-server-name topovox-server
  same_as_local shards
  note "--shards 3 over the 3 replicas' addresses: bytes equal local's"
}
step_container_shards() {  # the load client's container (the image's topovox), by service name
  "${COMPOSE[@]}" run --rm -T --no-deps -v "$WORK/data:/data:ro" -v "$WORK/out:/out" \
    --entrypoint topovox load voxelize "/data/$MODEL" --resolution "$RESOLUTION" \
    -o /out/container.binvox -o /out/container.ijk -o /out/container.vdb --quiet \
    --server server1:50051,server2:50051,server3:50051 --shards 3 \
    --tls-ca /etc/topovox/tls/ca.pem --tls-server-name topovox-server
  same_as_local container
  [ -s "$WORK/out/container.vdb" ]
  note "image's topovox, --shards 3 over server1..3: bytes equal local's (+ .vdb written)"
}
requests_logged() {  # requests_logged SERVICE: Voxelize lines in its log
  docker logs "$(container "$1")" 2>&1 | grep -c "rpc=Voxelize" || true
}
step_load() {  # 6 calls in flight: what one replica admits (max-jobs 2 + max-queued 4), so that
  # round_robin's spread cannot overfill one and every call must succeed
  local before=() s i=0
  for s in server1 server2 server3; do before+=("$(requests_logged "$s")"); done
  "${COMPOSE[@]}" run --rm -T --no-deps load --server server1:50051,server2:50051,server3:50051 \
    --tls-ca /etc/topovox/tls/ca.pem --tls-server-name topovox-server --concurrency 6 \
    --duration 10 --warmup 1 --resolution 64 --json --quiet >"$WORK/load.json"
  python3 - "$WORK/load.json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
print("calls", d["count"], "rps %.0f" % d["rps"], "errors", d["errorDistribution"])
sys.exit(0 if d["count"] > 0 and not d["errorDistribution"] else 1)
EOF
  local spread=""
  for s in server1 server2 server3; do
    local n=$(($(requests_logged "$s") - before[i]))
    i=$((i + 1))
    spread+="$s $n, "
    [ "$n" -gt 0 ] || { echo "$s served none of the load's calls"; return 1; }
  done
  note "$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print("%d calls, %.0f/s, no errors" % (d["count"], d["rps"]))' "$WORK/load.json"); calls logged (with warm-up): ${spread%, }"
}
cpu_ticks() {  # cpu_ticks PID: user + system clock ticks of a host process
  awk '{ print $14 + $15 }' "/proc/$1/stat"
}
step_drain() {  # SIGTERM (docker-compose stop) while a job runs: it completes, the server exits 0
  local c pid base log=$WORK/logs/drain-client.log
  c=$(container server1)
  pid=$(docker inspect -f '{{.State.Pid}}' "$c")
  base=$(cpu_ticks "$pid")
  "$TOPOVOX" voxelize "$WORK/data/$MODEL" "${DRAIN_JOB[@]}" -o "$WORK/out/drain.binvox" --quiet \
    --server "127.0.0.1:$HOST_PORT" --tls-ca "$WORK/certs/ca.pem" >"$log" 2>&1 &
  local client=$! tick
  tick=$(getconf CLK_TCK)
  # In flight: the server has spent a second of CPU since the call was sent (the engine at work).
  local deadline=$((SECONDS + 120))
  while [ $(($(cpu_ticks "$pid") - base)) -lt "$tick" ]; do
    kill -0 "$client" 2>/dev/null || { echo "the job ended before it was seen running"; cat "$log"; return 1; }
    [ "$SECONDS" -lt "$deadline" ] || { echo "the job never started"; return 1; }
    sleep 0.2
  done
  kill -0 "$client" 2>/dev/null || { echo "the job ended before the stop"; return 1; }
  # SIGTERM at once through the Docker CLI: docker-compose (v1, Python) took seconds to start on
  # a loaded machine (load ~20), and the job had ended before its SIGTERM arrived. compose stop
  # then waits for the exit within stop_grace_period (its second SIGTERM is ignored: the server
  # blocks the signal once it drains).
  docker kill --signal TERM "$c" >/dev/null
  "${COMPOSE[@]}" stop server1
  wait "$client" || { echo "the client failed during the drain:"; cat "$log"; return 1; }
  cmp "$WORK/out/local-big.binvox" "$WORK/out/drain.binvox"
  local code
  code=$(docker inspect -f '{{.State.ExitCode}}' "$c")
  docker logs "$c" 2>&1 | tail -n 3
  [ "$code" = 0 ] || { echo "server1 exited $code"; return 1; }
  docker logs "$c" 2>&1 | grep -q "drained, exiting" || { echo "server1 did not finish its drain"; return 1; }
  # The proof that the job was in flight: the server logged it (at its end) after SIGTERM.
  docker logs "$c" 2>&1 | awk '/: draining/ { d = 1 } d && /rpc=Voxelize/ && /status=OK/ { ok = 1 }
    END { exit !ok }' || { echo "the job did not finish after SIGTERM (not in flight?)"; return 1; }
  note "job (${DRAIN_JOB[*]}) finished during the drain, bytes equal local's; server1 exit 0"
}

if [ "$NO_BUILD" = 1 ]; then
  run_step "image (--no-build)" docker image inspect -f '{{.Id}}' "$IMAGE"
else
  run_step "base images" step_base
  must
  run_step "image build" step_build
fi
must
[ "$IMAGE_ONLY" = 1 ] && finish
run_step "certificates" step_certs
must
run_step "stack up, healthy" step_up
must
run_step "local reference run" step_local
must
run_step "TLS refusals" step_refused
run_step "host client, TLS" step_host
run_step "host client, 3 shards" step_host_shards
run_step "load container, 3 shards" step_container_shards
run_step "topovox-load, round_robin" step_load
run_step "stop with a job in flight" step_drain
finish
