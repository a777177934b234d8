"""``path_modeler`` node: per-observation contact sets -> segmentation while the demonstration
runs, and the full model at its end.

Subscribes ``scene`` (or parameter ``scene_file``), ``contacts`` (each carries its pose) and
``demo/end``. Publishes ``model/segments`` after every observation (segments so far) and, when
the demonstration ends, the model of apo_cspace.model.build_model, latched: ``model/json``
(formats.md), ``model/segments`` (final), ``model/path`` and ``model/markers``.

The end: ``demo/end`` carries the stamp of the demonstration's last observation; the model is
built as soon as that observation has been handled (it may arrive after ``demo/end``, which
takes a shorter path). If it never comes, ``end_grace_s`` after the latest observation; with no
``demo/end`` at all, after ``quiet_period_s`` without an observation.

Segments so far are apo_cspace.incremental.IncrementalModeler's provisional runs; its finish() is
build_model on the same observations, so the final model equals ``apo model`` offline. With
parameter ``estimator:=hmm`` (apo_cspace.estimator) ``model/segments`` also carries the
probabilities: while the demonstration runs, the latest observation's ``p_state`` and
``alternatives`` in its head status and each provisional segment's ``confidence``; at the end
each segment's ``confidence`` (and ``model/json`` every observation's ``p_state``).
"""

import time

import numpy as np

from apo_contacts.contacts import format_contact_set
from apo_contacts.errors import InputError
from apo_contacts.scene import load_scene
from apo_cspace import model as core
from apo_cspace.coverage import coverage
from apo_cspace.incremental import IncrementalModeler


def make_node():
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node

    from apo_msgs_py import convert as cv
    from apo_msgs_py import markers, topics
    from apo_msgs_py.node_util import changed_scene, declare, publisher, subscribe

    class PathModeler(Node):
        def __init__(self):
            super().__init__("path_modeler")
            self.scene_file = declare(self, "scene_file", "", "scene JSON file; empty: take the `scene` topic")
            self.sigma_m = declare(self, "sigma_m", 0.0, "observation noise [m]; 0: scene ve tolerance / 2.5")
            self.end_grace_s = declare(self, "end_grace_s", 0.5,
                                       "after demo/end, finish when its last observation is this late [s]")
            self.quiet_period_s = declare(self, "quiet_period_s", 2.0,
                                          "finish when no observation came for this long [s]; 0: never")
            self.estimator = declare(self, "estimator", "select",
                                     "contact states: select (per-frame selection) or hmm (evidence over time, "
                                     "with probabilities on model/segments)")
            if self.estimator not in ("select", "hmm"):
                raise InputError("parameters", "estimator", f"must be select or hmm, not {self.estimator!r}")
            if self.sigma_m < 0 or self.end_grace_s < 0 or self.quiet_period_s < 0:
                raise InputError("parameters", None, "sigma_m, end_grace_s and quiet_period_s must be >= 0")
            self.scene = None
            self.pending = []
            self.announced, self.sub_announced = set(), None  # tracker pose stamps (coverage.py)
            self.timer = None  # one-shot steady timer of the next end/quiet deadline; none while idle
            self.reset()
            self.pub_json = publisher(self, topics.MODEL_JSON)
            self.pub_segments = publisher(self, topics.MODEL_SEGMENTS)
            self.pub_path = publisher(self, topics.MODEL_PATH)
            self.pub_markers = publisher(self, topics.MODEL_MARKERS)
            self.sub_contacts = subscribe(self, topics.CONTACTS, self.on_contacts)
            self.sub_end = subscribe(self, topics.DEMO_END, self.on_end)
            if self.scene_file:
                self.set_scene(load_scene(self.scene_file))
            else:
                self.sub_scene = subscribe(self, topics.SCENE, self.on_scene)
            if self.scene is None:
                self.get_logger().info("waiting for the scene on `scene` (or set -p scene_file:=...)")

        def reset(self):
            self.t, self.poses, self.sets, self.indices = [], [], [], []
            self.end_t = None  # stamp of the last observation, from demo/end
            self.last_obs = None  # steady time of the latest observation
            self.incremental = None

        def set_scene(self, scene):
            self.scene = scene
            self.params = core.ModelParams.for_scene(scene, self.sigma_m or None, estimator=self.estimator)
            if self.sub_announced is None:  # what the tracker announced: the coverage's evidence
                self.sub_announced = subscribe(self, topics.tracker_pose(scene.moving.name),
                                               lambda m: self.announced.add(round(cv.stamp_from_msg(m.header.stamp), 6)))
            self.get_logger().info(f"scene {scene.name!r}; modeling observations from `contacts`")
            for msg in self.pending:
                self.on_contacts(msg)
            self.pending.clear()

        def on_scene(self, msg):
            scene = changed_scene(self, msg, self.scene)
            if scene is not None:
                self.set_scene(scene)

        def on_contacts(self, msg):
            if self.scene is None:
                self.pending.append(msg)
                return
            try:
                obs = cv.contact_set_from_msg(msg)
            except cv.MappingError as e:
                self.get_logger().error(f"bad message on `contacts`: {e}")
                return
            if self.t and (obs["index"] == 0 or obs["t"] < self.t[-1]):
                self.get_logger().warning(f"new demonstration after {len(self.t)} observations without an end")
                self.finish()
            self.t.append(obs["t"])
            self.poses.append(obs["pose"])
            self.sets.append(obs["contacts"])
            self.indices.append(obs["index"])
            self.publish_segments_so_far(obs["t"])
            self.last_obs = time.monotonic()
            if self.end_t is not None and self.t and self.t[-1] >= self.end_t:
                self.finish()
            self.arm()

        def publish_segments_so_far(self, stamp):
            if self.incremental is None:
                self.incremental = IncrementalModeler(self.scene, self.params)
            try:
                update = self.incremental.add(self.t[-1], self.poses[-1])
            except ValueError as e:
                self.get_logger().error(f"observation {len(self.t) - 1} not modeled: {e}")
                self.t.pop(), self.poses.pop(), self.sets.pop(), self.indices.pop()
                return
            segs = [self.segment_dict(state, a, b) for state, a, b in update.runs]
            frame = None
            if update.p_state is not None:  # estimator hmm: the latest frame's probabilities
                for seg, conf in zip(segs, update.confidence, strict=True):
                    seg["confidence"] = conf
                frame = {"p_state": update.p_state,
                         "alternatives": [{"contacts": [c.to_json() for c in sorted(cs)], "p": p}
                                          for cs, p in update.alternatives]}
            self.pub_segments.publish(cv.segments_to_msg(stamp, segs, self.scene.name, False, len(self.t), frame))

        def segment_dict(self, state, first, last):
            """A provisional segment: its contact set, observations and feature class."""
            seg = {"contacts": [c.to_json() for c in sorted(state)], "observations": [first, last]}
            feature = self.incremental.features.get(state) if state else None
            seg["feature"], seg["dimension"] = (feature.kind, int(feature.dimension)) if feature else ("free", 3)
            return seg

        def on_end(self, msg):
            self.end_t = cv.stamp_from_msg(msg.stamp) - 1e-9
            if self.t and self.t[-1] >= self.end_t:
                self.finish()
            self.arm(rearm=True)

        def arm(self, rearm=False):
            """Keep one one-shot steady timer pending for the nearest deadline (end grace, quiet
            period) of the current demonstration; with no observation there is no timer (the idle
            node sleeps). An observation leaves a pending timer alone (``rearm=False``): recreating
            it per message slowed the live path; the timer, when it fires early, re-arms for what
            is still ahead, and demo/end (a nearer deadline) re-arms at once."""
            if self.timer is not None and not rearm:
                return
            if self.timer is not None:
                self.destroy_timer(self.timer)
                self.timer = None
            waits = ([self.end_grace_s] if self.end_t is not None else []) + [self.quiet_period_s or float("inf")]
            if not self.t or min(waits) == float("inf"):
                return
            due_s = max(self.last_obs + min(waits) - time.monotonic(), 1e-3)
            self.timer = self.create_timer(due_s, self.on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))

        def on_timer(self):
            quiet = time.monotonic() - self.last_obs if self.t else 0.0
            if self.end_t is not None and self.t and quiet >= self.end_grace_s:
                self.get_logger().warning(f"demo/end came but not its last observation (t = {self.end_t:.3f} s): "
                                          f"modeling the {len(self.t)} that came")
                self.finish()
            elif self.quiet_period_s and self.t and quiet >= self.quiet_period_s:
                self.get_logger().info(f"no observation for {self.quiet_period_s} s: modeling what came")
                self.finish()
            self.arm(rearm=True)  # one-shot: the deadline still ahead, or no timer once the model is built

        def finish(self):
            t, incremental = np.array(self.t), self.incremental
            cover = coverage(t, self.indices, self.announced, self.end_t)
            self.announced = set()
            self.reset()
            clock = time.perf_counter()
            model = incremental.finish()  # = build_model(scene, t, poses, params)
            data = model.to_json()
            data["coverage"] = cover
            if cover["observations"] < cover["expected"]:
                self.get_logger().error(f"partial model: {cover['observations']} of {cover['expected']} observations "
                                        "of the demonstration came (a node upstream lost some or died)")
            stamp = float(t[-1])
            self.pub_segments.publish(cv.segments_to_msg(stamp, data["segments"], self.scene.name, True, len(t)))
            self.pub_markers.publish(markers.model_markers(self.scene, stamp, data))
            self.pub_json.publish(cv.json_to_msg(data))
            self.pub_path.publish(cv.path_to_msg(data["path"], stamp=stamp))  # last: starts the executor
            self.get_logger().info(f"model of {len(t)} observations: {len(model.segments)} segments "
                                   f"({1e3 * (time.perf_counter() - clock):.1f} ms)")
            for k, s in enumerate(data["segments"]):
                self.get_logger().info(f"  s{k}: {s['feature']} obs {s['observations'][0]}-{s['observations'][1]} "
                                       f"{format_contact_set(core.contacts_from_json(s['contacts']))}")

    return PathModeler()


def main(args=None):
    from apo_msgs_py.node_util import run

    return run(make_node, args)


if __name__ == "__main__":
    raise SystemExit(main())
