"""apo bag record / info / play round trips over DDS, and a recorder killed mid-way."""

import signal
import time

import pytest
import yaml
from graph_support import BUNDLED, Collector, apo_argv, run_apo, spin_until
from rclpy.serialization import deserialize_message

from apo_msgs_py import bag as bagio
from apo_msgs_py import topics

pytestmark = pytest.mark.graph
RECORDED = ["/logged/peg/pose", "/scene", "/demo/end"]


def decoded(records, names=None):
    return [(topic, deserialize_message(bytes(raw), topics.msg_class(ty)))
            for topic, ty, _, raw in records if names is None or topic in names]


def wait_count(path, n, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if (path / "metadata.yaml").exists():
            reader = bagio.BagReader(path)
            if sum(1 for _ in reader.messages()) >= n:
                return True
        time.sleep(0.1)
    return False


def test_record_info_play_give_identical_messages(tmp_path, started, rclpy_node):
    out = tmp_path / "rec"
    rec = started.start(apo_argv("bag", "record", *RECORDED, "-o", out))
    play = started.start(apo_argv("bag", "play", BUNDLED, "--rate", "8", "--topics", *RECORDED,
                                  "--wait-for-subscribers", "--delay", "0.5"))
    assert play.wait(120) == 0, play.stdout.read()
    assert wait_count(out, 66)
    assert started.stop(rec) == 0, rec.stdout.read()

    info = run_apo("bag", "info", out)
    assert info.returncode == 0, info.stderr
    assert "Messages:          66" in info.stdout
    assert "Topic: /logged/peg/pose | Type: geometry_msgs/msg/PoseStamped | Count: 64" in info.stdout
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    qos = {r["topic_metadata"]["name"]: r["topic_metadata"]["offered_qos_profiles"][0]
           for r in meta["topics_with_message_count"]}
    assert qos["/scene"]["durability"] == "transient_local" and qos["/logged/peg/pose"]["reliability"] == "reliable"

    original = decoded(bagio.read_bag(BUNDLED), RECORDED)
    recorded = decoded(bagio.read_bag(out))
    key = lambda rows: sorted(rows, key=lambda r: r[0])  # noqa: E731 (per-topic order is kept by sorted)
    assert key(recorded) == key(original)

    got = Collector(rclpy_node, ["/logged/peg/pose", "/demo/end"])
    play2 = started.start(apo_argv("bag", "play", out, "--rate", "8", "--wait-for-subscribers",
                                   "/logged/peg/pose", "/demo/end", "--delay", "0.5"))
    assert spin_until(rclpy_node, lambda: len(got.msgs["/logged/peg/pose"]) == 64 and got.msgs["/demo/end"])
    assert play2.wait(60) == 0
    poses = [m for t, m in original if t == "/logged/peg/pose"]
    assert got.decoded("/logged/peg/pose") == poses


def test_killed_recorder_leaves_a_readable_bag(tmp_path, started):
    out = tmp_path / "killed"
    rec = started.start(apo_argv("bag", "record", "/logged/peg/pose", "-o", out))
    play = started.start(apo_argv("bag", "play", BUNDLED, "--rate", "1", "--topics", "/logged/peg/pose",
                                  "--wait-for-subscribers", "--delay", "0.3"))
    assert wait_count(out, 10)
    rec.send_signal(signal.SIGKILL)
    rec.wait(10)
    started.stop(play)
    reader = bagio.BagReader(out)
    got = decoded(list(reader.messages()))
    assert len(got) >= 10 and reader.damage and "truncated" in reader.damage
    original = decoded(bagio.read_bag(BUNDLED), ["/logged/peg/pose"])
    assert got == original[: len(got)]
    info = run_apo("bag", "info", out)
    assert info.returncode == 2 and f"Messages:          {len(got)}" in info.stdout
    assert f"{len(got)} messages before it are readable" in info.stderr
