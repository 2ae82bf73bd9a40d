#!/usr/bin/env bash
# The main job on bundled/generated data (README: `make demo`).
set -eo pipefail
BUILD="${1:?usage: run_demo.sh BUILD_DIR}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
set +u; source "$BUILD/devel/setup.bash"; set -u
cd "$ROOT"
"$ROOT/.venv/bin/python" -m composite_nav.nav.vision_demo --out "$ROOT/results/vision_demo"
