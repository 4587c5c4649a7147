#!/usr/bin/env bash
# The 1 → 2 thread speed-up of the every-solver sweep, on a quarter of it (--shard 1/4): four
# alternating rounds on 1 and 2 threads, each with its wall, user and system seconds and the load
# average when it started, then the medians. The machine is shared: read the load column before
# the ratio. Run from anywhere (run.sh calls it); writes out/speedup-rounds.txt.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
cd "$here/../.."
cargo build --release -q -p grasp-workbench
g=target/release/graspbench
mkdir -p "$here/out"
tmp=$(mktemp -d)
TIMEFORMAT="%R %U %S"
for round in 1 2 3 4; do
  for threads in 1 2; do
    load=$(cut -d' ' -f1 /proc/loadavg)
    t=$( { time "$g" sweep sweeps/every-solver.toml --out "$tmp/$round-$threads" --shard 1/4 \
           --threads "$threads" > /dev/null; } 2>&1 )
    echo "$round $threads $t $load" >> "$tmp/times"
    rm -rf "$tmp/$round-$threads"
  done
done
{
  echo "commit $(git rev-parse HEAD), $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "round threads wall_s user_s sys_s load"
  cat "$tmp/times"
  median() {
    awk -v t="$1" '$2 == t { print $3 }' "$tmp/times" | sort -g |
      awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'
  }
  awk -v a="$(median 1)" -v b="$(median 2)" \
    'BEGIN { printf "median wall: 1 thread %.1f s, 2 threads %.1f s, speed-up %.2f\n", a, b, a / b }'
} > "$here/out/speedup-rounds.txt"
rm -rf "$tmp"
cat "$here/out/speedup-rounds.txt"
