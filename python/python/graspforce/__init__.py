"""Certified minimum contact forces for multifingered grasps, from numpy.

A thin layer over the Rust library ``grasp-solvers``: every number is computed there.

>>> import numpy as np, graspforce as gf
>>> grasp = gf.Grasp(positions=[[-1, 0, 0], [1, 0, 0]], normals=[[1, 0, 0], [-1, 0, 0]],
...                  mu=0.5, mu_spin=0.02)
>>> solver = gf.prepare(grasp, method="socp")
>>> round(solver.solve([0, 0, 1, 0, 0, 0]).sigma, 6)   # two fingers, μ = 0.5: 1 + 1
2.0

Names:

* ``Grasp`` — contacts from arrays (``Grasp(positions, normals, mu, mu_spin)``) or grasp files
  (``Grasp.load``, ``Grasp.from_json``, ``grasp.to_json()``).
* ``prepare(grasp, magnitude=..., method=..., tolerance=..., hierarchy=..., **settings)`` — a
  ``Solver`` for any method of ``METHODS`` under any magnitude of ``MAGNITUDES``;
  ``default_settings(method)`` lists a method's settings.
* ``Solver.solve(wrench, warm=False)`` → ``Solution``; ``Solver.solve_many(wrenches, threads=None)``
  → ``Batch`` (arrays; ``Batch.status`` codes index ``STATUS_NAMES``).
* ``Hierarchy.build`` / ``Hierarchy.load`` / ``save`` / ``report`` — the precomputed polytope
  hierarchy, shared by ``prepare(grasp, hierarchy=h)``.

Bad input raises ``ValueError`` (or ``TypeError`` for a wrong dtype, ``OSError`` for an
unreadable grasp file) with the library's one-line message.
"""

from ._native import (
    MAGNITUDES,
    METHODS,
    STATUS_NAMES,
    Batch,
    Grasp,
    Hierarchy,
    Solution,
    Solver,
    Verification,
    default_settings,
    prepare,
)

__all__ = [
    "MAGNITUDES",
    "METHODS",
    "STATUS_NAMES",
    "Batch",
    "Grasp",
    "Hierarchy",
    "Solution",
    "Solver",
    "Verification",
    "default_settings",
    "prepare",
]
