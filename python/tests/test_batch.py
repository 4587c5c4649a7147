"""solve_many against a loop of solve, warm trajectories against cold answers, and concurrent use
from Python threads."""

import threading
import time

import numpy as np
import pytest

import graspforce as gf
from conftest import check_forces, pinch, random_wrenches

FIELDS = ("sigma", "lower", "upper")


def assert_batch_equals_loop(solver, wrenches, batch):
    m = solver.contact_count
    n = len(wrenches)
    assert len(batch) == n
    assert batch.forces.shape == (n, m, 3) and batch.spins.shape == (n, m)
    assert batch.normal_forces.shape == (n, m) and batch.tangential.shape == (n, m, 2)
    assert batch.certificate.shape == (n, 6) and batch.status.dtype == np.uint8
    for j, w in enumerate(wrenches):
        sol = solver.solve(w)
        assert gf.STATUS_NAMES[batch.status[j]] == sol.status, j
        for field in FIELDS:
            expected = getattr(sol, field)
            got = getattr(batch, field)[j]
            if expected is None:
                assert np.isnan(got), (j, field)
            else:
                # The same deterministic computation on another copy of the prepared method.
                assert got == expected, (j, field, got, expected)
        assert batch.iterations[j] == sol.iterations
        if sol.forces is None:
            assert np.isnan(batch.forces[j]).all()
        else:
            np.testing.assert_array_equal(batch.forces[j], sol.forces)
            np.testing.assert_array_equal(batch.spins[j], sol.spins)
            np.testing.assert_array_equal(batch.normal_forces[j], sol.normal_forces)
            np.testing.assert_array_equal(batch.tangential[j], sol.tangential)
        if sol.certificate is None:
            assert np.isnan(batch.certificate[j]).all()
        else:
            np.testing.assert_array_equal(batch.certificate[j], sol.certificate)


@pytest.mark.parametrize("method", gf.METHODS)
def test_solve_many_equals_a_loop_of_solve(four, method):
    solver = gf.prepare(four, method=method)
    wrenches = random_wrenches(300, seed=11)  # several chunks per thread
    for threads in (1, 2, 3, None):  # 3: a pool of its own, more threads than cores
        batch = solver.solve_many(wrenches, threads=threads)
        assert_batch_equals_loop(solver, wrenches, batch)


def test_solve_many_reports_infeasible_rows_as_statuses():
    grasp = pinch(mu_spin=0.0)  # cannot twist about x
    solver = gf.prepare(grasp, method="ray-shooting")
    wrenches = np.array([[0, 0, 1, 0, 0, 0], [0, 0, 0, 1, 0, 0], [1, 0, 0, 0, 0, 0]], dtype=float)
    batch = solver.solve_many(wrenches)
    assert [gf.STATUS_NAMES[s] for s in batch.status] == ["solved", "infeasible", "solved"]
    assert np.isnan(batch.sigma[1]) and np.isnan(batch.forces[1]).all()
    assert batch.certificate[1, 3] > 0
    assert_batch_equals_loop(solver, wrenches, batch)


def test_solve_many_of_nothing():
    solver = gf.prepare(pinch(), method="ray-shooting")
    batch = solver.solve_many(np.zeros((0, 6)))
    assert len(batch) == 0 and batch.forces.shape == (0, 2, 3)


def test_batch_forces_pass_the_numpy_check(four, four_hierarchy):
    solver = gf.prepare(four, hierarchy=four_hierarchy)
    wrenches = random_wrenches(200, seed=5)
    batch = solver.solve_many(wrenches)
    assert (batch.status == 0).all()

    class Row:  # the fields check_forces reads, from one row of the batch
        def __init__(self, j):
            self.forces = batch.forces[j]
            self.spins = batch.spins[j]
            self.normal_forces = batch.normal_forces[j]
            self.sigma = batch.sigma[j]

    for j in range(0, 200, 7):
        check_forces(four, wrenches[j], Row(j), "normal-sum", tol=1e-6)
    assert (batch.upper <= batch.lower * (1 + 1e-6) * (1 + 1e-12)).all()


def rotating_gravity(n, turns=1.0):
    """The wrench a grasp must apply to hold a 1 kg object (unit weight) rotating about x with its
    centre of mass 0.1 off the grasp centre: gravity seen in the object's frame."""
    angle = np.linspace(0, 2 * np.pi * turns, n)
    g = np.stack([np.zeros(n), -np.sin(angle), -np.cos(angle)], axis=1)
    com = np.array([0.0, 0.0, 0.1])
    force = -g  # the contacts balance the weight
    torque = np.cross(np.broadcast_to(com, force.shape), force)
    return np.ascontiguousarray(np.hstack([force, torque]))


@pytest.mark.parametrize("method", ["ray-shooting", "hierarchy"])
def test_warm_trajectory_equals_cold_answers(four, four_hierarchy, method):
    tol = 1e-6
    if method == "hierarchy":
        solver = gf.prepare(four, hierarchy=four_hierarchy, tolerance=tol)
    else:
        solver = gf.prepare(four, method=method, tolerance=tol)
    assert solver.warm_start
    wrenches = rotating_gravity(400)
    for w in wrenches:
        warm = solver.solve(w, warm=True)
        cold = solver.solve(w)
        assert warm.status == "solved" and cold.status == "solved", (warm, cold)
        # Both certified within tol of σ*, so within tol of each other.
        assert abs(warm.sigma - cold.sigma) <= tol * cold.sigma * (1 + 1e-9), (warm, cold)
        assert warm.lower <= cold.upper * (1 + 1e-12) and cold.lower <= warm.upper * (1 + 1e-12)
        check_forces(four, w, warm, "normal-sum", tol=1e-6)
    solver.reset_warm()
    assert solver.solve(wrenches[0], warm=True).solved


def test_methods_without_warm_start_solve_cold(four):
    solver = gf.prepare(four, method="socp")
    assert not solver.warm_start
    w = rotating_gravity(3)[1]
    assert solver.solve(w, warm=True).sigma == solver.solve(w).sigma


@pytest.mark.parametrize("method", ["hierarchy", "socp"])
def test_two_python_threads_share_one_solver(four, method):
    solver = gf.prepare(four, method=method)
    wrenches = [random_wrenches(500, seed=s) for s in (1, 2)]
    expected = [solver.solve_many(w, threads=1) for w in wrenches]
    results = [None, None]
    errors = []
    start = threading.Barrier(2)

    def run(k):
        try:
            start.wait()
            out = []
            for _ in range(3):
                out.append(solver.solve_many(wrenches[k], threads=2))
                out.append(solver.solve(wrenches[k][k]))
            results[k] = out
        except Exception as e:  # reported below, not swallowed
            errors.append(e)

    threads = [threading.Thread(target=run, args=(k,)) for k in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for k in (0, 1):
        for item in results[k]:
            if isinstance(item, gf.Batch):
                np.testing.assert_array_equal(item.sigma, expected[k].sigma)
                np.testing.assert_array_equal(item.forces, expected[k].forces)
                np.testing.assert_array_equal(item.status, expected[k].status)
            else:
                assert item.sigma == expected[k].sigma[k]


def test_solve_many_releases_the_gil(four):
    # While one thread is inside a long solve_many, another runs Python code. Only the middle half
    # of the call counts: a forced GIL switch (every sys.getswitchinterval(), 5 ms) just before
    # or after the native call could otherwise let the other thread run even if the call held
    # the GIL throughout.
    solver = gf.prepare(four, method="socp")
    wrenches = random_wrenches(3000, seed=9)
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())

    counter = threading.Thread(target=count)
    counter.start()
    try:
        t0 = time.perf_counter()
        solver.solve_many(wrenches, threads=1)
        t1 = time.perf_counter()
    finally:
        done.set()
        counter.join()
    lo, hi = t0 + (t1 - t0) / 4, t1 - (t1 - t0) / 4
    inside = sum(lo <= t <= hi for t in ticks)
    assert inside > 100, (inside, len(ticks), t1 - t0)
