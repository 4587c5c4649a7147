#!/usr/bin/env python3
"""Per-query counts of each stage from callgrind_annotate --inclusive=yes output of examples/stages
in a cg mode: the inclusive events of each `stages::stage_*` wrapper (one call a query and pass),
and of a few library functions inside them, divided by the queries. Usage: cgsum.py FILE.annotate"""
import re
import sys

EVENTS = ["Ir", "Dr", "Dw", "I1mr", "D1mr", "D1mw", "ILmr", "DLmr", "DLmw"]
LIB = {
    "shoot": "grasp_solvers::engine::shoot",
    "polish": "grasp_solvers::engine::newton::polish",
    "support": "<grasp_solvers::oracle::WrenchSet as grasp_solvers::oracle::SupportOracle>::support",
    "verify_scaled": "grasp_solvers::verify::verify_scaled",
    "locate": "grasp_solvers::hierarchy::query::<impl grasp_solvers::hierarchy::structure::Hierarchy>::locate",
    "certify": "grasp_solvers::hierarchy::query::<impl grasp_solvers::hierarchy::structure::Hierarchy>::certify",
    "leaf_factored": "grasp_solvers::hierarchy::structure::<impl grasp_solvers::hierarchy::structure::Hierarchy>::leaf_factored",
    "dual_model.start": "grasp_solvers::hierarchy::dual_model::DualModel::start",
    "restore": "grasp_solvers::normalize::Normalized::restore",
}


def parse(path):
    text = open(path).read()
    queries = None
    stdout = path.replace(".annotate", ".stdout")
    for line in open(stdout):
        m = re.match(r"(\d+) queries", line)
        if m:
            queries = int(m.group(1))
    funcs = {}
    for line in text.splitlines():
        stripped = re.sub(r"\(\s*[\d.]+%\)", " ", line).split()
        if len(stripped) < 10 or not all(re.fullmatch(r"[\d,]+|\.", t) for t in stripped[:9]):
            continue
        vals = [0 if t == "." else int(t.replace(",", "")) for t in stripped[:9]]
        name = " ".join(stripped[9:])
        name = re.sub(r" \[[^\]]*\]$", "", name)
        fn = name.split(":", 1)[1] if ":" in name else name
        # A function appears once per source file its inlined code came from, and once merged
        # (the largest entry, which is its inclusive cost): keep the largest.
        acc = funcs.setdefault(fn, [0] * 9)
        if vals[0] > acc[0]:
            funcs[fn] = vals
    return queries, funcs


def main():
    path = sys.argv[1]
    queries, funcs = parse(path)
    print(f"# {path}: {queries} queries; events a query (inclusive)")
    print("name Ir I1mr D1mr+D1mw ILmr DLmr+DLmw")
    names = [(k, "stages::" + k) for k in
             ["stage_scale", "stage_seed", "stage_climb", "stage_locate", "stage_certify",
              "stage_answer", "stage_rs"]]
    names += list(LIB.items())
    for short, fn in names:
        if fn not in funcs:
            continue
        v = funcs[fn]
        e = dict(zip(EVENTS, v))
        q = queries
        print(f"{short} {e['Ir']/q:.0f} {e['I1mr']/q:.1f} {(e['D1mr']+e['D1mw'])/q:.1f} "
              f"{e['ILmr']/q:.1f} {(e['DLmr']+e['DLmw'])/q:.1f}")


if __name__ == "__main__":
    main()
