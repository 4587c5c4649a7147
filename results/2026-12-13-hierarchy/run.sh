#!/usr/bin/env bash
# Regenerates every table in this folder: the polytope hierarchy against the SOCP and cold ray
# shooting (issue 8's speed targets), the hierarchy's own answer against a cold ray shot, the
# sweep by ε (build, memory, facets, located gap, locators), the trajectory and batch modes, and
# saved hierarchies (build summaries with load times, one build trace), and the criterion query
# and refinement benchmarks. Run from anywhere:
#   results/2026-12-13-hierarchy/run.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=../provenance.sh
source "$here/../provenance.sh"
cd "$here/../.."
cargo build --release -q -p grasp-workbench
cargo build --release -q -p grasp-solvers --example hierarchy_sweep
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

# The speed targets: 4 contacts, 20 grasps × 100 wrenches, default ε, two rounds.
for round in 1 2; do
  for mag in normal-sum normal-max; do
    for tol in 1e-2 1e-6; do
      run "targets-$mag-tol$tol-round$round" --contacts 4 --grasps 20 --wrenches 100 \
        --magnitude "$mag" --solvers socp,ray-shooting,hierarchy --tolerance "$tol"
    done
  done
done

# The hierarchy's own answer (tolerance above every facet gap: locate and certify only) against
# a cold ray shot to the same loose tolerance.
for mag in normal-sum normal-max; do
  run "own-answer-$mag" --contacts 4 --grasps 20 --wrenches 100 --magnitude "$mag" \
    --solvers ray-shooting,hierarchy --tolerance 10
done

# By ε: build, memory, facets, located gap, facets visited and query time per locator; the
# trajectory mode; batch queries.
target/release/examples/hierarchy_sweep 5 400 > "$out/sweep.txt"

# Saved hierarchies of the two example grasps, all magnitudes: build summary and load time.
: > "$out/build.txt"
for grasp in two-finger four-finger-equator; do
  for mag in normal-sum normal-max weighted-sum weighted-max; do
    echo "\$ graspbench build --grasp datasets/examples/$grasp.json --magnitude $mag" >> "$out/build.txt"
    "$bench" build --grasp "datasets/examples/$grasp.json" --magnitude "$mag" \
      --out "$out/scratch.hierarchy" >> "$out/build.txt"
  done
done
# One build trace (the data of the paper's accuracy-versus-iterations curves).
"$bench" build --grasp datasets/examples/four-finger-equator.json --magnitude normal-max \
  --out "$out/scratch.hierarchy" --trace "$out/trace-equator-normal-max.csv" > /dev/null
rm -f "$out/scratch.hierarchy"

# criterion: the query by ε and locator, the refinement by tolerance (short measurement times:
# medians to compare within the run, on a shared machine).
cargo bench -q -p grasp-solvers --bench hierarchy -- "hierarchy_(query|refine)" \
  --warm-up-time 1 --measurement-time 2 --noplot 2>/dev/null \
  | grep -E "^hierarchy|time:" | paste - - | sed 's/  */ /g' > "$out/criterion.txt"
# criterion: the build by magnitude, ε (0.5, 0.25) and contact count (3, 4, 6, 8), ten samples.
"$here/build-bench.sh"
echo "written to $out"
