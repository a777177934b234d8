"""Recorder: rendered geometry matches the rig, and the bag reads back with a second library."""

import numpy as np

from apo_perception import bagio
from apo_perception.camera import rig_for_scene, transform_points
from apo_perception.prisms import moving_height
from apo_perception.render import StereoRenderer


def test_depth_buffer_lands_on_the_prism_planes(short_bag):
    _, scene, poses = short_bag
    rig = rig_for_scene(scene, poses, size=(160, 120))
    r = StereoRenderer(scene, rig, seed=0, hand=False)
    try:
        r.set_moving(poses[0])
        hi = rig.scaled(2)
        depth = r.depth(rig.T_world_left)
    finally:
        r.close()
    v, u = np.mgrid[0 : hi.height, 0 : hi.width]
    cam = np.stack([(u - hi.cx) / hi.fx * depth, (v - hi.cy) / hi.fy * depth, depth], -1).reshape(-1, 3)
    z = transform_points(rig.T_world_left, cam)[:, 2]
    for plane in (0.0, scene.thickness, moving_height(scene)):
        near = np.abs(z - plane) < 0.002
        assert near.sum() > 50
        assert np.median(np.abs(z[near] - plane)) < 6e-4  # the depth buffer is quantised (~0.3 mm here)


def test_bag_topics_and_rosbags_read_back(short_bag):
    from rosbags.highlevel import AnyReader

    path, scene, poses = short_bag
    q = lambda t: "/" + t.lstrip("/")  # noqa: E731 - bags store fully qualified names, as rosbag2
    with AnyReader([path]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
        info = next(reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages() if c.topic == q(bagio.RIGHT_INFO))
    assert all(t.startswith("/") for t in topics)
    assert topics[q(bagio.LEFT_IMAGE)] == "sensor_msgs/msg/Image"
    assert topics[q(bagio.SCENE)] == "std_msgs/msg/String"
    assert topics[q(bagio.EXTRINSIC)] == "geometry_msgs/msg/TransformStamped"
    assert counts[q(bagio.LEFT_IMAGE)] == counts[q(bagio.RIGHT_IMAGE)] == len(poses)
    assert counts[q(bagio.gt_topic(scene.moving.name))] == len(poses)
    assert counts[bagio.CLOCK] == len(poses)
    assert info.width == 640 and info.p[3] < 0  # right camera: P[0,3] = -fx * baseline
    bag = bagio.StereoBag(path)
    frames = list(bag.frames())
    assert len(frames) == len(poses) and bag.damage is None
    assert frames[0].left.shape == (480, 640) and frames[0].left.dtype == np.uint8
    assert bag.scene_json["name"] == scene.name and len(bag.scene_json["initial_pose"]) == 3
    assert abs(bag.rig.baseline - 0.05) < 1e-9
    gt = bag.ground_truth[scene.moving.name]
    T = gt[min(gt)]
    assert np.allclose([T[0, 3], T[1, 3]], poses[0][:2], atol=1e-9)
