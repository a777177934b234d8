"""The tracker node in stereo mode, over DDS on this machine: a replayed stereo bag in, poses out."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np

from apo_cspace.io import read_observations

ENV = dict(os.environ, ROS_DOMAIN_ID=str(200 + os.getpid() % 30), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def _start(argv):
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=ENV,
                            start_new_session=True)


def _stop(p):
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(15)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    return p.stdout.read()


def _apo(*args):
    return [sys.executable, "-m", "apo_contacts.cli", *map(str, args)]


def _echoed_xy(out):
    """(x, y) of each PoseStamped block printed by ``apo topic echo``."""
    blocks = [b for b in out.split("\n---\n") if "position:" in b]
    return [tuple(float(b.split("position:")[1].split(k + ":")[1].split()[0]) for k in ("x", "y")) for b in blocks]


def test_stereo_mode_publishes_the_poses_of_offline_tracking(short_bag, tmp_path):
    """The node on a replayed bag publishes the trusted poses ``apo track`` finds offline."""
    path, _, poses = short_bag
    scene = Path(__file__).resolve().parents[2] / "apo_cspace/apo_cspace/data/scenes/peg-in-hole.json"
    offline = subprocess.run(_apo("track", "--bag", path, "--scene", scene, "-o", tmp_path / "obs.csv", "-q"),
                             capture_output=True, text=True, env=ENV, timeout=300)
    assert offline.returncode == 0, offline.stderr
    expected = read_observations(str(tmp_path / "obs.csv"))[1]
    assert len(expected) >= 8  # of 10 frames
    node = _start([sys.executable, "-m", "apo_perception.tracker_node", "--ros-args", "-p", "mode:=stereo"])
    echo = _start(_apo("topic", "echo", "tracker/peg/pose", "-n", len(expected), "--timeout", 150))
    try:
        play = subprocess.run(
            _apo("bag", "play", path, "-r", 0.25, "--wait-for-subscribers", "stereo/left/image_raw", "stereo/right/image_raw",
                 "stereo/left/camera_info", "stereo/right/camera_info", "--wait-timeout", 60),
            capture_output=True, text=True, env=ENV, timeout=200,
        )
        assert play.returncode == 0, play.stdout + play.stderr
        echo.wait(160)
        out = _stop(echo)
    finally:
        log = _stop(node)
        _stop(echo)
    assert "frame_id: world" in out
    got = np.array(_echoed_xy(out))
    assert got.shape == (len(expected), 2), out + log
    assert np.abs(got - expected[:, :2]).max() < 1e-6, (got, expected)
    assert np.abs(got - poses[: len(got), :2]).max() < 0.003
