"""Median-time ratios of the bench JSON summaries in a folder: SOCP / ray shooting and
ray shooting / hierarchy per binary, magnitude, tolerance and round (the ratio is within one run)."""
import json, pathlib, sys

rows = []
for p in sorted(pathlib.Path(sys.argv[1]).glob("*.json")):
    parts = p.stem.split("-")
    which, rnd = parts[0], parts[-1]
    s = json.loads(p.read_text())
    mag, tol = s["magnitude"], f'{s["tolerance"]:g}'
    t = {x["solver"]: x for x in s["solvers"]}
    socp, rs, h = (t[k]["median_us"] for k in ("socp", "ray-shooting", "hierarchy"))
    solved = {k: f'{t[k]["solved"]}/{t[k]["cases"]}' for k in t}
    rows.append((mag, tol, rnd, which, socp, rs, h, solved))
print("| magnitude | tol | round | code | socp µs | rs µs | hierarchy µs | socp/rs | rs/hierarchy | socp/hierarchy | solved (socp, rs, h) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for mag, tol, rnd, which, socp, rs, h, solved in sorted(rows):
    print(f"| {mag} | {tol} | {rnd} | {which} | {socp:.1f} | {rs:.2f} | {h:.2f} | {socp/rs:.1f} | {rs/h:.2f} | {socp/h:.1f} | {', '.join(solved.values())} |")
