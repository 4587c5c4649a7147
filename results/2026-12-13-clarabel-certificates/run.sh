#!/usr/bin/env bash
# Regenerates out/: the clarabel solvers' benchmark before and after the backend refactor and the
# certified statuses, every solver's statuses on the ill-conditioned set before and after, the
# differential test's report, and the LP error table. Run from anywhere:
#   results/2026-12-13-clarabel-certificates/run.sh
# BEFORE names the commit to compare against (default: the branch point, b0177ac). The "before"
# status counts need the stress generator, which did not exist then: its current files are copied
# into the old tree (they only draw grasps; the solvers are the old ones).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=../provenance.sh
source "$here/../provenance.sh"
root="$here/../.."
cd "$root"
before="${BEFORE:-b0177ac}"
out="$here/out"
mkdir -p "$out"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

provenance "$out/machine.txt" "before: $(git rev-parse "$before")"

# The old tree, with the stress generator and the status example grafted on.
git archive "$before" | tar -x -C "$tmp"
cp solvers/src/stress.rs "$tmp/solvers/src/"
cp solvers/examples/stress_statuses.rs "$tmp/solvers/examples/"
sed -i 's/^pub mod solver;$/pub mod solver;\npub mod stress;/' "$tmp/solvers/src/lib.rs"
cp Cargo.lock "$tmp/"
(cd "$tmp" && CARGO_TARGET_DIR="$tmp/target" cargo build --release -q -p grasp-workbench \
  && CARGO_TARGET_DIR="$tmp/target" cargo build --release -q -p grasp-solvers --example stress_statuses)
cargo build --release -q -p grasp-workbench
cargo build --release -q -p grasp-solvers --example stress_statuses
bench_before="$tmp/target/release/graspbench"
bench_after=target/release/graspbench
stress_before="$tmp/target/release/examples/stress_statuses"
stress_after=target/release/examples/stress_statuses

# The benchmark of issue 7: before and after interleaved, three rounds, on one thread each.
args=(--contacts 4 --grasps 20 --wrenches 100 --solvers socp,lp-inner,lp-outer)
: > "$out/bench-medians.txt"
for round in 1 2 3; do
  for version in before after; do
    bin=$bench_before
    [ "$version" = after ] && bin=$bench_after
    for mag in normal-sum normal-max; do
      file="$out/bench-$version-$mag-$round.txt"
      echo "\$ graspbench bench ${args[*]} --magnitude $mag" > "$file"
      "$bin" bench "${args[@]}" --magnitude "$mag" >> "$file"
      tail -n 3 "$file" | awk -v v="$version" -v m="$mag" '{print v, m, $1, $2, $11}' \
        >> "$out/bench-medians.txt"
    done
  done
done
# Median over the rounds of each solver's median time and of its ratio against the SOCP.
sort -k2,2 -k3,3 -k1,1 "$out/bench-medians.txt" | awk '
  function med(list,   n, a, i, j, t) {
    n = split(list, a, " ")
    for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] + 0 < a[i] + 0) { t = a[i]; a[i] = a[j]; a[j] = t }
    return a[int((n + 1) / 2)]
  }
  { key = $2 " " $3 " " $1; us[key] = us[key] " " $4; ratio[key] = ratio[key] " " $5; order[key] = NR }
  END {
    printf "%-11s %-9s %-7s %-14s %s\n", "magnitude", "solver", "version", "median_us", "ratio_vs_socp"
    n = 0; for (k in order) keys[++n] = k
    for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (order[keys[j]] < order[keys[i]]) { t = keys[i]; keys[i] = keys[j]; keys[j] = t }
    for (i = 1; i <= n; i++) { split(keys[i], p, " "); printf "%-11s %-9s %-7s %-14s %s\n", p[1], p[2], p[3], med(us[keys[i]]), med(ratio[keys[i]]) }
  }' > "$out/bench-summary.txt"

# Statuses on the differential test's ill-conditioned set, and on many-contact clustered draws.
"$stress_before" > "$out/stress-statuses-before.txt"
"$stress_after" > "$out/stress-statuses-after.txt"
"$stress_before" 5 120 4 clustered 20 > "$out/stress-clustered-many-before.txt"
"$stress_after" 5 120 4 clustered 20 > "$out/stress-clustered-many-after.txt"

# The differential test's own report, and the LP error table.
cargo test --release -q -p grasp-solvers --test differential -- --nocapture --test-threads 1 \
  > "$out/differential.txt" 2>&1
cargo test --release -q -p grasp-solvers --test lp error_table_for_four_contact_grasps \
  -- --nocapture > "$out/lp-error-table.txt" 2>&1
echo "written to $out"
