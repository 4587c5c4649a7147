#!/usr/bin/env python3
"""The tables of README.md from the bench summaries in out/ (printed; `--fill` writes them into
README.md's placeholders HARNESS_TABLE, TAIL_TABLE, PAPER_TABLE)."""
import glob, json, os, sys
here = os.path.dirname(os.path.abspath(__file__))
load = lambda p: json.load(open(p))
def get(s, name):
    return next((x for x in s["solvers"] if x["solver"] == name), None)
def num(v, f):
    return "-" if v is None else format(v, f)

def harness():
    out = ["| magnitude | tolerance | round | before: RS | before: H | before RS/H | after: RS | after: H | after RS/H |",
           "|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for p in sorted(glob.glob(f"{here}/out/harness-before-*.json")):
        q = p.replace("harness-before-", "harness-after-")
        if not os.path.exists(q):
            continue
        rnd = p[:-5].rsplit("-", 1)[1]
        b, a = load(p), load(q)
        row = []
        for s in (b, a):
            rs, h = get(s, "ray-shooting")["median_us"], get(s, "hierarchy")["median_us"]
            row += [f"{rs:.2f}", f"{h:.2f}", f"{rs/h:.2f}"]
        out.append(f"| {b['magnitude']} | {b['tolerance']:g} | {rnd} | " + " | ".join(row) + " |")
    return "\n".join(out)

def tails():
    return sorted((load(p) for p in glob.glob(f"{here}/out/tail-*.json") if os.path.getsize(p)),
                  key=lambda s: (s["magnitude"], -s["tolerance"]))

def tail():
    out = ["| magnitude | tolerance | solver | median µs | p99 µs | p99.9 µs | max µs | median / p99.9 / most iterations | solved | max rel. error |",
           "|---|---|---|---:|---:|---:|---:|---|---|---:|"]
    for s in tails():
        for x in s["solvers"]:
            it = f"{num(x.get('median_iterations'), 'g')} / {num(x.get('p999_iterations'), 'g')} / {num(x.get('most_iterations'), 'g')}"
            out.append(f"| {s['magnitude']} | {s['tolerance']:g} | {x['solver']} | {x['median_us']:.2f} | {x['p99_us']:.2f} | {x['p999_us']:.0f} | {x['max_us']:.0f} | {it} | {x['solved']}/{x['cases']} | {num(x['max_rel_error'], '.1e')} |")
    return "\n".join(out)

def paper():
    out = ["| magnitude | tolerance | ray-shooting-paper / hierarchy | ray-shooting / hierarchy | ray-shooting-paper / ray-shooting |",
           "|---|---|---:|---:|---:|"]
    for s in tails():
        h, rs, pp = (get(s, k)["median_us"] for k in ("hierarchy", "ray-shooting", "ray-shooting-paper"))
        out.append(f"| {s['magnitude']} | {s['tolerance']:g} | {pp/h:.2f}× | {rs/h:.2f}× | {pp/rs:.2f}× |")
    return "\n".join(out)

tables = {"HARNESS_TABLE": harness(), "TAIL_TABLE": tail(), "PAPER_TABLE": paper()}
if "--fill" in sys.argv:
    path = f"{here}/README.md"
    text = open(path).read()
    for k, v in tables.items():
        text = text.replace(k, v)
    open(path, "w").write(text)
else:
    for k, v in tables.items():
        print(f"{k}\n{v}\n")
