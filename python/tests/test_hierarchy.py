"""Hierarchy.build / save / load / report, and solvers sharing one hierarchy."""

import numpy as np
import pytest

import graspforce as gf
from conftest import DATASETS, check_forces, four_finger, pinch, random_wrenches


def test_report(four_hierarchy):
    r = four_hierarchy.report
    assert r["stop"] in ("target", "facets", "memory", "time")
    assert r["facets"] == four_hierarchy.facets > 0
    assert r["memory_bytes"] > 0 and four_hierarchy.memory_bytes > 0
    assert r["build_ms"] > 0 and r["oracle_calls"] > 0
    assert r["epsilon"] == 0.1  # the sum magnitudes' default
    if r["stop"] == "target":
        assert r["worst_gap"] <= r["epsilon"]
    assert four_hierarchy.magnitude == "normal-sum"
    assert four_hierarchy.grasp == four_finger()
    assert "Hierarchy(" in repr(four_hierarchy)


def test_saved_hierarchy_answers_as_the_built_one(tmp_path, four, four_hierarchy):
    path = tmp_path / "four.hier"
    four_hierarchy.save(path)
    loaded = gf.Hierarchy.load(path, four, "normal-sum")
    assert loaded.facets == four_hierarchy.facets
    assert loaded.report["worst_gap"] == four_hierarchy.report["worst_gap"]
    wrenches = random_wrenches(100, seed=21)
    a = gf.prepare(four, hierarchy=four_hierarchy).solve_many(wrenches)
    b = gf.prepare(four, hierarchy=loaded).solve_many(wrenches)
    np.testing.assert_array_equal(a.sigma, b.sigma)
    np.testing.assert_array_equal(a.forces, b.forces)


def test_a_hierarchy_of_another_grasp_is_refused(tmp_path, four_hierarchy):
    path = tmp_path / "four.hier"
    four_hierarchy.save(path)
    other = gf.Grasp.load(DATASETS / "grasps" / "three-finger-hard.json")
    with pytest.raises(ValueError, match="built for another grasp or magnitude") as e:
        gf.Hierarchy.load(path, other, "normal-sum")
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="built for another grasp or magnitude"):
        gf.Hierarchy.load(path, four_finger(), "weighted-sum")
    # Nor may a built one serve another grasp or magnitude.
    with pytest.raises(ValueError, match="built for another grasp"):
        gf.prepare(other, hierarchy=four_hierarchy)
    with pytest.raises(ValueError, match="built for magnitude normal-sum, not weighted-max"):
        gf.prepare(four_finger(), magnitude="weighted-max", hierarchy=four_hierarchy)
    with pytest.raises(ValueError, match="hierarchy= is for method 'hierarchy', not 'socp'"):
        gf.prepare(four_finger(), method="socp", hierarchy=four_hierarchy)


def test_damaged_files_are_refused(tmp_path, four, four_hierarchy):
    path = tmp_path / "four.hier"
    four_hierarchy.save(path)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    corrupt = tmp_path / "corrupt.hier"
    corrupt.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="corrupt"):
        gf.Hierarchy.load(corrupt, four)
    short = tmp_path / "short.hier"
    short.write_bytes(bytes(path.read_bytes()[:100]))
    with pytest.raises(ValueError, match="truncated"):
        gf.Hierarchy.load(short, four)
    text = tmp_path / "grasp.json"
    text.write_text(four.to_json())
    with pytest.raises(ValueError, match="not a hierarchy file"):
        gf.Hierarchy.load(text, four)
    with pytest.raises(ValueError):
        gf.Hierarchy.load(tmp_path / "missing.hier", four)


def test_query_settings_apply_to_a_given_hierarchy(four, four_hierarchy):
    # The paper's setting: the located facet's own answer, certified to the build's ε.
    coarse = gf.prepare(four, hierarchy=four_hierarchy, tolerance=0.2)
    fine = gf.prepare(four, hierarchy=four_hierarchy, tolerance=1e-9)
    assert coarse.settings["tolerance"] == 0.2 and fine.settings["tolerance"] == 1e-9
    assert coarse.hierarchy is not None and coarse.method == "hierarchy"
    for w in random_wrenches(30, seed=4):
        c, f = coarse.solve(w), fine.solve(w)
        assert c.solved and f.solved
        assert c.gap <= 0.2 and f.gap <= 1e-9 * (1 + 1e-6)
        # Both bracket σ*: each lower bound is below the other's σ.
        assert c.lower <= f.sigma * (1 + 1e-12) and f.lower <= c.sigma * (1 + 1e-12)
        check_forces(four, w, c, "normal-sum", tol=1e-6)
        check_forces(four, w, f, "normal-sum", tol=1e-6)


def test_every_magnitude_builds_and_answers():
    grasp = pinch()
    for magnitude in gf.MAGNITUDES:
        h = gf.Hierarchy.build(grasp, magnitude, epsilon=0.3)
        assert h.report["epsilon"] == 0.3 and h.magnitude == magnitude
        solver = gf.prepare(grasp, hierarchy=h)
        assert solver.magnitude == magnitude
        sol = solver.solve([0, 0, 1, 0, 0, 0])
        assert sol.solved
        check_forces(grasp, [0, 0, 1, 0, 0, 0], sol, magnitude, tol=1e-6)
