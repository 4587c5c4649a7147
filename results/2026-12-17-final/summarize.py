#!/usr/bin/env python3
"""Issue 17's tables from out/ (see run.sh): per run the medians in µs and the ratios the issue is
judged by, each within one bench run; then the median over rounds of each ratio.
`summarize.py [FOLDER]`: the folder whose out/ it reads (default: this script's own; the later
runs of the same judged command, e.g. results/2026-12-17-fourth, pass theirs)."""
import glob, json, os, statistics, sys
here = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
def get(s, name): return next((x for x in s["solvers"] if x["solver"] == name), None)
def med(s, name):
    x = get(s, name)
    return None if x is None else x["median_us"]
def f(v, spec=".2f"): return "-" if v is None else format(v, spec)
def r(a, b): return None if a is None or b is None else a / b

rows = []
for p in sorted(glob.glob(f"{here}/out/*.json")):
    name = os.path.basename(p)[:-5]
    kind, rnd = name.split("-")[0], name.rsplit("-", 1)[1]
    s = json.load(open(p))
    so, rs, pp, h = (med(s, k) for k in ("socp", "ray-shooting", "ray-shooting-paper", "hierarchy"))
    hx = get(s, "hierarchy")
    rows.append(dict(kind=kind, round=rnd, magnitude=s["magnitude"], tolerance=s["tolerance"],
                     socp=so, rs=rs, paper=pp, h=h, rs_h=r(rs, h), paper_h=r(pp, h),
                     socp_rs=r(so, rs), socp_h=r(so, h), tail=r(hx.get("p999_us"), hx["median_us"]),
                     tail_rs=r(get(s, "ray-shooting").get("p999_us"), rs),
                     it=hx.get("median_iterations"), it999=hx.get("p999_iterations"),
                     solved=f"{hx['solved']}/{hx['cases']}"))

print("## Every run: medians (µs) and ratios within the run\n")
print("| run | round | magnitude | tol | socp | RS | RS-paper | H | RS/H | RS-paper/H | socp/RS | socp/H | H p99.9/med | RS p99.9/med | H it. med / p99.9 | solved H |")
print("|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|")
for x in rows:
    print(f"| {x['kind']} | {x['round']} | {x['magnitude']} | {x['tolerance']:g} | {f(x['socp'],'.1f')} | {f(x['rs'])} | {f(x['paper'])} | {f(x['h'])} | "
          f"{f(x['rs_h'])} | {f(x['paper_h'])} | {f(x['socp_rs'],'.1f')} | {f(x['socp_h'],'.1f')} | {f(x['tail'],'.1f')} | {f(x['tail_rs'],'.1f')} | "
          f"{f(x['it'],'.0f')} / {f(x['it999'],'.0f')} | {x['solved']} |")

print("\n## Median over rounds of each ratio\n")
print("| run | magnitude | tol | RS/H | RS-paper/H | socp/RS | socp/H | H p99.9/med |")
print("|---|---|---|---:|---:|---:|---:|---:|")
keys = sorted({(x["kind"], x["magnitude"], x["tolerance"]) for x in rows})
def m(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None
for k in keys:
    xs = [x for x in rows if (x["kind"], x["magnitude"], x["tolerance"]) == k]
    print(f"| {k[0]} | {k[1]} | {k[2]:g} | {f(m([x['rs_h'] for x in xs]))} | {f(m([x['paper_h'] for x in xs]))} | "
          f"{f(m([x['socp_rs'] for x in xs]),'.1f')} | {f(m([x['socp_h'] for x in xs]),'.1f')} | {f(m([x['tail'] for x in xs]),'.1f')} |")
