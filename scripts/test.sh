#!/usr/bin/env bash
# Set-up, Release build and the whole test suite (unit + end-to-end).
#
#   scripts/test.sh [CTEST_ARGS...]              Release build in build/
#                                                (or $BUILD_DIR)
#   scripts/test.sh --sanitize [CTEST_ARGS...]   ASan + UBSan build
#                                                (RelWithDebInfo) in
#                                                build-asan/ (or $BUILD_DIR)
#
# --sanitize runs every test with halt_on_error and LeakSanitizer on; leaks
# inside Debian's libraries (Mesa / EGL / llvmpipe, ...) are suppressed by
# scripts/lsan.supp. docs/reliability.md.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ "${1:-}" == "--sanitize" ]]; then
  shift
  build="${BUILD_DIR:-$root/build-asan}"
  "$root/scripts/setup.sh"
  launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DHANDTRACK_SANITIZE=ON -DHANDTRACK_BUILD_BENCHMARKS=OFF "${launcher[@]}"
  cmake --build "$build" -j"${JOBS:-2}"
  export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:print_stacktrace=1:check_initialization_order=1"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
  export LSAN_OPTIONS="suppressions=$root/scripts/lsan.supp:print_suppressions=0"
  cd "$build"
  ctest --output-on-failure -j"${JOBS:-2}" "$@"
  exit
fi
build="${BUILD_DIR:-$root/build}"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
cd "$build"
ctest --output-on-failure -j"${JOBS:-2}" "$@"
