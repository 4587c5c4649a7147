#!/bin/sh
# In-process profile of the three refinement paths (hierarchy_profile: 20 grasps x 100 wrenches,
# 4 contacts, seed 1), hot (MODE=hot) or with the SOCP between queries (MODE=cold, the default of
# the example), for both normal magnitudes at 1e-2 and 1e-6.
# Usage: profile.sh MODE ROUND  (writes out/profile-MODE-ROUND.txt)
set -e
cd "$(dirname "$0")/../.."
MODE=${1:-hot}; ROUND=${2:-1}
OUT=results/2026-12-17-dualmodel/out/profile-$MODE-$ROUND.txt
mkdir -p results/2026-12-17-dualmodel/out
: > "$OUT"
arg=""; [ "$MODE" = hot ] && arg=hot
for mag in normal-sum normal-max; do
  for tol in 1e-2 1e-6; do
    for refine in pivots newton-facet newton-model; do
      echo "== $mag $tol $refine $MODE" >> "$OUT"
      REFINE=$refine target/release/examples/hierarchy_profile $mag $tol - $arg 2>&1 | tail -9 >> "$OUT"
    done
  done
done
