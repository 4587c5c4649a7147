#!/usr/bin/env bash
# Issue 17, item 1 (ray shooting's pivots): instruction and mispredicted-branch counts of cold ray
# shooting per query (callgrind, repeatable), in-process wall-clock A/B, and the benchmark's
# socp/ray-shooting ratio, before and after. From the repository root:
#   results/2026-12-17-pivots/run.sh BEFORE_RS_PROFILE BEFORE_GRASPBENCH
# the two binaries built at the branch's base (b2eb9d5) with this branch's example copied in, in
# a target directory of their own, e.g.
#   git worktree add --detach /tmp/before b2eb9d5
#   cp solvers/examples/rs_profile.rs /tmp/before/solvers/examples/
#   (cd /tmp/before && CARGO_TARGET_DIR=/tmp/before/target cargo build --release \
#      -p grasp-solvers --example rs_profile && CARGO_TARGET_DIR=/tmp/before/target \
#      cargo build --release -p grasp-workbench)
#   run.sh /tmp/before/target/release/examples/rs_profile /tmp/before/target/release/graspbench
# (not this repository's target directory: cargo names a path package's artifacts by its path
# relative to the workspace, so two checkouts sharing one target directory overwrite each other's
# and each may take the other's as fresh). The example only calls the public API, so it builds
# against either version.
set -euo pipefail
OUT=results/2026-12-17-pivots/out
mkdir -p "$OUT"
cp "${1:?rs_profile built at the base}" "$OUT/rs_profile.before"
cp "${2:?graspbench built at the base}" "$OUT/graspbench.before"
cargo build --release -p grasp-solvers --example rs_profile
cargo build --release -p grasp-workbench
cp target/release/examples/rs_profile "$OUT/rs_profile.after"
cp target/release/graspbench "$OUT/graspbench.after"
cmp -s "$OUT/rs_profile.before" "$OUT/rs_profile.after" && { echo "before = after: not rebuilt"; exit 1; }
SETTINGS="normal-sum:1e-2 normal-sum:1e-6 normal-max:1e-2 normal-max:1e-6"
# 1. callgrind: instructions (Ir) and simulated mispredicted conditional branches (Bcm) of the
#    2000 queries (20 grasps x 100 wrenches, 4 contacts, the bench's draw), per query.
{
  echo "| setting | version | iterations/query | Ir/query | Bcm/query |"
  echo "|---|---|---|---|---|"
  for s in $SETTINGS; do m=${s%%:*}; t=${s##*:}; for v in before after; do
    valgrind --tool=callgrind --branch-sim=yes --callgrind-out-file="$OUT/cg.$v.$m.$t" \
      --toggle-collect='*rs_profile*queries*' "$OUT/rs_profile.$v" "$m" "$t" 1 > "$OUT/cg.$v.$m.$t.txt" 2>&1
    ir=$(grep -oP 'Collected : \K[0-9]+' "$OUT/cg.$v.$m.$t.txt")
    bcm=$(grep -oP 'Collected : [0-9]+ [0-9]+ \K[0-9]+' "$OUT/cg.$v.$m.$t.txt")
    it=$(grep -oP 'iterations \K[0-9.]+' "$OUT/cg.$v.$m.$t.txt")
    echo "| $m $t | $v | $it | $((ir / 2000)) | $((bcm / 2000)) |"
  done; done
} > "$OUT/callgrind.md"
# 2. In-process wall-clock, hot caches, before/after alternating, 4 rounds of 20 repetitions:
#    the median of the rounds' medians and the smallest time, µs a query.
for r in 1 2 3 4; do for s in $SETTINGS; do m=${s%%:*}; t=${s##*:}; for v in before after; do
  echo "$v $("$OUT/rs_profile.$v" "$m" "$t" 20)"
done; done; done > "$OUT/inprocess.txt"
# 3. The benchmark (socp interleaved), before/after alternating, twice each: socp/ray-shooting.
for r in 1 2; do for s in $SETTINGS; do m=${s%%:*}; t=${s##*:}; for v in before after; do
  "$OUT/graspbench.$v" bench --contacts 4 --grasps 20 --wrenches 100 --magnitude "$m" \
    --tolerance "$t" --solvers socp,ray-shooting > "$OUT/bench.$v.$m.$t.r$r.txt"
done; done; done
python3 results/2026-12-17-pivots/summarize.py "$OUT" > results/2026-12-17-pivots/tables.md
cat results/2026-12-17-pivots/tables.md
