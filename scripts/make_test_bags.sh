#!/usr/bin/env bash
# Generates the bags the rostests replay (never committed); cached by name in $1.
set -eo pipefail
OUT="${1:?usage: make_test_bags.sh OUT_DIR}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
PY="$ROOT/.venv/bin/python"
mkdir -p "$OUT"
[ -f "$OUT/vision.bag" ] || "$PY" "$ROOT/test/rostest/make_vision_bag.py" "$OUT/vision.bag"
[ -f "$OUT/localizer_nominal.bag" ] || "$PY" "$ROOT/scripts/make_bag.py" --scenario nominal --seed 3 --duration 20 --no-raw --malformed --out "$OUT/localizer_nominal.bag"
# Scenario replay tier (test/rostest/scenario_*.test): 12 s, 10 Hz raw images, seed 5.
for sc in nominal strong_light waterlogged mixed_house; do
  [ -f "$OUT/scenario_$sc.bag" ] || "$PY" "$ROOT/scripts/make_bag.py" --scenario "$sc" --seed 5 --duration 12 --camera-rate 10 --out "$OUT/scenario_$sc.bag"
done
