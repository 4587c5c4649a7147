#!/usr/bin/env bash
# Before/after the hierarchy speed work (the merge of branch `speed`): the issue's speed-target
# bench, `socp,ray-shooting,hierarchy` at 1e-2 and 1e-6 on `normal-sum` and `normal-max`
# (4 contacts, 20 grasps × 100 wrenches, default ε), for the commit before the merge (1cbfc4d) and
# the current one, in two alternating rounds. Writes out/speed-ab/{before,after}-MAG-TOL-ROUND.txt.
# Run from anywhere: results/2026-12-13-hierarchy/ab.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../.."
cd "$root"
cargo build --release -q -p grasp-workbench
after="$root/target/release/graspbench"
before_tree="$(mktemp -d)/before"
git worktree add -q --detach "$before_tree" 1cbfc4d
trap 'git -C "$root" worktree remove --force "$before_tree"' EXIT
(cd "$before_tree" && cargo build --release -q -p grasp-workbench)
before="$before_tree/target/release/graspbench"
out="$here/out/speed-ab"
mkdir -p "$out"
for round in 1 2; do
  for which in before after; do
    bin=${!which}
    for mag in normal-sum normal-max; do
      for tol in 1e-2 1e-6; do
        "$bin" bench --contacts 4 --grasps 20 --wrenches 100 --magnitude "$mag" \
          --solvers socp,ray-shooting,hierarchy --tolerance "$tol" > "$out/$which-$mag-$tol-$round.txt"
      done
    done
  done
done
echo "written to $out"
