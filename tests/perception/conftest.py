"""Small stereo bags (10 frames, 640x480) rendered once per test session."""

import numpy as np
import pytest

from apo_perception.camera import rig_for_scene
from apo_perception.record import record

FRAMES = slice(30, 40)  # ten consecutive frames of the 64-frame demo (peg entering the hole)


def _demo():
    from apo_cspace.synth import generate, load_builtin

    scene, motion = load_builtin("peg-in-hole")
    demo = generate(scene, motion, np.random.default_rng(1), frames=64)
    return scene, np.asarray(demo.t, float)[FRAMES], np.asarray(demo.true_poses, float)[FRAMES]


def _record(folder, name, jump=0.0):
    scene, t, poses = _demo()
    poses = poses.copy()
    if jump:
        poses[5:, :2] += jump * np.array([np.cos(0.5), np.sin(0.5)])
        poses[5:, 1] += 0.06  # out of the hole, clear of the fixture
    rig = rig_for_scene(scene, poses, size=(640, 480))  # 320x240 halves the wall points: too few for the gates
    return record(scene, t, poses, folder / name, rig, seed=3), scene, poses


@pytest.fixture(scope="session")
def short_bag(tmp_path_factory):
    """(bag path, scene, true poses) of a 10-frame peg-in-hole stereo bag."""
    return _record(tmp_path_factory.mktemp("bags"), "short")


@pytest.fixture(scope="session")
def jump_bag(tmp_path_factory):
    """A 10-frame bag where the peg teleports 40 mm at frame 5 (lost track)."""
    return _record(tmp_path_factory.mktemp("bags"), "jump", jump=0.04)
