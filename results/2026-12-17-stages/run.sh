#!/usr/bin/env bash
# Regenerates results/2026-12-17-stages: where each solver's time goes, stage by stage, on the
# judged draw (examples/stages.rs; README.md says what each number is).
#   run.sh [all|time|bench|cg|tables]   (default all; rounds FIRST=1 … ROUNDS=2, CG_GRASPS=5, CG_WRENCHES=40)
# time:  examples/stages cold and hot, every magnitude × tolerance, ROUNDS rounds, each run
#        started when the 1-minute load is below 2.5 (or after WAIT=120 s of waiting); the load
#        is written at the top of each output.
# bench: the judged command once per setting and round (graspbench at this tree).
# cg:    callgrind with the cache simulator (cg.sh) on CG_GRASPS × CG_WRENCHES of the draw, cold and
#        hot, hierarchy and ray shooting apart; LL = the L2 (512 KiB), and for the cold runs also
#        LL = the L3 (16 MiB).
# tables: summarize.py over out/ into tables.md.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=$here/out
mkdir -p "$out"
what=${1:-all}
ROUNDS=${ROUNDS:-2}
CG_GRASPS=${CG_GRASPS:-5}
CG_WRENCHES=${CG_WRENCHES:-40}
cd "$root"
cargo build --release -p grasp-solvers --example stages
[ -x target/release/graspbench ] || cargo build --release -p graspbench
bin=$root/target/release/examples/stages
settings="normal-sum:1e-2 normal-sum:1e-6 normal-max:1e-2 normal-max:1e-6"

quiet() {
  for _ in $(seq "${WAIT:-120}"); do
    awk '{exit !($1 < 2.5)}' /proc/loadavg && break
    sleep 1
  done
  cut -d' ' -f1-3 /proc/loadavg
}

if [ "$what" = all ] || [ "$what" = time ]; then
  for r in $(seq "${FIRST:-1}" "$ROUNDS"); do
    for s in $settings; do
      mag=${s%:*}; tol=${s#*:}
      for mode in cold hot; do
        f=$out/time-$mag-$tol-$mode-r$r
        load=$(quiet)
        { echo "load $load at $(date -u +%H:%M:%S)"; STAGES_CSV=$f.csv "$bin" "$mag" "$tol" "$mode"; } >"$f.txt"
        echo "$f.txt (load $load)"
      done
    done
  done
fi

if [ "$what" = all ] || [ "$what" = bench ]; then
  for r in $(seq "${FIRST:-1}" "$ROUNDS"); do
    for s in $settings; do
      mag=${s%:*}; tol=${s#*:}
      f=$out/bench-$mag-$tol-r$r
      load=$(quiet)
      echo "load $load at $(date -u +%H:%M:%S)" >"$f.load"
      target/release/graspbench bench --contacts 4 --grasps 20 --wrenches 100 --magnitude "$mag" \
        --tolerance "$tol" --solvers socp,ray-shooting,hierarchy --format json >"$f.json" 2>"$f.stderr"
      echo "$f.json (load $load)"
    done
  done
fi

if [ "$what" = all ] || [ "$what" = cg ]; then
  for s in $settings; do
    mag=${s%:*}; tol=${s#*:}
    for mode in cg-cold-h cg-cold-rs cg-hot-h cg-hot-rs; do
      "$here/cg.sh" "$out" "$mag" "$tol" "$mode" "$CG_GRASPS" "$CG_WRENCHES"
      echo "cg $mag $tol $mode"
    done
    for mode in cg-cold-h cg-cold-rs; do
      LL=16777216,16,64 LLNAME=l3 "$here/cg.sh" "$out" "$mag" "$tol" "$mode" "$CG_GRASPS" "$CG_WRENCHES"
      echo "cg $mag $tol $mode (L3)"
    done
  done
  # Kept: each run's counts a query (cgsum.py) and the annotation's first 150 lines; the
  # callgrind files compressed.
  for f in "$out"/cg-*.annotate; do
    python3 "$here/cgsum.py" "$f" >"${f%.annotate}.counts"
    head -150 "$f" >"$f.tmp" && mv "$f.tmp" "$f"
  done
  gzip -f "$out"/cg-*.callgrind
fi

if [ "$what" = all ] || [ "$what" = tables ]; then
  python3 "$here/summarize.py" "$out" >"$here/tables.md"
fi
