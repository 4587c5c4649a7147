#!/usr/bin/env bash
# The judged numbers of issues 17 and 18 after the merges, on a quiet machine, from the repository
# root:  results/2026-12-17-judged/run.sh [BEFORE_GRASPBENCH] [ROUNDS]
# BEFORE is a graspbench built at 1a65de6 (the session's start), e.g.
#   git worktree add /tmp/before 1a65de6 && (cd /tmp/before && cargo build --release -p grasp-workbench)
# 1. Issue 17: bench, 4 contacts, 20 grasps x 100 wrenches, both normal magnitudes, 1e-2 and 1e-6,
#    before/after alternating; after also runs ray-shooting-paper. Ratios are within one run.
# 2. Issue 18: the hierarchy on force-closure (sphere) and non-force-closure families in one
#    session, same settings.
set -euo pipefail
OUT=results/2026-12-17-judged/out
mkdir -p "$OUT"
cargo build --release -p grasp-workbench
GB=target/release/graspbench
BEFORE=${1:-}
ROUNDS=${2:-1}
for r in $(seq "$ROUNDS"); do for m in normal-sum normal-max; do for t in 1e-2 1e-6; do
  if [ -n "$BEFORE" ]; then
    "$BEFORE" bench --contacts 4 --grasps 20 --wrenches 100 --magnitude $m --tolerance $t \
      --solvers socp,ray-shooting,hierarchy --format json > "$OUT/before-$m-$t-r$r.json"
  fi
  $GB bench --contacts 4 --grasps 20 --wrenches 100 --magnitude $m --tolerance $t \
    --solvers socp,ray-shooting,ray-shooting-paper,hierarchy --format json > "$OUT/after-$m-$t-r$r.json"
done; done; done
for shape in sphere pressed-from-above held-from-below planar; do for m in normal-sum normal-max; do
  $GB bench --contacts 4 --grasps 10 --wrenches 100 --magnitude $m --tolerance 1e-6 --shape $shape \
    --solvers socp,ray-shooting,hierarchy --format json > "$OUT/family-$shape-$m.json"
done; done
python3 results/2026-12-17-judged/summarize.py > results/2026-12-17-judged/tables.md
cat results/2026-12-17-judged/tables.md
