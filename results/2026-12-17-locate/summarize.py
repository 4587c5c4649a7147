"""Summarizes results/2026-12-17-locate/out: per setting and version, the hierarchy's and cold ray
shooting's medians in each graspbench run, their ratio within the run, and the median over rounds;
the locate_profile medians; the callgrind counts per query."""
import re
import statistics
import sys
from pathlib import Path

out = Path(sys.argv[1])
print("graspbench bench --contacts 4 --grasps 20 --wrenches 100 --solvers socp,ray-shooting,hierarchy")
print(f"{'setting':<20} {'version':<7} {'H us':>6} {'RS us':>6} {'RS/H':>6} {'socp/H':>7}  (median over rounds; per-round RS/H)")
runs = {}
for f in sorted(out.glob("bench-*.txt")):
    m = re.match(r"bench-(normal-\w+)-(1e-\d)-(before|after)-r(\d+)\.txt", f.name)
    med = {}
    for line in f.read_text().splitlines():
        parts = line.split()
        if parts and parts[0] in ("socp", "ray-shooting", "hierarchy"):
            med[parts[0]] = float(parts[1])
    if len(med) == 3:
        runs.setdefault((m[1], m[2], m[3]), []).append(med)
for (mag, tol, v), rs in sorted(runs.items(), key=lambda k: (k[0][0], k[0][1], k[0][2] != "before")):
    h = statistics.median(r["hierarchy"] for r in rs)
    ray = statistics.median(r["ray-shooting"] for r in rs)
    ratios = [r["ray-shooting"] / r["hierarchy"] for r in rs]
    socp = statistics.median(r["socp"] / r["hierarchy"] for r in rs)
    print(f"{mag + ' ' + tol:<20} {v:<7} {h:>6.2f} {ray:>6.2f} {statistics.median(ratios):>6.2f} {socp:>7.1f}  {' '.join(f'{x:.2f}' for x in ratios)}")
print()
print("locate_profile (medians of 20 grasps x 100 wrenches; median over rounds)")
rows = {}
for line in (out / "locate_profile.txt").read_text().splitlines():
    m = re.match(r"(before|after) r\d+ (normal-\w+) (\w+): locate ([\d.]+) us, certify ([\d.]+) us, locate\+certify ([\d.]+) us.*visited median (\d+)", line)
    if m:
        rows.setdefault((m[2], m[3], m[1]), []).append((float(m[4]), float(m[5]), float(m[6]), int(m[7])))
print(f"{'setting':<16} {'version':<7} {'locate':>7} {'certify':>8} {'both':>6} {'visited':>8}")
for (mag, mode, v), rs in sorted(rows.items(), key=lambda k: (k[0][0], k[0][1], k[0][2] != "before")):
    med = [statistics.median(r[k] for r in rs) for k in range(3)]
    print(f"{mag + ' ' + mode:<16} {v:<7} {med[0]:>7.3f} {med[1]:>8.3f} {med[2]:>6.3f} {rs[0][3]:>8}")
print()
print("callgrind per query (Ir instructions, I1mr, D1mr+D1mw = L1 misses, DLmr = simulated 512 KiB L2 misses)")
cg = (out / "callgrind.txt").read_text().splitlines()
head = None
n = None
for line in cg:
    if line.startswith("=="):
        head = line.strip("= ")
        g, w = re.search(r"wrenches: (\d+) (\d+)", line).groups()
        n = int(g) * int(w)
    elif "Hierarchy>::" in line:
        vals = []
        for tok in line.split():
            if "/" in tok:
                break
            if tok.startswith("(") or tok.endswith("%)"):
                continue
            vals.append(0 if tok == "." else int(tok.replace(",", "")))
        fn = "locate" if "::locate" in line else "certify"
        ir, i1, d1r, d1w, dl = vals[:5]
        print(f"{head:<44} {fn:<8} Ir {ir / n:7.0f}  I1 {i1 / n:5.1f}  D1 {(d1r + d1w) / n:5.1f}  L2 {dl / n:5.1f}")

bp = out / "bench_penalty.txt"
if bp.exists():
    print()
    print("bench_penalty (10 grasps x 200 wrenches; hierarchy µs and rs/hierarchy, median over rounds)")
    table = {}
    version = setting = None
    for line in bp.read_text().splitlines():
        if line.startswith("== "):
            version = line.split()[1]
        elif "tolerance" in line:
            m = re.match(r"(normal-\w+), tolerance ([\de.+-]+),", line)
            setting = f"{m[1]} {float(m[2]):.0e}"
        else:
            parts = line.split()
            if len(parts) == 4 and parts[0] not in ("pass",):
                table.setdefault((setting, parts[0], version), []).append((float(parts[1]), float(parts[3])))
    passes = ["hot", "socp", "judge", "bench"]
    print(f"{'setting':<18} " + " ".join(f"{p + ' H before→after':>24} {'rs/H':>11}" for p in passes))
    for setting in sorted({k[0] for k in table}):
        cells = []
        for p in passes:
            b = table.get((setting, p, "before"), [])
            a = table.get((setting, p, "after"), [])
            if b and a:
                hb = statistics.median(x[0] for x in b)
                ha = statistics.median(x[0] for x in a)
                rb = statistics.median(x[1] for x in b)
                ra = statistics.median(x[1] for x in a)
                cells.append(f"{hb:>11.2f} → {ha:<10.2f} {rb:.2f}→{ra:.2f}")
        print(f"{setting:<18} " + " ".join(f"{c:>36}" for c in cells))
