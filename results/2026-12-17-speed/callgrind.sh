#!/bin/sh
# Instruction counts of the online queries alone (callgrind, collection toggled on
# PreparedGrasp::solve_into), 20 grasps x 100 wrenches, hot (no reference between queries).
# usage: callgrind.sh BINARY LABEL OUTDIR [configs...]; a config is magnitude:tolerance:mode,
# mode `only` (hierarchy) or `rs-only` (cold ray shooting).
bin=$1; label=$2; out=$3; shift 3
mkdir -p "$out"
for cfg in "$@"; do
  mag=${cfg%%:*}; rest=${cfg#*:}; tol=${rest%%:*}; mode=${rest#*:}
  f="$out/$label-$mag-$tol-$mode"
  valgrind --tool=callgrind --callgrind-out-file="$f.cg" "--toggle-collect=*PreparedGrasp>::solve_into" \
    "$bin" "$mag" "$tol" - "$mode" > "$f.log" 2>&1
  ir=$(grep -o 'Collected : [0-9]*' "$f.log" | grep -o '[0-9]*')
  it=$(grep -o 'mean iterations [0-9.]*' "$f.log" | grep -o '[0-9.]*$')
  echo "$label $mag $tol $mode instructions/query $((ir / 2000)) mean-iterations $it"
done
