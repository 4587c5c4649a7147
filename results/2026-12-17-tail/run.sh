#!/usr/bin/env bash
# Issue 17's 1e-6 tail (branch `tail`), from the repository root:
#   results/2026-12-17-tail/run.sh BEFORE_GRASPBENCH [ROUNDS]
# BEFORE is graspbench built at main 20c5843 (copied before this branch was built).
# 1. The diagnosis: examples/newton_tail at normal-sum and normal-max, 1e-6 (the benchmark's draw:
#    4 contacts, seed 1, 20 grasps x 100 wrenches) -> out/newton_tail-*.txt: every refined
#    query's Newton-first start polished with main's budget and with this branch's, the failure
#    kinds, the roles against the exact answer's, two controls, the fallback's cost, the nearest
#    kink, and hot in-process timings (fastest of 3) of ray shooting and the hierarchy.
# 2. The judged command, before and after alternating, ROUNDS rounds, per magnitude and tolerance:
#      judged — `graspbench bench ... --solvers socp,ray-shooting,hierarchy` (interleaved);
#      hot    — the same with `--order blocked --repeat 3 --reference-every 0`.
set -euo pipefail
HERE=results/2026-12-17-tail
OUT=$HERE/out
mkdir -p "$OUT"
BEFORE=${1:?a graspbench built at main 20c5843}
ROUNDS=${2:-2}
. results/provenance.sh
provenance "$OUT/machine.txt" "before: $BEFORE"
cargo build --release -p grasp-workbench
cargo build --release -p grasp-solvers --example newton_tail
for m in normal-sum normal-max; do
  target/release/examples/newton_tail $m 1e-6 > "$OUT/newton_tail-$m-1e-6.txt"
done
GB=target/release/graspbench
COMMON=(bench --contacts 4 --grasps 20 --wrenches 100 --format json --solvers socp,ray-shooting,hierarchy)
for r in $(seq "$ROUNDS"); do for m in normal-sum normal-max; do for t in 1e-2 1e-6; do
  "$BEFORE" "${COMMON[@]}" --magnitude $m --tolerance $t > "$OUT/judged-before-$m-$t-r$r.json"
  $GB "${COMMON[@]}" --magnitude $m --tolerance $t > "$OUT/judged-after-$m-$t-r$r.json"
  "$BEFORE" "${COMMON[@]}" --magnitude $m --tolerance $t --order blocked --repeat 3 --reference-every 0 \
    > "$OUT/hot-before-$m-$t-r$r.json"
  $GB "${COMMON[@]}" --magnitude $m --tolerance $t --order blocked --repeat 3 --reference-every 0 \
    > "$OUT/hot-after-$m-$t-r$r.json"
done; done; done
python3 $HERE/summarize.py > $HERE/tables.md
cat $HERE/tables.md
