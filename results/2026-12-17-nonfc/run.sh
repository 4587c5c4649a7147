#!/usr/bin/env bash
# Issue 18: the hierarchy on grasps that are not force closure beside force-closure ones.
# Alternating rounds (noise on a shared machine): per round, the force-closure sphere family and
# the two non-force-closure families (pressed from above, held from below), 4 contacts, with
# ray shooting first (ratios are against it); and the force-closure family with the binary of
# main before this change ($BEFORE, default /tmp/graspbench-before) to check it is unchanged.
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${BIN:-target/release/graspbench}
BEFORE=${BEFORE:-/tmp/graspbench-before}
OUT=results/2026-12-17-nonfc/out
ROUNDS=${ROUNDS:-3}
mkdir -p "$OUT"
common=(bench --solvers ray-shooting,hierarchy --contacts 4 --grasps 10 --wrenches 100 --seed 1)
for r in $(seq 1 "$ROUNDS"); do
  for shape in sphere pressed-from-above held-from-below; do
    "$BIN" "${common[@]}" --shape "$shape" --format json > "$OUT/r$r-$shape.json" 2> "$OUT/r$r-$shape.err" || true
  done
  if [ -x "$BEFORE" ]; then
    "$BEFORE" "${common[@]}" --shape sphere --format json > "$OUT/r$r-sphere-before.json" 2> "$OUT/r$r-sphere-before.err" || true
  fi
done
python3 - "$OUT" <<'PY'
import json, sys, glob, os, statistics
out = sys.argv[1]
rows = {}
for f in sorted(glob.glob(os.path.join(out, "r*-*.json"))):
    name = os.path.basename(f)[:-5].split("-", 1)[1]
    try:
        s = json.load(open(f))
    except Exception as e:
        print(f"{f}: {e}"); continue
    for sol in s.get("solvers", []):
        rows.setdefault((name, sol["solver"]), []).append(sol)
print(f"{'family':<22} {'solver':<14} {'median µs per round':<40} {'statuses'}")
for (name, solver), sols in sorted(rows.items()):
    med = [x.get("median_us", x.get("time_us", {}).get("median")) for x in sols]
    print(f"{name:<22} {solver:<14} {str(med):<40} {sols[-1].get('statuses')}")
PY
