"""A node started after the frames went by still gets the whole demonstration ("history" QoS).

The player can confirm only its own writers' matches; a link between two other nodes (tracker
-> contact detector) may match late under load, and a volatile reader then never receives the
frames sent before. The per-frame topics are transient local with a long history instead.
"""

import json

import pytest
from graph_support import BUNDLED, Collector, Started, apo_argv, spin_until
from rclpy.serialization import deserialize_message

from apo_bringup import launch
from apo_msgs_py import bag as bagio
from apo_msgs_py import convert as cv
from apo_msgs_py import topics

pytestmark = pytest.mark.graph


def test_a_contact_detector_started_after_the_replay_gets_every_pose(rclpy_node, tmp_path):
    raw = bagio.read_bag(BUNDLED, ["/scene"])[0][3]
    scene_file = tmp_path / "scene.json"  # the player is gone when the detector starts: no latched scene
    scene_file.write_text(json.dumps(cv.json_from_msg(deserialize_message(raw, topics.SCENE.msg_class()))))
    s = Started()
    tracker = launch.Launcher([launch.Proc("tracker", launch.node_argv("apo_perception.tracker_node", "tracker", {}))],
                              echo=False).start()
    late = None
    try:
        got = Collector(rclpy_node, ["/tracker/peg/pose", "/contacts"])
        player = s.start(apo_argv("bag", "play", BUNDLED, "--rate", "8", "--topics", "/logged/peg/pose", "/scene",
                                  "--wait-for-subscribers", "/logged/peg/pose"))
        assert player.wait(timeout=120) == 0, player.stdout.read()
        assert spin_until(rclpy_node, lambda: len(got.msgs["/tracker/peg/pose"]) == 64)
        # only now the contact detector: every pose went out before it existed
        late = launch.Launcher([launch.Proc("contact_detector", launch.node_argv(
            "apo_msgs_py.contact_detector_node", "contact_detector", {"scene_file": str(scene_file)}))],
            echo=False).start()
        assert spin_until(rclpy_node, lambda: len(got.msgs["/contacts"]) >= 64), \
            f"{len(got.msgs['/contacts'])} contact sets from a late contact detector"
        got.drain(rclpy_node)
        assert [cv.contact_set_from_msg(m)["index"] for m in got.decoded("/contacts")] == list(range(64))
    finally:
        for launcher in (late, tracker):
            if launcher is not None:
                launcher.stop()
        s.stop_all()
