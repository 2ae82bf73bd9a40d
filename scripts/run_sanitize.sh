#!/usr/bin/env bash
# The sanitizer job: every gtest (core, ROS glue, plugin adapter) built with
# -fsanitize=address,undefined in its own build tree and run; any report fails the job.
# Prints "N passed, N failed" like run_tests.sh and exits non-zero on any failure.
set -eo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:?usage: run_sanitize.sh BUILD_DIR}"
export PATH="/usr/bin:$PATH"
SAN="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -O1 -g"
mkdir -p "$BUILD"
if [ ! -f "$BUILD/Makefile" ]; then
  (cd "$BUILD" && cmake "$ROOT" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCATKIN_DEVEL_PREFIX="$BUILD/devel" \
    -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 -DCATKIN_ENABLE_TESTING=ON \
    -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
    -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >"$BUILD/cmake.log" 2>&1) || { cat "$BUILD/cmake.log"; exit 1; }
fi
echo "[sanitize] building the gtests with $SAN"
make --no-print-directory -C "$BUILD" -j"${JOBS:-2}" tests >"$BUILD/build.log" 2>&1 || {
  grep -E -A6 "error|Error" "$BUILD/build.log" | head -60; echo "sanitizer build failed: see $BUILD/build.log"; exit 1; }
# Leak checking stays off: ROS and MRPT keep singletons alive at exit by design.
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=0:halt_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
passed=0; failed=0
for t in "$BUILD"/devel/lib/composite_nav/test_*; do
  name="$(basename "$t")"
  case "$name" in *.py) continue ;; esac  # devel-space wrappers of the package's scripts
  [ -x "$t" ] || continue
  if "$t" --gtest_brief=1 >"$BUILD/$name.log" 2>&1 && ! grep -qE "runtime error|ERROR: AddressSanitizer" "$BUILD/$name.log"; then
    n=$(grep -oE "^\[  PASSED  \] [0-9]+" "$BUILD/$name.log" | grep -oE "[0-9]+$" || echo 0)
    passed=$((passed + n)); echo "[sanitize] $name: $n passed, clean"
  else
    failed=$((failed + 1)); echo "[sanitize] $name: FAILED (log $BUILD/$name.log):"
    grep -E "runtime error|ERROR: AddressSanitizer|FAILED|Failure" "$BUILD/$name.log" | head -10
  fi
done
echo "sanitize: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
