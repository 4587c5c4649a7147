#!/usr/bin/env bash
# Regenerates every table in this folder: the foundation (SOCP), ray-shooting and linearized-LP
# benchmark runs quoted in the closing notes of issues 2, 3 and 4. Run from anywhere:
#   results/2026-12-13-baselines/run.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=../provenance.sh
source "$here/../provenance.sh"
cd "$here/../.."
cargo build --release -q -p grasp-workbench
bench=target/release/graspbench
out="$here/out"
mkdir -p "$out"
provenance "$out/machine.txt"

run() { # name, then graspbench bench arguments
  local name=$1; shift
  echo "\$ graspbench bench $*" > "$out/$name.txt"
  "$bench" bench "$@" >> "$out/$name.txt"
  "$bench" bench "$@" --format json > "$out/$name.json"
}

# Issue 2: the SOCP alone, 3, 4 and 6 contacts.
for m in 3 4 6; do
  run "socp-m$m" --contacts "$m" --grasps 20 --wrenches 100 --magnitude normal-sum --solvers socp
done

# Issue 3: SOCP against ray shooting at tolerance 1e-6, and iterations at 1e-2 / 1e-6 / 1e-9.
for mag in normal-sum normal-max; do
  run "rs-$mag" --contacts 4 --grasps 20 --wrenches 100 --magnitude "$mag" \
    --solvers socp,ray-shooting --tolerance 1e-6
  for tol in 1e-2 1e-9; do
    run "rs-$mag-tol$tol" --contacts 4 --grasps 20 --wrenches 100 --magnitude "$mag" \
      --solvers ray-shooting --tolerance "$tol"
  done
done

# Issue 4: linearized cones, k = 4 … 64 generators per contact.
for mag in normal-sum normal-max; do
  for k in 4 8 16 32 64; do
    run "lp-$mag-k$k" --contacts 4 --grasps 20 --wrenches 100 --magnitude "$mag" \
      --solvers socp,lp-inner,lp-outer --generators "$k"
  done
done
# Issue 3: median iterations by certified gap, with and without the Newton polish.
cargo run --release -q -p grasp-solvers --example iterations > "$out/iterations.txt"
echo "written to $out"
