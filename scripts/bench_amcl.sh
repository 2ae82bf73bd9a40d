#!/usr/bin/env bash
# The package's localizer nodelet against ROS amcl on the scenario bags, same run
# (test/bench/bench_amcl.py: lock-step replay, process CPU per scan, RMSE against the ground
# truth, ratios package / amcl; settings and what they mean: doc/LOCALIZER.md, "Against amcl").
# Run by run_bench.sh with the build dir. amcl comes from the navigation-stack prefix
# (NAVSTACK, default /opt/navstack, see README "Inside move_base"); without it this bench
# says so and is skipped. Bags: CN_BAG_DIR, else generated into BUILD/bags.
# BENCH_AMCL_SEEDS (3): runs per bag and configuration. Further arguments go to bench_amcl.py
# (e.g. --offset=0,0,0: prior centred on the ground truth instead of 0.2 / -0.15 m / 0.05 rad off).
set -eo pipefail
BUILD="${1:?usage: bench_amcl.sh BUILD_DIR [bench_amcl.py options]}"
shift
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
NAVSTACK="${NAVSTACK:-/opt/navstack}"
export PATH="/usr/bin:$PATH"
export ROS_HOME="$BUILD/ros_home"
echo "== localizer vs amcl: scenario bags, lock-step replay, CPU per scan + accuracy =="
if [ ! -f "$NAVSTACK/setup.bash" ] || ! (set +u; source "$NAVSTACK/setup.bash" >/dev/null 2>&1; rospack find amcl >/dev/null 2>&1); then
  echo "amcl not found under NAVSTACK=$NAVSTACK: skipped"
  exit 0
fi
set +u; source "$BUILD/devel/setup.bash"; set -u
BAGS="${CN_BAG_DIR:-$BUILD/bags}"
mkdir -p "$ROOT/results"
args=()
for sc in nominal strong_light waterlogged mixed_house; do
  [ -f "$BAGS/scenario_$sc.bag" ] || bash "$ROOT/scripts/make_test_bags.sh" "$BAGS"
  args+=(--bag "$BAGS/scenario_$sc.bag")
done
/usr/bin/python3 "$ROOT/test/bench/bench_amcl.py" "$BUILD" "${args[@]}" --navstack "$NAVSTACK" \
  --seeds "${BENCH_AMCL_SEEDS:-3}" --package "defaults=" --package "aisle=$ROOT/config/localizer_aisle.yaml" \
  --csv "$ROOT/results/bench_amcl.csv" "$@"
