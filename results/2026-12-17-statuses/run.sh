#!/usr/bin/env bash
# Issue 19 §1-2: the statuses of lp-inner / lp-outer against the SOCP reference on the family that
# showed the problem (generated sphere grasps with large spin friction; three-finger normal-max),
# and the certificates of every solver on an infeasible wrench of a hard-finger pinch.
#   bash results/2026-12-17-statuses/run.sh   (from the repository root; writes statuses.txt here)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
bin="$repo/target/release/graspbench"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$bin" generate --out "$tmp/spin.json" --mu-spin 0.5,0.75 --contacts 3,4 --count 3 --directions 5 --seed 1 >/dev/null
"$bin" generate --out "$tmp/three.json" --contacts 3 --count 4 --directions 5 --seed 2 >/dev/null
python3 - "$bin" "$tmp" > "$here/statuses.txt" <<'PY'
import json, subprocess, sys, collections
bin, tmp = sys.argv[1], sys.argv[2]
def solve(g, w, solver, mag):
    out = subprocess.run([bin, "solve", "--grasp", g, "--wrench", ",".join(map(repr, w)),
                          "--solver", solver, "--magnitude", mag, "--format", "json"],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out)
for name, solver, mags in [("spin", "lp-inner", ["normal-sum", "weighted-max"]),
                           ("three", "lp-outer", ["normal-max"])]:
    d = json.load(open(f"{tmp}/{name}.json"))
    for mag in mags:
        counts = collections.Counter(); worst = 0.0; below = 0
        for i, g in enumerate(d["grasps"]):
            path = f"{tmp}/g{i}.json"; json.dump(g["grasp"], open(path, "w"))
            for w in g["directions"]:
                ref = solve(path, w, "socp", mag)["sigma"]
                s = solve(path, w, solver, mag)
                counts[s["status"]] += 1
                worst = max(worst, abs(s["sigma"] / ref - 1))
                lo = s["lower_bound"]
                below += int(lo is not None and s["sigma"] < lo * (1 - 1e-12))
                if s["status"] == "solved":
                    assert abs(s["sigma"] / ref - 1) <= s["accuracy"] + 1e-7, s
        print(f"{solver} on {name} grasps, {mag}: statuses {dict(counts)}; worst |σ/σ* − 1| {worst:.3f}; σ below its lower bound: {below}")
pinch = f"{tmp}/pinch.json"
json.dump({"contacts": [{"position": [-1, 0, 0], "normal": [1, 0, 0], "mu": 0.5},
                        {"position": [1, 0, 0], "normal": [-1, 0, 0], "mu": 0.5}]}, open(pinch, "w"))
for solver in ["socp", "ray-shooting", "lp-inner", "lp-outer"]:
    s = solve(pinch, [0.2, 0.1, 0, 1, 0.3, 0], solver, "normal-sum")
    print(f"hard pinch, wrench [0.2,0.1,0,1,0.3,0], {solver}: {s['status']} certificate "
          f"{[round(x, 9) for x in s['certificate']]} closest contact {s['closest_contact']}")
PY
cat "$here/statuses.txt"
