#!/usr/bin/env bash
# Regenerates this folder: the every-solver sweep (sweeps/every-solver.toml) on 2 threads with its
# report, the same sweep on 1 thread and speedup.sh (for the 1 → 2 thread speed-up), and the
# trajectory-mode bench tables (4 contacts, tolerance 1e-6, steps 1e-2, 1e-3, 1e-4, three
# rounds). Run from anywhere:
#   results/2026-12-13-sweep/run.sh
# rows.csv, traces.csv and prepare.csv of the sweeps (about 100 MB) are not committed; this
# script writes them again.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=../provenance.sh
source "$here/../provenance.sh"
cd "$here/../.."
cargo build --release -q -p grasp-workbench
g=target/release/graspbench
out="$here/out"
mkdir -p "$out"
provenance "$out/machine.txt"

rm -rf "$here/every-solver" "$here/every-solver-1-thread"
"$g" sweep sweeps/every-solver.toml --out "$here/every-solver" --threads 2
echo "load after the 2-thread sweep: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/machine.txt"
"$g" report "$here/every-solver" > /dev/null
"$g" sweep sweeps/every-solver.toml --out "$here/every-solver-1-thread" --threads 1
echo "load after the 1-thread sweep: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/machine.txt"
"$g" report "$here/every-solver-1-thread" > /dev/null

# The speed-up: the two whole sweeps' wall times (from their provenance), then four alternating
# rounds of a quarter of the sweep (speedup.sh).
elapsed() { grep -o '"elapsed_s": [0-9.]*' "$1/provenance.json" | tail -1 | grep -o '[0-9.]*$'; }
awk -v a="$(elapsed "$here/every-solver-1-thread")" -v b="$(elapsed "$here/every-solver")" \
  'BEGIN { printf "whole sweep: 1 thread %.1f s, 2 threads %.1f s, speed-up %.2f\n", a, b, a / b }' \
  > "$out/speedup.txt"
"$here/speedup.sh" > /dev/null

# Trajectory mode, three rounds (the machine is shared: compare the rounds' ratios).
for rep in 1 2 3; do
  for step in 0.01 0.001 0.0001; do
    args=(--contacts 4 --grasps 20 --wrenches 100 --magnitude normal-sum --solvers socp,ray-shooting,hierarchy
          --tolerance 1e-6 --trajectory "$step")
    name="bench-trajectory-$step-round$rep"
    echo "\$ graspbench bench ${args[*]}   (load $(cut -d' ' -f1 /proc/loadavg))" > "$out/$name.txt"
    "$g" bench "${args[@]}" >> "$out/$name.txt"
  done
done
# Three more rounds at the smallest step, where warm ray shooting's ratio to the SOCP is near 100×.
for rep in 4 5 6; do
  step=0.0001
  args=(--contacts 4 --grasps 20 --wrenches 100 --magnitude normal-sum --solvers socp,ray-shooting,hierarchy
        --tolerance 1e-6 --trajectory "$step")
  name="bench-trajectory-$step-round$rep"
  echo "\$ graspbench bench ${args[*]}   (load $(cut -d' ' -f1 /proc/loadavg))" > "$out/$name.txt"
  "$g" bench "${args[@]}" >> "$out/$name.txt"
  "$g" bench "${args[@]}" --format json > "$out/$name.json"
done
echo "written to $here"
