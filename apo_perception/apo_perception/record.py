"""Demonstration recorder: a generated demonstration -> rendered stereo bag.

The rig's true pose renders the images; the bag's ``stereo/left/extrinsic_prior`` carries a *prior*
extrinsic (the true one disturbed by ``PRIOR_ERROR``), as a rough hand-eye calibration
would, and the tracker refines it from the fixed parts. The scene JSON on ``scene``
gets ``initial_pose``: the first true pose disturbed by up to ``INITIAL_ERROR`` (the
demonstrator's rough statement of where the part starts), and ``moving_height``.
"""

import math

import numpy as np

from apo_perception import bagio
from apo_perception.camera import pose_matrix
from apo_perception.prisms import moving_height
from apo_perception.render import HAND_GAP_M, StereoRenderer

PRIOR_ERROR = (0.002, math.radians(0.4))  # translation [m], rotation [rad] of the extrinsic prior
INITIAL_ERROR = (0.002, math.radians(2.0))  # per axis [m], theta [rad] of the initial pose
HAND_PERIOD = 16  # frames; the hand occludes the part in the second half of each period


def perturb(T, rng, err_t, err_r):
    """T composed with a random rotation of angle ``err_r`` and translation of norm ``err_t``."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    D = np.eye(4)
    D[:3, :3] = np.eye(3) + math.sin(err_r) * K + (1 - math.cos(err_r)) * K @ K
    v = rng.normal(size=3)
    D[:3, 3] = err_t * v / np.linalg.norm(v)
    return T @ D


def hand_pose(scene, pose, gap=HAND_GAP_M):
    """The hand over the far end of the moving part (x, y, theta, z_bottom), ``gap`` above its top."""
    poly = scene.moving.polygon
    c = poly.mean(axis=0)
    grip = np.array([c[0], c[1] + 0.3 * np.ptp(poly[:, 1])])
    x, y, th = pose
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    gx, gy = R @ grip + (x, y)
    return gx, gy, th, moving_height(scene) + gap


def record(scene, t, poses, out, rig, seed=0, hand=True, description="", progress=None):
    """Render every pose and write the stereo bag ``out``; returns the bag path."""
    rng = np.random.default_rng(seed)
    prior = perturb(rig.T_world_left, rng, *PRIOR_ERROR)
    first = np.asarray(poses[0], float)
    initial = first + [rng.uniform(-1, 1) * INITIAL_ERROR[0], rng.uniform(-1, 1) * INITIAL_ERROR[0],
                       rng.uniform(-1, 1) * INITIAL_ERROR[1]]
    scene_json = dict(scene.to_json(), initial_pose=[float(v) for v in initial], moving_height=moving_height(scene))
    custom = {"apo.content": "rendered stereo demonstration (pybullet TinyRenderer)", "apo.generator": description,
              "apo.frames": str(len(t))}
    renderer = StereoRenderer(scene, rig, seed=seed, hand=hand)
    writer = bagio.StereoBagWriter(out, custom)
    T = bagio.typestore().types
    try:
        t0 = float(t[0])
        writer.write(bagio.SCENE, bagio.STRING, t0, T[bagio.STRING](data=_json(scene_json)))
        writer.write(bagio.EXTRINSIC, bagio.TRANSFORM, t0, bagio.transform_msg(t0, bagio.WORLD, bagio.LEFT_FRAME, prior))
        for k, (ti, q) in enumerate(zip(t, poses, strict=True)):
            ti = float(ti)
            hp = hand_pose(scene, q) if hand and (k // (HAND_PERIOD // 2)) % 2 == 1 else None
            left, right = renderer.render(q, hp)
            writer.write(bagio.CLOCK, bagio.CLOCK_T, ti, T[bagio.CLOCK_T](clock=bagio._stamp(ti)))
            writer.write(bagio.LEFT_INFO, bagio.INFO, ti, bagio.info_msg(ti, rig, False))
            writer.write(bagio.RIGHT_INFO, bagio.INFO, ti, bagio.info_msg(ti, rig, True))
            writer.write(bagio.LEFT_IMAGE, bagio.IMAGE, ti, bagio.image_msg(ti, left, bagio.LEFT_FRAME))
            writer.write(bagio.RIGHT_IMAGE, bagio.IMAGE, ti, bagio.image_msg(ti, right, bagio.RIGHT_FRAME))
            writer.write(bagio.gt_topic(scene.moving.name), bagio.POSE, ti, bagio.pose_msg(ti, pose_matrix(*q)))
            for b in scene.fixed:
                writer.write(bagio.gt_topic(b.name), bagio.POSE, ti, bagio.pose_msg(ti, np.eye(4)))
            if progress:
                progress(k + 1, len(t))
    except BaseException:
        writer.abort()
        raise
    finally:
        renderer.close()
    return writer.close()


def _json(data):
    import json

    return json.dumps(data, separators=(",", ":"))
