"""Execution core: a valid path succeeds, invalid ones are refused without motion, stop halts."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely

sys.path.insert(0, str(Path(__file__).parent))
from helpers import insertion_model, scene  # noqa: E402

from apo_contacts.errors import InputError  # noqa: E402
from apo_contacts.features import FeatureTable  # noqa: E402
from apo_contacts.polygons import convex_pieces  # noqa: E402
from apo_execution.config import ExecConfig  # noqa: E402
from apo_execution.execute import Execution, execute  # noqa: E402
from apo_execution.geometry import penetration_depth  # noqa: E402
from apo_execution.modelio import model_from_json  # noqa: E402
from apo_execution.trajectory import parametrize  # noqa: E402

APO = str(Path(sys.executable).parent / "apo")


def _path(sc, **kw):
    return model_from_json(insertion_model(**kw), table=FeatureTable(sc))


@pytest.mark.parametrize("mode", ["position", "hybrid"])
def test_valid_path_succeeds_at_tight_clearance(mode):
    sc = scene(half_gap=0.0101)  # 0.1 mm per side
    res, _ = execute(sc, _path(sc), ExecConfig(mode=mode))
    assert res["success"] and not res["refused"] and not res["jammed"]
    assert res["final_error"]["position_m"] < 2e-4
    assert res["max_penetration_m"] < 5e-5  # no tunnelling
    assert res["tracking_error"]["max_position_m"] < 5e-4
    assert len(res["joint_states"]["t"]) > 10
    if mode == "hybrid":  # presses on the floor: 0.5 N reference - 10 kN/m x 0.02 mm standoff = 0.3 N
        assert 0.1 < res["segments"][1]["mean_contact_force_n"] < 1.0
    else:  # commanded 0.02 mm off the floor: no force
        assert res["segments"][1]["peak_contact_force_n"] < 0.1


def test_hybrid_mode_tracks_a_free_approach_that_hugs_the_wall_line():
    """Generated 0.2 mm hole (grid cell 0.2 mm, 0.2 mm / 0.1 deg noise, seed 4): the modeled
    approach runs 4-20 um inside the right wall's line. Under the impedance law in free space
    the gantry overshot it by 12 um, the peg's corner landed on the wall's top and it jammed;
    free space is now position-controlled in hybrid mode too."""
    import math

    from apo_execution.bench import demo_of, evaluate

    sc, demo, sxy = demo_of("grid", (0.2, 0.0002, math.radians(0.1)), 4)
    rec, _ = evaluate(sc, demo, sxy, ("model-hybrid",))
    assert rec["model-hybrid"]["success"] and not rec["model-hybrid"]["jammed"], rec["model-hybrid"]
    assert rec["model-hybrid"]["peak_contact_force_n"] < 5.0


def test_penetrating_path_is_refused_and_nothing_moves():
    sc = scene(half_gap=0.0101)
    ex = Execution(sc, _path(sc, x=0.001))  # 1 mm off: runs through the wall
    assert ex.done and ex.sim is None  # no simulation, no motion
    res = ex.result()
    assert res["refused"] and not res["success"] and res["moved"] is False
    assert "penetrates" in res["reason"] and res["reason"].startswith("path[")


@pytest.mark.parametrize("edit, word", [
    (lambda m: m["path"].__setitem__(30, [m["path"][30][0], 0.0, 0.09, 0.0]), "discontinuous"),
    (lambda m: [r.__setitem__(1, 0.5) for r in m["path"]], "joint limits"),
    (lambda m: m["segments"][1].__setitem__("start", [0.0, -0.01, 0.0]), "does not meet"),
])
def test_infeasible_paths_are_refused(edit, word):
    sc = scene()
    m = insertion_model()
    edit(m)
    res, _ = execute(sc, model_from_json(m, table=FeatureTable(sc)))
    assert res["refused"] and word in res["reason"]


def test_jagged_path_is_slowed_to_the_limits():
    rng = np.random.default_rng(1)
    q = np.c_[np.zeros(50), np.linspace(0.01, -0.02, 50), np.zeros(50)] + rng.normal(0, 5e-4, (50, 3)) * [1, 1, 0.01]
    traj = parametrize(q, (0.05, 0.05, 0.5), (0.5, 0.5, 5.0))
    assert np.all(traj.peak_velocity() <= np.array([0.05, 0.05, 0.5]) * (1 + 1e-6))
    assert np.all(traj.peak_acceleration() <= np.array([0.5, 0.5, 5.0]) * (1 + 1e-6))
    qs, _, _ = traj.sample(traj.t[7])
    assert np.allclose(qs, q[7])
    # the dense command agrees with the analytic peaks and never overshoots a sample per joint
    ts = np.arange(0.0, traj.duration, 1e-3)
    dense = np.array([traj.sample(x)[0] for x in ts])
    vel = np.diff(dense, axis=0) / 1e-3
    assert np.all(np.abs(vel).max(axis=0) <= np.array([0.05, 0.05, 0.5]) * 1.01)
    k = np.searchsorted(traj.t, ts, side="right") - 1
    lo = np.minimum(traj.q[k], traj.q[np.minimum(k + 1, len(traj.q) - 1)]) - 1e-12
    hi = np.maximum(traj.q[k], traj.q[np.minimum(k + 1, len(traj.q) - 1)]) + 1e-12
    assert np.all((dense >= lo) & (dense <= hi))


def test_malformed_model_names_the_field():
    m = insertion_model()
    m["path"][3][2] = float("nan")
    with pytest.raises(InputError, match=r"path\[3\]\[2\]"):
        model_from_json(m, "m.json")
    m = insertion_model()
    m["segments"][1]["contacts"][0]["fixed"] = "floor/e9"
    with pytest.raises(InputError, match="unknown feature"):
        model_from_json(m, "m.json", FeatureTable(scene()))


def test_stop_mid_path_halts_the_gantry():
    sc = scene()
    ex = Execution(sc, _path(sc))
    try:
        ex.advance(int(0.4 * ex.traj.duration / ex.dt))
        ex.stop()
        y_stop = ex.sim.peg_pose()[1]
        ex.advance(10**6)
        q, qd = ex.sim.state()
        res = ex.result()
    finally:
        ex.close()
    assert ex.done and res["stopped"] and not res["success"]
    assert abs(q[1] - y_stop) < 1e-3 and np.abs(qd).max() < 1e-3  # halted where it was, at rest
    assert res["final"][1] > -0.01  # far from the goal at y = -0.02


def test_convex_pieces_cover_a_nonconvex_polygon():
    poly = np.array([[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]], float)
    pieces = convex_pieces(poly)
    assert len(pieces) == 2
    for p in pieces:
        sp = shapely.Polygon(p)
        assert sp.exterior.is_ccw and abs(sp.convex_hull.area - sp.area) < 1e-12
    assert abs(shapely.union_all([shapely.Polygon(p) for p in pieces]).area - 5.0) < 1e-12


def test_penetration_depth_of_poses():
    tab = FeatureTable(scene(half_gap=0.0105))
    d = penetration_depth(tab, np.array([[0, 0.01, 0], [0.0008, -0.01, 0], [0, -0.0203, 0]]))
    assert d[0] == pytest.approx(0) and d[1] == pytest.approx(3e-4, abs=1e-9) and d[2] == pytest.approx(3e-4, abs=1e-9)


def test_cli_execute_writes_result_and_refuses(tmp_path):
    sc = scene()
    (tmp_path / "s.json").write_text(json.dumps(sc.to_json()))
    (tmp_path / "m.json").write_text(json.dumps(insertion_model()))
    (tmp_path / "bad.json").write_text(json.dumps(insertion_model(x=0.001)))
    r = subprocess.run([APO, "execute", "--scene", tmp_path / "s.json", "--model", tmp_path / "m.json",
                        "--output", tmp_path / "r.json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "r.json").read_text())
    for key in ("success", "goal", "final", "final_error", "peak_contact_force_n", "jammed", "refused", "reason",
                "duration_s"):
        assert key in res
    assert res["success"]
    r = subprocess.run([APO, "execute", "--scene", tmp_path / "s.json", "--model", tmp_path / "bad.json",
                        "--output", tmp_path / "rb.json"], capture_output=True, text=True)
    # one error line (pybullet's import banner, printed by whichever module imports it first, aside)
    lines = [ln for ln in r.stderr.strip().splitlines() if not ln.startswith("pybullet build time")]
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("apo execute: error:") and "refused" in lines[0]
    assert not (tmp_path / "rb.json").exists()  # refused: the robot did not move, nothing written
    m = insertion_model()
    m["path"][5][3] = float("nan")
    (tmp_path / "nan.json").write_text(json.dumps(m))
    r = subprocess.run([APO, "execute", "--scene", tmp_path / "s.json", "--model", tmp_path / "nan.json",
                        "--output", tmp_path / "rn.json"], capture_output=True, text=True)
    assert r.returncode == 2 and "nan.json: path[5][3]" in r.stderr and not (tmp_path / "rn.json").exists()


def test_penetration_between_samples_is_caught():
    from apo_execution.modelio import path_from_poses

    sc = scene()
    q = np.array([[-0.012, 0.003, 0.0], [0.0, -0.009, 0.0]])  # both ends free, the line cuts the wall corner
    assert penetration_depth(FeatureTable(sc), q).max() == 0
    res, _ = execute(sc, path_from_poses([0.0, 1.0], q))
    assert res["refused"] and res["reason"].startswith("path[0..1]: penetrates")
