"""Every registered method through Python: the closed forms of docs/method.md §10, against each
other on a four-finger grasp, each answer's forces checked in numpy alone."""

import math

import numpy as np
import pytest

import graspforce as gf
from conftest import check_forces, closed_form_cases, pinch, random_wrenches

# The certified relative gap asked of the oracle-based methods.
TOL = 1e-6
EXACT = ("socp", "ray-shooting", "hierarchy")


def test_the_registry_reaches_python():
    # Every method and magnitude of the library, by its command-line name, and each method's
    # full settings table with a tolerance in it.
    assert set(gf.METHODS) == {"socp", "ray-shooting", "lp-inner", "lp-outer", "hierarchy", "ray-shooting-paper"}
    assert len(gf.MAGNITUDES) == 4 and "normal-sum" in gf.MAGNITUDES
    for method in gf.METHODS:
        settings = gf.default_settings(method)
        assert "tolerance" in settings, method


@pytest.mark.parametrize("unit", [1.0, 1000.0])
@pytest.mark.parametrize("method", EXACT)
def test_exact_methods_match_the_closed_forms(method, unit):
    grasp = pinch(unit)
    for wrench, magnitude, expected in closed_form_cases(unit):
        solver = gf.prepare(grasp, magnitude=magnitude, method=method, tolerance=TOL)
        sol = solver.solve(wrench)
        assert sol.status == "solved", (method, magnitude, wrench, sol)
        # Within the certified gap asked for (σ ≥ σ* always; clarabel's σ may sit a rounding
        # below).
        assert abs(sol.sigma - expected) <= 2 * TOL * expected, (method, magnitude, wrench, sol)
        check_forces(grasp, wrench, sol, magnitude, tol=1e-6)
        if sol.lower is not None:
            assert sol.lower <= expected * (1 + 1e-9), sol
            assert sol.lower >= expected * (1 - 2 * TOL), sol
        if sol.upper is not None:
            assert sol.upper >= expected * (1 - 1e-9), sol


@pytest.mark.parametrize("magnitude", ["normal-sum", "weighted-max"])
def test_linearized_lps_bracket_the_closed_forms(magnitude):
    grasp = pinch()
    for wrench, mag, expected in closed_form_cases():
        if mag != magnitude:
            continue
        inner = gf.prepare(grasp, magnitude=mag, method="lp-inner").solve(wrench)
        outer = gf.prepare(grasp, magnitude=mag, method="lp-outer").solve(wrench)
        # Certified answers, solved only within the accuracy: the inner LP's feasible forces are
        # `approximate` when its bounds are further apart, the outer LP's forces outside the cones
        # `relaxed` with σ its certified lower bound.
        assert inner.status in ("solved", "approximate"), inner
        assert outer.status in ("solved", "approximate", "relaxed"), outer
        assert inner.solved == (inner.status == "solved")
        assert expected * (1 + 1e-7) <= inner.sigma * (1 + 2e-7), inner
        if inner.status == "approximate":
            assert inner.lower <= expected * (1 + 1e-7) <= inner.upper * (1 + 2e-7), inner
            assert inner.upper / inner.lower - 1 > 1e-6, inner
        if outer.status == "relaxed":
            assert outer.sigma == outer.lower and outer.upper is None, outer
            assert outer.sigma <= expected * (1 + 1e-7), outer
        else:
            assert outer.sigma >= expected * (1 - 1e-6), outer
        assert outer.lower <= expected * (1 + 1e-7) and inner.lower <= expected * (1 + 1e-7)
        # The inner LP's forces are truly feasible; the outer LP's satisfy equilibrium only.
        check_forces(grasp, wrench, inner, mag, tol=1e-6)
        check_forces(grasp, wrench, outer, mag, tol=1e-6, relaxed=True)


@pytest.mark.parametrize("method", gf.METHODS)
def test_hard_pinch_cannot_twist_and_certifies_it(method):
    # §10.5: hard fingers on the x axis cannot apply a torque about it.
    # Every method, the hierarchy included (issue 18: its set has no interior, the engine answers).
    grasp = pinch(mu_spin=0.0)
    solver = gf.prepare(grasp, method=method)
    sol = solver.solve([0, 0, 0, 1, 0, 0])
    assert sol.status == "infeasible", sol
    assert sol.forces is None and sol.sigma is None
    u = sol.certificate
    assert u is not None and u.shape == (6,)
    # The certificate separates: positive along the wrench. It is unique here (τ_x is the one
    # thing the pinch cannot do), and every method gives it with unit length.
    assert abs(np.linalg.norm(u) - 1.0) <= 1e-12, u
    np.testing.assert_allclose(u, [0, 0, 0, 1, 0, 0], atol=1e-6)
    contact, reach = sol.closest_contact
    assert contact in (0, 1) and abs(reach) <= 1e-6, sol.closest_contact
    # A force along z still has its closed form.
    sol = solver.solve([0, 0, 1, 0, 0, 0])
    assert sol.status in ("solved", "approximate", "relaxed"), sol
    assert abs(sol.sigma - 2.0) <= 0.1


@pytest.mark.parametrize("magnitude", gf.MAGNITUDES)
def test_methods_agree_on_a_four_finger_grasp(four, magnitude):
    wrenches = random_wrenches(40, seed=7)
    # The oracle-based methods to the certified gap TOL; clarabel (the SOCP and the LPs) at its
    # own default accuracy, so that the reference is well inside TOL.
    solvers = {
        m: gf.prepare(
            four, magnitude=magnitude, method=m, tolerance=TOL if m in EXACT[1:] else None
        )
        for m in gf.METHODS
    }
    for w in wrenches:
        sols = {m: s.solve(w) for m, s in solvers.items()}
        reference = sols["socp"]
        assert reference.status == "solved", reference
        for m in EXACT:
            sol = sols[m]
            assert sol.solved, (m, sol)
            check_forces(four, w, sol, magnitude, tol=1e-6)
            assert abs(sol.sigma - reference.sigma) <= 3 * TOL * reference.sigma, (m, sol, reference)
        # Certified bounds hold across methods: every lower bound ≤ every σ of forces inside the
        # cones (those of ray shooting, the hierarchy and the inner LP are, to rounding; the
        # SOCP's only to its tolerance, so its σ may fall short of σ* by about that much).
        feasible = [sols[m].sigma for m in ("ray-shooting", "lp-inner", "hierarchy")]
        for m in ("ray-shooting", "hierarchy", "lp-outer", "socp"):
            assert sols[m].lower <= min(feasible) * (1 + 1e-9), (m, sols[m], feasible)
            assert sols[m].lower <= reference.sigma * (1 + 3 * TOL), (m, sols[m], reference)
        assert sols["lp-outer"].sigma <= min(feasible) * (1 + 1e-9)
        check_forces(four, w, sols["lp-inner"], magnitude, tol=1e-6)
        check_forces(four, w, sols["lp-outer"], magnitude, tol=1e-6, relaxed=True)


def test_verify_agrees_with_numpy(four):
    from conftest import recompute

    solver = gf.prepare(four, method="ray-shooting")
    for w in random_wrenches(10, seed=3):
        sol = solver.solve(w)
        v = sol.verify()
        residual, cone, sigma = recompute(four, w, sol.forces, sol.spins, "normal-sum")
        assert v.passes(1e-9)
        assert abs(v.sigma - sigma) <= 1e-12 * sigma
        assert abs(v.residual - residual) <= 1e-12 and abs(v.cone_violation - cone) <= 1e-12


def test_solution_fields(four):
    sol = gf.prepare(four, method="hierarchy").solve(np.array([0.1, -0.2, 1.0, 0.0, 0.05, 0.0]))
    assert sol.status == "solved" and sol.status_code == gf.STATUS_NAMES.index("solved")
    assert sol.forces.shape == (4, 3) and sol.tangential.shape == (4, 2)
    assert sol.normal_forces.shape == (4,) and sol.spins.shape == (4,)
    assert sol.iterations >= 0 and sol.time_s > 0 and sol.facets_visited > 0
    assert sol.certificate is None
    assert sol.gap is not None and 0 <= sol.gap <= TOL
    assert sol.forces is sol.forces  # one array, not rebuilt per access
    np.testing.assert_array_equal(sol.wrench, [0.1, -0.2, 1.0, 0.0, 0.05, 0.0])
    # Tangential components and normal force rebuild the object-frame force.
    t = four.tangents
    b = np.cross(four.normals, t)
    rebuilt = (
        sol.normal_forces[:, None] * four.normals
        + sol.tangential[:, :1] * t
        + sol.tangential[:, 1:] * b
    )
    np.testing.assert_allclose(rebuilt, sol.forces, atol=1e-12 * sol.sigma)
    assert math.isfinite(sol.sigma)
