#!/bin/bash
# Regenerates results/2026-12-17-build (issue 17, task `build`): what a hierarchy retains per leaf,
# the build's heap peak and time before/after (1 and 2 rayon threads), and the default ε chosen
# from query speed (in-process hot, and `graspbench bench` with the SOCP interleaved).
# Run from the repository root. "before" is main at b2eb9d5 with this commit's
# solvers/examples/build_memory.rs (the --breakdown mode), built in a temporary worktree.
set -euo pipefail
out=results/2026-12-17-build

cargo build --release -p grasp-solvers --example build_memory --example hierarchy_profile
cargo build --release -p grasp-workbench
cp target/release/examples/build_memory /tmp/bm_after
cp target/release/examples/hierarchy_profile /tmp/hp_after
cp target/release/graspbench /tmp/gb_after
if [ ! -x /tmp/bm_before ]; then
  git worktree add --detach /tmp/build-before b2eb9d5
  cp solvers/examples/build_memory.rs /tmp/build-before/solvers/examples/
  (cd /tmp/build-before && CARGO_TARGET_DIR=/tmp/target-before \
     cargo build --release -p grasp-solvers --example build_memory)
  cp /tmp/target-before/release/examples/build_memory /tmp/bm_before
fi

# 1. Per grasp of the benchmark's draw (seed 1, 20 × 4 contacts, normal-sum): leaves, facets
#    created, retained bytes per leaf, heap peak, build time; before, after on 1 thread, after on
#    2 threads, alternating, three rounds.
: > $out/breakdown.csv
for r in 1 2 3; do
  for v in before after1 after2; do
    case $v in before) b=/tmp/bm_before; t=1;; after1) b=/tmp/bm_after; t=1;; after2) b=/tmp/bm_after; t=2;; esac
    RAYON_NUM_THREADS=$t $b --breakdown normal-sum 0.1,0.03 | tail -n +2 | sed "s/^/$v,$r,/" >> $out/breakdown.csv
  done
done
# CPU time of one round on one thread (less sensitive to other load than the wall time).
: > $out/cpu_1thread.txt
for r in 1 2 3; do
  for v in before after; do
    echo "== $v round $r" >> $out/cpu_1thread.txt
    RAYON_NUM_THREADS=1 perf stat -x, -e task-clock /tmp/bm_$v --breakdown normal-sum 0.1,0.03 \
      2>> $out/cpu_1thread.txt > /dev/null || true
  done
done
python3 $out/summarize.py $out/breakdown.csv > $out/breakdown_summary.txt

# 2. Heap peak against the memory budget (the example's default mode: 3 sphere grasps, budgets
#    4/16/64 MiB, all four magnitudes).
/tmp/bm_after > $out/peak_after.csv

# 3. In-process, hot caches: RS and hierarchy medians by ε (hierarchy_profile MAG TOL EPS hot).
: > $out/eps_sweep_hot.txt
for spec in "normal-sum 0.1" "normal-sum 0.05" "normal-sum 0.03" "normal-sum 0.02" "normal-sum 0.015" "normal-max 0.25" "normal-max 0.15"; do
  set -- $spec
  for tol in 1e-2 1e-6; do
    echo "== $1 $tol eps $2" >> $out/eps_sweep_hot.txt
    /tmp/hp_after $1 $tol $2 hot 2>&1 | grep -E "^(build max|normal|ray-shooting|hierarchy )" >> $out/eps_sweep_hot.txt
  done
done

# 4. The benchmark (SOCP interleaved), by ε and at the defaults, two rounds.
: > $out/bench.txt
for rep in 1 2; do
  for mag in normal-sum normal-max; do
    case $mag in normal-sum) epss="0.1 0.05 0.03 0.02";; normal-max) epss="0.25 0.15";; esac
    for tol in 1e-2 1e-6; do
      for eps in $epss; do
        echo "== round $rep $mag tol $tol eps $eps" >> $out/bench.txt
        /tmp/gb_after bench --contacts 4 --grasps 20 --wrenches 100 --magnitude $mag --tolerance $tol \
          --solvers socp,ray-shooting,hierarchy --epsilon $eps 2>&1 | grep -E "^(solver|socp|ray-shooting|hierarchy) " >> $out/bench.txt
      done
    done
  done
done
