#!/usr/bin/env bash
# Peak resident set (VmHWM, /usr/bin/time %M) of whole processes, before / after / glibc, one run
# each: the huge_pages example per magnitude (builds, saves and loads the benchmark's twenty
# hierarchies, holding the twenty loaded ones at once) and the judged bench command at 1e-6.
#   results/2026-12-17-pages/peak_rss.sh BEFORE_GRASPBENCH BEFORE_HUGE_PAGES  (from the root)
set -euo pipefail
OUT=results/2026-12-17-pages/out/peak-rss.csv
BEFORE=${1:?}; BEFORE_EX=${2:?}
GB=target/release/graspbench; EX=target/release/examples/huge_pages
echo "what,magnitude,variant,peak_rss_mib,wall_s" > "$OUT"
peak() { # what magnitude variant command...
  local what=$1 m=$2 v=$3; shift 3
  /usr/bin/time -f "%M %e" -o /tmp/peak.$$ "$@" > /dev/null
  read -r kb s < /tmp/peak.$$
  echo "$what,$m,$v,$(awk -v k="$kb" 'BEGIN{printf "%.1f", k/1024}'),$s" >> "$OUT"
}
for m in normal-sum normal-max; do
  peak example $m before "$BEFORE_EX" $m
  peak example $m after $EX $m
  peak example $m glibc env GLIBC_TUNABLES=glibc.malloc.hugetlb=1 "$BEFORE_EX" $m
  B=(bench --contacts 4 --grasps 20 --wrenches 100 --format json --solvers socp,ray-shooting,hierarchy --magnitude $m --tolerance 1e-6)
  peak bench $m before "$BEFORE" "${B[@]}"
  peak bench $m after $GB "${B[@]}"
  peak bench $m glibc env GLIBC_TUNABLES=glibc.malloc.hugetlb=1 "$BEFORE" "${B[@]}"
done
rm -f /tmp/peak.$$
cat "$OUT"
