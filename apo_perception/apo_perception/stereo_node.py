"""The tracker node's stereo mode: ROS messages in, ``apo_perception.tracker`` core, poses out.

Kept apart from ``tracker_node`` (owned by the graph side) so that node stays a thin switch.
The scene follows ``track.resolve_scene`` (parameter ``scene_file`` wins, the ``scene``
topic supplies what it does not state). Every frame's quality message carries a
``tracker/diagnosis`` status (``diagnosis.diagnose`` over the frames so far: ERROR when
too few are trusted to model, OK otherwise); the node logs an error when it turns ERROR.
"""

import json

import numpy as np

from apo_perception.tracker import Tracker, TrackerConfig

WAITING_PAIRS = 120  # stereo pairs kept while the scene, camera info or extrinsic prior are missing


def _image(msg):
    data = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.step)
    if msg.encoding == "mono8":
        return data[:, : msg.width].copy()
    rgb = data[:, : 3 * msg.width].reshape(msg.height, msg.width, 3).astype(np.float32)
    w = np.array((0.299, 0.587, 0.114) if msg.encoding == "rgb8" else (0.114, 0.587, 0.299))
    return np.clip(rgb @ w, 0, 255).astype(np.uint8)


class StereoMode:
    """Subscriptions, pairing of left/right by stamp, and publishing for one tracker node."""

    def __init__(self, node, scene_file, method, image_reliability="reliable"):
        from rclpy.qos import ReliabilityPolicy

        from apo_msgs_py import topics
        from apo_msgs_py.node_util import ParameterProblem, publisher, subscribe

        if method not in ("bm", "sgbm"):
            raise ParameterProblem(f"parameter stereo_method: {method!r} is not bm or sgbm")
        if image_reliability not in ("reliable", "best_effort"):
            raise ParameterProblem(f"parameter image_reliability: {image_reliability!r} is not reliable or best_effort")
        sensor = topics.qos_profile(topics.SENSOR)
        sensor.reliability = ReliabilityPolicy[image_reliability.upper()]
        self.node, self.config, self.topics = node, TrackerConfig(stereo_method=method), topics
        self.scene = self.infos = None
        self.infos, self.T_world_left, self.tracker, self.pending, self.waiting = {}, None, None, {}, []
        self.scene_file, self.file_json, self.topic_json, self.seen, self.failing = scene_file, None, None, [], None
        if scene_file:
            from apo_contacts.inputs.files import read_json
            from apo_contacts.scene import scene_from_json

            self.file_json = read_json(scene_file, "scene file")
            self.scene = scene_from_json(self.file_json, source=scene_file)
        self.subs = [
            subscribe(node, topics.SCENE, self.on_scene),
            subscribe(node, topics.STEREO_LEFT_INFO, lambda m: self.infos.setdefault("left", m), qos=sensor),
            subscribe(node, topics.STEREO_RIGHT_INFO, lambda m: self.infos.setdefault("right", m), qos=sensor),
            subscribe(node, topics.STEREO_LEFT_IMAGE, lambda m: self.on_image("left", m), qos=sensor),
            subscribe(node, topics.STEREO_RIGHT_IMAGE, lambda m: self.on_image("right", m), qos=sensor),
            subscribe(node, topics.STEREO_EXTRINSIC_PRIOR, self.on_tf),
        ]
        self.quality_pub = publisher(node, topics.TRACKER_QUALITY)
        self.pose_pub = None
        self._pose_publisher()
        node.get_logger().info(f"mode stereo: tracking {topics.STEREO_LEFT_IMAGE.name} + right ({method}, "
                               f"{image_reliability})")

    def on_scene(self, msg):
        if self.topic_json is None:
            from apo_contacts.errors import InputError
            from apo_contacts.scene import scene_from_json

            try:
                self.topic_json = json.loads(msg.data)
                if self.scene is None:
                    self.scene = scene_from_json(self.topic_json, source="scene topic")
            except (ValueError, InputError) as e:
                self.topic_json = None
                self.node.get_logger().error(f"scene topic: {e}")
            self._pose_publisher()

    def _pose_publisher(self):
        """Create the pose publisher as soon as the part's name is known, before any image, so
        listeners are matched by the time the first poses go out."""
        if self.pose_pub is None and self.scene is not None:
            t = self.topics.tracker_pose(self.scene.moving.name)
            self.pose_pub = self.node.create_publisher(t.msg_class(), t.name, t.qos_profile())

    def on_tf(self, msg):
        from apo_perception.bagio import LEFT_FRAME, WORLD, matrix_from_quat

        if msg.header.frame_id.lstrip("/") == WORLD and msg.child_frame_id == LEFT_FRAME:
            r, v = msg.transform.rotation, msg.transform.translation
            self.T_world_left = matrix_from_quat((r.x, r.y, r.z, r.w), (v.x, v.y, v.z))

    def on_image(self, side, msg):
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        slot = self.pending.setdefault(stamp, {})
        slot[side] = msg
        if len(slot) < 2:
            return
        del self.pending[stamp]
        for old in [k for k in self.pending if k < stamp]:
            del self.pending[old]
        self.waiting.append((stamp, slot))
        if not self._ready():
            # Latched inputs can arrive after the first images: keep the pairs (tracking starts
            # from the scene's initial pose, so skipping the first frames would lose the track).
            del self.waiting[:-WAITING_PAIRS]
            missing = [n for n, ok in (("scene", self.scene is not None), ("camera_info", len(self.infos) == 2),
                                       (self.topics.STEREO_EXTRINSIC_PRIOR.name, self.T_world_left is not None)) if not ok]
            self.node.get_logger().warn(f"stereo pairs queued: no {', '.join(missing)} yet", throttle_duration_sec=5.0)
            return
        for stamp, slot in self.waiting:
            res = self.tracker.step(stamp, _image(slot["left"]), _image(slot["right"]))
            self._publish(res, slot["left"].header.stamp)
        self.waiting = []

    def _ready(self):
        if self.tracker is not None:
            return True
        if self.scene is None or len(self.infos) < 2 or self.T_world_left is None:
            return False
        from apo_perception.camera import rig_from_camera_info

        def fields(m):
            return {"width": m.width, "height": m.height, "p": list(m.p)}

        from apo_contacts.errors import InputError
        from apo_perception.track import resolve_scene

        try:
            scene = resolve_scene(self.file_json, self.topic_json, self.scene_file or "scene topic")
        except InputError as e:
            self.node.get_logger().error(f"cannot track: {e}", throttle_duration_sec=5.0)
            return False
        rig = rig_from_camera_info(fields(self.infos["left"]), fields(self.infos["right"]), self.T_world_left)
        self.tracker = Tracker(scene, rig, self.config, initial_pose=scene.extra.get("initial_pose"))
        self._pose_publisher()
        return True

    def _publish(self, res, stamp):
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from apo_msgs_py.convert import pose_stamped_to_msg

        if res.trusted:
            msg = pose_stamped_to_msg(res.t, res.planar)
            msg.header.stamp = stamp
            self.pose_pub.publish(msg)
        from types import SimpleNamespace

        from apo_perception.diagnosis import diagnose

        arr = DiagnosticArray()
        arr.header.stamp = stamp
        arr.header.frame_id = "world"
        self.seen.append(SimpleNamespace(t=res.t, trusted=res.trusted))
        problem = diagnose(self.seen)
        if problem and not self.failing:
            self.node.get_logger().error(f"tracking failed: {problem}: too few trusted frames to model")
        self.failing = problem
        arr.status.append(DiagnosticStatus(level=DiagnosticStatus.ERROR if problem else DiagnosticStatus.OK,
                                           name="tracker/diagnosis", message=problem or "enough trusted frames",
                                           values=[KeyValue(key="frames", value=str(len(self.seen))),
                                                   KeyValue(key="trusted", value=str(sum(r.trusted for r in self.seen)))]))
        for name, q in res.quality.items():
            values = {"fitness": q.fitness, "rmse_m": q.rmse, "points": q.points, "trusted": q.trusted, "source": q.source,
                      "pos_std_m": q.pos_std, "theta_std_rad": q.theta_std}
            arr.status.append(DiagnosticStatus(level=DiagnosticStatus.OK if q.trusted else DiagnosticStatus.WARN,
                                               name=f"tracker/{name}", message="trusted" if q.trusted else "untrusted",
                                               values=[KeyValue(key=k, value=str(v)) for k, v in values.items()]))
        self.quality_pub.publish(arr)
