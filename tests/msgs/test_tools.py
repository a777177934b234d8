"""Text output of the graph tools against reference texts written from ros2cli's (jazzy) and
rosidl_runtime_py's source formats: echo YAML/CSV blocks, hz lines, topic list -v."""

import textwrap

from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Byte, Char, Float64, UInt8MultiArray

from apo_msgs_py import convert as cv
from apo_msgs_py.cli_topic import HzMeter, _list_verbose
from apo_msgs_py.msgyaml import to_csv, to_yaml


def _camera_info():
    m = CameraInfo(height=480, width=640, distortion_model="plumb_bob")
    m.header.frame_id = "stereo_left_optical_frame"
    m.header.stamp.sec, m.header.stamp.nanosec = 1, 500000000
    m.d = [0.0] * 5
    m.k = [640.0, 0.0, 319.5, 0.0, 640.0, 239.5, 0.0, 0.0, 1.0]
    m.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    m.p = [640.0, 0.0, 319.5, -32.0, 0.0, 640.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]
    return m


CAMERA_INFO_NO_ARR = textwrap.dedent("""\
    header:
      stamp:
        sec: 1
        nanosec: 500000000
      frame_id: stereo_left_optical_frame
    height: 480
    width: 640
    distortion_model: plumb_bob
    d: '<sequence type: double, length: 5>'
    k: '<array type: double[9]>'
    r: '<array type: double[9]>'
    p: '<array type: double[12]>'
    binning_x: 0
    binning_y: 0
    roi:
      x_offset: 0
      y_offset: 0
      height: 0
      width: 0
      do_rectify: false
    """)


def test_echo_no_arr_summarises_arrays_as_ros2_does():
    assert to_yaml(_camera_info(), no_arr=True) == CAMERA_INFO_NO_ARR
    img = Image(height=2, width=3, encoding="mono8", step=3, data=bytes(range(6)))
    assert to_yaml(img, no_arr=True).splitlines()[-1] == "data: '<sequence type: uint8, length: 6>'"
    assert "data:\n- 0\n- 1\n- 2\n- '...'\n" in to_yaml(img, truncate=3)


def test_echo_bytes_floats_and_strings_as_ros2_prints_them():
    assert to_yaml(Byte()) == 'data: "\\0"\n'
    assert to_yaml(Byte(data=b"A")) == "data: A\n"
    assert to_yaml(Char(data=65)) == "data: 65\n"
    assert to_yaml(Float64(data=1e-05)) == "data: 1.0e-05\n"  # PyYAML's float text, as ros2 echo
    assert to_yaml(Float64(data=float("nan"))) == "data: .nan\n"
    assert to_yaml(UInt8MultiArray(data=[1, 2])).endswith("data:\n- 1\n- 2\n")
    pose = cv.pose_stamped_to_msg(1.5, [0.1, 0.2, 0.0])
    assert to_yaml(pose, no_str=True).splitlines()[4] == "  frame_id: '<string length: <5>>'"


def test_echo_csv_and_flow_style():
    m = _camera_info()
    assert to_csv(m, no_arr=True) == ("1,500000000,stereo_left_optical_frame,480,640,plumb_bob,"
                                      "<sequence type: double, length: 5>,<array type: double[9]>,"
                                      "<array type: double[9]>,<array type: double[12]>,0,0,0,0,0,0,False")
    assert to_csv(m, truncate=2).split(",")[6:10] == ["0.0", "0.0", "...", "640.0"]
    assert to_yaml(m.roi, flow_style=True) == "{x_offset: 0, y_offset: 0, height: 0, width: 0, do_rectify: false}\n"


def test_echo_yaml_lists_and_truncation():
    from apo_contacts.contacts import Contact

    msg = cv.contact_set_to_msg(0.0, 2, [0, 0, 0], frozenset({Contact("ve", "peg/v0", "left/e2")}))
    text = to_yaml(msg)
    assert "- level: \"\\0\"\n  name: observation" in text and "message: '{ve:peg/v0|left/e2}'" in text
    path = cv.path_to_msg([[i * 0.1, 0, 0, 0] for i in range(200)])
    assert to_yaml(path, truncate=3).count("- header:") == 3 and "- '...'" in to_yaml(path, truncate=3)


def _hz_lines(times_ns, window=10000):
    meter, out = HzMeter(window), []
    for t in times_ns:
        meter.add(t)
        line = meter.line()
        if line:
            out.append(line)
    return out


def test_hz_counts_intervals_and_prints_once_a_second_as_ros2():
    times = [1_000_000_000 + i * 100_000_000 for i in range(32)]  # 10 Hz from t = 1 s to 4.1 s
    # ros2cli: the first message starts the clock, the first interval arms the printer, then a
    # line whenever the last message is >= 1 s after the last printed one; window = intervals
    assert _hz_lines(times) == [
        "average rate: 10.000\n\tmin: 0.100s max: 0.100s std dev: 0.00000s window: 11",
        "average rate: 10.000\n\tmin: 0.100s max: 0.100s std dev: 0.00000s window: 21",
        "average rate: 10.000\n\tmin: 0.100s max: 0.100s std dev: 0.00000s window: 31",
    ]
    assert _hz_lines(times, window=5)[-1].endswith("window: 5")
    uneven = [10**9, 11 * 10**8, 13 * 10**8, 16 * 10**8, 20 * 10**8, 25 * 10**8]
    assert _hz_lines(uneven) == ["average rate: 3.333\n\tmin: 0.100s max: 0.500s std dev: 0.14142s window: 5"]


def test_hz_ignores_a_clock_at_zero_and_restarts_when_time_goes_back():
    meter = HzMeter()
    meter.add(0)  # sim time before the first /clock
    assert meter.intervals == []
    for t in (5 * 10**9, 6 * 10**9, 7 * 10**9):
        meter.add(t)
    assert meter.intervals == [10**9, 10**9]
    meter.add(2 * 10**9)  # a replay started again: ros2cli resets t0
    assert meter.intervals == []


def test_topic_list_verbose_block():
    rows = [("/a", ["std_msgs/msg/String"], 1, 0), ("/b", ["std_msgs/msg/Empty"], 2, 3)]
    assert _list_verbose(rows, True) == ("Published topics:\n * /a [std_msgs/msg/String] 1 publisher\n"
                                         " * /b [std_msgs/msg/Empty] 2 publishers\n")
    assert _list_verbose(rows, False) == "Subscribed topics:\n * /b [std_msgs/msg/Empty] 3 subscribers\n"


class _FakeGraph:
    """The graph queries ``graph.consistent`` makes, answered from tables."""

    def __init__(self, nodes, pubs, readers):
        self.nodes, self.pubs, self.readers = nodes, pubs, readers

    def get_name(self):
        return "_apo_topic_1"

    def get_namespace(self):
        return "/"

    def get_publisher_names_and_types_by_node(self, name, ns):
        return self.pubs.get(name, [])

    def get_subscriber_names_and_types_by_node(self, name, ns):
        return self.readers.get(name, [])

    def get_service_names_and_types_by_node(self, name, ns):
        return []


def test_discovery_waits_until_nodes_and_endpoints_agree():
    from apo_msgs_py.graph import UNKNOWN_NODE, consistent

    rosout = [("/rosout", ["rcl_interfaces/msg/Log"])]
    nodes = [("tracker", "/"), ("_apo_topic_1", "/"), ("_ros2cli_9", "/")]
    topics_seen = [("/rosout", ("rcl_interfaces/msg/Log",), (("/", "tracker", b"1"),))]
    full = _FakeGraph(nodes, {"tracker": rosout, "_ros2cli_9": rosout}, {"tracker": rosout})
    assert consistent(full, (nodes, topics_seen, []))
    # a node whose publications are not discovered yet (its subscriptions may be)
    assert not consistent(_FakeGraph(nodes, {"_ros2cli_9": rosout}, {"tracker": rosout}), (nodes, topics_seen, []))
    # a non-hidden node without any reader discovered yet (a hidden tool node needs none)
    assert not consistent(_FakeGraph(nodes, {"tracker": rosout, "_ros2cli_9": rosout}, {}), (nodes, topics_seen, []))
    # an endpoint whose node has not been announced yet
    orphan = topics_seen + [("/x", ("std_msgs/msg/String",), (("/", UNKNOWN_NODE, b"2"),))]
    assert not consistent(full, (nodes, orphan, []))


def test_recorded_offered_qos_plays_back_as_keep_last():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    from apo_msgs_py.bag import rclpy_qos

    # what a publisher's QoS looks like from the graph (Fast DDS does not say history or depth)
    q = rclpy_qos({"history": "unknown", "depth": 0, "reliability": "reliable", "durability": "transient_local"})
    assert (q.history, q.depth, q.reliability, q.durability) == (
        HistoryPolicy.KEEP_LAST, 10, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)


def test_offered_qos_is_stored_as_rosbag2_writes_it():
    from rclpy.duration import Infinite
    from rclpy.qos import QoSProfile

    from apo_msgs_py.bag import rclpy_qos_dict

    q = QoSProfile(depth=7, deadline=Infinite, lifespan=Infinite, liveliness_lease_duration=Infinite)
    d = rclpy_qos_dict(q)
    assert list(d) == ["history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
                       "liveliness_lease_duration", "avoid_ros_namespace_conventions"]
    assert d["depth"] == 7 and d["history"] == "keep_last" and d["reliability"] == "reliable"
    assert d["deadline"] == d["lifespan"] == {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE
