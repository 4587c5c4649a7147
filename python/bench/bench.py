"""Speed of the Python layer: its overhead over the Rust calls it wraps, and the route Python users
take today (cvxpy with the SOCP formulation, one solve per wrench), side by side.

Three measurements, each repeated (the machine is a shared, noisy 2-core VM: medians and ratios
are what to read, and every pair is taken back to back so that both sides see the same load):

1. ``solve`` overhead: a Python loop of ``solver.solve(w)`` over N wrenches against the Rust loop
   of ``PreparedGrasp::solve_into`` the call wraps, on the same prepared method
   (``graspforce._native._rust_solve_loop``), per call; the overhead is their difference.
2. ``solve_many`` of 10,000 wrenches against the same batch written in Rust with rayon
   (``graspforce._native._rust_batch``: chunks into a ``Vec<Solution>``, a prepared copy per
   thread), same threads; the ratio.
3. cvxpy: the SOCP of docs/method.md §8.1 built with cvxpy and solved by Clarabel, per wrench,
   two ways — rebuilt per wrench (what a script does), and compiled once with the wrench as a
   ``cp.Parameter`` (cvxpy's fastest route) — against ``graspforce`` on the same wrenches, σ
   compared.

Usage: ``python bench.py [--out DIR] [--quick]`` (needs graspforce, and cvxpy for part 3).
Writes ``results.json`` and prints a Markdown summary.
"""

import argparse
import json
import pathlib
import platform
import statistics
import sys
import time

import numpy as np

import graspforce as gf
from graspforce import _native as native

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]


def wrenches(n, seed):
    rng = np.random.default_rng(seed)
    return np.ascontiguousarray(rng.standard_normal((n, 6)))


def quartiles(values):
    return statistics.quantiles(values, n=4, method="inclusive")


def python_loop(solver, rows):
    solve = solver.solve
    start = time.perf_counter()
    for w in rows:
        solve(w)
    return (time.perf_counter() - start) / len(rows)


def overhead(label, solver, n, repeats):
    ws = wrenches(n, seed=1)
    rows = list(ws)  # contiguous (6,) views, as a control loop holds them
    python_loop(solver, rows)  # warm caches and the solver's scratch
    py, rust, diff = [], [], []
    for _ in range(repeats):
        r = native._rust_solve_loop(solver, ws, 1)[0]
        p = python_loop(solver, rows)
        py.append(p)
        rust.append(r)
        diff.append(p - r)
    return {
        "method": label,
        "wrenches": n,
        "repeats": repeats,
        "python_us_median": statistics.median(py) * 1e6,
        "rust_us_median": statistics.median(rust) * 1e6,
        "overhead_us_median": statistics.median(diff) * 1e6,
        "overhead_us_p25": quartiles(diff)[0] * 1e6,
        "overhead_us_p75": quartiles(diff)[2] * 1e6,
    }


def batch(label, solver, n, threads, repeats):
    ws = wrenches(n, seed=2)
    solver.solve_many(ws, threads=threads)  # workers prepared and kept
    native._rust_batch(solver, ws, threads, 1)
    py, rust, ratio = [], [], []
    for _ in range(repeats):
        r = native._rust_batch(solver, ws, threads, 2)[1]  # the second reuses its buffers
        start = time.perf_counter()
        solver.solve_many(ws, threads=threads)
        p = time.perf_counter() - start
        py.append(p)
        rust.append(r)
        ratio.append(p / r)
    return {
        "method": label,
        "wrenches": n,
        "threads": threads,
        "repeats": repeats,
        "python_ms_median": statistics.median(py) * 1e3,
        "rust_ms_median": statistics.median(rust) * 1e3,
        "ratio_median": statistics.median(ratio),
        "ratio_of_medians": statistics.median(py) / statistics.median(rust),
        "ratio_p25": quartiles(ratio)[0],
        "ratio_p75": quartiles(ratio)[2],
    }


def contact_maps(grasp):
    """The 6×4 maps G_i (docs/method.md §1.1) from the grasp's arrays."""
    p, n, o = grasp.positions, grasp.normals, grasp.tangents
    t = np.cross(n, o)
    maps = []
    for i in range(len(grasp)):
        g = np.zeros((6, 4))
        g[:3, 0], g[:3, 1], g[:3, 2] = n[i], o[i], t[i]
        g[3:, 0], g[3:, 1], g[3:, 2] = np.cross(p[i], n[i]), np.cross(p[i], o[i]), np.cross(p[i], t[i])
        g[3:, 3] = n[i]
        maps.append(g)
    return maps


def cvxpy_problem(grasp, cp, wrench):
    """min Σ f_i1 s.t. Σ G_i f_i = w, ‖(f_i2/μ, f_i3/μ, f_i4/μ_s)‖ ≤ f_i1 (normal-sum)."""
    maps = contact_maps(grasp)
    m = len(grasp)
    f = cp.Variable((m, 4))
    constraints = [sum(maps[i] @ f[i] for i in range(m)) == wrench]
    for i, (mu, mu_s) in enumerate(zip(grasp.mu, grasp.mu_spin)):
        if mu_s > 0:
            constraints.append(cp.SOC(f[i, 0], cp.hstack([f[i, 1] / mu, f[i, 2] / mu, f[i, 3] / mu_s])))
        else:
            constraints.append(f[i, 3] == 0)
            constraints.append(cp.SOC(f[i, 0], cp.hstack([f[i, 1] / mu, f[i, 2] / mu])))
    return cp.Problem(cp.Minimize(cp.sum(f[:, 0])), constraints)


def against_cvxpy(grasp, solvers, n, repeats):
    import cvxpy as cp

    ws = wrenches(n, seed=3)
    w_param = cp.Parameter(6)
    compiled = cvxpy_problem(grasp, cp, w_param)
    rows = []

    def rebuilt():
        out = []
        for w in ws:
            prob = cvxpy_problem(grasp, cp, w)
            out.append(prob.solve(solver=cp.CLARABEL))
        return out

    def parametrized():
        out = []
        for w in ws:
            w_param.value = w
            out.append(compiled.solve(solver=cp.CLARABEL))
        return out

    timings = {"cvxpy rebuilt per wrench": [], "cvxpy compiled once (Parameter)": []}
    for s in solvers:
        timings[f"graspforce {s.method} solve"] = []
    timings["graspforce hierarchy solve_many (2 threads)"] = []
    sigma = {}
    for _ in range(repeats):
        for name, run in (("cvxpy rebuilt per wrench", rebuilt), ("cvxpy compiled once (Parameter)", parametrized)):
            start = time.perf_counter()
            sigma[name] = np.array(run())
            timings[name].append((time.perf_counter() - start) / n)
        for s in solvers:
            start = time.perf_counter()
            sigma[s.method] = np.array([s.solve(w).sigma for w in ws])
            timings[f"graspforce {s.method} solve"].append((time.perf_counter() - start) / n)
        h = next(s for s in solvers if s.method == "hierarchy")
        start = time.perf_counter()
        h.solve_many(ws, threads=2)
        timings["graspforce hierarchy solve_many (2 threads)"].append((time.perf_counter() - start) / n)
    reference = sigma["cvxpy compiled once (Parameter)"]
    for name, values in timings.items():
        rows.append({"route": name, "us_per_wrench_median": statistics.median(values) * 1e6})
    base = rows[0]["us_per_wrench_median"]
    for r in rows:
        r["speedup_over_cvxpy_rebuilt"] = base / r["us_per_wrench_median"]
    agreement = {
        m: float(np.max(np.abs(sigma[m] - reference) / reference)) for m in [s.method for s in solvers]
    }
    agreement["cvxpy rebuilt per wrench"] = float(
        np.max(np.abs(sigma["cvxpy rebuilt per wrench"] - reference) / reference)
    )
    return {
        "wrenches": n,
        "repeats": repeats,
        "cvxpy": cp.__version__,
        "routes": rows,
        "max_relative_sigma_difference_from_cvxpy": agreement,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=pathlib.Path, default=None)
    parser.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    parser.add_argument("--no-cvxpy", action="store_true")
    args = parser.parse_args()
    repeats = 5 if args.quick else 21

    grasp = gf.Grasp.load(REPO / "datasets" / "examples" / "four-finger-equator.json")
    hierarchy = gf.Hierarchy.build(grasp, "normal-sum")
    solvers = [
        gf.prepare(grasp, hierarchy=hierarchy),
        gf.prepare(grasp, method="ray-shooting"),
        gf.prepare(grasp, method="socp"),
    ]
    # The paper's setting: the located facet's own certified answer (gap ≤ the build's ε), no
    # refinement — the cheapest call, so the one where the layer's overhead shows most.
    paper = gf.prepare(grasp, hierarchy=hierarchy, tolerance=0.2)
    labels = ["hierarchy, tolerance 1e-6", "ray-shooting, tolerance 1e-6", "socp"]
    r = repeats
    result = {
        "machine": {
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "platform": platform.platform(),
            "cpus": __import__("os").cpu_count(),
        },
        "grasp": "datasets/examples/four-finger-equator.json (4 soft fingers), normal-sum",
        "hierarchy": {k: hierarchy.report[k] for k in ("facets", "worst_gap", "epsilon", "build_ms", "memory_bytes")},
        "overhead": [
            overhead("hierarchy, tolerance 0.2 (paper)", paper, 200, 7 * r),
            overhead(labels[0], solvers[0], 200, 3 * r),
            overhead(labels[1], solvers[1], 200, 3 * r),
            overhead(labels[2], solvers[2], 50, r),
        ],
        "batch": [
            batch("hierarchy, tolerance 0.2 (paper)", paper, 10_000, threads, r) for threads in (1, 2)
        ]
        + [batch(labels[0], solvers[0], 10_000, threads, r) for threads in (1, 2)]
        + [batch(labels[1], solvers[1], 10_000, 2, max(5, r // 3))],
    }
    if not args.no_cvxpy:
        result["cvxpy"] = against_cvxpy(grasp, solvers, 50 if args.quick else 200, 3 if args.quick else 5)
    text = json.dumps(result, indent=2)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "results.json").write_text(text + "\n")
    print(summary(result))


def summary(r):
    lines = ["## solve overhead (per call, medians over repeats)", ""]
    lines.append("| method | wrenches | Python solve µs | Rust solve_into µs | overhead µs (median) | p25 | p75 |")
    lines.append("|---|---:|---:|---:|---:|---:|---:|")
    for o in r["overhead"]:
        lines.append(
            f"| {o['method']} | {o['wrenches']} | {o['python_us_median']:.2f} | {o['rust_us_median']:.2f} | "
            f"{o['overhead_us_median']:.3f} | {o['overhead_us_p25']:.3f} | {o['overhead_us_p75']:.3f} |"
        )
    lines += ["", "## solve_many against the Rust batch (10,000 wrenches)", ""]
    lines.append("| method | threads | Python solve_many ms | Rust batch ms | ratio (median of pairs) | p25 | p75 |")
    lines.append("|---|---:|---:|---:|---:|---:|---:|")
    for b in r["batch"]:
        lines.append(
            f"| {b['method']} | {b['threads']} | {b['python_ms_median']:.2f} | {b['rust_ms_median']:.2f} | "
            f"{b['ratio_median']:.3f} | {b['ratio_p25']:.3f} | {b['ratio_p75']:.3f} |"
        )
    if "cvxpy" in r:
        c = r["cvxpy"]
        lines += ["", f"## against cvxpy {c['cvxpy']} + Clarabel, {c['wrenches']} wrenches, one solve each", ""]
        lines.append("| route | µs per wrench (median) | speed-up over cvxpy rebuilt |")
        lines.append("|---|---:|---:|")
        for row in c["routes"]:
            lines.append(f"| {row['route']} | {row['us_per_wrench_median']:.1f} | {row['speedup_over_cvxpy_rebuilt']:.0f}× |")
        lines += ["", "Largest relative σ difference from cvxpy (compiled): " + ", ".join(
            f"{k} {v:.1e}" for k, v in c["max_relative_sigma_difference_from_cvxpy"].items())]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
