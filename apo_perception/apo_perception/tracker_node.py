"""``tracker`` node: publishes each part's pose on ``tracker/<part>/pose``.

Modes (parameter ``mode``):

- ``logged``: relays the observed poses recorded in a pose bag, ``logged/<part>/pose``, to
  ``tracker/<part>/pose`` unchanged (stamp, frame, values). These are logged observations,
  replayed as they were recorded: no tracking happens in this mode.

- ``stereo``: tracks the parts in ``stereo/{left,right}/image_raw`` (+ camera_info, the
  ``scene`` topic or parameter ``scene_file``, the extrinsic prior on
  ``stereo/left/extrinsic_prior``) with
  ``apo_perception.tracker``; publishes trusted poses of the moving part on
  ``tracker/<part>/pose`` and every frame's quality on ``tracker/quality``.
  The images are requested reliable by default (parameter ``image_reliability``): a
  left/right pair of 300 kB images published back to back overruns Fast DDS's default
  512 kB shared-memory segment, and a best-effort reader then loses one image of most pairs.
"""

MODES = ("logged", "stereo")


def make_node():
    from rclpy.node import Node

    from apo_msgs_py import topics
    from apo_msgs_py.node_util import ParameterProblem, declare, publisher, subscribe

    class Tracker(Node):
        def __init__(self):
            super().__init__("tracker")
            self.mode = declare(self, "mode", "logged", f"where poses come from: {', '.join(MODES)}")
            self.parts = declare(self, "parts", ["peg"], "names of the tracked parts")
            if self.mode not in MODES:
                raise ParameterProblem(f"parameter mode: {self.mode!r} is not one of {', '.join(MODES)}")
            self.subs, self.pubs, self.counts = [], {}, {}
            if self.mode == "stereo":
                from apo_perception.stereo_node import StereoMode

                self.stereo = StereoMode(self, declare(self, "scene_file", "", "scene JSON (default: the scene topic)"),
                                         declare(self, "stereo_method", "sgbm", "disparity: sgbm (3-way) or bm"),
                                         declare(self, "image_reliability", "reliable",
                                                 "QoS reliability requested for the stereo images and camera_info: "
                                                 "reliable, or best_effort for a camera that offers only that"))
                return
            for part in self.parts:
                try:
                    src, dst = topics.logged_pose(part), topics.tracker_pose(part)
                except ValueError as e:
                    raise ParameterProblem(f"parameter parts: {e}") from None
                self.pubs[part] = publisher(self, dst)
                self.counts[part] = 0
                self.subs.append(subscribe(self, src, lambda msg, p=part: self.relay(p, msg), raw=True))
                self.get_logger().info(f"mode logged: relaying logged observations {src.name} -> {dst.name}")

        def relay(self, part, raw):
            self.pubs[part].publish(raw)  # CDR bytes as recorded
            self.counts[part] += 1

    return Tracker()


def main(args=None):
    from apo_msgs_py.node_util import run

    return run(make_node, args)


if __name__ == "__main__":
    raise SystemExit(main())
