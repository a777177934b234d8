"""``contact_detector`` node: tracked poses -> per-observation reduced contact sets.

Subscribes ``scene`` (latched scene JSON; or parameter ``scene_file``) and
``tracker/<part>/pose``; publishes ``contacts`` (apo.contact_set/1: index, pose, reduced set)
and ``contacts/markers``. Poses that arrive before the scene are kept and handled once it
comes. A pose stamped earlier than the previous one starts a new demonstration (index 0).
The work is apo_contacts.detect.detect_contacts; this file only wires topics to it.
"""

import time

from apo_contacts.detect import detect_contacts
from apo_contacts.features import FeatureTable
from apo_contacts.scene import load_scene


def make_node():
    from rclpy.node import Node

    from apo_msgs_py import convert as cv
    from apo_msgs_py import markers, topics
    from apo_msgs_py.node_util import changed_scene, declare, publisher, subscribe

    class ContactDetector(Node):
        def __init__(self):
            super().__init__("contact_detector")
            self.scene_file = declare(self, "scene_file", "", "scene JSON file; empty: take the `scene` topic")
            self.part = declare(self, "part", "peg", "moving part whose poses are read; empty: the scene's")
            self.markers_on = declare(self, "publish_markers", True, "also publish contacts/markers")
            self.scene = self.table = None
            self.pending = []
            self.index, self.last_t, self.near = 0, None, None
            self.pub = publisher(self, topics.CONTACTS)
            self.pub_markers = publisher(self, topics.CONTACTS_MARKERS)
            self.pose_sub = None
            if self.scene_file:
                self.set_scene(load_scene(self.scene_file))
            else:
                self.scene_sub = subscribe(self, topics.SCENE, self.on_scene)
                self.get_logger().info("waiting for the scene on `scene` (or set -p scene_file:=...)")
            if self.part:
                self.listen(self.part)

        def listen(self, part):
            topic = topics.tracker_pose(part)
            self.pose_sub = subscribe(self, topic, self.on_pose)
            self.get_logger().info(f"detecting contacts of {part} from {topic.name}")

        def set_scene(self, scene):
            self.scene, self.table = scene, FeatureTable(scene)
            if not self.part:
                self.part = scene.moving.name
                self.listen(self.part)
            elif self.part != scene.moving.name:
                self.get_logger().error(f"part {self.part!r} is not the scene's moving part {scene.moving.name!r}")
            for msg in self.pending:
                self.on_pose(msg)
            self.pending.clear()

        def on_scene(self, msg):
            scene = changed_scene(self, msg, self.scene)
            if scene is not None:
                self.get_logger().info(f"scene {scene.name!r}")
                self.set_scene(scene)

        def on_pose(self, msg):
            if self.scene is None:
                self.pending.append(msg)
                return
            t = cv.stamp_from_msg(msg.header.stamp)
            if self.last_t is not None and t < self.last_t:
                self.get_logger().info("pose stamped before the previous one: a new demonstration")
                self.index, self.near = 0, None
            clock = time.perf_counter()
            _, pose = cv.pose_stamped_from_msg(msg, near=self.near)
            contacts = detect_contacts(self.table, pose[None, :], self.scene.tolerances)[0]
            self.pub.publish(cv.contact_set_to_msg(t, self.index, pose, contacts, part=self.part))
            if self.markers_on:
                self.pub_markers.publish(markers.contacts_markers(self.scene, t, pose, contacts))
            self.get_logger().debug(f"obs {self.index}: {len(contacts)} contacts "
                                    f"({1e3 * (time.perf_counter() - clock):.2f} ms)")
            self.index, self.last_t, self.near = self.index + 1, t, pose[2]

    return ContactDetector()


def main(args=None):
    from apo_msgs_py.node_util import run

    return run(make_node, args)


if __name__ == "__main__":
    raise SystemExit(main())
