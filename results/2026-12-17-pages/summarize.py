#!/usr/bin/env python3
"""Tables of results/2026-12-17-pages/out (see run.sh): per run the medians (µs) and ratios within
the run; the median over rounds; then the memory example's rows."""
import csv, glob, json, os, statistics
import sys
here = os.path.dirname(os.path.abspath(__file__))
# The folder of runs: out/ unless named (out-per-table/, out-group/: earlier variants).
OUTDIR = sys.argv[1] if len(sys.argv) > 1 else "out"
def get(s, name): return next(x for x in s["solvers"] if x["solver"] == name)
def f(v, spec=".2f"): return "-" if v is None else format(v, spec)
rows = []
for p in sorted(glob.glob(f"{here}/{OUTDIR}/*.json")):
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
print("\n## Median over rounds (ratios are per round, within adjacent runs of that round)\n")
print("| magnitude | tol | rounds | H before | H after | H glibc | H after/before | H glibc/before | RS/H before | RS/H after | RS/H glibc |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
def pick(kind, k, rnd):
    return next(x for x in rows if (x["kind"], x["magnitude"], x["tolerance"], x["round"]) == (kind,) + k + (rnd,))
for k in sorted({(x["magnitude"], x["tolerance"]) for x in rows}):
    rounds = sorted({x["round"] for x in rows if (x["magnitude"], x["tolerance"]) == k})
    per = [(pick("before", k, r), pick("after", k, r), pick("glibc", k, r)) for r in rounds]
    md = lambda f: statistics.median([f(*t) for t in per])
    print(f"| {k[0]} | {k[1]:g} | {len(rounds)} | {md(lambda b,a,g: b['h']):.2f} | {md(lambda b,a,g: a['h']):.2f} | {md(lambda b,a,g: g['h']):.2f} | "
          f"{md(lambda b,a,g: a['h']/b['h']):.3f} | {md(lambda b,a,g: g['h']/b['h']):.3f} | "
          f"{md(lambda b,a,g: b['rs_h']):.2f} | {md(lambda b,a,g: a['rs_h']):.2f} | {md(lambda b,a,g: g['rs_h']):.2f} |")
print("\n## Build, load and memory (examples/huge_pages.rs: the twenty hierarchies held at once)\n")
print("| run | round | magnitude | leaves | build ms | load ms | memory_bytes MiB | RSS added MiB | AnonHugePages added MiB |")
print("|---|---|---|---:|---:|---:|---:|---:|---:|")
mem = []
for p in sorted(glob.glob(f"{here}/{OUTDIR}/memory-*.csv")):
    kind, rnd = os.path.basename(p)[:-4].split("-")[1:]
    for r in csv.DictReader(open(p)):
        mem.append((r["magnitude"], rnd, order[kind], kind, r))
for m, rnd, _, kind, r in sorted(mem, key=lambda x: x[:3]):
    print(f"| {kind} | {rnd} | {m} | {r['leaves_median']} | {r['build_ms_median']} | {r['load_ms_median']} | "
          f"{r['memory_bytes_mib']} | {r['rss_added_mib']} | {r['anon_huge_added_mib']} |")
peak = f"{here}/{OUTDIR}/peak-rss.csv"
if os.path.exists(peak):
    print("\n## Peak resident set of whole processes (peak_rss.sh, one run each)\n")
    print("| process | magnitude | variant | peak RSS MiB | wall s |")
    print("|---|---|---|---:|---:|")
    for r in csv.DictReader(open(peak)):
        print(f"| {r['what']} | {r['magnitude']} | {r['variant']} | {r['peak_rss_mib']} | {r['wall_s']} |")
