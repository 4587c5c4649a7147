#!/usr/bin/env bash
# One callgrind run of examples/stages in a cg mode: instrumentation switched on after the build
# (STAGES_WAIT), events collected only inside `stages::collected` (the measured calls), the cache
# simulator on (the same I1/D1/LL model as cachegrind). Caches as this VM's: I1, D1 32 KiB 8-way;
# LL = the 512 KiB 8-way L2 by default (valgrind's autodetection says a 256 MiB direct-mapped LL
# here, which is wrong), or LL=16777216,16,64 for the shared L3.
# Usage: [LL=size,assoc,line] cg.sh OUTDIR MAGNITUDE TOL MODE GRASPS WRENCHES
set -euo pipefail
out=$1; mag=$2; tol=$3; mode=$4; g=$5; w=$6
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=$root/target/release/examples/stages
ll=${LL:-524288,8,64}
name=$out/cg-$mag-$tol-$mode${LLNAME:+-$LLNAME}
flag=$(mktemp -u /tmp/stages-flag.XXXXXX)
STAGES_WAIT=$flag valgrind --tool=callgrind --cache-sim=yes --I1=32768,8,64 --D1=32768,8,64 --LL="$ll" \
  --instr-atstart=no \
  --collect-atstart=no --toggle-collect='stages::collected' \
  --callgrind-out-file="$name.callgrind" "$bin" "$mag" "$tol" "$mode" "$g" "$w" \
  >"$name.stdout" 2>"$name.stderr" &
pid=$!
until grep -q built "$name.stdout" 2>/dev/null; do
  sleep 0.5
  kill -0 $pid 2>/dev/null || { cat "$name.stderr"; exit 1; }
done
callgrind_control -i on $pid >/dev/null
touch "$flag"
wait $pid
rm -f "$flag"
callgrind_annotate --inclusive=yes --threshold=100 "$name.callgrind" >"$name.annotate"
