"""Smoothing, standoff, contact extent, clearance scenes and the OMPL planner."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import scene  # noqa: E402

from apo_contacts.collision import penetration_depth  # noqa: E402
from apo_contacts.contacts import Contact  # noqa: E402
from apo_contacts.features import FeatureTable  # noqa: E402
from apo_execution.contact_geom import active, distance_rows, standoff_path  # noqa: E402
from apo_execution.modelio import model_from_json  # noqa: E402
from apo_execution.smooth import savgol, savgol_coefficients  # noqa: E402

WALL = Contact("ee", "peg/e1", "right/e3")
FLOOR = Contact("ee", "peg/e0", "floor/e2")


def test_savgol_known_weights_and_polynomials():
    assert np.allclose(savgol_coefficients(5, 2) * 35, [-3, 12, 17, 12, -3])
    x = np.linspace(0, 1, 40)
    quad = np.c_[2 * x**2 - x, 1 - x**2]
    assert np.allclose(savgol(quad, 9, 2), quad, atol=1e-12)  # ends included
    noise = np.random.default_rng(0).normal(0, 1, 2000)
    assert 0.45 < savgol(noise, 9, 2).std() < 0.55  # sqrt(sum c^2) = 0.505 for (9, 2)


def _wall_model(half_gap=0.0102, depth=0.02):
    """Slide down the right wall, flush (ee), then onto the floor; free approach before."""
    xs = half_gap - 0.01
    free = [[0.1 * i, -0.02 + 0.02 * i / 10, 0.01, 0.0] for i in range(10)]  # ends flush above the hole
    free = [[t, x if x < xs else xs, y, th] for t, x, y, th in free]
    wall = [[1.0 + 0.1 * i, xs, 0.01 - (0.01 + depth) * i / 20, 0.0] for i in range(21)]
    rows = free + wall
    obs = [{"t": r[0], "segment": 0 if i < 10 else 1, "corrected": r[1:]} for i, r in enumerate(rows)]
    obs[-1]["segment"] = 2
    segs = [{"contacts": [], "start": rows[0][1:], "end": rows[10][1:]},
            {"contacts": [WALL.to_json()], "start": rows[10][1:], "end": rows[-1][1:]},
            {"contacts": [WALL.to_json(), FLOOR.to_json()], "start": rows[-1][1:], "end": rows[-1][1:]}]
    return {"scene": "peg-in-hole", "observations": obs, "segments": segs, "path": rows}


def test_standoff_keeps_off_modeled_surfaces_only():
    sc = scene(half_gap=0.0102)
    tab = FeatureTable(sc)
    path = model_from_json(_wall_model(), table=tab)
    q = standoff_path(tab, path, 2e-5)
    for i in np.flatnonzero(path.segment_of >= 1):
        g, _ = distance_rows(tab, path.segments[path.segment_of[i]].contacts, q[i])
        assert np.allclose(g, 2e-5, atol=1e-9)
    assert np.allclose(q[:5], path.q[:5])  # far free samples unchanged
    assert np.all(q[:, 0] <= path.q[:, 0].max() - 2e-5 + 1e-12)  # the approach never ends flush
    assert penetration_depth(tab, q).max() == 0


def test_contact_extent():
    tab = FeatureTable(scene(half_gap=0.0102))
    assert active(tab, WALL, np.array([0.0002, -0.01, 0.0]))
    assert not active(tab, WALL, np.array([0.0002, 0.002, 0.0]))  # edge above the wall's top
    assert active(tab, Contact("ve", "peg/v0", "left/e2"), np.array([-0.005, 0.0, 0.0]))
    assert not active(tab, Contact("ve", "peg/v0", "left/e2"), np.array([0.005, 0.0, 0.0]))


def test_clearance_scene_moves_the_walls():
    from apo_execution.bench import clearance_scene

    sc = clearance_scene(0.2e-3)
    left, right = sc.fixed_body("left").polygon, sc.fixed_body("right").polygon
    assert right[:, 0].min() - left[:, 0].max() == pytest.approx(0.0202)


def test_bench_failure_line_says_whether_the_model_goal_was_off():
    from apo_execution.bench import METHODS, _failure_line

    ok = {"success": True, "refused": False, "jammed": False, "final_error": {"position_m": 1e-5}}
    off = {"success": False, "refused": False, "jammed": False, "final_error": {"position_m": 1.3e-3}}
    rec = {m: ok for m in METHODS}
    rec["about"] = {"model_goal_vs_true": {"position_m": 1.31e-3, "theta_rad": 0.0},
                    "final_segment": {"contacts": "{ee:peg/e1|right/e3}", "dimension": 1, "observations": [59, 63]}}
    assert _failure_line("cell", 4, rec) is None
    rec["model"] = off
    rec["raw"] = off  # a baseline's failure is not the model's
    line = _failure_line("cell", 4, rec)
    assert "model ended 1.30 mm off" in line and "modeled goal 1.31 mm" in line and "frames 59-63" in line
    assert "model-hybrid" not in line and "raw" not in line


def test_planner_finds_a_valid_path_through_a_wide_hole():
    pytest.importorskip("ompl")
    from apo_execution.plan import plan_insertion
    from apo_execution.validate import densify

    sc = scene(half_gap=0.013)  # 6 mm clearance: solved in well under a second
    res = plan_insertion(sc, (-0.03, 0.03, 0.0), (0.0, -0.02, 0.0), time_limit_s=20.0, range_m=0.01)
    assert res["solved"] and res["checks"] > 0
    q, _ = densify(res["path"], 1e-5, FeatureTable(sc).m_radius)
    assert penetration_depth(FeatureTable(sc), q).max() <= 1e-6
    assert np.allclose(res["path"][-1], [0.0, -0.02, 0.0], atol=1e-9)


def test_standoff_ignores_a_next_wall_the_part_is_not_beside():
    # the free approach passes over the right block, beyond the infinite line of the wall it
    # will slide down next but above the wall's top: that wall is not near, nothing moves
    sc = scene(half_gap=0.0102)
    tab = FeatureTable(sc)
    model = _wall_model()
    over = [[0.1 * i, 0.0008, 0.012 - 0.0008 * i, 0.0] for i in range(10)]  # y 12 -> 4.8 mm
    model["path"] = over + model["path"][10:]
    for i, r in enumerate(over):
        model["observations"][i]["corrected"] = r[1:]
    model["segments"][0]["start"] = over[0][1:]
    path = model_from_json(model, table=tab)
    free = np.flatnonzero(path.segment_of == 0)
    assert penetration_depth(tab, path.q[free]).max() == 0
    assert not any(active(tab, WALL, q) for q in path.q[free])
    q = standoff_path(tab, path, 2e-5)
    assert np.array_equal(q[free], path.q[free])
