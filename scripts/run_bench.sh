#!/usr/bin/env bash
# Benchmarks (not tests): vision pipeline C++ vs a Python/OpenCV baseline measured in
# the same run; other components add their own below. Writes results/bench_*.csv.
set -eo pipefail
BUILD="${1:?usage: run_bench.sh BUILD_DIR}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
set +u; source "$BUILD/devel/setup.bash"; set -u
mkdir -p "$ROOT/results"
N="${BENCH_FRAMES:-500}"
echo "== vision pipeline, 640x480, single thread, $N frames =="
"$BUILD/devel/lib/composite_nav/bench_vision" "$N" >"$ROOT/results/bench_vision_cpp.csv"
"$ROOT/.venv/bin/python" "$ROOT/test/bench/bench_vision_py.py" "$N" >"$ROOT/results/bench_vision_py.csv"
/usr/bin/python3 - "$ROOT/results/bench_vision_cpp.csv" "$ROOT/results/bench_vision_py.csv" <<'PY'
import csv, sys
c = {r["stage"]: r for r in csv.DictReader(open(sys.argv[1]))}
p = {r["stage"]: r for r in csv.DictReader(open(sys.argv[2]))}
print(f"{'stage':22s} {'C++ median':>11s} {'C++ p99':>9s} {'Py median':>10s} {'Py p99':>8s} {'Py/C++':>7s}")
for k in c:
    cm, cp, pm, pp = (float(c[k]["median_ms"]), float(c[k]["p99_ms"]), float(p[k]["median_ms"]), float(p[k]["p99_ms"]))
    print(f"{k:22s} {cm:9.3f}ms {cp:7.3f}ms {pm:8.3f}ms {pp:6.3f}ms {pm / cm if cm > 0 else float('nan'):6.1f}x")
PY
# The speed levers against the full-resolution whole-ROI search, same run, same frames:
# synthetic renders and simulator frames (written once per build dir by sim_frames.py).
FRAMES="$BUILD/bench_frames"
if [ ! -f "$FRAMES/.done" ]; then
  "$ROOT/.venv/bin/python" "$ROOT/test/bench/sim_frames.py" "$FRAMES" --frames 120 >/dev/null
  touch "$FRAMES/.done"
fi
echo "== vision speed levers: levers_on (the defaults: decimation 2 + band 24 px) vs levers_off (full-resolution whole-ROI search) vs paper vs each lever alone, $N frames per set =="
"$BUILD/devel/lib/composite_nav/bench_vision" compare "$N" "$FRAMES/strong_light" "$FRAMES/waterlogged" \
  >"$ROOT/results/bench_vision_levers.csv"
/usr/bin/python3 - "$ROOT/results/bench_vision_levers.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print(f"{'set':13s} {'config':10s} {'median':>8s} {'p99':>8s} {'off/this':>8s} {'p99 off/this':>12s} {'tracked':>7s} {'full':>7s} "
      f"{'yaw RMSE':>9s} {'lat RMSE':>8s} {'R impr.':>7s}")
for r in rows:
    print(f"{r['set']:13s} {r['config']:10s} {float(r['median_ms']):6.3f}ms {float(r['p99_ms']):6.3f}ms "
          f"{float(r['median_ratio']):7.2f}x {float(r['p99_ratio']):11.2f}x {int(r['tracked']):4d}/{int(r['frames'])} {int(r['full_searches']):4d}/{int(r['frames'])} "
          f"{float(r['yaw_rmse_deg']):7.3f}deg {float(r['lateral_rmse_cm']):6.2f}cm {float(r['mean_rel_improved']):7.3f}")
PY
for extra in "$ROOT"/scripts/bench_*.sh; do
  [ -x "$extra" ] && "$extra" "$BUILD"
done
exit 0
