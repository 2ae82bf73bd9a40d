#!/usr/bin/env bash
# Latency (sensor stamp -> cmd_vel) and CPU of the nodelet stack vs the vision nodelet
# alone, same run (test/bench/bench_latency.py): end to end through this bench's own rospy
# publisher/subscriber, and (a second pass per configuration with the nodelets' latency
# debug loggers on) the part spent in the nodelet manager. Run by run_bench.sh with the
# build dir; further arguments go to bench_latency.py (e.g. --no-manager-timing).
set -eo pipefail
BUILD="${1:?usage: bench_latency.sh BUILD_DIR [bench_latency.py options]}"
shift
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
export PATH="/usr/bin:$PATH"
export ROS_HOME="$BUILD/ros_home"
set +u; source "$BUILD/devel/setup.bash"; set -u
mkdir -p "$ROOT/results"
echo "== nodelet stack latency + CPU (30 Hz camera, 50 Hz localizer_status + odom), ${BENCH_LATENCY_S:-20} s per config and pass =="
/usr/bin/python3 "$ROOT/test/bench/bench_latency.py" "$BUILD" --duration "${BENCH_LATENCY_S:-20}" \
  --csv "$ROOT/results/bench_latency.csv" "$@"
