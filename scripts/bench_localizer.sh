#!/usr/bin/env bash
# Localizer benchmark (run by make bench): CPU per update vs particles / beams, and the
# accuracy it buys, on a synthetic 30 m aisle; ratios vs fixed 1000 particles / 60 beams.
set -eo pipefail
BUILD="${1:?usage: bench_localizer.sh BUILD_DIR}"
echo "== localizer: CPU per filter update (2 seeds) =="
"$BUILD/devel/lib/composite_nav/bench_localizer" 2
