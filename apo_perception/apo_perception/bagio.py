"""Stereo bags: rosbag2 v9 MCAP folders (apo_msgs_py.bag's writer), read tolerantly (no rclpy).

Written topics (names from DESIGN.md / apo_msgs_py.topics): ``stereo/{left,right}/image_raw``
(sensor_msgs/Image mono8), ``stereo/{left,right}/camera_info``, ``ground_truth/<part>/pose``,
``/clock``, ``scene`` (std_msgs/String) and ``stereo/left/extrinsic_prior``
(geometry_msgs/TransformStamped, the *prior* world -> stereo_left_optical_frame; read
from ``/tf_static`` too when a bag has that instead). MCAP chunks are zstd-compressed.
Reading uses ``apo_msgs_py.bag.BagReader`` (mcap stream reader: frames before damage are
still delivered) and rosbags' CDR decoder.
"""

import json
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from apo_contacts.errors import InputError
from apo_msgs_py.bag import Recorder, typestore
from apo_perception.camera import camera_info_fields, rig_from_camera_info
from apo_perception.msgcheck import camera_info, decode, image_array

LEFT_IMAGE, RIGHT_IMAGE = "stereo/left/image_raw", "stereo/right/image_raw"
LEFT_INFO, RIGHT_INFO = "stereo/left/camera_info", "stereo/right/camera_info"
SCENE, CLOCK, TF_STATIC = "scene", "/clock", "/tf_static"
EXTRINSIC = "stereo/left/extrinsic_prior"  # TransformStamped world -> left optical frame (latched)
WORLD, LEFT_FRAME, RIGHT_FRAME = "world", "stereo_left_optical_frame", "stereo_right_optical_frame"
IMAGE, INFO = "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo"
POSE, STRING = "geometry_msgs/msg/PoseStamped", "std_msgs/msg/String"
CLOCK_T = "rosgraph_msgs/msg/Clock"
TRANSFORM = "geometry_msgs/msg/TransformStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"


def gt_topic(part):
    return f"ground_truth/{part}/pose"


# ---- small converters (rosbags message classes) ---------------------------------------------

def _stamp(t):
    T = typestore().types
    sec = int(np.floor(t))
    return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)


def _header(t, frame):
    return typestore().types["std_msgs/msg/Header"](stamp=_stamp(t), frame_id=frame)


def stamp_seconds(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def quat_from_matrix(R):
    """(x, y, z, w) of a rotation matrix."""
    w = np.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = np.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = np.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = np.copysign(x, R[2, 1] - R[1, 2])
    y = np.copysign(y, R[0, 2] - R[2, 0])
    z = np.copysign(z, R[1, 0] - R[0, 1])
    return np.array([x, y, z, w]) / np.linalg.norm([x, y, z, w])


def matrix_from_quat(q, t=(0, 0, 0)):
    x, y, z, w = q
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = t
    return T


def image_msg(t, img, frame):
    T = typestore().types
    h, w = img.shape
    return T[IMAGE](header=_header(t, frame), height=h, width=w, encoding="mono8", is_bigendian=0, step=w,
                    data=np.ascontiguousarray(img, np.uint8).ravel())


def image_from_msg(msg):
    if msg.encoding == "mono8":
        return np.asarray(msg.data, np.uint8).reshape(msg.height, msg.step)[:, : msg.width]
    if msg.encoding in ("rgb8", "bgr8"):
        rgb = np.asarray(msg.data, np.uint8).reshape(msg.height, msg.step)[:, : 3 * msg.width].reshape(msg.height, msg.width, 3)
        w = (0.299, 0.587, 0.114) if msg.encoding == "rgb8" else (0.114, 0.587, 0.299)
        return np.clip(rgb @ np.array(w), 0, 255).astype(np.uint8)
    raise ValueError(f"image encoding {msg.encoding!r} is not supported (mono8, rgb8, bgr8)")


def info_msg(t, rig, right):
    T = typestore().types
    f = camera_info_fields(rig, right)
    roi = T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return T[INFO](
        header=_header(t, RIGHT_FRAME if right else LEFT_FRAME), height=f["height"], width=f["width"],
        distortion_model=f["distortion_model"], d=np.array(f["d"]), k=np.array(f["k"]), r=np.array(f["r"]),
        p=np.array(f["p"]), binning_x=0, binning_y=0, roi=roi,
    )


def info_fields(msg):
    return {"width": msg.width, "height": msg.height, "d": list(msg.d), "k": list(msg.k), "r": list(msg.r), "p": list(msg.p)}


def _pose(T4):
    Ty = typestore().types
    q = quat_from_matrix(T4[:3, :3])
    return Ty["geometry_msgs/msg/Pose"](
        position=Ty["geometry_msgs/msg/Point"](x=float(T4[0, 3]), y=float(T4[1, 3]), z=float(T4[2, 3])),
        orientation=Ty["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
    )


def pose_msg(t, T4, frame=WORLD):
    return typestore().types[POSE](header=_header(t, frame), pose=_pose(T4))


def matrix_from_transform(tr):
    r, v = tr.rotation, tr.translation
    return matrix_from_quat((r.x, r.y, r.z, r.w), (v.x, v.y, v.z))


def matrix_from_pose(p):
    o, q = p.position, p.orientation
    return matrix_from_quat((q.x, q.y, q.z, q.w), (o.x, o.y, o.z))


def transform_msg(t, parent, child, T4):
    """geometry_msgs/TransformStamped of T_parent_child (4, 4)."""
    Ty = typestore().types
    q = quat_from_matrix(T4[:3, :3])
    tr = Ty["geometry_msgs/msg/Transform"](
        translation=Ty["geometry_msgs/msg/Vector3"](x=float(T4[0, 3]), y=float(T4[1, 3]), z=float(T4[2, 3])),
        rotation=Ty["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
    )
    return Ty[TRANSFORM](header=_header(t, parent), child_frame_id=child, transform=tr)


# ---- writing ---------------------------------------------------------------------------------

class StereoBagWriter:
    """Writes a stereo bag (apo_msgs_py.bag.Recorder's format, zstd chunks, fully qualified
    topic names) into a temporary folder; ``close()`` renames it into place."""

    def __init__(self, path, custom_data=None):
        self.path = Path(path)
        if self.path.exists():
            raise InputError(self.path, None, "exists already (not overwriting)")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=self.path.parent))
        self.writer = Recorder(self.tmp / self.path.name, custom_data, compression="zstd", chunk_age_s=float("inf"))

    def write(self, topic, type_name, t, msg):
        self.writer.add_topic(topic, type_name)
        self.writer.write(topic, int(round(t * 1e9)), typestore().serialize_cdr(msg, type_name))

    def close(self):
        self.writer.close()
        os.replace(self.tmp / self.path.name, self.path)
        shutil.rmtree(self.tmp, ignore_errors=True)
        return self.path

    def abort(self):
        try:
            self.writer.close()
        except Exception:  # noqa: BLE001 - the temp folder goes anyway
            pass
        shutil.rmtree(self.tmp, ignore_errors=True)


# ---- reading ---------------------------------------------------------------------------------

@dataclass
class StereoFrame:
    """One synchronised stereo pair (mono8) with its stamp [s]."""

    t: float
    left: np.ndarray
    right: np.ndarray


@dataclass
class StereoBag:
    """A stereo bag being read: header data (scene, rig) as it arrives, frames, damage."""

    path: Path
    scene_json: dict = None
    rig: object = None
    ground_truth: dict = field(default_factory=dict)  # part -> {t: T_world_part (4, 4)}
    damage: str = None
    frames_read: int = 0
    _infos: dict = field(default_factory=dict)
    _T_world_left: np.ndarray = None

    def frames(self):
        """Yield ``StereoFrame`` in time order; sets ``damage`` if the file ends badly.

        Raises InputError when the bag holds no stereo pair at all (missing topics) or
        frames come before their calibration.
        """
        from apo_msgs_py.bag import BagReader

        reader = BagReader(self.path)
        pending = {}
        ts = typestore()
        for topic, type_name, _, raw in reader.messages():
            topic = topic if topic == CLOCK or topic == TF_STATIC else topic.lstrip("/")
            if topic in (LEFT_IMAGE, RIGHT_IMAGE):
                msg = decode(ts, raw, type_name, IMAGE, self.path, topic)
                t = stamp_seconds(msg.header.stamp)
                img = image_array(msg, self.path, topic)
                slot = pending.setdefault(t, {})
                slot[topic] = img
                if len(slot) == 2:
                    del pending[t]
                    for old in [k for k in pending if k < t]:
                        del pending[old]  # a lone image whose partner never came
                    self._ensure_rig()
                    self.frames_read += 1
                    yield StereoFrame(t, slot[LEFT_IMAGE], slot[RIGHT_IMAGE])
            elif topic in (LEFT_INFO, RIGHT_INFO) and topic not in self._infos:
                self._infos[topic] = camera_info(info_fields(decode(ts, raw, type_name, INFO, self.path, topic)),
                                                 self.path, topic, right=topic == RIGHT_INFO)
            elif topic == SCENE and self.scene_json is None:
                try:
                    self.scene_json = json.loads(decode(ts, raw, type_name, STRING, self.path, topic).data)
                except json.JSONDecodeError as e:
                    raise InputError(self.path, "scene", f"scene topic is not JSON ({e.msg})") from None
                if not isinstance(self.scene_json, dict):
                    raise InputError(self.path, "scene", "scene topic is not a JSON object")
            elif topic in (TF_STATIC, EXTRINSIC):
                msg = decode(ts, raw, type_name, TF_MESSAGE if topic == TF_STATIC else TRANSFORM, self.path, topic)
                for tr in msg.transforms if topic == TF_STATIC else [msg]:
                    if tr.header.frame_id.lstrip("/") == WORLD and tr.child_frame_id == LEFT_FRAME:
                        self._T_world_left = matrix_from_transform(tr.transform)
            elif topic.startswith("ground_truth/") and topic.endswith("/pose"):
                msg = decode(ts, raw, type_name, POSE, self.path, topic)
                part = topic.split("/")[1]
                self.ground_truth.setdefault(part, {})[stamp_seconds(msg.header.stamp)] = matrix_from_pose(msg.pose)
        self.damage = reader.damage
        if self.frames_read == 0 and self.damage is not None:
            raise InputError(self.path, None, self.damage)
        if self.frames_read == 0:
            missing = [t for t in (LEFT_IMAGE, RIGHT_IMAGE) if t not in reader.topics and "/" + t not in reader.topics]
            what = f"no topic {', '.join(missing)}" if missing else "no complete stereo pair"
            raise InputError(self.path, None, f"{what} in the bag")

    def _ensure_rig(self):
        if self.rig is not None:
            return
        if LEFT_INFO not in self._infos or RIGHT_INFO not in self._infos:
            raise InputError(self.path, None, f"images before {LEFT_INFO} and {RIGHT_INFO} (no calibration)")
        if self._T_world_left is None:
            raise InputError(self.path, None, f"no {EXTRINSIC} (or {TF_STATIC}) {WORLD} -> {LEFT_FRAME} (extrinsic prior) before the images")
        self.rig = rig_from_camera_info(self._infos[LEFT_INFO], self._infos[RIGHT_INFO], self._T_world_left)
        self.left_info, self.right_info = self._infos[LEFT_INFO], self._infos[RIGHT_INFO]
