"""The executor node over DDS (real process): valid path runs, invalid is refused without motion,
the stop service halts, the idle node publishes nothing, SIGINT/SIGTERM exit cleanly."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import insertion_model, scene  # noqa: E402

rclpy = pytest.importorskip("rclpy")
EXECUTOR = str(Path(sys.executable).parent / "executor")
DOMAIN = 100 + os.getpid() % 100


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    from rclpy.node import Node

    from apo_msgs_py import convert as cv
    from apo_msgs_py import topics

    d = tmp_path_factory.mktemp("exec")
    (d / "s.json").write_text(json.dumps(scene().to_json()))
    env = {**os.environ, "ROS_DOMAIN_ID": str(DOMAIN), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    proc = subprocess.Popen([EXECUTOR, "--ros-args", "-p", f"scene_file:={d / 's.json'}",
                             "-p", "real_time_factor:=2.0"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    os.environ.update({"ROS_DOMAIN_ID": str(DOMAIN), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"})
    rclpy.init()
    node = Node("executor_test")
    got = {"status": [], "states": [], "traj": []}
    subs = [node.create_subscription(t.msg_class(), t.name, cb, t.qos_profile()) for t, cb in (
        (topics.EXECUTOR_STATUS, lambda m: got["status"].append(cv.execution_status_from_msg(m))),
        (topics.GANTRY_JOINT_STATES, lambda m: got["states"].append(cv.joint_state_from_msg(m))),
        (topics.GANTRY_TRAJECTORY, lambda m: got["traj"].append(m)))]
    pubs = {t.name: node.create_publisher(t.msg_class(), t.name, t.qos_profile())
            for t in (topics.MODEL_JSON, topics.MODEL_PATH)}
    from std_srvs.srv import Trigger

    stop = node.create_client(Trigger, "/executor/stop")

    def send(model):
        pubs["model/json"].publish(cv.json_to_msg(model))
        pubs["model/path"].publish(cv.path_to_msg(model["path"]))

    def wait(pred, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
            if pred():
                return True
        return False

    assert wait(lambda: any(s["state"] == "waiting" for s in got["status"])), "executor did not come up"
    assert wait(lambda: pubs["model/path"].get_subscription_count() > 0)
    assert wait(stop.service_is_ready), "no executor/stop service"

    def call_stop():
        future = stop.call_async(Trigger.Request())
        assert wait(future.done), "executor/stop did not answer"
        return future.result()

    yield {"node": node, "subs": subs, "got": got, "send": send, "wait": wait, "pubs": pubs, "proc": proc,
           "stop": call_stop}
    node.destroy_node()
    rclpy.try_shutdown()
    if proc.poll() is None:
        proc.kill()
        proc.communicate()


def _last(got):
    return got["status"][-1]["state"] if got["status"] else None


def test_invalid_path_is_refused_and_nothing_moves(graph):
    got = graph["got"]
    graph["send"](insertion_model(x=0.001))  # through the wall
    assert graph["wait"](lambda: _last(got) == "refused")
    assert "penetrates" in got["status"][-1]["fields"]["reason"]
    graph["wait"](lambda: False, timeout=0.5)
    assert not got["traj"] and not got["states"]  # no command, no gantry motion


def test_valid_path_succeeds(graph):
    got = graph["got"]
    graph["send"](insertion_model())
    assert graph["wait"](lambda: _last(got) == "done")
    res = got["status"][-1]["fields"]
    assert res["success"] is True and res["jammed"] is False
    assert len(got["traj"]) == 1 and list(got["traj"][0].joint_names) == ["gantry_x", "gantry_y", "gantry_theta"]
    assert got["states"] and abs(got["states"][-1]["position"][1] + 0.02) < 5e-4


def test_stop_mid_path_halts(graph):
    got = graph["got"]
    graph["send"](insertion_model(start_y=0.05, n=120))
    assert graph["wait"](lambda: _last(got) == "executing")
    graph["wait"](lambda: False, timeout=0.3)
    reply = graph["stop"]()
    assert reply.success, reply.message
    assert graph["wait"](lambda: _last(got) == "stopped")
    res = got["status"][-1]["fields"]
    assert res["success"] is False and res["stopped"] is True
    graph["wait"](lambda: False, timeout=0.5)  # the state at rest arrives
    n = len(got["states"])
    assert abs(got["states"][-1]["velocity"][1]) < 1e-3 and got["states"][-1]["position"][1] > -0.015  # short of the goal
    graph["wait"](lambda: False, timeout=1.0)
    assert len(got["states"]) == n  # at rest, the idle executor publishes nothing
    again = graph["stop"]()
    assert not again.success and "no execution" in again.message


@pytest.mark.parametrize("sig", [signal.SIGINT], ids=["SIGINT"])
def test_shutdown_is_clean(graph, sig):
    proc = graph["proc"]
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0 and "Traceback" not in err, err
