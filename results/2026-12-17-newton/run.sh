#!/usr/bin/env bash
# Newton polish before/after (issue 17). `run.sh bench [ROUNDS]`: the judged command, main's
# graspbench ($MAIN, default /tmp/graspbench-newton-main) and this branch's alternating, per
# round and setting; medians into out/bench.tsv. `run.sh cg`: callgrind instructions inside
# `newton::polish` (hierarchy_profile normal-sum 1e-6 rs-only: 2000 ray-shooting queries + the builds' axis shots), for
# $CG_BEFORE and $CG_AFTER (hierarchy_profile binaries built at main and at this branch).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out="$here/out"; mkdir -p "$out"
MAIN=${MAIN:-/tmp/graspbench-newton-main}
NEW=${NEW:-$root/target/release/graspbench}
case "${1:-bench}" in
bench)
  rounds=${2:-2}
  [ -f "$out/bench.tsv" ] || printf 'round\tbuild\tmagnitude\ttolerance\tload1\tsocp_us\trs_us\th_us\tsocp/rs\trs/h\tsocp/h\th_p99.9_us\n' > "$out/bench.tsv"
  for r in $(seq 1 "$rounds"); do
    for setting in "normal-sum 1e-6" "normal-max 1e-6" "normal-sum 1e-2" "normal-max 1e-2"; do
      set -- $setting
      for build in main newton; do
        bin=$MAIN; [ $build = newton ] && bin=$NEW
        load=$(cut -d' ' -f1 /proc/loadavg)
        "$bin" bench --contacts 4 --grasps 20 --wrenches 100 --magnitude "$1" --tolerance "$2" \
          --solvers socp,ray-shooting,hierarchy > "$out/bench-$r-$build-$1-$2.txt"
        awk -v r="$r" -v b=$build -v m="$1" -v t="$2" -v l="$load" '
          $1=="socp"{s=$2} $1=="ray-shooting"{rs=$2} $1=="hierarchy"{h=$2; hp=$5}
          END{printf "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%.1f\t%.2f\t%.1f\t%s\n", r,b,m,t,l,s,rs,h,s/rs,rs/h,s/h,hp}' \
          "$out/bench-$r-$build-$1-$2.txt" >> "$out/bench.tsv"
      done
    done
  done
  column -t "$out/bench.tsv" ;;
cg)
  for build in before after; do
    bin=${CG_BEFORE:-/tmp/newton-cg/hp-before}; [ $build = after ] && bin=${CG_AFTER:-$root/target/release/examples/hierarchy_profile}
    for m in normal-sum; do  # normal-max: its build polishes ~16G instructions under valgrind (13 min)
      valgrind --tool=callgrind --dump-instr=no --callgrind-out-file="$out/cg-$build-$m.out" \
        '--toggle-collect=*newton*polish*' "$bin" "$m" 1e-6 - rs-only > /dev/null 2> "$out/cg-$build-$m.err"
      callgrind_annotate --inclusive=yes "$out/cg-$build-$m.out" 2>/dev/null \
        | grep -E "PROGRAM TOTALS|newton::newton_step \[|add_wrench_curvature_packed \[|curvature_form \[|newton::polish \(|try_polish" \
        > "$out/cg-$build-$m.txt" || true
      echo "== $build $m"; cat "$out/cg-$build-$m.txt"
    done
  done ;;
esac
