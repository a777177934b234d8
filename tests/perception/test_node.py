"""The tracker node in stereo mode, over DDS on this machine: a replayed stereo bag in, poses out."""

import os
import signal
import subprocess
import sys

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


def test_stereo_mode_publishes_tracked_poses(short_bag):
    path, _, poses = short_bag
    node = _start([sys.executable, "-m", "apo_perception.tracker_node", "--ros-args", "-p", "mode:=stereo"])
    echo = _start(_apo("topic", "echo", "tracker/peg/pose", "-n", 2, "--timeout", 150))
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
    assert out.count("---") == 2, out + log
    assert "frame_id: world" in out
    x = float(out.split("x:")[1].split()[0])
    assert min(abs(x - q[0]) for q in poses) < 0.003
