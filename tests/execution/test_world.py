"""Execution in a world that is not the demonstration's: the simulator's fixed parts move, the
plan does not; the monitor reports deviations and recovers or stops."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import insertion_model, scene  # noqa: E402

from apo_contacts.features import FeatureTable  # noqa: E402
from apo_execution.config import ExecConfig, MonitorSettings  # noqa: E402
from apo_execution.execute import Execution, execute  # noqa: E402
from apo_execution.modelio import model_from_json  # noqa: E402
from apo_execution.render import frame_captions  # noqa: E402
from apo_execution.world import Displacement, random_displacement  # noqa: E402

APO = str(Path(sys.executable).parent / "apo")
MONITOR = ExecConfig(monitor=MonitorSettings(enabled=True))


def _path(sc, **kw):
    return model_from_json(insertion_model(**kw), table=FeatureTable(sc))


def test_displacement_moves_the_simulated_world_and_not_the_plan():
    sc = scene()
    w = Displacement(0.0003, -0.001, math.radians(0.5), grasp_rad=math.radians(0.3))
    plain, moved = Execution(sc, _path(sc)), Execution(sc, _path(sc), world=w)
    try:
        assert np.array_equal(plain.traj.q, moved.traj.q)  # validated and planned with the scene
        for a, b in zip(sc.fixed, moved.sim.scene.fixed, strict=True):
            assert np.allclose(b.polygon, w.points(a.polygon)) and not np.allclose(a.polygon, b.polygon)
        assert moved.scene is sc and moved.table.scene is sc
        q0 = moved.sim.state()[0]
        assert moved.sim.peg_pose()[2] == pytest.approx(q0[2] + w.grasp_rad, abs=1e-9)  # the grasp is turned
    finally:
        plain.close()
        moved.close()
    g = np.array([0.0, -0.02, 0.0])
    assert np.allclose(w.apply(g)[:2], w.points(g[None, :2])[0]) and w.apply(g)[2] == pytest.approx(w.dtheta)


def test_success_is_judged_in_the_displaced_world():
    sc = scene()
    res, _ = execute(sc, _path(sc), world=Displacement(0.0, -0.001, 0.0))  # floor 1 mm lower
    assert not res["success"] and not res["jammed"]  # ends where the model's goal is: 1 mm above the floor
    assert res["world"]["goal"] == pytest.approx([0.0, -0.021, 0.0])
    assert res["final_error"]["position_m"] == pytest.approx(1e-3, abs=2e-4)
    assert "monitor" not in res  # the field exists only when monitoring


def test_monitor_seats_on_a_floor_that_moved_away_and_says_so():
    sc = scene()
    res, _ = execute(sc, _path(sc), MONITOR, world=Displacement(0.0, -0.001, 0.0))
    devs = [e["deviation"] for e in res["monitor"]]
    assert "goal contact missing at its predicted place" in devs, res["monitor"]
    assert res["success"], res["monitor"]
    ev = next(e for e in res["monitor"] if e["deviation"].startswith("goal contact missing"))
    assert ev["expected"] == ["{ee:peg/e0|floor/e2}"] and ev["travelled_m"] == pytest.approx(1e-3, abs=2e-4)
    assert {"time", "expected", "seen", "action"} <= set(ev)


def test_a_wall_moved_into_the_path_is_an_unexpected_contact():
    sc = scene(half_gap=0.0105)  # 0.5 mm per side; the walls 0.8 mm to the right: the peg lands on the left one
    w = Displacement(0.0008, 0.0, 0.0)
    res, _ = execute(sc, _path(sc), world=w)
    assert not res["success"] and res["jammed"]  # without monitoring: jammed on the wall's top
    res, _ = execute(sc, _path(sc), MONITOR, world=w)
    first = res["monitor"][0]
    assert first["deviation"] == "unexpected contact" and first["seen"][0]["part"] == "left"
    assert res["success"], res["monitor"]  # slid off the wall's top into the hole
    assert not res["jammed"] and not res["stopped"]


def test_a_failed_run_ends_stopped_with_an_event_naming_the_deviation():
    sc = scene(half_gap=0.0105)
    res, _ = execute(sc, _path(sc), MONITOR, world=Displacement(0.006, 0.0, 0.0))  # beyond any search
    assert not res["success"] and res["stopped"] and not res["jammed"]
    assert res["monitor"][-1]["action"] == "stop" and "recovery failed" in res["monitor"][-1]["deviation"]


def test_no_event_in_the_demonstrations_own_world():
    sc = scene(half_gap=0.0101)
    for mode in ("position", "hybrid"):
        res, _ = execute(sc, _path(sc), MONITOR.with_(mode=mode))
        assert res["success"] and res["monitor"] == [], (mode, res["monitor"])


def test_generator_draws_within_the_stated_ranges_reproducibly():
    rng = np.random.default_rng(5)
    ws = [random_displacement(rng) for _ in range(200)]
    assert max(w.offset_m for w in ws) <= 0.002 and max(abs(w.dtheta) for w in ws) <= math.radians(1.0)
    assert max(abs(w.grasp_rad) for w in ws) <= math.radians(1.0) and min(w.dtheta for w in ws) < 0 < max(w.dtheta for w in ws)
    assert random_displacement(np.random.default_rng(5)) == ws[0]


def test_filmstrip_captions_put_each_event_under_its_frame():
    frames = [(0.0, None), (1.0, None), (2.0, None)]
    ev = [{"time": 0.5, "deviation": "unexpected contact", "action": "recover: slide"},
          {"time": 1.5, "deviation": "recovery failed", "action": "stop"}]
    cap = frame_captions(frames, ev)
    assert cap[0] == [] and "unexpected contact: recover" in cap[1][0] and "stop" in cap[2][0]


def test_cli_displace_and_monitor(tmp_path):
    sc = scene()
    (tmp_path / "s.json").write_text(json.dumps(sc.to_json()))
    (tmp_path / "m.json").write_text(json.dumps(insertion_model()))
    r = subprocess.run([APO, "execute", "--scene", tmp_path / "s.json", "--model", tmp_path / "m.json",
                        "--displace", "0", "-0.001", "0", "--grasp-rotate", "0.002", "--monitor",
                        "--output", tmp_path / "r.json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    res = json.loads((tmp_path / "r.json").read_text())
    assert res["success"] and res["world"]["dy_m"] == -0.001 and res["world"]["grasp_rad"] == 0.002
    assert res["monitor"] and "monitor events" in r.stdout
