#!/usr/bin/env bash
# Simulator renderer benchmark (run by make bench): the compiled kernel against the numpy
# reference in the same run, per scenario; also counts poses whose radiance differs (0).
set -eo pipefail
BUILD="${1:?usage: bench_render.sh BUILD_DIR}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
echo "== simulator renderer: numba kernel vs numpy reference, ms per 640x480 frame =="
"$ROOT/.venv/bin/python" "$ROOT/test/bench/bench_render.py" --frames "${BENCH_RENDER_FRAMES:-30}"
