#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan + UBSan) into build-fuzz/
# and runs each for SECONDS (default 600) on its seed corpus.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]     (targets default to all; a
#                                             target is e.g. depth_exr)
#   BUILD_DIR  build folder (build-fuzz/)     JOBS      build jobs (2)
#   PARALLEL   targets fuzzed at once (1)     FUZZ_ARGS extra libFuzzer flags
#   NO_BUILD=1 run the targets already built
#
# Seeds are read from fuzz/corpus/<target>/ and never written; inputs the
# fuzzer finds are kept in BUILD_DIR/corpus/<target>/. Crashes, leaks,
# timeouts and out-of-memory inputs go to fuzz/findings/<target>/, and each
# run's log to BUILD_DIR/logs/<target>.log. Fuzzers run under nice -n 19.
# Exits non-zero if any target had a finding. docs/reliability.md.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build-fuzz}"
jobs="${JOBS:-2}"
parallel="${PARALLEL:-1}"
seconds=600
if [[ $# -gt 0 && "$1" =~ ^[0-9]+$ ]]; then
  seconds="$1"
  shift
fi

all_targets=()
for f in "$root"/fuzz/*_fuzzer.cc; do
  t="$(basename "$f" _fuzzer.cc)"
  all_targets+=("$t")
done
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=("${all_targets[@]}")
for t in "${targets[@]}"; do
  [[ -f "$root/fuzz/${t}_fuzzer.cc" ]] || {
    echo "fuzz.sh: unknown target '$t' (one of: ${all_targets[*]})" >&2
    exit 2
  }
done

if [[ "${NO_BUILD:-0}" != 1 ]]; then
  launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # -O1 -g with assertions on (no NDEBUG): Eigen's and nlohmann's index
  # checks abort on out-of-range access.
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DHANDTRACK_FUZZ=ON \
    -DHANDTRACK_BUILD_TESTS=OFF -DHANDTRACK_BUILD_BENCHMARKS=OFF \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" "${launcher[@]}" >/dev/null
  nice -n 19 cmake --build "$build" -j"$jobs" \
    --target $(printf '%s_fuzzer ' "${targets[@]}")
fi

mkdir -p "$build/logs"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# Leaks wholly inside Debian's libraries (scripts/lsan.supp) are recorded in
# docs/reliability.md, not findings of ours.
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$root/scripts/lsan.supp:print_suppressions=0}"

run_target() {
  local t="$1" seeds="$root/fuzz/corpus/$1" corpus="$build/corpus/$1"
  local findings="$root/fuzz/findings/$1"
  mkdir -p "$corpus" "$findings" "$seeds"
  local start=$SECONDS
  # The HDF5 loaders read each file in a child process first
  # (util/hdf5_check.h); libFuzzer's malloc limit would count an allocation
  # there (HDF5 taking a damaged string length, 4 GB) as a finding of the
  # fuzzer's process, while the child's allocations are the check's to
  # judge. The RSS limit still holds for the fuzzer's process.
  local extra=""
  case "$t" in
    training_set | frame_source_h5 | reinit_model) extra="-malloc_limit_mb=16384" ;;
  esac
  # shellcheck disable=SC2086
  # -fork=1 -ignore_crashes=1: a finding is saved and fuzzing goes on, so
  # one run reports every finding of its time (a crash inside a Debian
  # library would otherwise end the run early).
  nice -n 19 "$build/bin/fuzz/${t}_fuzzer" -max_total_time="$seconds" \
    -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
    -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 \
    -print_funcs=0 \
    -artifact_prefix="$findings/" $extra ${FUZZ_ARGS:-} "$corpus" "$seeds" \
    >"$build/logs/$t.log" 2>&1 || true
  echo $((SECONDS - start)) >"$build/logs/$t.seconds"
  rmdir "$findings" 2>/dev/null || true
}

running=0
for t in "${targets[@]}"; do
  echo "fuzz.sh: $t for ${seconds} s"
  run_target "$t" &
  running=$((running + 1))
  if [[ $running -ge $parallel ]]; then
    wait -n || true
    running=$((running - 1))
  fi
done
wait

status=0
printf '\n%-22s %8s %12s %7s %7s %7s  %s\n' target seconds execs cov ft corpus findings
for t in "${targets[@]}"; do
  log="$build/logs/$t.log"
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1 || true)"
  secs="$(cat "$build/logs/$t.seconds" 2>/dev/null || true)"
  last="$(grep -E '^#[0-9]+' "$log" | tail -1 || true)"
  # -fork mode prints no final stats: its last status line counts.
  [[ -n "$execs" ]] || execs="$(sed -n 's/^#\([0-9]*\).*/\1/p' <<<"$last")"
  cov="$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")"
  ft="$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")"
  corp="$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<<"$last")"
  # Findings by kind, e.g. "2 crash 1 leak".
  found="$(ls "$root/fuzz/findings/$t" 2>/dev/null | sed 's/-.*//' | sort |
    uniq -c | awk '{printf "%s %s ", $1, $2}' || true)"
  [[ -z "$found" ]] || status=1
  printf '%-22s %8s %12s %7s %7s %7s  %s\n' "$t" "${secs:-?}" "${execs:-?}" \
    "${cov:-?}" "${ft:-?}" "${corp:-?}" "${found:-none}"
done
exit $status
