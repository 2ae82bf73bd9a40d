#!/usr/bin/env bash
# Runs every test tier against a built tree: gtest + rostest (catkin run_tests), pytest.
# Prints one summary line "N passed, N failed" and exits non-zero on any failure.
set -eo pipefail
BUILD="${1:?usage: run_tests.sh BUILD_DIR}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
VENV="$ROOT/.venv"
export PATH="/usr/bin:$PATH"
export ROS_HOME="$BUILD/ros_home"
export CN_BAG_DIR="$BUILD/bags"
mkdir -p "$ROS_HOME" "$CN_BAG_DIR"
set +u
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
set -u
RESULTS="$BUILD/test_results"
rm -rf "$RESULTS"
mkdir -p "$RESULTS/composite_nav"

echo "[test] fixtures: generating test bags in $CN_BAG_DIR (cached)"
"$ROOT/scripts/make_test_bags.sh" "$CN_BAG_DIR"

echo "[test] gtest + rostest"
make --no-print-directory -C "$BUILD" -j1 run_tests >"$BUILD/run_tests.log" 2>&1 || true

echo "[test] pytest"
"$VENV/bin/python" -m pytest "$ROOT/test/python" -q -p no:cacheprovider \
  --junitxml="$RESULTS/composite_nav/pytest.xml" >"$BUILD/pytest.log" 2>&1 || true
tail -n 3 "$BUILD/pytest.log" | sed 's/^/[pytest] /'

# Every .test file must have produced its result (a crashed or skipped rostest is a failure).
ROSTEST_EXPECT=()
for t in "$ROOT"/test/rostest/*.test; do
  ROSTEST_EXPECT+=(--expect "rostest-test_rostest_$(basename "$t" .test).xml")
done
# The navigation-stack tier exists where the build found move_base + TEB (the plugin is built).
if [ -f "$BUILD/devel/lib/libcomposite_nav_local_planner.so" ] && grep -q "rostest_navstack" "$BUILD/Makefile" 2>/dev/null; then
  echo "[test] navigation-stack tier: on (move_base + TEB found)"
  for t in "$ROOT"/test/rostest_navstack/*.test; do
    ROSTEST_EXPECT+=(--expect "rostest-test_rostest_navstack_$(basename "$t" .test).xml")
  done
else
  echo "[test] navigation-stack tier: off (no move_base/TEB underlay; see README)"
fi

/usr/bin/python3 "$ROOT/scripts/test_summary.py" "$RESULTS" "${ROSTEST_EXPECT[@]}" \
  --expect gtest-test_vision --expect gtest-test_fusion --expect gtest-test_navigation \
  --expect gtest-test_localizer.xml --expect gtest-test_localizer_mrpt --expect gtest-test_localizer_faults --expect gtest-test_route --expect gtest-test_ros_glue \
  --expect gtest-test_plugin_adapter --expect pytest \
  --logs "$BUILD/run_tests.log" "$BUILD/pytest.log"
