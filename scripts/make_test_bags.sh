#!/usr/bin/env bash
# Generates the bags the rostests replay (never committed); cached by name in $1.
set -eo pipefail
OUT="${1:?usage: make_test_bags.sh OUT_DIR}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
PY="$ROOT/.venv/bin/python"
mkdir -p "$OUT"
[ -f "$OUT/vision.bag" ] || "$PY" "$ROOT/test/rostest/make_vision_bag.py" "$OUT/vision.bag"
[ -f "$OUT/localizer_nominal.bag" ] || "$PY" "$ROOT/scripts/make_bag.py" --scenario nominal --seed 3 --duration 20 --no-raw --malformed --out "$OUT/localizer_nominal.bag"
