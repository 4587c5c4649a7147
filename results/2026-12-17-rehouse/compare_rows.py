"""Field-by-field comparison of two results folders' CSV files, timing columns left out."""
import csv, pathlib, sys

TIMING = {"time_us", "prepare_us", "elapsed_ms", "rows_fnv", "traces_fnv", "prepares_fnv",
          "prepare_traces_fnv", "memory_bytes", "peak_bytes"}
a, b = (pathlib.Path(x) for x in sys.argv[1:3])
status = 0
for name in ["rows.csv", "traces.csv", "prepare.csv", "prepare_trace.csv"]:
    ra = list(csv.DictReader(open(a / name)))
    rb = list(csv.DictReader(open(b / name)))
    keys = [k for k in (ra[0].keys() if ra else []) if k not in TIMING]
    if name == "prepare_trace.csv":
        ra = [r for r in ra if "time" not in r["metric"] and "memory" not in r["metric"]]
        rb = [r for r in rb if "time" not in r["metric"] and "memory" not in r["metric"]]
    diffs = {}
    for x, y in zip(ra, rb):
        for k in keys:
            if x.get(k) != y.get(k):
                src = x.get("source", "")
                diffs.setdefault((k, src), 0)
                diffs[(k, src)] += 1
    same = len(ra) == len(rb) and not diffs
    status |= not same
    print(f"{name}: {len(ra)} vs {len(rb)} rows; " + ("identical (timing columns aside)" if same else
          "differences (column, trace source): " + ", ".join(f"{k}[{s}]×{n}" for (k, s), n in sorted(diffs.items()))))
sys.exit(status)
