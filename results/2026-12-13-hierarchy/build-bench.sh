#!/usr/bin/env bash
# criterion's build benchmark of the hierarchy (by magnitude, ε 0.5 / 0.25, 3, 4, 6, 8 contacts),
# into out/criterion-build.txt. Called by run.sh; runs alone from anywhere.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../.."
cargo bench -q -p grasp-solvers --bench hierarchy -- "hierarchy_build" \
  --warm-up-time 1 --measurement-time 3 --noplot 2>/dev/null \
  | grep -E "^hierarchy|time:" | paste - - | sed 's/  */ /g' > "$here/out/criterion-build.txt"
