#!/usr/bin/env bash
# The main job (README: `make demo`): the paper's Table I in closed loop on the
# simulator, plus the vision pipeline's overlay sequence.
set -eo pipefail
BUILD="${1:?usage: run_demo.sh BUILD_DIR}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
set +u; source "$BUILD/devel/setup.bash"; set -u
cd "$ROOT"
"$ROOT/.venv/bin/python" -m composite_nav.nav.vision_demo --out "$ROOT/results/vision_demo" | tail -n 4
"$ROOT/.venv/bin/python" -m composite_nav.nav.table1 --out "$ROOT/results"
