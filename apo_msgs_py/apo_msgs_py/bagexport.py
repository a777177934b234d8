"""``apo bag export``: a bag's pose topic -> observation CSV (+ its scene JSON), checked.

The bag must be whole (``bagcheck``) unless the user asks for its readable part; the topic
must carry geometry_msgs/PoseStamped; every message must decode, with a unit quaternion;
the rows must pass the observation log's rules (``apo_cspace.io.check_log``: finite,
stamps strictly increasing) before anything is written; the scene must pass the scene
checker. Both files are written, or neither.
"""

import math

import numpy as np

from apo_contacts.errors import InputError
from apo_msgs_py import bag as bagio
from apo_msgs_py.bagcheck import check_mcap

POSE_TYPE = "geometry_msgs/msg/PoseStamped"
STRING_TYPE = "std_msgs/msg/String"
QUAT_TOL = 1e-3  # |q| of a stored orientation within this of 1, else the message is damaged


def require_whole(bag, allow_damaged=False):
    """The BagCheck of a bag's MCAP; InputError when it is damaged and that is not allowed."""
    _, mcap_path, _ = bagio.find_mcap(bag)
    check = check_mcap(mcap_path)
    if not check.whole and not allow_damaged:
        raise InputError(bag, mcap_path.name, f"{check.summary()} (--allow-damaged exports the readable part)")
    return check


def _decode(raw, cls, source, where, type_name):
    from rclpy.serialization import deserialize_message

    try:
        return deserialize_message(bytes(raw), cls)
    except Exception as e:  # noqa: BLE001 - rclpy raises RMWError / assorted on bad bytes
        raise InputError(source, where, f"does not decode as {type_name} ({type(e).__name__})") from None


def poses_of(records, topic, source="<bag>"):
    """(t list, poses (N,3)) of the PoseStamped messages on ``topic``, theta unwrapped along;
    InputError for another type, bytes that do not decode, or a non-unit quaternion."""
    from geometry_msgs.msg import PoseStamped

    from apo_msgs_py import convert as cv

    t, poses, near = [], [], None
    k = 0
    for name, type_name, _, raw in records:
        if name != topic:
            continue
        where = f"{topic} message {k}"
        if type_name != POSE_TYPE:
            raise InputError(source, topic, f"carries {type_name}, not {POSE_TYPE}")
        msg = _decode(raw, PoseStamped, source, where, POSE_TYPE)
        o = msg.pose.orientation
        norm = math.sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w)
        if not abs(norm - 1) <= QUAT_TOL:
            raise InputError(source, where, f"orientation is not a unit quaternion (|q| = {norm:.6g}; damaged?)")
        ti, q = cv.pose_stamped_from_msg(msg, near)
        near = q[2] if math.isfinite(q[2]) else near
        t.append(ti)
        poses.append(q)
        k += 1
    return t, np.array(poses, dtype=float).reshape(-1, 3)


def scene_json_of(bag, allow_damaged=False):
    """The bag's last scene message as a checked scene's JSON."""
    from std_msgs.msg import String

    from apo_contacts.inputs.files import parse_json
    from apo_contacts.scene import scene_from_json
    from apo_msgs_py import topics

    name = "/" + topics.SCENE.name
    recs = bagio.read_bag(bag, [name], strict=not allow_damaged)
    if not recs:
        raise InputError(bag, name, "no scene message in the bag")
    topic, type_name, _, raw = recs[-1]
    if type_name != STRING_TYPE:
        raise InputError(bag, topic, f"carries {type_name}, not {STRING_TYPE}")
    text = _decode(raw, String, bag, topic, STRING_TYPE).data
    data = parse_json(text, f"{bag}: {topic}")
    scene_from_json(data, source=f"{bag}: {topic}")  # the scene checker's rules
    return data


def export(bag, topic, csv_path, scene_path=None, allow_damaged=False):
    """Write the observation CSV (and scene JSON); returns (rows, BagCheck)."""
    from apo_contacts.outputs import all_or_none, check_output
    from apo_cspace.io import LogLimits, check_log, write_json, write_observations

    check_output(csv_path, "observation CSV")
    if scene_path:
        check_output(scene_path, "scene JSON")
    check = require_whole(bag, allow_damaged)
    records = bagio.read_bag(bag, [topic], strict=not allow_damaged)
    t, poses = poses_of(records, topic, bag)
    if not t:
        raise bagio.BagError(bag, f"no messages on {topic}")
    places = [f"{topic} message {i}" for i in range(len(t))]
    log = check_log(t, poses, bag, LogLimits(max(len(t), 1), math.inf), places)
    scene = scene_json_of(bag, allow_damaged) if scene_path else None
    with all_or_none():
        if scene is not None:
            write_json(scene_path, scene)
        write_observations(csv_path, log.t, log.poses)
    return len(log.t), check
