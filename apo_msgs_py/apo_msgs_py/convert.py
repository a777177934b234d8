"""Converters between APO's internal values and ROS messages (``*_to_msg`` / ``*_from_msg``).

The one place where core types meet messages; every pair is round-trip tested. APO's
project-specific records travel as a documented, versioned composition of standard types
(README.md says why): a ``diagnostic_msgs/DiagnosticArray`` whose first status is a header
record (``hardware_id`` = the mapping name and version, e.g. ``apo.contact_set/1``) and whose
``KeyValue.value`` strings are always JSON text (floats are written by ``repr``, so they
round-trip exactly).

Poses: (x, y, theta) <-> ``geometry_msgs/Pose`` with z = 0 and the quaternion of a rotation
by theta about z. A quaternion only fixes theta modulo 4*pi (we never flip its sign), so
``*_from_msg`` takes ``near`` to unwrap theta next to a previous value (logs are continuous).
"""

import json
import math

import numpy as np

from apo_msgs_py.topics import GANTRY_JOINTS, WORLD_FRAME

CONTACT_SET_V = "apo.contact_set/1"
SEGMENTS_V = "apo.segments/1"
EXECUTION_V = "apo.execution/1"
MONITOR_EVENT_V = "apo.monitor_event/1"
TWO_PI = 2.0 * math.pi


class MappingError(ValueError):
    """A message does not follow the APO mapping it claims (or claims none)."""


# --- time --------------------------------------------------------------------------------

def stamp_to_msg(t):
    """builtin_interfaces/Time for ``t`` seconds (rounded to the nanosecond, t >= 0)."""
    from builtin_interfaces.msg import Time

    ns = int(round(float(t) * 1e9))
    if ns < 0:
        raise ValueError(f"negative time {t}")
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def stamp_from_msg(stamp):
    """Seconds (float) of a builtin_interfaces/Time."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_ns(stamp):
    """Integer nanoseconds of a builtin_interfaces/Time."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def duration_to_msg(dt):
    from builtin_interfaces.msg import Duration

    ns = int(round(float(dt) * 1e9))
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def duration_from_msg(d):
    return d.sec + d.nanosec * 1e-9


# --- poses and paths ---------------------------------------------------------------------

def unwrap(theta, near):
    """theta shifted by a multiple of 2*pi to lie within pi of ``near`` (None: unchanged)."""
    if near is None:
        return theta
    return theta + TWO_PI * round((near - theta) / TWO_PI)


def pose_to_msg(pose):
    """geometry_msgs/Pose of (x [m], y [m], theta [rad]) in the plane z = 0."""
    from geometry_msgs.msg import Pose

    x, y, th = (float(v) for v in pose)
    msg = Pose()
    msg.position.x, msg.position.y, msg.position.z = x, y, 0.0
    msg.orientation.z, msg.orientation.w = math.sin(th / 2.0), math.cos(th / 2.0)
    return msg


def pose_from_msg(msg, near=None):
    """(x, y, theta) ndarray of a geometry_msgs/Pose; theta unwrapped next to ``near``."""
    q = msg.orientation
    # yaw of a general quaternion; equals 2*atan2(z, w) for a pure z rotation
    th = 2.0 * math.atan2(q.z, q.w) if (q.x == 0.0 and q.y == 0.0) else math.atan2(
        2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    if near is None and th > math.pi:
        th -= TWO_PI
    elif near is None and th <= -math.pi:
        th += TWO_PI
    return np.array([msg.position.x, msg.position.y, unwrap(th, near)])


def pose_stamped_to_msg(t, pose, frame_id=WORLD_FRAME):
    """geometry_msgs/PoseStamped of a pose observed at ``t`` seconds."""
    from geometry_msgs.msg import PoseStamped

    msg = PoseStamped()
    msg.header.stamp = stamp_to_msg(t)
    msg.header.frame_id = frame_id
    msg.pose = pose_to_msg(pose)
    return msg


def pose_stamped_from_msg(msg, near=None):
    """(t [s], pose (3,)) of a geometry_msgs/PoseStamped."""
    return stamp_from_msg(msg.header.stamp), pose_from_msg(msg.pose, near)


def path_to_msg(path, frame_id=WORLD_FRAME, stamp=None):
    """nav_msgs/Path of ``path`` (N, 4) rows (t, x, y, theta); header stamp = ``stamp`` or t[-1]."""
    from nav_msgs.msg import Path

    path = np.asarray(path, float).reshape(-1, 4)
    msg = Path()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp_to_msg(path[-1, 0] if stamp is None and len(path) else (stamp or 0.0))
    msg.poses = [pose_stamped_to_msg(r[0], r[1:], frame_id) for r in path]
    return msg


def path_from_msg(msg, near=None):
    """(N, 4) ndarray (t, x, y, theta) of a nav_msgs/Path, theta unwrapped along the path."""
    rows = []
    for ps in msg.poses:
        t, q = pose_stamped_from_msg(ps, near)
        near = q[2]
        rows.append((t, *q))
    return np.array(rows, float).reshape(-1, 4)


# --- the JSON-valued DiagnosticArray mapping ---------------------------------------------

def _kv(key, value):
    from diagnostic_msgs.msg import KeyValue

    return KeyValue(key=key, value=json.dumps(value, default=_json_default))


def _status(name, message, mapping, values, level=0):
    from diagnostic_msgs.msg import DiagnosticStatus

    return DiagnosticStatus(level=bytes([level]), name=name, message=message, hardware_id=mapping,
                            values=[_kv(k, v) for k, v in values])


def _values(status, where):
    try:
        return [(kv.key, json.loads(kv.value)) for kv in status.values]
    except json.JSONDecodeError as e:
        raise MappingError(f"{where}: value is not JSON ({e})") from None


def _array(stamp, statuses, frame_id=WORLD_FRAME):
    from diagnostic_msgs.msg import DiagnosticArray

    msg = DiagnosticArray()
    msg.header.stamp = stamp_to_msg(stamp)
    msg.header.frame_id = frame_id
    msg.status = statuses
    return msg


def _check(msg, mapping):
    if not msg.status or msg.status[0].hardware_id != mapping:
        got = msg.status[0].hardware_id if msg.status else "no status"
        raise MappingError(f"expected mapping {mapping}, got {got!r}")


def _contact_values(contacts):
    out = []
    for c in sorted(contacts):
        out += [("kind", c.kind), ("moving", c.moving), ("fixed", c.fixed)]
    return out


def _contacts_of(values, where):
    from apo_contacts.contacts import Contact

    vals = [(k, v) for k, v in values if k in ("kind", "moving", "fixed")]
    triples = [vals[i:i + 3] for i in range(0, len(vals), 3)]
    if any([k for k, _ in tr] != ["kind", "moving", "fixed"] for tr in triples):
        raise MappingError(f"{where}: contacts must be (kind, moving, fixed) triples")
    return frozenset(Contact(*(v for _, v in tr)) for tr in triples)


# --- per-observation contact sets ---------------------------------------------------------

def contact_set_to_msg(t, index, pose, contacts, part="peg"):
    """DiagnosticArray (``apo.contact_set/1``) of observation ``index`` at ``t`` s: its pose and
    reduced contact set. status[0] "observation" holds index, part, x, y, theta; status[1] "contacts"
    holds (kind, moving, fixed) triples; its message is the readable set (``free`` when empty)."""
    from apo_contacts.contacts import format_contact_set

    x, y, th = (float(v) for v in pose)
    head = _status("observation", f"observation {int(index)} of {part}", CONTACT_SET_V,
                   [("index", int(index)), ("part", part), ("x", x), ("y", y), ("theta", th)])
    body = _status("contacts", format_contact_set(contacts), CONTACT_SET_V, _contact_values(contacts))
    return _array(t, [head, body])


def contact_set_from_msg(msg):
    """dict(t, index, part, pose (3,), contacts frozenset[Contact]) of a contact-set message."""
    _check(msg, CONTACT_SET_V)
    if len(msg.status) < 2:
        raise MappingError("contact set: missing contacts status")
    head = dict(_values(msg.status[0], "observation"))
    try:
        pose = np.array([head["x"], head["y"], head["theta"]], float)
        index, part = int(head["index"]), str(head["part"])
    except (KeyError, TypeError, ValueError) as e:
        raise MappingError(f"observation: bad or missing field {e}") from None
    contacts = _contacts_of(_values(msg.status[1], "contacts"), "contacts")
    return {"t": stamp_from_msg(msg.header.stamp), "index": index, "part": part, "pose": pose,
            "contacts": contacts}


# --- segments ----------------------------------------------------------------------------

SEGMENT_KEYS = ("feature", "dimension", "observations", "start", "end", "confidence")
FRAME_KEYS = ("p_state", "alternatives")


def segments_to_msg(stamp, segments, scene="", final=False, n_observations=0, frame=None):
    """DiagnosticArray (``apo.segments/1``) of segments as in the model JSON (formats.md).

    status[0] "model": scene, final, observations, and (``frame``, optional) the latest
    observation's ``p_state`` and ``alternatives``; then one status "segment/<k>" per segment with
    feature, dimension, observations [first, last], start, end (absent while still open),
    confidence (when the model gives it) and the contact triples; its message is the readable
    contact set.
    """
    from apo_contacts.contacts import Contact, format_contact_set

    head = _status("model", f"{len(segments)} segments ({'final' if final else 'so far'})", SEGMENTS_V,
                   [("scene", scene), ("final", bool(final)), ("observations", int(n_observations))]
                   + [(k, _plain(v)) for k, v in (frame or {}).items() if k in FRAME_KEYS])
    out = [head]
    for k, seg in enumerate(segments):
        contacts = frozenset(c if isinstance(c, Contact) else Contact.from_json(c) for c in seg["contacts"])
        vals = [(key, _plain(seg[key])) for key in SEGMENT_KEYS if seg.get(key) is not None]
        out.append(_status(f"segment/{k}", format_contact_set(contacts), SEGMENTS_V,
                           vals + _contact_values(contacts)))
    return _array(stamp, out)


def _json_default(v):
    if isinstance(v, (np.ndarray, np.generic)):
        return v.tolist()
    raise TypeError(f"not JSON-able: {type(v).__name__}")


def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v


def segments_from_msg(msg):
    """dict(t, scene, final, observations, segments=[{contacts: [json], feature, ...}])."""
    _check(msg, SEGMENTS_V)
    head = dict(_values(msg.status[0], "model"))
    segs = []
    for k, st in enumerate(msg.status[1:]):
        where = f"segment/{k}"
        if st.name != where or st.hardware_id != SEGMENTS_V:
            raise MappingError(f"{where}: unexpected status {st.name!r}")
        vals = _values(st, where)
        seg = {key: v for key, v in vals if key in SEGMENT_KEYS}
        seg["contacts"] = [c.to_json() for c in sorted(_contacts_of(vals, where))]
        segs.append(seg)
    return {"t": stamp_from_msg(msg.header.stamp), "scene": head.get("scene", ""),
            "final": bool(head.get("final", False)), "observations": int(head.get("observations", 0)),
            "segments": segs, "frame": {k: head[k] for k in FRAME_KEYS if k in head}}


# --- execution status ----------------------------------------------------------------------

OK, WARN, ERROR = 0, 1, 2


def execution_status_to_msg(stamp, state, fields=None):
    """DiagnosticArray (``apo.execution/1``) of the executor's ``state`` (e.g. "waiting",
    "executing", "done", "refused", "failed") and any JSON-able ``fields`` (the execution result
    of formats.md when done). Level: ERROR when refused/jammed/failed, OK otherwise."""
    fields = dict(fields or {})
    bad = state in ("refused", "failed") or fields.get("jammed") or fields.get("refused")
    bad = bad or (state == "done" and fields.get("success") is False)
    message = fields.get("reason") or state
    vals = [("state", state)] + [(k, _plain(v)) for k, v in fields.items() if k != "state"]
    return _array(stamp, [_status("execution", message, EXECUTION_V, vals, ERROR if bad else OK)])


def monitor_event_to_msg(stamp, event):
    """DiagnosticArray (``apo.monitor_event/1``) of one execution monitor event (a dict with
    time, deviation, expected, seen, action and extra fields); message: "deviation: action".
    Level WARN when the action recovers or continues, ERROR when it stops."""
    level = ERROR if event.get("action") == "stop" else WARN
    vals = [(k, _plain(v)) for k, v in event.items()]
    return _array(stamp, [_status("monitor", f"{event.get('deviation')}: {event.get('action')}", MONITOR_EVENT_V,
                                  vals, level)])


def monitor_event_from_msg(msg):
    """The event dict of a monitor event message."""
    _check(msg, MONITOR_EVENT_V)
    return dict(_values(msg.status[0], "monitor"))


def execution_status_from_msg(msg):
    """dict(t, state, level, fields) of an execution status message."""
    _check(msg, EXECUTION_V)
    vals = dict(_values(msg.status[0], "execution"))
    state = vals.pop("state", "")
    return {"t": stamp_from_msg(msg.header.stamp), "state": state, "level": msg.status[0].level[0],
            "fields": vals}


# --- gantry --------------------------------------------------------------------------------

def trajectory_to_msg(t, q, stamp=None, joint_names=GANTRY_JOINTS, frame_id="gantry_base"):
    """trajectory_msgs/JointTrajectory of joint positions ``q`` (N, J) at times ``t`` (N,) s;
    time_from_start = t - t[0]; header stamp = ``stamp`` (default t[0]; 0 means "start now")."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    t = np.asarray(t, float)
    q = np.asarray(q, float).reshape(len(t), -1)
    msg = JointTrajectory()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp_to_msg(t[0] if stamp is None else stamp)
    msg.joint_names = list(joint_names)
    for ti, qi in zip(t, q, strict=True):
        msg.points.append(JointTrajectoryPoint(positions=[float(v) for v in qi],
                                               time_from_start=duration_to_msg(ti - t[0])))
    return msg


def trajectory_from_msg(msg):
    """(t_from_start (N,), q (N, J), joint_names, stamp [s]) of a JointTrajectory."""
    t = np.array([duration_from_msg(p.time_from_start) for p in msg.points], float)
    q = np.array([list(p.positions) for p in msg.points], float).reshape(len(t), len(msg.joint_names))
    return t, q, list(msg.joint_names), stamp_from_msg(msg.header.stamp)


def joint_state_to_msg(t, position, velocity=(), effort=(), joint_names=GANTRY_JOINTS):
    """sensor_msgs/JointState at ``t`` s."""
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.header.stamp = stamp_to_msg(t)
    msg.name = list(joint_names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    msg.effort = [float(v) for v in effort]
    return msg


def joint_state_from_msg(msg):
    """dict(t, names, position, velocity, effort) of a JointState."""
    return {"t": stamp_from_msg(msg.header.stamp), "names": list(msg.name),
            "position": np.array(msg.position, float), "velocity": np.array(msg.velocity, float),
            "effort": np.array(msg.effort, float)}


# --- strings -------------------------------------------------------------------------------

def json_to_msg(data):
    """std_msgs/String holding ``data`` as JSON (scene, model)."""
    from std_msgs.msg import String

    return String(data=json.dumps(data, default=_json_default))


def json_from_msg(msg):
    """The JSON value of a std_msgs/String (MappingError if it is not JSON)."""
    try:
        return json.loads(msg.data)
    except json.JSONDecodeError as e:
        raise MappingError(f"not JSON: {e}") from None
