#!/bin/sh
# Regenerates results/2026-12-17-dualmodel/out/: the refinement paths in-process (hot and with the
# SOCP between queries, profile.sh), and graspbench bench (socp interleaved) with the default
# refinement (Refine::Auto) at both normal magnitudes x 1e-2 / 1e-6, ROUNDS rounds.
set -e
cd "$(dirname "$0")/../.."
cargo build --release -p grasp-workbench
cargo build --release -p grasp-solvers --example hierarchy_profile
R=results/2026-12-17-dualmodel
mkdir -p $R/out
if [ "${PROFILE:-1}" = 1 ]; then
  $R/profile.sh hot 1
  $R/profile.sh cold 1
fi
for round in $(seq 1 "${ROUNDS:-2}"); do
  for mag in normal-sum normal-max; do
    for tol in 1e-2 1e-6; do
      target/release/graspbench bench --contacts 4 --grasps 20 --wrenches 100 \
        --magnitude $mag --tolerance $tol --solvers socp,ray-shooting,hierarchy \
        > $R/out/bench-$mag-$tol-round$round.txt 2>&1
    done
  done
done
