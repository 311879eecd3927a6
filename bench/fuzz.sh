#!/usr/bin/env bash
# Fuzzes the libFuzzer targets of tests/fuzz for a time budget each, saves every new crash,
# timeout or out-of-memory input with a readable name, and prints a Markdown table (also written
# to bench/results/fuzz.md): target, runs, exec/s, coverage, features, corpus size, findings.
#
# usage: bench/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (default 60 s, every target)
# knobs (environment): BUILD_DIR (build-fuzz: clang, TOPOVOX_FUZZ=ON), JOBS (build jobs, 2),
#   WORKERS (fuzzing processes per target, libFuzzer -fork, 2), TIMEOUT (seconds one input may
#   take, 5; a timeout is saved if its replay also takes REPLAY_TIMEOUT, 15), RSS_MB (2048; also
#   the largest single allocation), SAVE_DIR (where findings go, tests/fuzz/regressions; CTest
#   replays that folder, so point it at tests/fuzz/findings for findings not fixed yet),
#   MINIMIZE_SECONDS (shrinking each crash input, 20; 0: off), MERGE (1: add the inputs that
#   reach new coverage to the committed corpus, at most MERGE_MAX_FILES per target, 10; default
#   0), INTERNAL_IS_FINDING (1: Error(kInternal) counts as a finding too, see
#   tests/fuzz/fuzz_support.h), DETECT_LEAKS (1; 0 skips LeakSanitizer's scan after each input
#   that allocated more than it freed, which Assimp's own leak on bad files makes frequent: the
#   mesh targets ran 15 times as many inputs without it on a loaded machine).
set -euo pipefail
# shellcheck source=bench/common.sh
source "$(dirname "$0")/common.sh"
SECONDS_PER_TARGET=${1:-60}
shift || true
BUILD_DIR=${BUILD_DIR:-$ROOT/build-fuzz}
WORKERS=${WORKERS:-2}
TIMEOUT=${TIMEOUT:-5}
REPLAY_TIMEOUT=${REPLAY_TIMEOUT:-$((TIMEOUT * 3))}
RSS_MB=${RSS_MB:-2048}
SAVE_DIR=${SAVE_DIR:-$ROOT/tests/fuzz/regressions}
MINIMIZE_SECONDS=${MINIMIZE_SECONDS:-20}
MERGE=${MERGE:-0}
DETECT_LEAKS=${DETECT_LEAKS:-1}
MERGE_MAX_FILES=${MERGE_MAX_FILES:-10}
FUZZ_SRC=$ROOT/tests/fuzz
WORK=$BUILD_DIR/fuzz-work
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$FUZZ_SRC/lsan.supp}
export TOPOVOX_FUZZ_INTERNAL_IS_FINDING=${INTERNAL_IS_FINDING:-0}

# --- build -------------------------------------------------------------------------------------
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_COMPILER=clang++ -DTOPOVOX_FUZZ=ON -DTOPOVOX_BUILD_BENCH=OFF "${launcher[@]}" \
    >/dev/null
fi
cmake --build "$BUILD_DIR" -j "$JOBS" --target fuzz_targets >/dev/null

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for dir in "$FUZZ_SRC"/corpus/*/; do targets+=("$(basename "$dir")"); done
fi

# --- naming a finding --------------------------------------------------------------------------
# finding_name EXE INPUT KIND: KIND-<what the replay reports>-<sha1 prefix>, e.g.
# crash-heap-buffer-overflow-read_voxels.cpp-212-1f2e3d4c; nothing when the replay passes. A
# timeout is replayed with REPLAY_TIMEOUT (3 x TIMEOUT): on a machine loaded by other jobs an
# input of a few hundred milliseconds can miss TIMEOUT once, a hang misses any bound.
finding_name() {
  local exe=$1 input=$2 kind=$3 report what timeout=$TIMEOUT
  [ "$kind" = timeout ] && timeout=$REPLAY_TIMEOUT
  if report=$("$exe" -timeout="$timeout" -rss_limit_mb="$RSS_MB" "$input" 2>&1); then return; fi
  what=$(printf '%s\n' "$report" | awk '
    /topovox fuzz finding:/ { sub(/.*topovox fuzz finding: /, ""); print; exit }
    /^SUMMARY: / {
      sub(/^SUMMARY: [A-Za-z]+Sanitizer: /, "")
      n = split($0, w, " "); out = w[1]
      for (i = 2; i <= n; i++) if (w[i] ~ /:[0-9]+/) { sub(/^.*\//, "", w[i]); out = out " " w[i]; break }
      print out; exit
    }
    /ERROR: libFuzzer: / { sub(/.*ERROR: libFuzzer: /, ""); print; exit }')
  what=$(printf '%s' "$what" | tr -c 'A-Za-z0-9._\n' '-' | tr -s '-' | cut -c1-60 | sed 's/-$//')
  echo "$kind${what:+-$what}-$(sha1sum "$input" | cut -c1-8)"
}

# save_findings TARGET EXE: every artifact of the run, named, into SAVE_DIR/TARGET, shrunk if it
# is a crash; one per name (the same report at the same place is the same bug), so an artifact
# whose name is known already is neither shrunk nor saved. Prints how many are new.
save_findings() {
  local target=$1 exe=$2 artifact kind name new=0 small shrunk_name
  mkdir -p "$SAVE_DIR/$target"
  for artifact in "$WORK/$target/artifacts"/*; do
    [[ -f $artifact && $artifact != *.min ]] || continue
    kind=$(basename "$artifact" | cut -d- -f1)
    case $kind in crash | timeout | oom | leak) ;; *) continue ;; esac
    name=$(finding_name "$exe" "$artifact" "$kind")
    if [ -z "$name" ]; then
      echo "  $target: $(basename "$artifact") passes when replayed (load?); not saved" >&2
      continue
    fi
    local known=0 prefix=${name%-*}
    for old in "$SAVE_DIR/$target/$prefix"-*; do [ -e "$old" ] && known=1; done
    [ $known -eq 1 ] && continue
    small=$artifact
    if [ "$kind" = crash ] && [ "$MINIMIZE_SECONDS" -gt 0 ]; then
      "$exe" -minimize_crash=1 -max_total_time="$MINIMIZE_SECONDS" -timeout="$TIMEOUT" \
        -rss_limit_mb="$RSS_MB" -exact_artifact_path="$artifact.min" "$artifact" \
        >/dev/null 2>&1 || true
      # The shrunk input only if it still fails the same way.
      if [ -s "$artifact.min" ]; then
        shrunk_name=$(finding_name "$exe" "$artifact.min" "$kind")
        [ "${shrunk_name%-*}" = "$prefix" ] && small=$artifact.min name=$shrunk_name
      fi
    fi
    cp "$small" "$SAVE_DIR/$target/$name"
    new=$((new + 1))
  done
  echo "$new"
}

# merge_corpus TARGET EXE: the scratch corpus's inputs that reach new coverage, into the
# committed corpus (at most MERGE_MAX_FILES of them, smallest first).
merge_corpus() {
  local target=$1 exe=$2 merged=$WORK/$1/merged
  rm -rf "$merged" && mkdir -p "$merged"
  cp "$FUZZ_SRC/corpus/$target"/* "$merged"/
  "$exe" -merge=1 -timeout="$TIMEOUT" -rss_limit_mb="$RSS_MB" "$merged" "$WORK/$target/corpus" \
    >"$WORK/$target/merge.log" 2>&1 || true
  local added=0 file
  while read -r file; do
    [ -e "$FUZZ_SRC/corpus/$target/$(basename "$file")" ] && continue
    [ $added -ge "$MERGE_MAX_FILES" ] && break
    cp "$file" "$FUZZ_SRC/corpus/$target/merged-$(basename "$file" | cut -c1-12)"
    added=$((added + 1))
  done < <(find "$merged" -type f -printf '%s %p\n' | sort -n | cut -d' ' -f2-)
  echo "  $target: $added inputs merged into tests/fuzz/corpus/$target" >&2
}

# --- fuzzing -----------------------------------------------------------------------------------
rows=()
for target in "${targets[@]}"; do
  exe=$BUILD_DIR/tests/fuzz/fuzz_$target
  [ -x "$exe" ] || { echo "no fuzz target '$target' in $BUILD_DIR" >&2; exit 2; }
  dir=$WORK/$target
  rm -rf "$dir" && mkdir -p "$dir/corpus" "$dir/artifacts"
  # A scratch copy: libFuzzer adds to its first folder; the committed corpus stays as it is.
  cp "$FUZZ_SRC/corpus/$target"/* "$dir/corpus"/
  find "$FUZZ_SRC/regressions/$target" -type f ! -name '.*' -exec cp {} "$dir/corpus"/ \; 2>/dev/null || true
  dict=()
  [ -f "$FUZZ_SRC/dict/$target.dict" ] && dict=(-dict="$FUZZ_SRC/dict/$target.dict")
  echo "fuzzing $target for ${SECONDS_PER_TARGET} s on $WORKERS workers" >&2
  # -fork keeps fuzzing past a finding (-ignore_*), merging every worker's coverage.
  (cd "$dir" && "$exe" -fork="$WORKERS" -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
    -max_total_time="$SECONDS_PER_TARGET" -timeout="$TIMEOUT" -rss_limit_mb="$RSS_MB" \
    -detect_leaks="$DETECT_LEAKS" \
    -artifact_prefix="$dir/artifacts/" "${dict[@]}" corpus >"$dir/fuzz.log" 2>&1) || true
  # The last status line: "#RUNS: cov: C ft: F corp: N exec/s E oom/timeout/crash: a/b/c ...".
  stats=$(grep -E '^#[0-9]+: cov: ' "$dir/fuzz.log" | tail -1 || true)
  runs=$(sed -E 's/^#([0-9]+):.*/\1/' <<<"$stats")
  cov=$(sed -E 's/.* cov: ([0-9]+).*/\1/' <<<"$stats")
  ft=$(sed -E 's/.* ft: ([0-9]+).*/\1/' <<<"$stats")
  eps=$(sed -E 's/.* exec\/s ([0-9]+).*/\1/' <<<"$stats")
  corp=$(find "$dir/corpus" -type f | wc -l)
  artifacts=$(find "$dir/artifacts" -type f ! -name '*.min' | wc -l)
  new=$(save_findings "$target" "$exe")
  [ "$MERGE" = 1 ] && merge_corpus "$target" "$exe"
  rows+=("| $target | ${runs:-0} | ${eps:-0} | ${cov:-0} | ${ft:-0} | $corp | $artifacts ($new new) |")
done

{
  echo "libFuzzer, ${SECONDS_PER_TARGET} s per target on $WORKERS workers, $(date -u +%Y-%m-%d), load $(cut -d' ' -f1-3 /proc/loadavg)"
  echo
  echo "| target | runs | exec/s | cov | ft | corpus | findings |"
  echo "|---|---:|---:|---:|---:|---:|---|"
  printf '%s\n' "${rows[@]}"
  echo
  echo "findings: inputs that crashed, hung past ${TIMEOUT} s or went over ${RSS_MB} MiB (new: reproduced on replay and saved in ${SAVE_DIR#"$ROOT"/}/<target>/)"
} | tee "$BENCH/results/fuzz.md"
