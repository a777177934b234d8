"""Round trips of every converter pair in apo_msgs_py.convert (and through CDR bytes)."""

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from apo_contacts.contacts import Contact
from apo_msgs_py import convert as cv
from apo_msgs_py import topics


def cdr(msg):
    """The message after a CDR serialize/deserialize (what a bag or DDS hands back)."""
    return deserialize_message(serialize_message(msg), type(msg))


@pytest.mark.parametrize("theta", [0.0, 0.3, -1.2, math.pi - 1e-9, 3.5, -7.0, 20.0])
def test_pose_round_trip_with_unwrap(theta):
    pose = np.array([0.0123456789, -0.0456, theta])
    t, back = cv.pose_stamped_from_msg(cdr(cv.pose_stamped_to_msg(12.345678901, pose)), near=theta + 0.4)
    assert abs(t - 12.345678901) < 1e-9
    assert np.allclose(back, pose, atol=1e-12, rtol=0)


def test_pose_without_near_is_wrapped_and_flat():
    msg = cv.pose_stamped_to_msg(1.0, [1, 2, 3.5])
    assert msg.pose.position.z == 0.0 and msg.header.frame_id == "world"
    _, q = cv.pose_stamped_from_msg(msg)
    assert abs(q[2] - (3.5 - 2 * math.pi)) < 1e-12


def test_path_round_trip_keeps_theta_continuous():
    t = np.linspace(0, 2, 50)
    path = np.c_[t, np.sin(t), np.cos(t), np.linspace(-0.5, 9.0, 50)]
    back = cv.path_from_msg(cdr(cv.path_to_msg(path)), near=-0.5)
    assert back.shape == (50, 4)
    assert np.abs(back - path).max() < 1e-9


def test_contact_set_round_trip():
    cs = frozenset({Contact("ve", "peg/v0", "left/e2"), Contact("ee", "peg/e0", "floor/e2")})
    msg = cdr(cv.contact_set_to_msg(3.25, 17, [0.1, -0.2, 0.01], cs, part="peg"))
    assert msg.status[1].message == "{ee:peg/e0|floor/e2, ve:peg/v0|left/e2}"
    d = cv.contact_set_from_msg(msg)
    assert d["contacts"] == cs and d["index"] == 17 and d["part"] == "peg"
    assert d["t"] == pytest.approx(3.25, abs=1e-9)
    assert d["pose"].tolist() == [0.1, -0.2, 0.01]  # exact: floats travel as repr text


def test_free_contact_set_and_mapping_errors():
    d = cv.contact_set_from_msg(cv.contact_set_to_msg(0.0, 0, [0, 0, 0], frozenset()))
    assert d["contacts"] == frozenset()
    with pytest.raises(cv.MappingError, match="apo.contact_set/1"):
        cv.contact_set_from_msg(cv.segments_to_msg(0.0, []))
    bad = cv.contact_set_to_msg(0.0, 0, [0, 0, 0], frozenset({Contact("ve", "peg/v0", "left/e2")}))
    bad.status[1].values[0].value = "{not json"
    with pytest.raises(cv.MappingError, match="not JSON"):
        cv.contact_set_from_msg(bad)


def test_segments_round_trip_including_open_segment():
    segs = [
        {"contacts": [], "dimension": 3, "feature": "free", "observations": [0, 9],
         "start": [0.0, 0.05, 0.1], "end": [0.001, 0.0, 0.05]},
        {"contacts": [{"kind": "ve", "moving": "peg/v0", "fixed": "left/e2"}], "dimension": 2,
         "feature": "facet-ve", "observations": [10, 12], "start": [0.001, 0.0, 0.05]},
    ]
    d = cv.segments_from_msg(cdr(cv.segments_to_msg(1.5, segs, scene="peg-in-hole", n_observations=13)))
    assert d["segments"] == segs and d["scene"] == "peg-in-hole" and not d["final"]
    assert d["observations"] == 13


def test_execution_status_round_trip_and_level():
    result = {"success": False, "goal": [0, 0, 0], "final_error": {"position_m": 0.01}, "jammed": True,
              "reason": "jammed at segment 2"}
    msg = cdr(cv.execution_status_to_msg(4.0, "done", result))
    d = cv.execution_status_from_msg(msg)
    assert d["state"] == "done" and d["fields"] == result and d["level"] == cv.ERROR
    assert msg.status[0].message == "jammed at segment 2"
    assert cv.execution_status_from_msg(cv.execution_status_to_msg(0, "waiting"))["level"] == cv.OK


def test_trajectory_and_joint_state_round_trip():
    t = np.array([2.0, 2.5, 3.25])
    q = np.array([[0, 0.1, 0.0], [0.01, 0.05, 0.02], [0.0, 0.0, -0.01]])
    tt, qq, names, stamp = cv.trajectory_from_msg(cdr(cv.trajectory_to_msg(t, q)))
    assert names == list(topics.GANTRY_JOINTS) and stamp == 2.0
    assert np.allclose(tt, t - 2.0, atol=1e-9) and np.array_equal(qq, q)
    js = cv.joint_state_from_msg(cdr(cv.joint_state_to_msg(1.0, [1, 2, 3], [0.1, 0.2, 0.3])))
    assert js["names"] == list(topics.GANTRY_JOINTS) and js["position"].tolist() == [1, 2, 3]


def test_json_string_round_trip():
    data = {"name": "peg-in-hole", "x": [0.1, 1e-17], "n": np.int64(3)}
    assert cv.json_from_msg(cdr(cv.json_to_msg(data))) == {"name": "peg-in-hole", "x": [0.1, 1e-17], "n": 3}


def test_registry_types_and_qos():
    for topic in topics.FIXED:
        assert topic.msg_class().__name__ == topic.type.split("/")[-1]
    assert topics.lookup("/tracker/peg/pose") == topics.tracker_pose("peg")
    assert topics.lookup("model/path").qos_profile().durability.name == "TRANSIENT_LOCAL"
    assert topics.STEREO_LEFT_IMAGE.qos_profile().reliability.name == "BEST_EFFORT"
    with pytest.raises(ValueError):
        topics.tracker_pose("a/b")
    with pytest.raises(ValueError, match="unknown message type"):
        topics.msg_class("nope_msgs/msg/X")
