"""The single registry of APO topics: name, message type and QoS (DESIGN.md table).

Every node and tool takes names, types and QoS from here. Names are relative so
namespaces and remaps work. The three QoS profiles of STYLE.md: ``sensor`` (best
effort, volatile, depth 5) for images, ``stream`` (reliable, volatile, depth 100) for
poses, commands and state, ``latched`` (reliable, transient local, keep last 1) for what
a late joiner needs (scene, model, executor status); and a fourth, ``history`` (reliable,
transient local, keep last 1000), for the per-frame results the graph passes from node to
node (tracked poses, contact sets). A reader matched late to a volatile writer never gets
what was sent before, and nothing in DDS tells a third process (the player) when two
other nodes have matched: a graph replayed as soon as it showed up lost a demonstration's
first frames between the tracker and the contact detector under load. With ``history``
a node matched late still receives the whole demonstration, in order.

>>> tracker_pose("peg").name
'tracker/peg/pose'
"""

import importlib
from dataclasses import dataclass

SENSOR, STREAM, LATCHED, HISTORY, CLOCK = "sensor", "stream", "latched", "history", "clock"

# Depths: poses arrive at a few hundred Hz at most when a bag is replayed fast; 100 keeps
# a reliable subscriber that is busy for a moment from losing any.
SENSOR_DEPTH = 5
STREAM_DEPTH = 100
HISTORY_DEPTH = 1000  # frames of one demonstration a late-matched reader still receives
WORLD_FRAME = "world"
GANTRY_JOINTS = ("gantry_x", "gantry_y", "gantry_theta")


@dataclass(frozen=True)
class Topic:
    """One topic: relative ``name``, ROS ``type`` ("pkg/msg/Name") and QoS profile name."""

    name: str
    type: str
    qos: str
    doc: str = ""

    def msg_class(self):
        """The rclpy message class of this topic."""
        return msg_class(self.type)

    def qos_profile(self):
        """The rclpy QoSProfile of this topic."""
        return qos_profile(self.qos)


def msg_class(type_name):
    """Message class for "pkg/msg/Name" (or "pkg/Name"); ValueError if unknown."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"not a message type name: {type_name!r}")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError):
        raise ValueError(f"unknown message type {type_name!r}") from None


def qos_profile(name, depth=None):
    """rclpy QoSProfile for a profile name (sensor, stream, latched, history, clock)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    if name == SENSOR:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth or SENSOR_DEPTH,
                          reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
    if name == STREAM:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth or STREAM_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    if name == HISTORY:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth or HISTORY_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    if name == LATCHED:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth or 1,
                          reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    if name == CLOCK:  # what rosbag2 player and the rclpy time source use
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth or 1,
                          reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
    raise ValueError(f"unknown QoS profile {name!r}")


def _t(name, type_, qos, doc):
    return Topic(name, type_, qos, doc)


STEREO_LEFT_IMAGE = _t("stereo/left/image_raw", "sensor_msgs/msg/Image", SENSOR, "left camera image")
STEREO_RIGHT_IMAGE = _t("stereo/right/image_raw", "sensor_msgs/msg/Image", SENSOR, "right camera image")
STEREO_LEFT_INFO = _t("stereo/left/camera_info", "sensor_msgs/msg/CameraInfo", SENSOR, "left calibration")
STEREO_RIGHT_INFO = _t("stereo/right/camera_info", "sensor_msgs/msg/CameraInfo", SENSOR, "right calibration")
STEREO_EXTRINSIC_PRIOR = _t("stereo/left/extrinsic_prior", "geometry_msgs/msg/TransformStamped", LATCHED,
                            "prior pose of the left optical frame in world (the tracker refines it)")
TRACKER_QUALITY = _t("tracker/quality", "diagnostic_msgs/msg/DiagnosticArray", STREAM,
                     "tracker quality per frame (fitness, rmse, points, trusted)")
SCENE = _t("scene", "std_msgs/msg/String", LATCHED, "the scene JSON of formats.md")
CONTACTS = _t("contacts", "diagnostic_msgs/msg/DiagnosticArray", HISTORY,
              "per-observation reduced contact set + pose (mapping apo.contact_set/1, see convert.py)")
CONTACTS_MARKERS = _t("contacts/markers", "visualization_msgs/msg/MarkerArray", STREAM, "contacts for RViz")
MODEL_MARKERS = _t("model/markers", "visualization_msgs/msg/MarkerArray", LATCHED, "model for RViz")
MODEL_PATH = _t("model/path", "nav_msgs/msg/Path", LATCHED, "modeled path (x, y, yaw = theta)")
MODEL_SEGMENTS = _t("model/segments", "diagnostic_msgs/msg/DiagnosticArray", LATCHED,
                    "segments so far / final (mapping apo.segments/1, see convert.py)")
MODEL_JSON = _t("model/json", "std_msgs/msg/String", LATCHED, "the final model JSON of formats.md")
GROUND_TRUTH_CONTACTS = _t("ground_truth/contacts", "diagnostic_msgs/msg/DiagnosticArray", STREAM,
                           "true reduced contact set per frame (apo.contact_set/1), from the generator")
DEMO_END = _t("demo/end", "std_msgs/msg/Header", STREAM,
              "end of the demonstration: stamp = time of its last observation (frame world)")
GANTRY_TRAJECTORY = _t("gantry/joint_trajectory", "trajectory_msgs/msg/JointTrajectory", STREAM,
                       "gantry command, joints gantry_x, gantry_y, gantry_theta")
GANTRY_JOINT_STATES = _t("gantry/joint_states", "sensor_msgs/msg/JointState", STREAM, "gantry state")
EXECUTOR_STATUS = _t("executor/status", "diagnostic_msgs/msg/DiagnosticArray", LATCHED,
                     "execution status/result (mapping apo.execution/1, see convert.py)")
EXECUTOR_MONITOR = _t("executor/monitor", "diagnostic_msgs/msg/DiagnosticArray", STREAM,
                      "execution monitor events (mapping apo.monitor_event/1, see convert.py)")
CLOCK_TOPIC = _t("/clock", "rosgraph_msgs/msg/Clock", CLOCK, "simulated time from replay")


def _pose_topic(prefix, part, doc, qos=STREAM):
    if not part or "/" in part or ":" in part:
        raise ValueError(f"bad part name {part!r}")
    return Topic(f"{prefix}/{part}/pose", "geometry_msgs/msg/PoseStamped", qos, doc)


def ground_truth_pose(part):
    """True pose of a part (from the generator)."""
    return _pose_topic("ground_truth", part, "true pose from the generator")


def logged_pose(part):
    """Observed pose of a part as recorded in a pose bag (logged observations)."""
    return _pose_topic("logged", part, "observed pose recorded in a pose bag")


def tracker_pose(part):
    """The tracker's output pose of a part."""
    return _pose_topic("tracker", part, "tracker output", HISTORY)


FIXED = (STEREO_LEFT_IMAGE, STEREO_RIGHT_IMAGE, STEREO_LEFT_INFO, STEREO_RIGHT_INFO, STEREO_EXTRINSIC_PRIOR,
         TRACKER_QUALITY,
         SCENE, CONTACTS, CONTACTS_MARKERS, MODEL_MARKERS, MODEL_PATH, MODEL_SEGMENTS, MODEL_JSON,
         GROUND_TRUTH_CONTACTS, DEMO_END, GANTRY_TRAJECTORY, GANTRY_JOINT_STATES, EXECUTOR_STATUS, EXECUTOR_MONITOR,
         CLOCK_TOPIC)


def lookup(name):
    """The Topic for a name (leading '/' ignored, except /clock), or None."""
    key = name if name == "/clock" else name.lstrip("/")
    for topic in FIXED:
        if topic.name == key:
            return topic
    parts = key.split("/")
    if len(parts) == 3 and parts[2] == "pose":
        maker = {"ground_truth": ground_truth_pose, "logged": logged_pose, "tracker": tracker_pose}.get(parts[0])
        if maker:
            return maker(parts[1])
    return None
