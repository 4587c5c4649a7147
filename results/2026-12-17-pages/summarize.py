#!/usr/bin/env python3
"""Tables of results/2026-12-17-pages/out (see run.sh): per run the medians (µs) and ratios within
the run; the median over rounds; then the memory example's rows."""
import csv, glob, json, os, statistics
here = os.path.dirname(os.path.abspath(__file__))
def get(s, name): return next(x for x in s["solvers"] if x["solver"] == name)
def f(v, spec=".2f"): return "-" if v is None else format(v, spec)
rows = []
for p in sorted(glob.glob(f"{here}/out/*.json")):
    name = os.path.basename(p)[:-5]
    kind, rnd = name.split("-")[0], name.rsplit("-", 1)[1]
    s = json.load(open(p))
    so, rs, h = (get(s, k) for k in ("socp", "ray-shooting", "hierarchy"))
    rows.append(dict(kind=kind, round=rnd, magnitude=s["magnitude"], tolerance=s["tolerance"],
                     socp=so["median_us"], rs=rs["median_us"], h=h["median_us"],
                     rs_h=rs["median_us"] / h["median_us"], socp_h=so["median_us"] / h["median_us"],
                     tail=h["p999_us"] / h["median_us"], prep=h["prepare_median_ms"],
                     solved=f"{h['solved']}/{h['cases']}"))
print("## Every run: medians (µs) and ratios within the run\n")
print("| run | round | magnitude | tol | socp | RS | H | RS/H | socp/H | H p99.9/med | H prepare ms | solved H |")
print("|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|")
order = {"before": 0, "after": 1, "glibc": 2}
rows.sort(key=lambda x: (x["magnitude"], x["tolerance"], x["round"], order[x["kind"]]))
for x in rows:
    print(f"| {x['kind']} | {x['round']} | {x['magnitude']} | {x['tolerance']:g} | {x['socp']:.1f} | {x['rs']:.2f} | {x['h']:.2f} | "
          f"{x['rs_h']:.2f} | {x['socp_h']:.1f} | {x['tail']:.1f} | {x['prep']:.0f} | {x['solved']} |")
print("\n## Median over rounds\n")
print("| magnitude | tol | H before | H after | H glibc | after/before | RS/H before | RS/H after | RS/H glibc |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
def med(kind, key, k):
    return statistics.median([x[key] for x in rows if (x["kind"], x["magnitude"], x["tolerance"]) == (kind,) + k])
for k in sorted({(x["magnitude"], x["tolerance"]) for x in rows}):
    hb, ha, hg = (med(kind, "h", k) for kind in ("before", "after", "glibc"))
    print(f"| {k[0]} | {k[1]:g} | {hb:.2f} | {ha:.2f} | {hg:.2f} | {ha/hb:.3f} | "
          f"{med('before','rs_h',k):.2f} | {med('after','rs_h',k):.2f} | {med('glibc','rs_h',k):.2f} |")
print("\n## Build, load and memory (examples/huge_pages.rs: the twenty hierarchies held at once)\n")
print("| run | round | magnitude | leaves | build ms | load ms | memory_bytes MiB | RSS added MiB | AnonHugePages added MiB |")
print("|---|---|---|---:|---:|---:|---:|---:|---:|")
mem = []
for p in sorted(glob.glob(f"{here}/out/memory-*.csv")):
    kind, rnd = os.path.basename(p)[:-4].split("-")[1:]
    for r in csv.DictReader(open(p)):
        mem.append((r["magnitude"], rnd, order[kind], kind, r))
for m, rnd, _, kind, r in sorted(mem, key=lambda x: x[:3]):
    print(f"| {kind} | {rnd} | {m} | {r['leaves_median']} | {r['build_ms_median']} | {r['load_ms_median']} | "
          f"{r['memory_bytes_mib']} | {r['rss_added_mib']} | {r['anon_huge_added_mib']} |")
