#!/usr/bin/env bash
# Every solver's statuses on the differential test's ill-conditioned set at the commit that closes
# the session (after the hierarchy's refinement moved into the engine and Newton's certifying
# stop), and the differential test's own report — the issue-11 numbers re-measured on the final
# code. Run from anywhere: results/2026-12-13-final-statuses/run.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=../provenance.sh
source "$here/../provenance.sh"
cd "$here/../.."
cargo build --release -q -p grasp-solvers --example stress_statuses
out="$here/out"
mkdir -p "$out"
provenance "$out/machine.txt"
target/release/examples/stress_statuses > "$out/stress-statuses.txt"
target/release/examples/stress_statuses 5 120 4 clustered 20 > "$out/stress-clustered-many.txt"
cargo test --release -q -p grasp-solvers --test differential -- --nocapture --test-threads 1 \
  > "$out/differential.txt" 2>&1
echo "written to $out"
