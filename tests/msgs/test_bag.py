"""Bag IO: bags read back by rosbags and mcap's indexed reader, killed recordings, damage handling."""

import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from rclpy.serialization import deserialize_message, serialize_message

from apo_msgs_py import bag as bagio
from apo_msgs_py import convert as cv
from apo_msgs_py import topics

REPO = Path(__file__).resolve().parents[2]
BUNDLED = REPO / "bags" / "peg_in_hole_poses"


def decoded(records):
    """(topic, t_ns, decoded message) of raw records (compare messages, never CDR bytes)."""
    return [(topic, t, deserialize_message(bytes(raw), topics.msg_class(type_name)))
            for topic, type_name, t, raw in records]


def rosbags_records(path):
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(path)], default_typestore=bagio.typestore()) as r:
        return [(c.topic, c.msgtype, t, raw) for c, t, raw in r.messages()]


def small_records(n=5):
    out = [("/scene", topics.SCENE.type, 0, serialize_message(cv.json_to_msg({"name": "x"})))]
    for i in range(n):
        msg = cv.pose_stamped_to_msg(0.1 * (i + 1), [0.001 * i, 0.002, 0.01 * i])
        out.append(("/logged/peg/pose", topics.logged_pose("peg").type, int(1e8) * (i + 1), serialize_message(msg)))
    return out


def test_written_bag_reads_back_with_rosbags_and_mcap(tmp_path):
    recs = small_records()
    bagio.write_bag(tmp_path / "b", recs, custom_data={"k": "v"})
    meta = yaml.safe_load((tmp_path / "b" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap" and meta["message_count"] == 6
    qos = {r["topic_metadata"]["name"]: r["topic_metadata"]["offered_qos_profiles"][0]
           for r in meta["topics_with_message_count"]}
    assert qos["/scene"]["durability"] == "transient_local" and qos["/logged/peg/pose"]["reliability"] == "reliable"
    back = bagio.read_bag(tmp_path / "b")
    assert decoded(back) == decoded(recs)
    assert decoded(rosbags_records(tmp_path / "b")) == decoded(recs)


def test_write_bag_refuses_to_overwrite(tmp_path):
    (tmp_path / "b").mkdir()
    with pytest.raises(bagio.BagError, match="exists already"):
        bagio.write_bag(tmp_path / "b", small_records())


def test_recorder_bag_reads_back_with_rosbags(tmp_path):
    rec = bagio.Recorder(tmp_path / "r")
    recs = small_records()
    for topic, type_name, t, raw in recs:
        rec.add_topic(topic, type_name)
        rec.write(topic, t, raw)
    rec.close()
    assert decoded(rosbags_records(tmp_path / "r")) == decoded(recs)
    info = bagio.BagReader(tmp_path / "r").info()
    assert info["complete"] and info["count"] == 6
    assert info["metadata"]["message_count"] == 6


def _indexed(path):
    """(messages, metadata record names, chunk count) through mcap's indexed reader (summary)."""
    from mcap.reader import make_reader

    mcap = next(Path(path).glob("*.mcap"))
    with open(mcap, "rb") as f:
        r = make_reader(f)
        summary = r.get_summary()
        assert summary is not None  # an indexed reader needs the summary
        msgs = [(ch.topic, m.log_time, m.data) for _, ch, m in r.iter_messages(log_time_order=False)]
        meta = {m.name: m.metadata for m in r.iter_metadata()}
        return msgs, meta, len(summary.chunk_indexes)


def test_recorder_writes_chunked_indexed_mcap_as_rosbag2(tmp_path):
    rec = bagio.Recorder(tmp_path / "r", chunk_bytes=300)
    recs = [(t.lstrip("/"), ty, ns, raw) for t, ty, ns, raw in small_records()]  # relative names given
    for topic, type_name, t, raw in recs:
        rec.add_topic(topic, type_name)
        rec.write(topic, t, raw)
    rec.close()
    msgs, meta, chunks = _indexed(tmp_path / "r")
    assert chunks > 1 and [(t, ns, bytes(d)) for t, ns, d in msgs] == [("/" + t, ns, raw) for t, _, ns, raw in recs]
    stored = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
    assert stored["message_count"] == 6 and stored["ros_distro"] == "jazzy"
    assert [r["topic_metadata"]["name"] for r in stored["topics_with_message_count"]] == ["/scene", "/logged/peg/pose"]
    assert decoded(rosbags_records(tmp_path / "r")) == decoded(small_records())


def test_killed_recorder_loses_only_its_last_chunk_and_reindex_completes_it(tmp_path):
    from rosbags.highlevel import AnyReader

    script = (
        "import os, signal, sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from test_bag import small_records\n"
        "from apo_msgs_py import bag as bagio\n"
        "rec = bagio.Recorder(sys.argv[1], chunk_bytes=1000)\n"
        "for topic, ty, t, raw in small_records(40):\n"
        "    rec.add_topic(topic, ty); rec.write(topic, t, raw)\n"
        "os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    proc = subprocess.run([sys.executable, "-c", script, str(tmp_path / "k")], capture_output=True)
    assert proc.returncode == -signal.SIGKILL
    with pytest.raises(Exception):  # noqa: B017,PT011 - no summary/footer: the standard reader refuses it
        with AnyReader([tmp_path / "k"]) as r:
            list(r.messages())
    reader = bagio.BagReader(tmp_path / "k")
    got = list(reader.messages())
    whole = small_records(40)
    per_chunk = 1000 // (len(whole[1][3]) + 31) + 1
    assert 41 - per_chunk <= len(got) < 41 and decoded(got) == decoded(whole[: len(got)])

    fixed = run_apo("bag", "reindex", tmp_path / "k")
    assert fixed.returncode == 0, fixed.stderr
    assert f"{len(got)} messages indexed" in fixed.stdout
    assert decoded(rosbags_records(tmp_path / "k")) == decoded(got)
    msgs, meta, _ = _indexed(tmp_path / "k")
    assert len(msgs) == len(got) and "rosbag2" in meta
    info = bagio.BagReader(tmp_path / "k").info()
    assert info["complete"] and info["metadata"]["message_count"] == len(got)


def test_topics_select_by_relative_or_qualified_name():
    assert bagio.read_bag(BUNDLED, ["scene"]) == bagio.read_bag(BUNDLED, ["/scene"])
    assert len(bagio.read_bag(BUNDLED, ["logged/peg/pose", "/demo/end"])) == 65


def test_every_bundled_bag_stores_qualified_names_and_jazzy():
    for path in sorted((REPO / "bags").iterdir()):
        if not path.is_dir():
            continue
        meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        names = [r["topic_metadata"]["name"] for r in meta["topics_with_message_count"]]
        assert meta["ros_distro"] == "jazzy" and all(n.startswith("/") for n in names), path
        msgs, rec, _ = _indexed(path)
        assert {t for t, _, _ in msgs} == set(names) and len(msgs) == meta["message_count"] and "rosbag2" in rec


def test_bundled_bag_holds_the_demonstration():
    info = bagio.BagReader(BUNDLED).info()
    counts = {t.name: t.count for t in info["topics"]}
    assert info["complete"]
    assert counts["/logged/peg/pose"] == counts["/ground_truth/peg/pose"] == counts["/ground_truth/contacts"] == 64
    assert counts["/scene"] == 1 and counts["/demo/end"] == 1
    assert len(rosbags_records(BUNDLED)) == info["count"]


def _copy_bag(tmp_path):
    dst = tmp_path / "copy"
    shutil.copytree(BUNDLED, dst)
    return dst, next(dst.glob("*.mcap"))


def test_truncated_bag_reads_up_to_the_damage(tmp_path):
    dst, mcap = _copy_bag(tmp_path)
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])
    reader = bagio.BagReader(dst)
    got = list(reader.messages())
    assert reader.damage and "MCAP" in reader.damage
    whole = bagio.read_bag(BUNDLED)
    assert 0 < len(got) < len(whole)  # records of the cut chunk are salvaged
    assert decoded(got) == decoded(whole[: len(got)])
    with pytest.raises(bagio.BagError, match=str(dst)):
        bagio.read_bag(dst)


def test_corrupt_bag_is_reported(tmp_path):
    dst, mcap = _copy_bag(tmp_path)
    data = bytearray(mcap.read_bytes())
    second = 17 + int.from_bytes(data[9:17], "little")  # magic (8) + header record: the next record
    data[second + 1: second + 9] = b"\xff" * 8  # its length field: garbage
    mcap.write_bytes(bytes(data))
    reader = bagio.BagReader(dst)
    list(reader.messages())
    assert reader.damage and reader.damage.startswith("corrupt MCAP")


@pytest.mark.parametrize("make, problem", [
    (lambda p: p.mkdir(), "not a bag folder"),
    (lambda p: p.write_text("x"), "not a bag folder or .mcap file"),
    (lambda p: None, "no such bag folder"),
    (lambda p: (p.mkdir(), (p / "metadata.yaml").write_text("a: [")), "metadata.yaml is not rosbag2 metadata"),
])
def test_not_a_bag(tmp_path, make, problem):
    path = tmp_path / "nobag"
    make(path)
    with pytest.raises(bagio.BagError, match=problem) as err:
        bagio.BagReader(path)
    assert str(err.value).startswith(str(path))


def test_missing_topic_is_named(tmp_path):
    with pytest.raises(bagio.BagError, match="no topic /nope"):
        bagio.read_bag(BUNDLED, ["/nope"])


def test_unknown_message_type_is_named(tmp_path):
    from mcap.writer import Writer

    (tmp_path / "u").mkdir()
    with open(tmp_path / "u" / "u_0.mcap", "wb") as f:
        w = Writer(f)
        w.start(profile="ros2")
        sid = w.register_schema("nope_msgs/msg/Thing", "ros2msg", b"int32 a\n")
        cid = w.register_channel("/thing", "cdr", sid)
        w.add_message(cid, log_time=1, data=b"\x00\x01\x00\x00\x01\x00\x00\x00", publish_time=1)
        w.finish()
    import rclpy

    from apo_msgs_py.player import Player

    rclpy.init()
    try:
        node = rclpy.create_node("_test_unknown_type")
        with pytest.raises(bagio.BagError, match="unknown message type 'nope_msgs/msg/Thing'"):
            Player(node, tmp_path / "u")
        node.destroy_node()
    finally:
        rclpy.try_shutdown()


def run_apo(*args):
    return subprocess.run([sys.executable, "-m", "apo_contacts.cli", *map(str, args)], capture_output=True, text=True)


def test_cli_info_and_bad_bag_exit_2(tmp_path):
    ok = run_apo("bag", "info", BUNDLED)
    assert ok.returncode == 0, ok.stderr
    assert "Messages:          194" in ok.stdout and "Topic: /logged/peg/pose | Type: geometry_msgs/msg/PoseStamped" in ok.stdout
    dst, mcap = _copy_bag(tmp_path)
    mcap.write_bytes(mcap.read_bytes()[:20000])
    bad = run_apo("bag", "info", dst)
    assert bad.returncode == 2
    lines = [x for x in bad.stderr.strip().splitlines() if x.startswith("apo ")]
    assert "Traceback" not in bad.stderr and len(lines) == 1
    assert lines[0].startswith(f"apo bag: error: {dst}: truncated MCAP") and "messages before it are readable" in lines[0]
    assert "Messages:" in bad.stdout  # what could be read is still reported


def test_cli_export_writes_the_logged_poses(tmp_path):
    from apo_cspace.io import read_observations

    r = run_apo("bag", "export", BUNDLED, "--csv", tmp_path / "o.csv", "--scene", tmp_path / "s.json")
    assert r.returncode == 0, r.stderr
    t, poses = read_observations(str(tmp_path / "o.csv"))
    records = bagio.read_bag(BUNDLED, ["/logged/peg/pose"])
    first = cv.pose_stamped_from_msg(deserialize_message(records[0][3], topics.logged_pose("peg").msg_class()))
    assert len(t) == 64 and t[0] == first[0] and (poses[0] == first[1]).all()


V9_FIELDS = {"version", "storage_identifier", "duration", "starting_time", "message_count",
             "topics_with_message_count", "compression_format", "compression_mode", "relative_file_paths",
             "files", "custom_data", "ros_distro"}
TOPIC_FIELDS = {"name", "type", "serialization_format", "offered_qos_profiles", "type_description_hash"}


@pytest.mark.parametrize("writer", ["write_bag", "recorder"])
def test_metadata_has_every_field_rosbag2_v9_requires(tmp_path, writer):
    recs = small_records()
    if writer == "write_bag":
        bagio.write_bag(tmp_path / "m", recs, custom_data={"k": "v"})
    else:
        rec = bagio.Recorder(tmp_path / "m")
        for topic, type_name, t, raw in recs:
            rec.add_topic(topic, type_name)
            rec.write(topic, t, raw)
        rec.close()
    meta = yaml.safe_load((tmp_path / "m" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert V9_FIELDS <= set(meta) and meta["version"] == 9 and isinstance(meta["custom_data"], dict)
    for row in meta["topics_with_message_count"]:
        tm = row["topic_metadata"]
        assert TOPIC_FIELDS <= set(tm) and tm["type_description_hash"].startswith("RIHS01_")
        assert isinstance(tm["offered_qos_profiles"], list) and tm["offered_qos_profiles"][0]["history"] == "keep_last"
    assert (tmp_path / "m" / meta["relative_file_paths"][0]).is_file()
    assert meta["files"][0]["message_count"] == meta["message_count"] == len(recs)
