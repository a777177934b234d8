"""Text output of the graph tools: echo YAML blocks and hz lines like the ros2 CLI."""

from apo_contacts.contacts import Contact
from apo_msgs_py import convert as cv
from apo_msgs_py.cli_bag import format_info
from apo_msgs_py.cli_topic import hz_line
from apo_msgs_py.msgyaml import to_yaml


def test_echo_yaml_of_a_pose():
    text = to_yaml(cv.pose_stamped_to_msg(1.5, [0.1, 0.2, 0.0]))
    assert text.splitlines()[:5] == ["header:", "  stamp:", "    sec: 1", "    nanosec: 500000000", "  frame_id: world"]
    assert "    x: 0.1" in text and "    w: 1.0" in text


def test_echo_yaml_lists_and_truncation():
    msg = cv.contact_set_to_msg(0.0, 2, [0, 0, 0], frozenset({Contact("ve", "peg/v0", "left/e2")}))
    text = to_yaml(msg)
    assert "- level: 0\n  name: observation" in text and "message: '{ve:peg/v0|left/e2}'" in text
    path = cv.path_to_msg([[i * 0.1, 0, 0, 0] for i in range(200)])
    assert to_yaml(path, truncate=3).count("- header:") == 3 and "- '...'" in to_yaml(path, truncate=3)


def test_hz_lines():
    assert hz_line([1.0]) is None
    text = hz_line([0.0, 0.1, 0.2, 0.3])
    assert text.splitlines()[0] == "average rate: 10.000"
    assert text.splitlines()[1] == "\tmin: 0.100s max: 0.100s std dev: 0.00000s window: 4"


def test_bag_info_labels_padded_to_19():
    from pathlib import Path

    from apo_msgs_py.bag import TopicInfo

    info = {"metadata": {"ros_distro": "jazzy", "message_count": 3}, "file": Path("b/b_0.mcap"), "size": 2048,
            "count": 3, "start_ns": 0, "end_ns": 1_500_000_000,
            "topics": [TopicInfo("/a", "std_msgs/msg/String", 1), TopicInfo("/b", "std_msgs/msg/Empty", 2)]}
    lines = format_info(info).splitlines()
    assert lines[1] == "Files:             b_0.mcap" and lines[2] == "Bag size:          2.0 KiB"
    assert "Duration:          1.500s" in lines
    assert lines[-2] == "Topic information: Topic: /a | Type: std_msgs/msg/String | Count: 1 | Serialization Format: cdr"
    assert lines[-1].startswith(" " * 19 + "Topic: /b")
