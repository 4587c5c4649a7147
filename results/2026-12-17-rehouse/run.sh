#!/usr/bin/env bash
# Issue 15 (the re-housing, behaviour unchanged): the code before it (01f9590) against the current
# main, on the same queries.
#  1. `graspbench bench --solvers socp,ray-shooting,hierarchy` (4 contacts, 20 grasps × 100
#     wrenches) on normal-sum and normal-max at 1e-2 and 1e-6, two alternating rounds
#     before/after: out/bench/{before,after}-MAG-TOL-ROUND.json and summary.md (time ratios).
#  2. `graspbench reproduce --quick` with each binary: rows compared field by field with the
#     timing columns left out (out/reproduce-diff.txt).
# BEFORE=path/to/graspbench skips building the old commit in a temporary worktree.
# Run from anywhere: results/2026-12-17-rehouse/run.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"
source results/provenance.sh
cargo build --release -q -p grasp-workbench
after="$root/target/release/graspbench"
before="${BEFORE:-}"
if [ -z "$before" ]; then
  tree="$(mktemp -d)/before"
  git worktree add -q --detach "$tree" 01f9590
  trap 'git -C "$root" worktree remove --force "$tree"' EXIT
  (cd "$tree" && cargo build --release -q -p grasp-workbench)
  before="$tree/target/release/graspbench"
fi
out="$here/out"
mkdir -p "$out/bench"
provenance "$out/machine.txt" "before: 01f9590" "after: $(git rev-parse HEAD)"
for round in 1 2; do
  for which in before after; do
    bin=${!which}
    for mag in normal-sum normal-max; do
      for tol in 1e-2 1e-6; do
        "$bin" bench --contacts 4 --grasps 20 --wrenches 100 --magnitude "$mag" \
          --solvers socp,ray-shooting,hierarchy --tolerance "$tol" --format json \
          > "$out/bench/$which-$mag-$tol-$round.json"
      done
    done
  done
done
python3 "$here/summarize.py" "$out/bench" > "$out/bench/summary.md"
cat "$out/bench/summary.md"

# reproduce --quick from each binary (each writes under its own folder), rows compared.
rm -rf "$out/tmp" && mkdir -p "$out/tmp"
"$before" reproduce --quick --out "$out/tmp/before" > /dev/null
"$after" reproduce --quick --out "$out/tmp/after" > /dev/null
python3 "$here/compare_rows.py" "$out/tmp/before/results/reproduce-quick" \
  "$out/tmp/after/results/reproduce-quick" > "$out/reproduce-diff.txt" || true
python3 "$here/sigma_diff.py" "$out/tmp/before/results/reproduce-quick" \
  "$out/tmp/after/results/reproduce-quick" >> "$out/reproduce-diff.txt"
rm -rf "$out/tmp"
cat "$out/reproduce-diff.txt"
