"""How far two results folders' rows.csv answers differ: per solver, the rows whose σ differs and
the largest relative difference of σ, of the bounds, and of iterations (rows matched in order)."""
import csv, sys
a = list(csv.DictReader(open(sys.argv[1] + "/rows.csv")))
b = list(csv.DictReader(open(sys.argv[2] + "/rows.csv")))
assert len(a) == len(b)
per = {}
def rel(x, y):
    if x == y:
        return 0.0
    if not x or not y:
        return float("inf")
    x, y = float(x), float(y)
    return abs(x - y) / max(abs(x), abs(y), 1e-300)
for x, y in zip(a, b):
    assert (x["task"], x["run"], x["query_kind"], x["query"], x["step"]) == (y["task"], y["run"], y["query_kind"], y["query"], y["step"])
    s = per.setdefault(x["run"], {"rows": 0, "sigma": 0, "max_sigma": 0.0, "max_bounds": 0.0, "iters": 0, "status": 0})
    s["rows"] += 1
    r = rel(x["sigma"], y["sigma"])
    s["sigma"] += r > 0
    s["max_sigma"] = max(s["max_sigma"], r)
    s["max_bounds"] = max(s["max_bounds"], rel(x["lower_bound"], y["lower_bound"]), rel(x["upper_bound"], y["upper_bound"]))
    s["iters"] += x["iterations"] != y["iterations"]
    s["status"] += x["status"] != y["status"]
print("| run | rows | σ differs | max rel Δσ | max rel Δbounds | iterations differ | status differs |")
print("|---|---|---|---|---|---|---|")
for run, s in sorted(per.items()):
    print(f"| {run} | {s['rows']} | {s['sigma']} | {s['max_sigma']:.1e} | {s['max_bounds']:.1e} | {s['iters']} | {s['status']} |")
