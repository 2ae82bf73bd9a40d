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
for extra in "$ROOT"/scripts/bench_*.sh; do
  [ -x "$extra" ] && "$extra" "$BUILD"
done
exit 0
