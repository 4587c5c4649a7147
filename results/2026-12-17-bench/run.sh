#!/usr/bin/env bash
# Issue 17 §3-5 measurements (see README.md here). From the repository root:
#   results/2026-12-17-bench/run.sh            # everything
#   BEFORE=/path/to/old/graspbench results/2026-12-17-bench/run.sh   # also the harness before/after
# BEFORE is a graspbench built from the parent of the harness change (commit 1a65de6), e.g.
#   git worktree add /tmp/before 1a65de6 && (cd /tmp/before && cargo build --release -p grasp-workbench)
set -euo pipefail
OUT=results/2026-12-17-bench/out
mkdir -p "$OUT"
cargo build --release -p grasp-workbench -p grasp-solvers --example bench_penalty
GB=target/release/graspbench

# 1. Where the hierarchy's benchmark penalty comes from: one prepared hierarchy and cold ray
#    shooting timed under different surroundings of each call, in-process.
: > "$OUT/penalty.txt"
for m in normal-sum normal-max; do for t in 1e-2 1e-6; do
  target/release/examples/bench_penalty $m $t 10 200 >> "$OUT/penalty.txt"
done; done

# 2. The harness before/after (reference between timed calls vs before the timed loop),
#    alternating rounds, same queries.
if [ -n "${BEFORE:-}" ]; then
  for round in 1 2; do for m in normal-sum normal-max; do for t in 1e-2 1e-6; do
    for which in before after; do
      bin=$GB; [ $which = before ] && bin=$BEFORE
      $bin bench --contacts 4 --grasps 10 --wrenches 100 --magnitude $m --tolerance $t \
        --solvers socp,ray-shooting,hierarchy --format json > "$OUT/harness-$which-$m-$t-r$round.json"
    done
  done; done; done
fi

# 3. The latency tail and the paper-era baseline: 100,000 queries (50 grasps x 2,000), the
#    reference on every 100th query.
for m in normal-sum normal-max; do for t in 1e-2 1e-6; do
  $GB bench --contacts 4 --grasps 50 --wrenches 2000 --magnitude $m --tolerance $t \
    --solvers ray-shooting,hierarchy,ray-shooting-paper --reference-every 100 --format json \
    > "$OUT/tail-$m-$t.json"
done; done
