"""Medians per (variant, ε) of results/2026-12-17-build/breakdown.csv (see run.sh)."""
import collections
import csv
import statistics as st
import sys

cols = ["variant", "round", "magnitude", "epsilon", "grasp", "leaves", "created", "vertices",
        "retained_b", "b_per_leaf", "peak_mib", "build_ms", "stop"]
rows = [dict(zip(cols, r)) for r in csv.reader(open(sys.argv[1]))]
by = collections.defaultdict(list)
for r in rows:
    by[(r["epsilon"], r["variant"])].append(r)
print("epsilon variant  rounds  median_build_ms(per round)  b_per_leaf med/max  peak_mib med/max  leaves med")
for (eps, v), rs in sorted(by.items()):
    rounds = sorted({r["round"] for r in rs})
    ms = [st.median(float(r["build_ms"]) for r in rs if r["round"] == k) for k in rounds]
    bl = [float(r["b_per_leaf"]) for r in rs]
    pk = [float(r["peak_mib"]) for r in rs]
    lv = [int(r["leaves"]) for r in rs]
    print(f"{eps:7} {v:8} {len(rounds):6}  {' '.join(f'{m:.0f}' for m in ms):26}  "
          f"{st.median(bl):.0f}/{max(bl):.0f}  {st.median(pk):.1f}/{max(pk):.1f}  {st.median(lv):.0f}")

total = collections.defaultdict(float)
for r in rows:
    total[(r["epsilon"], r["variant"], r["round"])] += float(r["build_ms"])
print("\ntotal build seconds over the 20 grasps, per round")
for eps in sorted({r["epsilon"] for r in rows}, key=float, reverse=True):
    for v in ["before", "after1", "after2"]:
        rounds = sorted({k[2] for k in total if k[0] == eps and k[1] == v})
        print(eps, v, " ".join(f"{total[(eps, v, k)] / 1e3:.2f}" for k in rounds))
