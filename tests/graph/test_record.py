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
    from mcap.reader import make_reader

    with open(next(out.glob("*.mcap")), "rb") as f:  # an indexed reader (Foxglove's way) reads it all
        indexed = make_reader(f)
        assert indexed.get_summary().chunk_indexes and sum(1 for _ in indexed.iter_messages()) == 66
        assert [m.name for m in indexed.iter_metadata()] == ["rosbag2"]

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


def test_killed_recording_loses_only_its_last_chunk_and_reindex_completes_it(tmp_path, started):
    """A recording of a real publisher cut by SIGKILL: its complete chunks (closed at least once a
    second) are on disk and metadata.yaml counts them; after ``apo bag reindex`` rosbags and
    mcap's indexed reader read them all."""
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    out = tmp_path / "killed"
    rec = started.start(apo_argv("bag", "record", "/logged/peg/pose", "-o", out))
    play = started.start(apo_argv("bag", "play", BUNDLED, "--rate", "1", "--topics", "/logged/peg/pose",
                                  "--wait-for-subscribers", "--delay", "0.3"))
    assert wait_count(out, 10)
    rec.send_signal(signal.SIGKILL)
    rec.wait(10)
    started.stop(play)
    with pytest.raises(Exception):  # noqa: B017,PT011 - no summary yet: the standard reader refuses it
        with AnyReader([out]) as r:
            list(r.messages())
    reader = bagio.BagReader(out)
    got = decoded(list(reader.messages()))
    original = decoded(bagio.read_bag(BUNDLED), ["/logged/peg/pose"])
    first = original.index(got[0])  # a reader can match its writer after the first messages went out
    assert len(got) >= 10 and got == original[first: first + len(got)]
    assert reader.damage and "truncated" in reader.damage

    fixed = run_apo("bag", "reindex", out)
    assert fixed.returncode == 0 and f"{len(got)} messages indexed" in fixed.stdout, fixed.stdout + fixed.stderr
    with AnyReader([out], default_typestore=bagio.typestore()) as r:
        assert decoded([(c.topic, c.msgtype, t, raw) for c, t, raw in r.messages()]) == got
    with open(next(out.glob("*.mcap")), "rb") as f:
        indexed = make_reader(f)
        assert indexed.get_summary() is not None and sum(1 for _ in indexed.iter_messages()) == len(got)
        assert [m.name for m in indexed.iter_metadata()] == ["rosbag2"]
    info = run_apo("bag", "info", out)
    assert info.returncode == 0 and f"Messages:          {len(got)}" in info.stdout, info.stdout + info.stderr
    qos = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"][
        "topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"]
    assert len(qos) == 1 and qos[0]["reliability"] == "reliable"  # what the player's publisher offers
