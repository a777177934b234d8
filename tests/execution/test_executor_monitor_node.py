"""The executor node in a displaced world with monitoring: its events arrive on executor/monitor."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import insertion_model, scene  # noqa: E402

rclpy = pytest.importorskip("rclpy")
EXECUTOR = str(Path(sys.executable).parent / "executor")
DOMAIN = 100 + (os.getpid() + 37) % 100


def test_monitor_event_message_round_trip():
    from apo_msgs_py import convert as cv

    ev = {"time": 1.25, "deviation": "unexpected contact", "expected": ["{ee:peg/e0|floor/e2}"],
          "seen": [{"part": "left", "force_n": 2.5, "point": [0.01, 0.0], "normal": [0.0, 1.0]}],
          "action": "stop", "travelled_m": 0.003}
    msg = cv.monitor_event_to_msg(3.0, ev)
    assert msg.status[0].level == bytes([2]) and msg.status[0].message == "unexpected contact: stop"
    assert cv.monitor_event_from_msg(msg) == ev


def test_node_in_a_displaced_world_reports_monitor_events(tmp_path):
    from rclpy.node import Node

    from apo_msgs_py import convert as cv
    from apo_msgs_py import topics

    (tmp_path / "s.json").write_text(json.dumps(scene().to_json()))
    env = {**os.environ, "ROS_DOMAIN_ID": str(DOMAIN), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    proc = subprocess.Popen([EXECUTOR, "--ros-args", "-p", f"scene_file:={tmp_path / 's.json'}",
                             "-p", "real_time_factor:=2.0", "-p", "monitor:=true", "-p", "world_dy_m:=-0.001"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    os.environ.update({"ROS_DOMAIN_ID": str(DOMAIN), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    rclpy.init()
    node = Node("executor_monitor_test")
    got = {"status": [], "events": []}
    subs = [node.create_subscription(t.msg_class(), t.name, cb, t.qos_profile()) for t, cb in (
        (topics.EXECUTOR_STATUS, lambda m: got["status"].append(cv.execution_status_from_msg(m))),
        (topics.EXECUTOR_MONITOR, lambda m: got["events"].append(cv.monitor_event_from_msg(m))))]
    pubs = {t.name: node.create_publisher(t.msg_class(), t.name, t.qos_profile())
            for t in (topics.MODEL_JSON, topics.MODEL_PATH)}

    def wait(pred, timeout=60.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
            if pred():
                return True
        return False

    try:
        assert wait(lambda: any(s["state"] == "waiting" for s in got["status"])), "executor did not come up"
        assert wait(lambda: pubs["model/path"].get_subscription_count() > 0)
        model = insertion_model()
        pubs["model/json"].publish(cv.json_to_msg(model))
        pubs["model/path"].publish(cv.path_to_msg(model["path"]))
        assert wait(lambda: got["status"] and got["status"][-1]["state"] in ("done", "stopped"))
        wait(lambda: len(got["events"]) >= len(got["status"][-1]["fields"].get("monitor", [])), timeout=5.0)
        res = got["status"][-1]["fields"]
        assert res["success"] is True and res["world"]["dy_m"] == -0.001
        assert [e["deviation"] for e in got["events"]] == [e["deviation"] for e in res["monitor"]]
        assert "goal contact missing at its predicted place" in [e["deviation"] for e in got["events"]]
    finally:
        del subs
        node.destroy_node()
        rclpy.try_shutdown()
        proc.terminate()
        try:  # a loaded machine can take a while to tear the simulation down
            proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
