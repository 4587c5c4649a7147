"""Tables of results/2026-12-17-pivots/out (see run.sh)."""
import collections
import glob
import os
import re
import statistics
import sys

out = sys.argv[1]
print("## Callgrind, per query (2000 cold ray-shooting queries)\n")
print(open(os.path.join(out, "callgrind.md")).read())
print("## In-process, hot caches, µs a query (median of 4 rounds' medians / smallest)\n")
d = collections.defaultdict(list)
for line in open(os.path.join(out, "inprocess.txt")):
    v, m, t = line.split()[:3]
    med = float(re.search(r"median ([\d.]+)", line).group(1))
    mn = float(re.search(r"min ([\d.]+)", line).group(1))
    d[(m, t.rstrip(":"), v)].append((med, mn))
print("| setting | before | after | before/after |")
print("|---|---|---|---|")
for m, t in sorted({(k[0], k[1]) for k in d}):
    b = statistics.median(x[0] for x in d[(m, t, "before")])
    a = statistics.median(x[0] for x in d[(m, t, "after")])
    bm = min(x[1] for x in d[(m, t, "before")])
    am = min(x[1] for x in d[(m, t, "after")])
    print(f"| {m} {t} | {b:.2f} / {bm:.2f} | {a:.2f} / {am:.2f} | {b / a:.2f} / {bm / am:.2f} |")
print("\n## graspbench bench --solvers socp,ray-shooting: median µs, socp/ray-shooting\n")
print("| setting | round | before socp | before RS | before ratio | after socp | after RS | after ratio |")
print("|---|---|---|---|---|---|---|---|")
rows = collections.defaultdict(dict)
for f in sorted(glob.glob(os.path.join(out, "bench.*.txt"))):
    _, v, m, t, r = os.path.basename(f)[:-4].split(".")
    med = {}
    for line in open(f):
        p = line.split()
        if p and p[0] in ("socp", "ray-shooting"):
            med[p[0]] = float(p[1])
    rows[(m, t, r)][v] = med
for (m, t, r), vs in sorted(rows.items()):
    cells = []
    for v in ("before", "after"):
        s, rs = vs[v]["socp"], vs[v]["ray-shooting"]
        cells += [f"{s:.1f}", f"{rs:.2f}", f"{s / rs:.1f}×"]
    print(f"| {m} {t} | {r} | " + " | ".join(cells) + " |")
