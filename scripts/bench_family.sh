#!/usr/bin/env bash
# Closed-loop benchmark on the generated house family (run by make bench; doc/HOUSE_FAMILY.md):
# fusion / vision_only / laser_only in FAMILY_HOUSES generated houses x the kinds dry,
# strong_light, wet, dim, mixed, on 2 processes. Writes results/family/{family_runs,
# family_kinds,family_houses}.csv and family.md. About 20-30 min on 2 cores with 4 houses.
set -eo pipefail
BUILD="${1:?usage: bench_family.sh BUILD_DIR}"
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
set +u; source "$BUILD/devel/setup.bash"; set -u
echo "== closed loop on the generated house family (${FAMILY_HOUSES:-4} houses x 5 kinds x 3 modes) =="
"$ROOT/.venv/bin/python" -m composite_nav.nav.family --houses "${FAMILY_HOUSES:-4}" --jobs 2 \
  --out "$ROOT/results/family" ${FAMILY_ARGS:-}
