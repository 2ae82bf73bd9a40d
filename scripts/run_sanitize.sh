#!/usr/bin/env bash
# The sanitizer job: every gtest (core, ROS glue, plugin adapter) and the nodelets built with
# -fsanitize=address,undefined in their own build tree; the gtests run, then one rostest
# (faults_localizer: malformed and absurd input, odometry jumps, a clock jump) with the nodelet
# manager under the sanitizer runtime. Any report fails the job.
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
# One rostest with the sanitized nodelets: the manager binary is Debian's (not instrumented),
# so the ASan runtime is preloaded into it alone (the Python nodes stay as they are). A report
# (in a file under log_path, or on the manager's stderr, where UBSan writes when preloaded this
# way) fails the job even if the test itself passed. Checked by planting a heap overflow in
# LocalizerNodelet::onInit: UBSan reported it and the job failed.
echo "[sanitize] building the nodelets and messages"
make --no-print-directory -C "$BUILD" -j"${JOBS:-2}" composite_nav_nodelets composite_nav_generate_messages \
  composite_nav_gencfg >>"$BUILD/build.log" 2>&1 || {
  grep -E -A6 "error|Error" "$BUILD/build.log" | head -60; echo "sanitizer build failed: see $BUILD/build.log"; exit 1; }
export CN_BAG_DIR="${CN_BAG_DIR:-$ROOT/build/bags}"
"$ROOT/scripts/make_test_bags.sh" "$CN_BAG_DIR" >/dev/null
export ROS_HOME="$BUILD/ros_home"
REPORTS="$BUILD/sanitizer_reports"
rm -rf "$REPORTS" "$ROS_HOME/test_results"; mkdir -p "$REPORTS" "$ROS_HOME"
LIBASAN="$(gcc -print-file-name=libasan.so)"
prefix="env LD_PRELOAD=$LIBASAN ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:log_path=$REPORTS/asan UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:log_path=$REPORTS/ubsan"
rc=0
(
  set +u
  # shellcheck disable=SC1091
  source "$BUILD/devel/setup.bash"
  unset ASAN_OPTIONS UBSAN_OPTIONS  # only the manager runs instrumented code
  rostest --results-filename faults_localizer_sanitized.xml composite_nav faults_localizer.test \
    manager_prefix:="$prefix" time_limit:=180
) >"$BUILD/rostest_faults_localizer.log" 2>&1 || rc=$?
# rostest writes its own result and the checker's (rosunit-*.xml): both must exist and be clean.
xmls=("$ROS_HOME"/test_results/composite_nav/*faults_localizer*.xml)
if [ $rc -eq 0 ] && [ ${#xmls[@]} -ge 2 ] && [ -f "${xmls[0]}" ] && ! grep -qE '<(failure|error)' "${xmls[@]}" &&
  [ -z "$(ls -A "$REPORTS")" ] && ! grep -qE "runtime error|ERROR: AddressSanitizer" "$BUILD/rostest_faults_localizer.log"; then
  passed=$((passed + 1)); echo "[sanitize] rostest faults_localizer (sanitized manager): passed, clean"
else
  failed=$((failed + 1))
  echo "[sanitize] rostest faults_localizer (sanitized manager): FAILED (rc $rc, log $BUILD/rostest_faults_localizer.log)"
  cat "$REPORTS"/* "$BUILD/rostest_faults_localizer.log" 2>/dev/null | grep -E "runtime error|ERROR: AddressSanitizer|SUMMARY: " | head -10
  grep -E "FAIL|AssertionError|Error" "$BUILD/rostest_faults_localizer.log" | head -10
fi
echo "sanitize: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
