"""The node graph on a replayed bag equals the offline ``apo model`` of the same poses."""

import json

import numpy as np
import pytest
from graph_support import BUNDLED, Collector, apo_argv, run_apo, spin_until
from rclpy.serialization import deserialize_message

from apo_bringup import launch
from apo_contacts.detect import detect_contacts
from apo_contacts.features import FeatureTable
from apo_contacts.scene import scene_from_json
from apo_msgs_py import bag as bagio
from apo_msgs_py import convert as cv
from apo_msgs_py import topics
from apo_msgs_py.cli_bag import poses_of

pytestmark = pytest.mark.graph
TOL = 1e-9
WATCHED = ["/tracker/peg/pose", "/contacts", "/model/segments", "/model/json", "/model/path", "/clock"]


@pytest.fixture(scope="module")
def replay(rclpy_node, tmp_path_factory):
    """Run tracker + contact_detector + path_modeler, replay the bundled bag at 8x with /clock."""
    procs = launch.graph_procs(use_sim_time=True, executor=False)
    launcher = launch.Launcher(procs, echo=False).start()
    got = Collector(rclpy_node, WATCHED)
    got.wait_matched(rclpy_node, [n for n in WATCHED if n != "/clock"])  # /clock: the player's, started below
    player = None
    try:
        from graph_support import Started

        s = Started()
        player = s.start(apo_argv("bag", "play", BUNDLED, "--clock", "--rate", "8", "--wait-for-subscribers",
                                  "/logged/peg/pose", "/tracker/peg/pose:2", "/contacts:2", "/demo/end",
                                  "/scene:2", "--delay", "2"))
        outputs = ("/model/json", "/model/path")

        def finished():
            final = got.msgs["/model/segments"] and cv.segments_from_msg(got.decoded("/model/segments")[-1])["final"]
            return (final and all(got.msgs[n] for n in outputs)) or not launcher.poll()

        done = spin_until(rclpy_node, finished) and all(got.msgs[n] for n in outputs)
        play_out = player.communicate(timeout=60)[0]
        got.drain(rclpy_node)
        assert done, "no model/json from the graph:\n" + "\n".join(sum((p.lines for p in procs), []))
        assert player.returncode == 0, play_out
        yield got, procs, tmp_path_factory.mktemp("offline")
    finally:
        if player and player.poll() is None:
            player.kill()
        launcher.stop()
    for p in procs:  # clean shutdown: exit 0 and no traceback
        assert p.popen.returncode == 0, (p.name, p.lines)
        assert not any("Traceback" in line for line in p.lines), (p.name, p.lines)


def bag_poses():
    return poses_of(bagio.read_bag(BUNDLED, ["/logged/peg/pose"]), "/logged/peg/pose")


def test_every_pose_arrives_on_the_tracker_topic_unchanged(replay):
    got, _, _ = replay
    t, poses = bag_poses()
    msgs = got.decoded("/tracker/peg/pose")
    assert len(msgs) == 64
    for ti, q, msg in zip(t, poses, msgs, strict=True):
        tm, qm = cv.pose_stamped_from_msg(msg, near=q[2])
        assert tm == ti and np.array_equal(qm, q)


def test_contact_sets_are_those_of_detect_contacts(replay):
    got, _, _ = replay
    t, poses = bag_poses()
    sets = [cv.contact_set_from_msg(m) for m in got.decoded("/contacts")]
    assert [s["index"] for s in sets] == list(range(64))
    assert np.array_equal(np.array([s["pose"] for s in sets]), poses)
    scene_raw = bagio.read_bag(BUNDLED, ["/scene"])[0][3]
    scene = scene_from_json(cv.json_from_msg(deserialize_message(scene_raw, topics.SCENE.msg_class())))
    expected = detect_contacts(FeatureTable(scene), poses, scene.tolerances)
    assert [s["contacts"] for s in sets] == expected
    assert any(expected) and not all(expected)  # the demonstration has free and contact frames


def _same_model(a, b):
    assert len(a["segments"]) == len(b["segments"])
    for sa, sb in zip(a["segments"], b["segments"], strict=True):
        assert sorted(map(json.dumps, sa["contacts"])) == sorted(map(json.dumps, sb["contacts"]))
        assert sa["observations"] == sb["observations"] and sa["feature"] == sb["feature"]
        assert sa["dimension"] == sb["dimension"]
        assert np.allclose(sa["start"], sb["start"], atol=TOL, rtol=0)
        assert np.allclose(sa["end"], sb["end"], atol=TOL, rtol=0)
    assert [o["segment"] for o in a["observations"]] == [o["segment"] for o in b["observations"]]
    assert np.allclose([o["corrected"] for o in a["observations"]], [o["corrected"] for o in b["observations"]],
                       atol=TOL, rtol=0)
    assert np.allclose(a["path"], b["path"], atol=TOL, rtol=0)


def test_graph_model_equals_offline_apo_model(replay):
    got, _, tmp = replay
    graph_model = cv.json_from_msg(got.decoded("/model/json")[-1])
    r = run_apo("bag", "export", BUNDLED, "--csv", tmp / "obs.csv", "--scene", tmp / "scene.json")
    assert r.returncode == 0, r.stderr
    r = run_apo("model", "--scene", tmp / "scene.json", "--observations", tmp / "obs.csv", "--output",
                tmp / "model.json", "--quiet")
    assert r.returncode == 0, r.stderr
    offline = json.loads((tmp / "model.json").read_text())
    assert len(offline["segments"]) >= 3
    _same_model(graph_model, offline)


def test_segments_and_path_topics_carry_the_model(replay):
    got, _, _ = replay
    model = cv.json_from_msg(got.decoded("/model/json")[-1])
    final = cv.segments_from_msg(got.decoded("/model/segments")[-1])
    assert final["final"] and final["observations"] == 64
    _same_model({**model, "segments": final["segments"]}, model)
    so_far = [cv.segments_from_msg(m) for m in got.decoded("/model/segments")[:-1]]
    # one update per observation, but the topic is latched with depth 1: a listener that is
    # slow (a loaded machine) may see only some of them, always in order and never final
    counts = [s["observations"] for s in so_far]
    assert counts == sorted(set(counts)) and set(counts) <= set(range(1, 65))
    assert not any(s["final"] for s in so_far)
    path = cv.path_from_msg(got.decoded("/model/path")[-1], near=model["path"][0][3])
    assert np.abs(path - np.array(model["path"])).max() < TOL


def test_replay_publishes_clock_over_the_bag_span(replay):
    got, _, _ = replay
    clock = [m.clock.sec + m.clock.nanosec * 1e-9 for m in got.decoded("/clock")]
    assert len(clock) > 10 and clock == sorted(clock)
    t, _ = bag_poses()
    assert clock[0] <= t[0] + 0.2 and clock[-1] >= t[-1]


def test_late_joiner_still_gets_the_latched_model(replay, started):
    """A process started after the model was published receives model/path and model/json."""
    got, _, _ = replay
    echo = started.start(apo_argv("topic", "echo", "/model/path", "--once", "--timeout", "60"))
    out = echo.communicate(timeout=90)[0]
    assert echo.returncode == 0 and "poses:" in out and out.rstrip().endswith("---"), out
    model = cv.json_from_msg(got.decoded("/model/json")[-1])
    first = f"x: {model['path'][0][1]!r}"
    assert first in out


@pytest.mark.skipif(not launch.has_module("apo_execution.executor_node"), reason="no executor node yet")
def test_late_joining_executor_receives_the_latched_path(replay, started, rclpy_node):
    """An executor started after the model was published still gets model/path and acts on it."""
    _, _, tmp = replay
    r = run_apo("bag", "export", BUNDLED, "--csv", tmp / "late.csv", "--scene", tmp / "late_scene.json")
    assert r.returncode == 0, r.stderr
    got = Collector(rclpy_node, ["/executor/status"])
    ex = started.start(launch.node_argv("apo_execution.executor_node", "executor",
                                        {"scene_file": str(tmp / "late_scene.json"), "real_time_factor": 50.0}))
    states = lambda: [cv.execution_status_from_msg(m)["state"] for m in got.decoded("/executor/status")]  # noqa: E731
    assert spin_until(rclpy_node, lambda: any(s != "waiting" for s in states())), (states(), ex.poll())
    assert {"executing", "refused", "done"} & set(states())  # it received the path: it ran or judged it
