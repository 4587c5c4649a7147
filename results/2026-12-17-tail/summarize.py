#!/usr/bin/env python3
"""Tables of results/2026-12-17-tail/out (see run.sh): per bench run the hierarchy's and ray
shooting's medians (µs), RS/H, the hierarchy's p99.9/median and iterations; then per setting the
median over rounds of each."""
import glob, json, os, statistics
here = os.path.dirname(os.path.abspath(__file__))
def get(s, name): return next((x for x in s["solvers"] if x["solver"] == name), None)
def f(v, spec=".2f"): return "-" if v is None else format(v, spec)
rows = []
for p in sorted(glob.glob(f"{here}/out/*.json")):
    name = os.path.basename(p)[:-5]
    mode, side = name.split("-")[0], name.split("-")[1]
    rnd = name.rsplit("-", 1)[1]
    s = json.load(open(p))
    h, rs, so = get(s, "hierarchy"), get(s, "ray-shooting"), get(s, "socp")
    rows.append(dict(mode=mode, side=side, round=rnd, magnitude=s["magnitude"], tolerance=s["tolerance"],
                     h=h["median_us"], rs=rs["median_us"], socp=so["median_us"],
                     rs_h=rs["median_us"] / h["median_us"], socp_h=so["median_us"] / h["median_us"],
                     tail=h["p999_us"] / h["median_us"], h999=h["p999_us"], rs999=rs["p999_us"] / rs["median_us"],
                     it=h["median_iterations"], it999=h["p999_iterations"], itmax=h["most_iterations"],
                     rsit999=rs["p999_iterations"], solved=f"{h['solved']}/{h['cases']}"))
print("## Every run (medians µs; ratios within the run)\n")
print("| mode | side | round | magnitude | tol | socp | RS | H | RS/H | socp/H | H p99.9 µs | H p99.9/med | RS p99.9/med | H it. med / p99.9 / max | RS it. p99.9 | H solved |")
print("|---|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---|")
order = lambda x: (x["magnitude"], x["tolerance"], x["mode"], x["round"], x["side"] != "before")
for x in sorted(rows, key=order):
    print(f"| {x['mode']} | {x['side']} | {x['round']} | {x['magnitude']} | {x['tolerance']:g} | {x['socp']:.1f} | {x['rs']:.2f} | {x['h']:.2f} | {x['rs_h']:.2f} | {x['socp_h']:.1f} | {x['h999']:.1f} | {x['tail']:.1f} | {x['rs999']:.1f} | {x['it']:.0f} / {x['it999']:.0f} / {x['itmax']:.0f} | {x['rsit999']:.0f} | {x['solved']} |")
print("\n## Median over rounds\n")
print("| mode | magnitude | tol | side | RS | H | RS/H | socp/H | H p99.9/med | H it. p99.9 |")
print("|---|---|---|---|---:|---:|---:|---:|---:|---:|")
keys = sorted({(x["mode"], x["magnitude"], x["tolerance"], x["side"]) for x in rows}, key=lambda k: (k[1], k[2], k[0], k[3] != "before"))
m = lambda xs: statistics.median(xs)
for k in keys:
    xs = [x for x in rows if (x["mode"], x["magnitude"], x["tolerance"], x["side"]) == k]
    print(f"| {k[0]} | {k[1]} | {k[2]:g} | {k[3]} | {m([x['rs'] for x in xs]):.2f} | {m([x['h'] for x in xs]):.2f} | {m([x['rs_h'] for x in xs]):.2f} | {m([x['socp_h'] for x in xs]):.1f} | {m([x['tail'] for x in xs]):.1f} | {m([x['it999'] for x in xs]):.0f} |")
