#!/usr/bin/env bash
# Issue 16 (extreme and hostile input): the build budgets measured on this machine, and the
# hostile-input and fuzz tests run once, their summaries kept.
#   out/build-memory.csv  peak heap of builds against their memory budget (retained vs peak)
#   out/build-time.csv    wall time of builds stopped by their time budget, over the budget
#   out/tests.txt         the result lines of every hostile-input and fuzz test binary
# Run from anywhere: results/2026-12-17-hostile/run.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"
source results/provenance.sh
mkdir -p "$here/out"
provenance "$here/out/machine.txt"
cargo run --release -q -p grasp-solvers --example build_memory > "$here/out/build-memory.csv"
cargo run --release -q -p grasp-solvers --example build_memory -- --time > "$here/out/build-time.csv"
{
  for t in extremes hostile_files hostile_grasps hostile_budgets fuzz; do
    echo "== solvers/tests/$t.rs"
    cargo test --release -q -p grasp-solvers --test "$t" 2>&1 | grep -E '^test result'
  done
  for t in hostile fuzz cluster; do
    echo "== workbench/tests/$t.rs"
    cargo test --release -q -p grasp-workbench --test "$t" 2>&1 | grep -E '^test result'
  done
} > "$here/out/tests.txt"
cat "$here/out/tests.txt"
