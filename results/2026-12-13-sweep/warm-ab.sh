#!/usr/bin/env bash
# Before/after warm starts reused the previous solve's inverse (commit c1793d3): the trajectory
# bench at step 1e-4 (4 contacts, 20 grasps × 100 steps, normal-sum, tolerance 1e-6), three
# alternating rounds of the commit before (8976a0d) and the current tree, as JSON summaries in
# out/warm-inverse-ab/{before,after}-roundR.json. Run from anywhere.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../.."
cd "$root"
cargo build --release -q -p grasp-workbench
after="$root/target/release/graspbench"
before_tree="$(mktemp -d)/before"
git worktree add -q --detach "$before_tree" 8976a0d
trap 'git -C "$root" worktree remove --force "$before_tree"' EXIT
(cd "$before_tree" && cargo build --release -q -p grasp-workbench)
before="$before_tree/target/release/graspbench"
out="$here/out/warm-inverse-ab"
mkdir -p "$out"
for round in 1 2 3; do
  for which in before after; do
    bin=${!which}
    "$bin" bench --contacts 4 --grasps 20 --wrenches 100 --magnitude normal-sum \
      --solvers socp,ray-shooting --tolerance 1e-6 --trajectory 0.0001 --format json \
      > "$out/$which-round$round.json"
  done
done
echo "written to $out"
