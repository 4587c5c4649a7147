#!/usr/bin/env python3
"""Tables of results/2026-12-17-dualmodel/out: the A/B graspbench rounds (RS/H per round and
their median) and the in-process profile paths (RS/H, Newton steps, failed Newton starts)."""
import glob, os, re, statistics

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "out")

def bench(path):
    rows = {}
    for line in open(path):
        f = line.split()
        if f and f[0] in ("socp", "ray-shooting", "hierarchy"):
            rows[f[0]] = dict(med=float(f[1]), p999=float(f[4]), prep=float(f[6]), it=f[13])
    return rows

for folder, title in ((here, "ab.sh (the branch before the last two changes)"), (os.path.join(here, "final"), "ab_final.sh (final)")):
  print(f"graspbench bench, {title}: median us (RS/H), RS/H per round, median RS/H; hierarchy prep ms")
  for mag in ("normal-sum", "normal-max"):
    for tol in ("1e-2", "1e-6"):
        for which in ("before", "after"):
            ratios, cells, prep = [], [], []
            for p in sorted(glob.glob(f"{folder}/ab-{mag}-{tol}-{which}-round*.txt")):
                r = bench(p)
                if "hierarchy" not in r:
                    continue
                rs, h = r["ray-shooting"]["med"], r["hierarchy"]["med"]
                ratios.append(rs / h)
                cells.append(f"{rs:.1f}/{h:.1f}")
                prep.append(r["hierarchy"]["prep"])
            if ratios:
                print(f"| {mag} | {tol} | {which} | {' '.join(cells)} | "
                      f"{' '.join(f'{x:.2f}' for x in ratios)} | {statistics.median(ratios):.2f} | "
                      f"{statistics.median(prep):.0f} |")
  print()

print("in-process profile (hierarchy_profile), RS/H by path; H Newton steps (median); failed Newton starts")
for p in sorted(glob.glob(f"{here}/profile-*.txt")):
    mode = os.path.basename(p)
    block = None
    for line in open(p):
        m = re.match(r"== (\S+) (\S+) (\S+) (\S+)", line)
        if m:
            block = dict(name=m.groups())
            continue
        if block is None:
            continue
        if line.startswith("ray-shooting"):
            block["rs"] = float(line.split()[2])
        elif line.startswith("hierarchy "):
            f = line.split()
            block["h"] = float(f[2])
            block["it"] = f[7]
        elif "QueryCounters" in line:
            fail = re.search(r"newton_failed: (\d+)", line)
            newton = re.search(r"newton: (\d+)", line)
            n, mg, path, md = block["name"]
            print(f"| {md} | {n} | {mg} | {path} | {block['rs']:.2f} | {block['h']:.2f} | "
                  f"{block['rs'] / block['h']:.2f} | {block['it']} | {fail.group(1) if fail else '-'} |")
            block = None
