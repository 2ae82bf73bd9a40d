#!/usr/bin/env bash
# Latency (sensor stamp -> cmd_vel) and CPU of the nodelet stack vs the vision nodelet
# alone, same run (test/bench/bench_latency.py). Run by run_bench.sh with the build dir.
set -eo pipefail
BUILD="${1:?usage: bench_latency.sh BUILD_DIR}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
export PATH="/usr/bin:$PATH"
export ROS_HOME="$BUILD/ros_home"
set +u; source "$BUILD/devel/setup.bash"; set -u
mkdir -p "$ROOT/results"
echo "== nodelet stack latency + CPU (30 Hz camera, 50 Hz laser_yaw + odom), ${BENCH_LATENCY_S:-20} s per config =="
/usr/bin/python3 "$ROOT/test/bench/bench_latency.py" "$BUILD" --duration "${BENCH_LATENCY_S:-20}" \
  --csv "$ROOT/results/bench_latency.csv"
