#!/usr/bin/env python3
"""Tables of the judged runs in out/ (see run.sh): medians in µs and the ratios issues 17 and 18
are judged by, each within one bench run."""
import glob, json, os
here = os.path.dirname(os.path.abspath(__file__))
def load(p): return json.load(open(p))
def get(s, name): return next((x for x in s["solvers"] if x["solver"] == name), None)
def med(s, name):
    x = get(s, name)
    return None if x is None else x["median_us"]
def f(v, spec=".2f"): return "-" if v is None else format(v, spec)

print("## Issue 17: medians (µs) and ratios within each run\n")
print("| run | magnitude | tolerance | socp | RS | RS-paper | H | RS/H | RS-paper/H | socp/RS | socp/H | H p99.9/median | solved H |")
print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
for p in sorted(glob.glob(f"{here}/out/before-*.json") + glob.glob(f"{here}/out/after-*.json")):
    s = load(p); run = os.path.basename(p)[:-5]
    so, rs, pp, h = (med(s, k) for k in ("socp", "ray-shooting", "ray-shooting-paper", "hierarchy"))
    hx = get(s, "hierarchy")
    tail = hx.get("p999_us") / hx["median_us"] if hx.get("p999_us") else None
    r = lambda a, b: None if a is None or b is None else a / b
    print(f"| {run.split('-')[0]} {run.rsplit('-',1)[1]} | {s['magnitude']} | {s['tolerance']:g} | {f(so)} | {f(rs)} | {f(pp)} | {f(h)} | "
          f"{f(r(rs,h))} | {f(r(pp,h))} | {f(r(so,rs),'.1f')} | {f(r(so,h),'.1f')} | {f(tail,'.1f')} | {hx['solved']}/{hx['cases']} |")
print("\n## Issue 18: the hierarchy by grasp family (tolerance 1e-6)\n")
print("| family | magnitude | H median µs | H / sphere H | RS median µs | H/RS | H solved | cases |")
print("|---|---|---:|---:|---:|---:|---|---|")
fam = {}
for p in glob.glob(f"{here}/out/family-*.json"):
    s = load(p); fam[(os.path.basename(p)[7:-5].rsplit('-', 2)[0], s["magnitude"])] = s
for (shape, m), s in sorted(fam.items()):
    h = get(s, "hierarchy"); base = fam.get(("sphere", m))
    ratio = h["median_us"] / get(base, "hierarchy")["median_us"] if base else None
    print(f"| {shape} | {m} | {h['median_us']:.2f} | {f(ratio)} | {med(s,'ray-shooting'):.2f} | {h['median_us']/med(s,'ray-shooting'):.2f} | {h['solved']} | {h['cases']} |")
