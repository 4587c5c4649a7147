#!/usr/bin/env python3
"""tables.md from out/: per setting, stage → µs cold and hot (each round), and callgrind's events a
query (instructions, I1 / D1 / LL misses; LL = the 512 KiB L2, and the 16 MiB L3 for cold).
Usage: summarize.py OUT_DIR"""
import csv
import glob
import os
import re
import statistics
import sys

OUT = sys.argv[1]
SETTINGS = [("normal-sum", "1e-2"), ("normal-sum", "1e-6"), ("normal-max", "1e-2"), ("normal-max", "1e-6")]


def med(v):
    v = [x for x in v if x == x]
    return statistics.median(v) if v else float("nan")


def mean(v):
    v = [x for x in v if x == x]
    return sum(v) / len(v) if v else float("nan")


def fit(x, y):
    """Least squares y = a + b x over the points with y between its 2nd and 98th percentile."""
    pts = [(a, b) for a, b in zip(x, y) if b == b]
    if len(pts) < 3:
        return float("nan"), float("nan")
    ys = sorted(b for _, b in pts)
    cut = len(ys) // 50
    lo, hi = ys[cut], ys[-1 - cut]
    pts = [(a, b) for a, b in pts if lo <= b <= hi]
    mx, my = mean([a for a, _ in pts]), mean([b for _, b in pts])
    sxx = sum((a - mx) ** 2 for a, _ in pts)
    sxy = sum((a - mx) * (b - my) for a, b in pts)
    b = sxy / sxx if sxx > 0 else float("nan")
    return my - b * mx, b


def rows(path):
    with open(path) as f:
        out = []
        for r in csv.DictReader(f):
            out.append({k: (v if k == "path" else float(v)) for k, v in r.items()})
        return out


def text_value(path, pattern):
    m = re.search(pattern, open(path).read())
    return float(m.group(1)) if m else float("nan")


def timing(mag, tol, mode, r):
    base = f"{OUT}/time-{mag}-{tol}-{mode}-r{r}"
    if not os.path.exists(base + ".csv"):
        return None
    q = rows(base + ".csv")
    txt = base + ".txt"
    t = {}
    keys = ["scale", "seed", "climb", "locate", "certify", "answer", "traced", "rs", "rs_traced"]
    m = {k: med([x[k] for x in q]) for k in keys}
    t["load"] = open(txt).readline().split()[1]
    t["scale"] = m["scale"]
    t["seed scan"] = m["seed"] - m["scale"]
    t["climb"] = m["climb"] - m["seed"]
    t["finish"] = m["locate"] - m["climb"]
    t["certify"] = m["certify"] - m["locate"]
    t["refine+seal"] = m["answer"] - m["certify"]
    t["H answer"] = m["answer"]
    t["climb steps"] = mean([x["climb_steps"] for x in q])
    n = len(q)
    for p in ["Accepted", "NewtonFirst", "NewtonFailed", "Engine"]:
        qs = [x for x in q if x["path"] == p]
        if not qs:
            continue
        rest = [x["answer"] - x["certify"] for x in qs]
        it = [x["iterations"] for x in qs]
        nxt = [x["h_next"] for x in qs]
        t[f"{p} share"] = len(qs) / n
        t[f"{p} rest"] = med(rest)
        t[f"{p} iterations"] = mean(it)
        t[f"{p} next"] = med(nxt)
        t[f"{p} next fit"] = fit(it, nxt)
        t[f"{p} rest fit"] = fit(it, rest)
        t[f"{p} seal"] = med([x["traced"] - x["h_last"] for x in qs])
        if p == "NewtonFailed":
            t["attempt steps"] = mean([x["attempt_steps"] for x in qs])
    srt = sorted(q, key=lambda x: x["answer"])
    tail = srt[-max(1, n // 100):]
    t["H p99.9"] = srt[min(n - 1, int(0.999 * n))]["answer"]
    t["tail"] = (
        srt[-max(1, n // 100)]["answer"],
        {p: sum(1 for x in tail if x["path"] == p) / len(tail) for p in ["Accepted", "NewtonFirst", "NewtonFailed", "Engine"]},
        mean([x["iterations"] for x in tail]),
    )
    t["H pivot"] = text_value(txt, r"engine pivot .*→ ([\d.]+) us")
    t["H trace row"] = text_value(txt, r"engine pivot .*less trace cost a row ([\d.]+)")
    t["RS answer"] = m["rs"]
    t["RS first"] = med([x["rs_first"] for x in q])
    t["RS pivots"] = mean([x["rs_iterations"] - x["rs_polish_steps"] for x in q])
    t["RS pivot"] = text_value(txt, r"pivots\) median [\d.]+ us, less trace cost a row [\d.]+ → ([\d.]+) us")
    t["RS trace row"] = text_value(txt, r"pivots\) median [\d.]+ us, less trace cost a row ([\d.]+)")
    pol = [x["rs_polish"] for x in q if x["rs_polish"] == x["rs_polish"]]
    t["RS polish"] = med(pol)
    t["RS polished"] = len(pol) / n
    t["RS polish steps"] = mean([x["rs_polish_steps"] for x in q if x["rs_polish"] == x["rs_polish"]])
    t["RS seal"] = med([x["rs_traced"] - x["rs_last"] for x in q])
    t["RS fit"] = fit([x["rs_iterations"] for x in q], [x["rs"] for x in q])
    return t


def counts(mag, tol, mode, solver, l3=False):
    f = f"{OUT}/cg-{mag}-{tol}-cg-{mode}-{solver}{'-l3' if l3 else ''}.counts"
    if not os.path.exists(f):
        return {}
    c = {}
    for line in open(f):
        parts = line.split()
        if len(parts) == 6 and not line.startswith(("#", "name")):
            c[parts[0]] = [float(x) for x in parts[1:]]
    return c


def diff(c, a, b):
    if a not in c:
        return None
    if b is None:
        return c[a]
    if b not in c:
        return None
    return [x - y for x, y in zip(c[a], c[b])]


def fmt(x, d=2):
    if x is None or x != x:
        return "–"
    return f"{x:.{d}f}"


def bench(mag, tol, r):
    f = f"{OUT}/bench-{mag}-{tol}-r{r}.json"
    if not os.path.exists(f):
        return None
    import json
    d = json.load(open(f))
    out = {"load": open(f[:-5] + ".load").readline().split()[1]}
    for sv in d["solvers"]:
        out[sv["solver"]] = (sv["median_us"], sv["p999_us"])
    return out


def main():
    print("# Stage tables (generated by summarize.py from out/)\n")
    print("µs: medians (a stage = its prefix's median less the previous prefix's), round 1 / round 2.")
    print("Events a query (callgrind, CG sample): Ir; I1 misses; D1 misses (reads + writes); LL misses")
    print("with LL = the 512 KiB L2 (`L2`) and, cold only, the 16 MiB L3 (`L3`); `cold / hot`.\n")
    for mag, tol in SETTINGS:
        tc = [timing(mag, tol, "cold", r) for r in (1, 2)]
        th = [timing(mag, tol, "hot", r) for r in (1, 2)]
        ch = counts(mag, tol, "cold", "h")
        hh = counts(mag, tol, "hot", "h")
        cl3 = counts(mag, tol, "cold", "h", True)
        cr = counts(mag, tol, "cold", "rs")
        hr = counts(mag, tol, "hot", "rs")
        crl3 = counts(mag, tol, "cold", "rs", True)
        loads = " / ".join(t["load"] for t in tc + th if t)
        print(f"## {mag} {tol}\n")
        print(f"Loads at the runs' starts (cold r1, r2, hot r1, r2): {loads}\n")
        bs = [bench(mag, tol, r) for r in (1, 2, 3)]
        if any(bs):
            print("The judged command (`graspbench bench … --solvers socp,ray-shooting,hierarchy`), round 1 / 2 / 3:")
            def bb(f):
                return " / ".join(f(b) if b else "–" for b in bs)
            print(f"socp {bb(lambda b: fmt(b['socp'][0], 1))} µs, RS {bb(lambda b: fmt(b['ray-shooting'][0]))}, "
                  f"H {bb(lambda b: fmt(b['hierarchy'][0]))} (p99.9 {bb(lambda b: fmt(b['hierarchy'][1]))}); "
                  f"RS/H {bb(lambda b: fmt(b['ray-shooting'][0] / b['hierarchy'][0]))}, "
                  f"socp/RS {bb(lambda b: fmt(b['socp'][0] / b['ray-shooting'][0], 1))}, "
                  f"socp/H {bb(lambda b: fmt(b['socp'][0] / b['hierarchy'][0], 1))}, "
                  f"H p99.9/median {bb(lambda b: fmt(b['hierarchy'][1] / b['hierarchy'][0], 1))} "
                  f"(loads {bb(lambda b: b['load'])})\n")
        print("| stage | µs cold | µs hot | Ir cold / hot | I1 miss cold / hot | D1 miss cold / hot | L2 miss cold / hot | L3 miss cold |")
        print("|---|---|---|---|---|---|---|---|")

        def line(label, key, ca=None, cb=None, cc=None, hc=None, l3=None, d=2):
            def us(ts):
                return " / ".join(fmt(t.get(key) if t else None, d) for t in ts)
            ev = [diff(cc, ca, cb) if cc is not None and ca else None,
                  diff(hc, ca, cb) if hc is not None and ca else None,
                  diff(l3, ca, cb) if l3 is not None and ca else None]
            def e(i, dd=0):
                return " / ".join(fmt(v[i] if v else None, dd) for v in ev[:2])
            l3v = fmt(ev[2][4] if ev[2] else None, 1)
            print(f"| {label} | {us(tc)} | {us(th)} | {e(0)} | {e(1, 1)} | {e(2, 1)} | {e(4, 1)} | {l3v} |")

        H = dict(cc=ch, hc=hh, l3=cl3)
        line("H: scale", "scale", "stage_scale", None, **H)
        line("H: seed scan", "seed scan", "stage_seed", "stage_scale", **H)
        line("H: climb", "climb", "stage_climb", "stage_seed", **H)
        line("H: finish (V⁻¹d, plateau)", "finish", "stage_locate", "stage_climb", **H)
        line("H: certify", "certify", "stage_certify", "stage_locate", **H)
        line("H: refine + seal (answer − certify)", "refine+seal", "stage_answer", "stage_certify", **H)
        line("H: answer (whole call)", "H answer", "stage_answer", None, **H)
        line("  of it: engine (`engine::shoot`, incl. its polish)", "–", "shoot", None, **H)
        line("  of it: Newton (`newton::polish`, first + engine's)", "–", "polish", None, **H)
        line("  of it: dual model start", "–", "dual_model.start", None, **H)
        R = dict(cc=cr, hc=hr, l3=crl3)
        line("RS: answer (whole call)", "RS answer", "stage_rs", None, **R)
        line("  of it: engine (`engine::shoot`)", "–", "shoot", None, **R)
        line("  of it: Newton polish (`newton::polish`)", "–", "polish", None, **R)
        line("  of it: outside the engine (normalize, write, seal)", "–", "stage_rs", "shoot", **R)
        print()
        print("Refinement and ray shooting, timed (cold r1 / r2 ; hot r1 / r2):\n")
        def both(f):
            return " ; ".join(" / ".join(f(t) if t else "–" for t in ts) for ts in (tc, th))
        print(f"* climb steps a query (mean): {both(lambda t: fmt(t['climb steps']))}")
        for p in ["Accepted", "NewtonFirst", "NewtonFailed", "Engine"]:
            if not any(t and f"{p} share" in t for t in tc):
                continue
            print(f"* path {p}: share {both(lambda t: fmt(t.get(f'{p} share'), 3))}; "
                  f"answer − certify median {both(lambda t: fmt(t.get(f'{p} rest')))} µs; "
                  f"iterations mean {both(lambda t: fmt(t.get(f'{p} iterations')))}")
            if p in ("NewtonFirst", "NewtonFailed", "Engine"):
                print(f"  * traced, step 0 → next row median {both(lambda t: fmt(t.get(f'{p} next')))} µs; "
                      f"fit next row = a + b·iterations: "
                      f"{both(lambda t: fmt(t.get(f'{p} next fit', (None, None))[0]) + ' + ' + fmt(t.get(f'{p} next fit', (None, None))[1]))}; "
                      f"fit answer − certify = a + b·iterations: "
                      f"{both(lambda t: fmt(t.get(f'{p} rest fit', (None, None))[0]) + ' + ' + fmt(t.get(f'{p} rest fit', (None, None))[1]))}; "
                      f"after the last row {both(lambda t: fmt(t.get(f'{p} seal')))} µs")
            if p == "NewtonFailed":
                print(f"  * Newton steps spent before the fallback (mean) {both(lambda t: fmt(t.get('attempt steps')))}")
        def tail(t):
            shares = ", ".join(f"{k} {v:.2f}" for k, v in t["tail"][1].items() if v > 0)
            return f"p99.9 {fmt(t['H p99.9'])} µs; slowest 1% from {fmt(t['tail'][0])} µs: {shares}, iterations mean {fmt(t['tail'][2], 1)}"
        print(f"* H tail: {both(tail)}")
        print(f"* H engine pivot (trace row to row less the trace's cost a row): {both(lambda t: fmt(t['H pivot'], 3))} µs "
              f"(trace cost a row {both(lambda t: fmt(t['H trace row'], 3))})")
        print(f"* RS: answer median {both(lambda t: fmt(t['RS answer']))} µs; first row (cold basis + first pricing) "
              f"{both(lambda t: fmt(t['RS first']))}; pivots a query (mean) {both(lambda t: fmt(t['RS pivots'], 1))} at "
              f"{both(lambda t: fmt(t['RS pivot'], 3))} µs each (trace cost a row {both(lambda t: fmt(t['RS trace row'], 3))} removed); "
              f"polish (share {both(lambda t: fmt(t['RS polished']))}, steps mean {both(lambda t: fmt(t['RS polish steps']))}) median "
              f"{both(lambda t: fmt(t['RS polish']))} µs; after the last row {both(lambda t: fmt(t['RS seal']))} µs; "
              f"fit answer = a + b·iterations {both(lambda t: fmt(t['RS fit'][0]) + ' + ' + fmt(t['RS fit'][1], 3))}")
        print()


main()
