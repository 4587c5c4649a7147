#!/bin/sh
# The final branch (Refine::Auto: the model below newton_below, pivots above; the centre optimum by
# Newton from the facet first) against BEFORE (see ab.sh), alternating, ROUNDS rounds, into out/final/.
set -e
cd "$(dirname "$0")/../.."
BEFORE=${BEFORE:-/tmp/graspbench-before}
AFTER=target/release/graspbench
R=results/2026-12-17-dualmodel/out/final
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
