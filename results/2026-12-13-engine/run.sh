#!/usr/bin/env bash
# The engine issue's measurements: cold ray shooting against the SOCP at tolerance 1e-6, before
# the engine was made a reusable seam (commit 04b7af4) and now, alternating two rounds of each so
# that drifts of the shared machine hit both alike. Run from anywhere:
#   results/2026-12-13-engine/run.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=../provenance.sh
source "$here/../provenance.sh"
root="$here/../.."
cd "$root"
cargo build --release -q -p grasp-workbench
after="$root/target/release/graspbench"
before_tree="$(mktemp -d)/before"
git worktree add -q --detach "$before_tree" 04b7af4
trap 'git -C "$root" worktree remove --force "$before_tree"' EXIT
(cd "$before_tree" && cargo build --release -q -p grasp-workbench)
before="$before_tree/target/release/graspbench"
out="$here/out"
mkdir -p "$out"
provenance "$out/machine.txt" "before: 04b7af4"
args=(--contacts 4 --grasps 20 --wrenches 100 --solvers socp,ray-shooting --tolerance 1e-6)
for round in 1 2; do
  for which in before after; do
    bin=${!which}
    for mag in normal-sum normal-max; do
      f="$out/$which-$mag-round$round.txt"
      echo "\$ graspbench bench ${args[*]} --magnitude $mag   # $which" > "$f"
      "$bin" bench "${args[@]}" --magnitude "$mag" >> "$f"
    done
  done
done
# References that would lead a reader outside the repository (expected: none).
git grep -nE '(^|[^/])method\.md|crates\.md|\.\./shared' -- . ':!docs/method.md' ':!Cargo.lock' \
  ':!results/2026-12-13-engine/run.sh' | grep -v 'docs/method\.md' > "$out/outside-references.txt" || true
echo "written to $out"
