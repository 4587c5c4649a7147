#!/bin/sh
# Regenerates results/2026-12-17-speed (issue 17 items 1-2): `graspbench bench` before/after in
# alternating rounds, and callgrind instruction counts of the queries alone (repeatable under load).
# usage: run.sh [BEFORE_GRASPBENCH] [AFTER_GRASPBENCH] [BEFORE_PROFILE] [AFTER_PROFILE] [ROUNDS]
# The *_PROFILE binaries are solvers/examples/hierarchy_profile built from main and from this branch.
set -e
here=$(cd "$(dirname "$0")" && pwd)
before=${1:-/tmp/graspbench-before}
after=${2:-$here/../../target/release/graspbench}
pbefore=${3:-/tmp/hprof-before}
pafter=${4:-$here/../../target/release/examples/hierarchy_profile}
rounds=${5:-2}
out=$here/out
mkdir -p "$out"
for r in $(seq "$rounds"); do
  for mag in normal-sum normal-max; do
    for tol in 1e-2 1e-6; do
      for v in before after; do
        if [ $v = before ]; then bin=$before; else bin=$after; fi
        "$bin" bench --contacts 4 --grasps 20 --wrenches 100 --solvers socp,ray-shooting,hierarchy \
          --tolerance $tol --magnitude $mag > "$out/bench-$mag-$tol-$v-r$r.txt" 2>&1
      done
    done
  done
done
: > "$out/callgrind.txt"
for v in before after; do
  if [ $v = before ]; then bin=$pbefore; else bin=$pafter; fi
  "$here/callgrind.sh" "$bin" $v /tmp/speed-callgrind \
    normal-sum:1e-6:only normal-sum:1e-6:rs-only normal-sum:1e-2:only normal-sum:1e-2:rs-only \
    normal-max:1e-6:only normal-max:1e-6:rs-only normal-max:1e-2:only normal-max:1e-2:rs-only \
    >> "$out/callgrind.txt"
done
# In-process medians (the hierarchy's build at native speed, so the same structure before/after):
for r in 1 2; do for v in before after; do
  if [ $v = before ]; then bin=$pbefore; else bin=$pafter; fi
  echo "== $v normal-sum 1e-6"; "$bin" normal-sum 1e-6 - hot | sed -n 3,6p
done; done > "$out/profile-hot-normal-sum-1e-6.txt"
# The refinement's choice at 1e-2 (Newton first from the facet forced by NEWTON_BELOW=1):
for mag in normal-sum normal-max; do
  NEWTON_BELOW=1 "$here/callgrind.sh" "$pafter" after-newton-below-1 /tmp/speed-callgrind \
    $mag:1e-2:only >> "$out/callgrind.txt"
done
