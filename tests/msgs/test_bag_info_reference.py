"""``apo bag info`` against the text ``ros2 bag info`` prints for the same bag, written from
rosbag2's (jazzy) rosbag2_py/format_bag_metadata.cpp: labels padded to 19 columns, duration and
times to the nanosecond (``%b %e %Y %H:%M:%S.NNNNNNNNN (S.NNNNNNNNN)``, local time), bag size =
the folder's files with one decimal (KiB...), service event topics apart, then ``Service:`` and
``Service information:`` (python's print adds the last newline)."""

import os
import subprocess
import sys
import time
from pathlib import Path

from apo_msgs_py.bag import TopicInfo
from apo_msgs_py.cli_bag import format_info

REPO = Path(__file__).resolve().parents[2]
BUNDLED = REPO / "bags" / "peg_in_hole_poses"

# metadata.yaml: duration 8330158730 ns, start 0; folder = metadata.yaml 3920 B + the .mcap 59509 B
# = 63429 B = 61.94 KiB.
ROS2_BAG_INFO = """
Files:             peg_in_hole_poses.mcap
Bag size:          61.9 KiB
Storage id:        mcap
ROS Distro:        jazzy
Duration:          8.330158730s
Start:             Jan  1 1970 00:00:00.000000000 (0.000000000)
End:               Jan  1 1970 00:00:08.330158730 (8.330158730)
Messages:          194
Topic information: Topic: /scene | Type: std_msgs/msg/String | Count: 1 | Serialization Format: cdr
                   Topic: /logged/peg/pose | Type: geometry_msgs/msg/PoseStamped | Count: 64 | Serialization Format: cdr
                   Topic: /ground_truth/peg/pose | Type: geometry_msgs/msg/PoseStamped | Count: 64 | Serialization Format: cdr
                   Topic: /ground_truth/contacts | Type: diagnostic_msgs/msg/DiagnosticArray | Count: 64 | Serialization Format: cdr
                   Topic: /demo/end | Type: std_msgs/msg/Header | Count: 1 | Serialization Format: cdr
Service:           0
Service information: 
"""  # noqa: W291 - rosbag2 ends the last line with a space


def test_bundled_bag_info_is_ros2_bag_info():
    sizes = sum(p.stat().st_size for p in BUNDLED.iterdir())
    assert sizes == 63429, "the bundled bag changed: recompute the reference from its metadata.yaml"
    r = subprocess.run([sys.executable, "-m", "apo_contacts.cli", "bag", "info", str(BUNDLED)],
                       capture_output=True, text=True, env={**os.environ, "TZ": "UTC"})
    assert r.returncode == 0, r.stderr
    assert r.stdout == ROS2_BAG_INFO
    names = subprocess.run([sys.executable, "-m", "apo_contacts.cli", "bag", "info", "-t", str(BUNDLED)],
                           capture_output=True, text=True)
    assert names.stdout == "/scene\n/logged/peg/pose\n/ground_truth/peg/pose\n/ground_truth/contacts\n/demo/end\n"


def test_service_event_topics_are_listed_as_services(monkeypatch):
    meta = {"relative_file_paths": ["b_0.mcap", "b_1.mcap"], "storage_identifier": "mcap", "ros_distro": "",
            "duration": {"nanoseconds": 1_500_000_001}, "starting_time": {"nanoseconds_since_epoch": 86_400_000_000_123},
            "message_count": 7, "topics_with_message_count": [
                {"topic_metadata": {"name": "/add/_service_event", "type": "example_interfaces/srv/AddTwoInts_Event",
                                    "serialization_format": "cdr"}, "message_count": 4},
                {"topic_metadata": {"name": "/a", "type": "std_msgs/msg/String", "serialization_format": "cdr"},
                 "message_count": 3},
                {"topic_metadata": {"name": "/b/_service_event", "type": "std_srvs/srv/Trigger_Event",
                                    "serialization_format": "cdr"}, "message_count": 0}]}
    info = {"metadata": meta, "bag_size": 1023, "file": Path("b/b_0.mcap"), "topics": [TopicInfo("/a", "x", 3)]}
    monkeypatch.setenv("TZ", "UTC")
    time.tzset()
    try:
        text = format_info(info) + "\n"
    finally:
        monkeypatch.undo()
        time.tzset()
    assert text == """
Files:             b_0.mcap
                   b_1.mcap
Bag size:          1023 B
Storage id:        mcap
ROS Distro:        unknown
Duration:          1.500000001s
Start:             Jan  2 1970 00:00:00.000000123 (86400.000000123)
End:               Jan  2 1970 00:00:01.500000124 (86401.500000124)
Messages:          3
Topic information: Topic: /a | Type: std_msgs/msg/String | Count: 3 | Serialization Format: cdr
Service:           2
Service information: Service: /add | Type: example_interfaces/srv/AddTwoInts | Event Count: 4 | Serialization Format: cdr
                     Service: /b | Type: std_srvs/srv/Trigger | Event Count: 0 | Serialization Format: cdr
"""
