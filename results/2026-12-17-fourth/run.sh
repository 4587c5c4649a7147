#!/usr/bin/env bash
# Issue 17's judged numbers at the end of the fourth 2026-12-17 session, from the repository root:
#   results/2026-12-17-fourth/run.sh BEFORE_GRASPBENCH [ROUNDS]
# BEFORE is graspbench built at 20c5843 (the fourth session's start), e.g.
#   git worktree add /tmp/before 20c5843 && (cd /tmp/before && cargo build --release -p grasp-workbench)
# Per round, per magnitude (normal-sum, normal-max) and tolerance (1e-2, 1e-6), alternating:
#   before  — the judged command (interleaved calls, socp in the list: cold caches);
#   after   — the same command on this commit;
#   blocked — after, `--order blocked` (each solver through a grasp's queries in turn: hot);
#   tail    — after, `--order blocked --repeat 3 --reference-every 0` (each call the fastest of 3:
#             the work's own latency tail without the machine's preemptions).
# All: 4 contacts, 20 grasps x 100 wrenches, seed 1; ratios are within one run.
set -euo pipefail
OUT=results/2026-12-17-fourth/out
mkdir -p "$OUT"
. results/provenance.sh
provenance "$OUT/machine.txt" "before: ${1:-none}"
cargo build --release --workspace
GB=target/release/graspbench
BEFORE=${1:?a graspbench built at 20c5843}
ROUNDS=${2:-2}
COMMON=(bench --contacts 4 --grasps 20 --wrenches 100 --format json)
for r in $(seq "$ROUNDS"); do for m in normal-sum normal-max; do for t in 1e-2 1e-6; do
  "$BEFORE" "${COMMON[@]}" --magnitude $m --tolerance $t \
    --solvers socp,ray-shooting,ray-shooting-paper,hierarchy > "$OUT/before-$m-$t-r$r.json"
  $GB "${COMMON[@]}" --magnitude $m --tolerance $t \
    --solvers socp,ray-shooting,ray-shooting-paper,hierarchy > "$OUT/after-$m-$t-r$r.json"
  $GB "${COMMON[@]}" --magnitude $m --tolerance $t --order blocked \
    --solvers socp,ray-shooting,ray-shooting-paper,hierarchy > "$OUT/blocked-$m-$t-r$r.json"
  $GB "${COMMON[@]}" --magnitude $m --tolerance $t --order blocked --repeat 3 --reference-every 0 \
    --solvers socp,ray-shooting,ray-shooting-paper,hierarchy > "$OUT/tail-$m-$t-r$r.json"
done; done; done
python3 results/2026-12-17-final/summarize.py results/2026-12-17-fourth > results/2026-12-17-fourth/tables.md
cat results/2026-12-17-fourth/tables.md
