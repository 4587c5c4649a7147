"""Shared fixtures and the numpy-only checker of contact forces.

``check_forces`` recomputes, from a solution's per-contact forces and the grasp's arrays alone
(never the library's ``verify``), the equilibrium residual, the friction-cone violation and σ,
in the scaled coordinates of docs/method.md §4 (torques about the contact centroid divided by the
largest contact distance L), so that every tolerance below is relative: the residual to the
wrench's scaled norm, the cone violation and σ to σ.
"""

import math
import pathlib

import numpy as np
import pytest

import graspforce as gf

REPO = pathlib.Path(__file__).resolve().parents[2]
DATASETS = REPO / "datasets"


def pinch(unit=1.0, mu_spin=0.02):
    """The two-finger pinch of docs/method.md §10.1 (positions and μ_s in units of ``unit``)."""
    return gf.Grasp(
        positions=[[-unit, 0, 0], [unit, 0, 0]],
        normals=[[1, 0, 0], [-1, 0, 0]],
        mu=0.5,
        mu_spin=mu_spin * unit,
    )


def closed_form_cases(unit=1.0):
    """(wrench, magnitude, σ*) of docs/method.md §10.2–10.4, derived there by hand."""
    s5 = math.sqrt(5.0)
    fz = [0, 0, 1, 0, 0, 0]
    tx = [0, 0, 0, unit, 0, 0]
    fx = [1, 0, 0, 0, 0, 0]
    return [
        (fz, "normal-sum", 2.0),
        (fz, "normal-max", 1.0),
        (fz, "weighted-sum", s5),
        (fz, "weighted-max", s5 / 2),
        (tx, "normal-sum", 50.0),
        (tx, "normal-max", 25.0),
        (tx, "weighted-sum", 25 * s5),
        (tx, "weighted-max", 25 * s5 / 2),
        (fx, "normal-sum", 1.0),
        (fx, "normal-max", 1.0),
        (fx, "weighted-sum", 1.0),
        (fx, "weighted-max", 1.0),
    ]


def four_finger():
    return gf.Grasp.load(DATASETS / "examples" / "four-finger-equator.json")


def random_wrenches(n, seed, scale=1.0):
    """Seeded wrenches with unit-normal components (forces and torques alike)."""
    rng = np.random.default_rng(seed)
    return np.ascontiguousarray(scale * rng.standard_normal((n, 6)))


def scaled_frame(grasp):
    p = grasp.positions
    c = p.mean(axis=0)
    length = np.linalg.norm(p - c, axis=1).max()
    return c, (length if length > 0 else 1.0)


def scale_wrench(grasp, w):
    c, length = scaled_frame(grasp)
    w = np.asarray(w, dtype=float)
    return np.concatenate([w[:3], (w[3:] - np.cross(c, w[:3])) / length])


def recompute(grasp, wrench, forces, spins, magnitude):
    """(residual, cone violation, σ) of object-frame forces ``(m, 3)`` and spins ``(m,)``."""
    p, n = grasp.positions, grasp.normals
    mu, mu_spin = grasp.mu, grasp.mu_spin
    c, length = scaled_frame(grasp)
    force = forces.sum(axis=0)
    torque = (np.cross(p - c, forces) + spins[:, None] * n).sum(axis=0)
    resultant = np.concatenate([force, torque / length])
    d = scale_wrench(grasp, wrench)
    dn = np.linalg.norm(d)
    residual = np.linalg.norm(resultant - d) / (dn if dn > 0 else 1.0)

    normal = np.einsum("ij,ij->i", forces, n)
    tangential = np.linalg.norm(forces - normal[:, None] * n, axis=1)
    # Cone: sqrt(T²/μ² + s²/μ_s²) ≤ N, a component the contact cannot carry counting in full
    # (spins in scaled units, s/L against μ_s/L).
    q2 = np.zeros_like(normal)
    forbidden = np.zeros_like(normal)
    has_mu = mu > 0
    q2[has_mu] += (tangential[has_mu] / mu[has_mu]) ** 2
    forbidden[~has_mu] += tangential[~has_mu]
    has_spin = mu_spin > 0
    q2[has_spin] += (spins[has_spin] / mu_spin[has_spin]) ** 2
    forbidden[~has_spin] += np.abs(spins[~has_spin]) / length
    excess = np.maximum(np.maximum(np.sqrt(q2) - normal, -normal), 0.0) + forbidden

    if magnitude.startswith("normal"):
        each = normal
    else:
        spin_term = np.where(has_spin, mu * spins / np.where(has_spin, mu_spin, 1.0), 0.0)
        each = np.sqrt(normal**2 + tangential**2 + spin_term**2)
    sigma = each.sum() if magnitude.endswith("sum") else each.max()
    cone = excess.max() / (sigma if sigma > 0 else 1.0)
    return residual, cone, sigma


def check_forces(grasp, wrench, sol, magnitude, tol, relaxed=False):
    """Asserts a solution's forces balance the wrench, lie in the cones and have the σ it reports
    (for ``relaxed``, the outer LP, equilibrium only: its forces leave the true cones and its σ is
    the relaxation's, a lower bound on σ*)."""
    assert sol.forces is not None, sol
    assert sol.forces.shape == (len(grasp), 3)
    assert sol.spins.shape == (len(grasp),)
    residual, cone, sigma = recompute(grasp, wrench, sol.forces, sol.spins, magnitude)
    assert residual <= tol, f"residual {residual:.3e} > {tol:.1e}: {sol}"
    if relaxed:
        return residual, cone, sigma
    assert cone <= tol, f"cone violation {cone:.3e} > {tol:.1e}: {sol}"
    assert abs(sigma - sol.sigma) <= 1e-9 * max(sigma, 1e-300), (sigma, sol.sigma)
    # The normal forces reported are the forces' normal components.
    np.testing.assert_allclose(
        sol.normal_forces,
        np.einsum("ij,ij->i", sol.forces, grasp.normals),
        rtol=0,
        atol=1e-12 * max(sigma, 1.0),
    )
    return residual, cone, sigma


@pytest.fixture(scope="session")
def four():
    return four_finger()


@pytest.fixture(scope="session")
def four_hierarchy(four):
    return gf.Hierarchy.build(four, "normal-sum")
