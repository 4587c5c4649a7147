#!/bin/sh
# Alternating before/after rounds of graspbench bench (socp interleaved). BEFORE is a graspbench
# whose Refine::Auto is the session start's rule (Newton from the facet for the sum magnitudes below
# newton_below, pivots otherwise, no dual model), built from this tree with `choose` edited so;
# AFTER is target/release/graspbench.
set -e
cd "$(dirname "$0")/../.."
BEFORE=${BEFORE:-/tmp/graspbench-before}
AFTER=target/release/graspbench
R=results/2026-12-17-dualmodel/out
mkdir -p $R
for round in $(seq 1 "${ROUNDS:-2}"); do
  for mag in normal-sum normal-max; do
    for tol in 1e-2 1e-6; do
      for which in before after; do
        bin=$AFTER; [ $which = before ] && bin=$BEFORE
        $bin bench --contacts 4 --grasps 20 --wrenches 100 --magnitude $mag --tolerance $tol \
          --solvers socp,ray-shooting,hierarchy > $R/ab-$mag-$tol-$which-round$round.txt 2>&1
      done
    done
  done
done
