#!/bin/sh
# Regenerates results/2026-12-17-locate (issue 17, the hierarchy's locate + certify layout).
# usage: run.sh BEFORE_DIR AFTER_DIR [ROUNDS]
# Each *_DIR holds graspbench, examples/locate_profile and examples/bench_penalty
# (binaries `graspbench`, `locate_profile`, `bench_penalty`) built from main (b2eb9d5) and from
# this branch. Before/after alternate in every round; ratios are read within one run.
set -e
here=$(cd "$(dirname "$0")" && pwd)
before=${1:?before dir}
after=${2:?after dir}
rounds=${3:-3}
out=$here/out
mkdir -p "$out"
# graspbench bench, the judged comparison (socp interleaved: the hierarchy's tables go cold).
for r in $(seq "$rounds"); do
  for mag in normal-sum normal-max; do
    for tol in 1e-2 1e-6; do
      for v in before after; do
        if [ $v = before ]; then d=$before; else d=$after; fi
        "$d/graspbench" bench --contacts 4 --grasps 20 --wrenches 100 --magnitude $mag \
          --tolerance $tol --solvers socp,ray-shooting,hierarchy > "$out/bench-$mag-$tol-$v-r$r.txt" 2>&1
      done
    done
  done
done
# locate + certify alone, hot and cold (the reference SOCP and ray shooting at 1e-10 between queries).
: > "$out/locate_profile.txt"
for r in $(seq "$rounds"); do
  for mag in normal-sum normal-max; do
    for mode in hot cold; do
      for v in before after; do
        if [ $v = before ]; then d=$before; else d=$after; fi
        echo "$v r$r $("$d/locate_profile" $mag $mode)" >> "$out/locate_profile.txt"
      done
    done
  done
done
# callgrind: instructions, simulated L1 (32 KiB) and L2 (512 KiB, as LL) misses of locate and
# certify, with the references between queries (cold) and without (hot): normal-sum 4 grasps x 100
# wrenches, normal-max 1 grasp x 200 (its 24k-facet builds are slow under valgrind).
: > "$out/callgrind.txt"
for v in before after; do
  if [ $v = before ]; then d=$before; else d=$after; fi
  for mag in normal-sum normal-max; do
    if [ $mag = normal-sum ]; then size="4 100"; else size="1 200"; fi
    for mode in cg-hot cg-cold; do
      f=/tmp/locate-cg-$v-$mag-$mode
      valgrind --tool=callgrind --cache-sim=yes --D1=32768,8,64 --LL=524288,8,64 \
        --callgrind-out-file=$f.cg "--toggle-collect=*Hierarchy>::locate" \
        "--toggle-collect=*Hierarchy>::certify" "$d/locate_profile" $mag $mode $size > $f.log 2>&1
      echo "== $v $mag $mode (grasps x wrenches: $size)" >> "$out/callgrind.txt"
      callgrind_annotate --inclusive=yes --show=Ir,I1mr,D1mr,D1mw,DLmr $f.cg 2>/dev/null | grep -E "Events recorded|PROGRAM TOTALS|Hierarchy>::(locate|certify) \[" >> "$out/callgrind.txt"
    done
  done
done

# bench_penalty: the hierarchy and ray shooting under each surrounding of a timed call (hot, the
# SOCP before each, the benchmark's references, the benchmark's rotation), 10 grasps x 200.
: > "$out/bench_penalty.txt"
for r in $(seq "$rounds"); do
  for mag in normal-sum normal-max; do
    for tol in 1e-2 1e-6; do
      for v in before after; do
        if [ $v = before ]; then d=$before; else d=$after; fi
        echo "== $v r$r" >> "$out/bench_penalty.txt"
        "$d/bench_penalty" $mag $tol >> "$out/bench_penalty.txt" 2>&1
      done
    done
  done
done
python3 "$here/summarize.py" "$out" > "$here/summary.txt"
