"""A rotating object held by four soft fingers: per-tick contact forces from the hierarchy.

The object (0.5 kg, centre of mass 2 cm off the grasp centre) turns once about the x axis in two
seconds while a 1 kHz controller asks, at every tick, for the least total normal force that holds
it against gravity (seen in the object's frame, gravity rotates). The hierarchy is built once;
each tick is one ``solver.solve(wrench, warm=True)``, which starts from the previous tick's facet.
The whole trajectory is then answered again by one ``solve_many`` call, and the two compared.

Run: ``python examples/trajectory.py`` (after ``pip install ./python``).
"""

import time

import numpy as np

import graspforce as gf

# Four fingertips on the equator of a 4 cm sphere, pushing inward; μ = 0.6, μ_spin = 2 mm.
angles = np.deg2rad([0, 100, 180, 280])
positions = 0.04 * np.stack([np.cos(angles), np.sin(angles), np.zeros(4)], axis=1)
grasp = gf.Grasp(positions=positions, normals=-positions, mu=0.6, mu_spin=0.002)

# The trajectory: gravity in the object's frame while it turns about x, 1 kHz for 2 s.
mass, g = 0.5, 9.81
ticks = 2000
angle = np.linspace(0.0, 2 * np.pi, ticks)
gravity = mass * g * np.stack([np.zeros(ticks), -np.sin(angle), -np.cos(angle)], axis=1)
com = np.array([0.0, 0.0, 0.02])
force = -gravity  # what the fingers must apply
torque = np.cross(com, force)
wrenches = np.ascontiguousarray(np.hstack([force, torque]))

start = time.perf_counter()
hierarchy = gf.Hierarchy.build(grasp, "normal-sum")
build_s = time.perf_counter() - start
report = hierarchy.report
solver = gf.prepare(grasp, hierarchy=hierarchy, tolerance=1e-6)

# The control loop: one query per tick.
sigma = np.empty(ticks)
normal = np.empty((ticks, len(grasp)))
latency = np.empty(ticks)
worst_residual = worst_cone = 0.0
statuses = {}
for k, w in enumerate(wrenches):
    t0 = time.perf_counter()
    sol = solver.solve(w, warm=True)
    latency[k] = time.perf_counter() - t0
    statuses[sol.status] = statuses.get(sol.status, 0) + 1
    sigma[k] = sol.sigma
    normal[k] = sol.normal_forces
    check = sol.verify()
    worst_residual = max(worst_residual, check.residual)
    worst_cone = max(worst_cone, check.cone_violation)

# The same trajectory as one batch on every core.
t0 = time.perf_counter()
batch = solver.solve_many(wrenches)
batch_s = time.perf_counter() - t0
agree = np.max(np.abs(batch.sigma - sigma) / sigma)

print(f"grasp: {len(grasp)} soft fingers, mu = 0.6, mu_spin = 2 mm")
print(
    f"hierarchy: {report['facets']} facets, worst certified gap {report['worst_gap']:.3f} "
    f"(asked {report['epsilon']}), {report['memory_bytes'] / 1e6:.1f} MB, built in {build_s:.2f} s"
)
print(f"trajectory: {ticks} ticks, object weight {mass * g:.2f} N, one turn about x")
print(f"statuses: {statuses}")
print(
    f"total normal force: min {sigma.min():.3f} N, max {sigma.max():.3f} N "
    f"(weight {mass * g:.2f} N; the ratio is what friction saves or costs)"
)
for i in range(len(grasp)):
    print(f"  finger {i}: normal force {normal[:, i].min():6.3f} .. {normal[:, i].max():6.3f} N")
print(f"verify: worst residual {worst_residual:.1e}, worst cone violation {worst_cone:.1e}")
print(
    f"per-tick solve (Python call, warm): median {np.median(latency) * 1e6:.1f} us, "
    f"p99 {np.percentile(latency, 99) * 1e6:.1f} us"
)
print(
    f"solve_many of the trajectory: {batch_s * 1e3:.2f} ms "
    f"({batch_s / ticks * 1e6:.2f} us per wrench); largest relative difference from the loop "
    f"{agree:.1e}"
)
assert statuses == {"solved": ticks}, statuses
assert worst_residual < 1e-9 and worst_cone < 1e-9
assert agree <= 1e-6
