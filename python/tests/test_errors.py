"""Bad input raises the right exception with the library's one-line message, never crashes."""

import json

import numpy as np
import pytest

import graspforce as gf
from conftest import DATASETS, pinch

POS = [[-1, 0, 0], [1, 0, 0]]
NRM = [[1, 0, 0], [-1, 0, 0]]


def one_line(e):
    message = str(e.value)
    assert "\n" not in message, message
    return message


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(positions=[[0, 0]], normals=[[1, 0, 0]], mu=0.5), r"positions must have shape \(m, 3\)"),
        (dict(positions=POS, normals=[[1, 0, 0]], mu=0.5), "normals has 1 rows, positions has 2"),
        (dict(positions=POS, normals=NRM, mu=[0.5, 0.5, 0.5]), r"mu must be a number or have shape \(2,\)"),
        (dict(positions=POS, normals=NRM, mu=[0.5, -0.1]), r"contacts\[1\]\.mu is negative \(-0\.1\); friction coefficients must be ≥ 0"),
        (dict(positions=POS, normals=NRM, mu=0.5, mu_spin=-1.0), r"contacts\[0\]\.mu_spin is negative"),
        (dict(positions=[[np.nan, 0, 0], [1, 0, 0]], normals=NRM, mu=0.5), r"contacts\[0\]\.position is not finite"),
        (dict(positions=POS, normals=[[0, 0, 0], [-1, 0, 0]], mu=0.5), r"contacts\[0\]\.normal is zero"),
        (dict(positions=POS, normals=NRM, mu=0.0, mu_spin=0.1), r"contacts\[0\] has mu_spin = 0\.1 > 0 with mu = 0"),
        (dict(positions=np.zeros((0, 3)), normals=np.zeros((0, 3)), mu=0.5), "the grasp has no contacts"),
        (dict(positions=POS, normals=NRM, mu="high"), "mu must be numbers"),
    ],
)
def test_invalid_grasps_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match) as e:
        gf.Grasp(**kwargs)
    one_line(e)


def test_grasp_accepts_strided_and_integer_arrays():
    # Construction is not a hot path: any array-like is read (copied where numpy must).
    big = np.zeros((2, 6))
    big[:, :3] = POS
    g = gf.Grasp(positions=big[:, :3], normals=np.array(NRM, dtype=np.int32), mu=0.5)
    np.testing.assert_array_equal(g.positions, POS)
    assert g == pinch(mu_spin=0.0)


def test_grasp_files(tmp_path):
    g = gf.Grasp.load(DATASETS / "examples" / "two-finger.json")
    assert g == pinch() and len(g) == 2 and g.name.startswith("two-finger")
    again = gf.Grasp.from_json(g.to_json())
    assert again == g and again.name == g.name
    with pytest.raises(OSError, match="cannot read grasp file") as e:
        gf.Grasp.load(tmp_path / "missing.json")
    one_line(e)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"contacts": [{"position": [0, 0, 0], "normal": [1, 0, 0], "mu": 0.5, "mu_spn": 0.1}]}))
    with pytest.raises(ValueError, match="unknown field `mu_spn`") as e:
        gf.Grasp.load(bad)
    assert str(bad) in one_line(e)
    bad.write_text(json.dumps({"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 0], "mu": 0.5}]}))
    with pytest.raises(ValueError, match=r"contacts\[0\]\.normal is zero"):
        gf.Grasp.load(bad)


@pytest.fixture(scope="module")
def solver():
    return gf.prepare(pinch(), method="ray-shooting")


@pytest.mark.parametrize(
    "wrench, error, match",
    [
        ([0, 0, 1, 0, 0], TypeError, "wrench must be 6 numbers"),
        (np.zeros(5), ValueError, r"wrench must have shape \(6,\), got \(5,\)"),
        (np.zeros((1, 6)), ValueError, r"wrench must have shape \(6,\), got \[1, 6\]"),
        (np.zeros(6, dtype=np.int64), TypeError, "wrench must be a float64 array, got dtype int64"),
        (np.zeros(12)[::2], ValueError, "wrench must be C-contiguous"),
        ([0, 0, np.nan, 0, 0, 0], ValueError, "the wrench must be 6 finite numbers"),
        (np.array([0, 0, np.inf, 0, 0, 0]), ValueError, "the wrench must be 6 finite numbers"),
        ("wrench", TypeError, "wrench must be 6 numbers"),
    ],
)
def test_bad_wrenches(solver, wrench, error, match):
    with pytest.raises(error, match=match) as e:
        solver.solve(wrench)
    one_line(e)


def test_lists_and_tuples_are_wrenches(solver):
    assert solver.solve((0, 0, 1, 0, 0, 0)).sigma == solver.solve(np.array([0.0, 0, 1, 0, 0, 0])).sigma


@pytest.mark.parametrize(
    "wrenches, error, match",
    [
        (np.zeros((4, 5)), ValueError, r"wrenches must have shape \(n, 6\), got \[4, 5\]"),
        (np.zeros(6), ValueError, r"wrenches must have shape \(n, 6\), got \[6\]"),
        (np.zeros((4, 6), dtype=np.float32), TypeError, "wrenches must be a float64 array, got dtype float32"),
        (np.zeros((8, 6))[::2], ValueError, r"wrenches must be C-contiguous.*numpy\.ascontiguousarray"),
        (np.asfortranarray(np.ones((4, 6))), ValueError, "wrenches must be C-contiguous"),
        (np.zeros((4, 12))[:, :6], ValueError, "wrenches must be C-contiguous"),
        ([["a"] * 6], TypeError, "wrenches must be numbers"),
    ],
)
def test_bad_wrench_arrays(solver, wrenches, error, match):
    with pytest.raises(error, match=match) as e:
        solver.solve_many(wrenches)
    one_line(e)


def test_a_nan_row_is_named_before_anything_is_solved(solver):
    w = np.zeros((10, 6))
    w[:, 2] = 1.0
    w[7, 4] = np.nan
    w[9, 0] = np.inf
    with pytest.raises(ValueError, match=r"^wrenches\[7\]: the wrench must be 6 finite numbers") as e:
        solver.solve_many(w)
    one_line(e)
    with pytest.raises(ValueError, match="threads must be at least 1"):
        solver.solve_many(w[:3], threads=0)
    # Lists of rows are converted once and answered.
    assert len(solver.solve_many([[0, 0, 1, 0, 0, 0]] * 3)) == 3


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(method="simplex"), "unknown solver 'simplex' \\(expected one of: socp, ray-shooting, lp-inner, lp-outer, hierarchy, ray-shooting-paper\\)"),
        (dict(magnitude="normal-avg"), "unknown magnitude 'normal-avg'"),
        (dict(method="ray-shooting", tolerence=1e-3), "ray-shooting settings: unknown field `tolerence`"),
        (dict(method="socp", tolerance=-1.0), "invalid setting"),
        (dict(method="lp-inner", generators=2), "generators"),
        (dict(method="hierarchy", locator="nearest"), "unknown variant `nearest`"),
        (dict(method="ray-shooting", max_iterations="many"), r"ray-shooting settings: invalid type: string \"many\", expected usize"),
        (dict(method="ray-shooting", tolerance=float("nan")), "tolerance must be finite"),
        (dict(method="ray-shooting", max_iterations=[1]), "setting max_iterations must be a number"),
    ],
)
def test_bad_settings_raise_the_library_message(kwargs, match):
    error = TypeError if kwargs.get("max_iterations") == [1] else ValueError
    with pytest.raises(error, match=match) as e:
        gf.prepare(pinch(), **kwargs)
    one_line(e)


def test_settings_reach_the_method():
    solver = gf.prepare(pinch(), method="hierarchy", tolerance=1e-3, locator="scan", epsilon=0.2)
    s = solver.settings
    assert (s["tolerance"], s["locator"], s["epsilon"]) == (1e-3, "scan", 0.2)
    assert solver.hierarchy.report["epsilon"] == 0.2
    assert solver.hierarchy.report["worst_gap"] <= 0.2 or solver.hierarchy.report["stop"] != "target"
    s = gf.prepare(pinch(), method="ray-shooting", max_iterations=7, warm_start=False).settings
    assert s["max_iterations"] == 7


def test_the_hierarchy_takes_grasps_that_are_not_force_closure():
    # Issue 18: hard fingers on one line cannot twist about it; the hierarchy builds (no interior:
    # the engine answers) and certifies the torque about the line as infeasible.
    h = gf.Hierarchy.build(pinch(mu_spin=0.0))
    assert h.report["shape"] == "engine", h.report
