#!/usr/bin/env bash
# The hierarchy's query tables on transparent huge pages (solvers/src/pages.rs), from the
# repository root:
#   results/2026-12-17-pages/run.sh BEFORE_GRASPBENCH BEFORE_HUGE_PAGES [ROUNDS [FIRST]]
# (rounds FIRST..ROUNDS, FIRST defaulting to 1: more rounds can be added to out/ later)
# BEFORE_* are built at main 20c5843 (the branch's base), e.g.
#   mkdir /tmp/before && git archive 20c5843 | tar -x -C /tmp/before
#   cp solvers/examples/huge_pages.rs /tmp/before/solvers/examples/
#   (cd /tmp/before && cargo build --release -p grasp-workbench && cargo build --release -p grasp-solvers --example huge_pages)
# (copy both binaries elsewhere before building this commit if they share a target dir).
# Per round, per magnitude (normal-sum, normal-max) and tolerance (1e-2, 1e-6), alternating:
#   before  — the judged command (interleaved calls, socp in the list: cold caches), main;
#   after   — the same command on this commit;
#   glibc   — before with GLIBC_TUNABLES=glibc.malloc.hugetlb=1 (glibc madvises its mmap'd
#             chunks for THP): the upper bound the task compares with.
# Then per round the huge_pages example (build/load ms, memory_bytes, RSS and AnonHugePages of the
# twenty hierarchies held at once), before / after / glibc.
# All: 4 contacts, 20 grasps x 100 wrenches, seed 1; ratios are within one run.
set -euo pipefail
D=results/2026-12-17-pages
OUT=$D/out
mkdir -p "$OUT"
. results/provenance.sh
BEFORE=${1:?a graspbench built at 20c5843}
BEFORE_EX=${2:?the huge_pages example built at 20c5843}
ROUNDS=${3:-2}
FIRST=${4:-1}
provenance "$OUT/machine-r$FIRST.txt" "before: 20c5843 ($BEFORE, $BEFORE_EX)" \
  "thp: $(cat /sys/kernel/mm/transparent_hugepage/enabled)" \
  "thp defrag: $(cat /sys/kernel/mm/transparent_hugepage/defrag)"
# Two builds: `--example` with `-p grasp-workbench` would build only the example.
cargo build --release -p grasp-workbench
cargo build --release -p grasp-solvers --example huge_pages
GB=target/release/graspbench
EX=target/release/examples/huge_pages
COMMON=(bench --contacts 4 --grasps 20 --wrenches 100 --format json --solvers socp,ray-shooting,hierarchy)
for r in $(seq "$FIRST" "$ROUNDS"); do
  for m in normal-sum normal-max; do for t in 1e-2 1e-6; do
    "$BEFORE" "${COMMON[@]}" --magnitude $m --tolerance $t > "$OUT/before-$m-$t-r$r.json"
    $GB "${COMMON[@]}" --magnitude $m --tolerance $t > "$OUT/after-$m-$t-r$r.json"
    GLIBC_TUNABLES=glibc.malloc.hugetlb=1 "$BEFORE" "${COMMON[@]}" --magnitude $m --tolerance $t \
      > "$OUT/glibc-$m-$t-r$r.json"
  done; done
  "$BEFORE_EX" > "$OUT/memory-before-r$r.csv"
  $EX > "$OUT/memory-after-r$r.csv"
  GLIBC_TUNABLES=glibc.malloc.hugetlb=1 "$BEFORE_EX" > "$OUT/memory-glibc-r$r.csv"
done
bash $D/peak_rss.sh "$BEFORE" "$BEFORE_EX"
python3 $D/summarize.py > $D/tables.md
cat $D/tables.md
