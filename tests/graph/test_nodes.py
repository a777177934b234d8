"""Node processes: parameters from --ros-args, clean Ctrl-C/SIGTERM, launch stops all on a death."""

import signal
import sys

import pytest

from apo_bringup import launch

pytestmark = pytest.mark.graph


def node(module, *params):
    return launch.node_argv(module, module.rsplit(".", 1)[1].replace("_node", ""), dict(params))


def wait_line(proc, text, limit=200):
    """Read the process's output up to a line holding ``text``."""
    lines = []
    for line in proc.stdout:
        lines.append(line)
        if text in line or len(lines) > limit:
            break
    return "".join(lines)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_node_stops_cleanly_and_takes_an_int_for_a_float(started, sig):
    p = started.start(node("apo_msgs_py.path_modeler_node", ("end_grace_s", 1), ("quiet_period_s", 0)))
    wait_line(p, "waiting for the scene")  # its first log line: the node is up
    p.send_signal(sig)
    out = p.communicate(timeout=30)[0]
    assert p.returncode == 0, out
    assert "Traceback" not in out


def test_bad_parameter_is_one_line_and_exit_2(started):
    p = started.start(node("apo_msgs_py.contact_detector_node", ("publish_markers", "maybe")))
    out = p.communicate(timeout=30)[0]
    assert p.returncode == 2
    lines = out.strip().splitlines()
    assert len(lines) == 1 and "publish_markers" in lines[0] and "Traceback" not in out


def test_missing_scene_file_is_one_line_and_exit_2(started, tmp_path):
    p = started.start(node("apo_msgs_py.path_modeler_node", ("scene_file", str(tmp_path / "none.json"))))
    out = p.communicate(timeout=30)[0]
    assert p.returncode == 2 and "none.json" in out and "Traceback" not in out


def test_unknown_tracker_mode_is_refused(started):
    p = started.start(node("apo_perception.tracker_node", ("mode", "dreamed")))
    out = p.communicate(timeout=30)[0]
    assert p.returncode == 2 and "mode" in out and "Traceback" not in out


def test_launcher_stops_everything_when_one_dies():
    dying = launch.Proc("dying", [sys.executable, "-c", "import time, sys; time.sleep(3); sys.exit(3)"])
    procs = [launch.Proc("tracker", node("apo_perception.tracker_node")), dying]
    launcher = launch.Launcher(procs, echo=False).start()
    assert launcher.wait() == 1
    assert launcher.died is dying
    assert procs[0].popen.returncode == 0 and not any("Traceback" in x for x in procs[0].lines)


def _until(ok, *args, tries=3):
    from graph_support import run_apo

    for _ in range(tries):
        r = run_apo(*args)
        if ok(r):
            break
    return r


def test_topic_and_node_tools_see_the_graph(started):
    from graph_support import BUNDLED, apo_argv, run_apo

    started.start(node("apo_perception.tracker_node"))
    started.start(apo_argv("bag", "play", BUNDLED, "--loop", "--rate", "2", "--topics", "/logged/peg/pose"))
    # echo first: it waits for data, so the two processes are up (imports take seconds on a
    # loaded machine) before the tools that, like ros2's, report the graph as it is right now
    echo = run_apo("topic", "echo", "/tracker/peg/pose", "--times", "2", "--timeout", "30")
    assert echo.stdout.count("\n---\n") == 2 and echo.stdout.startswith("header:"), echo.stdout
    # a fresh process's discovery can take longer than the tools' 5 s on a loaded machine
    # (no daemon here): up to three tries, as a user would run the command again
    nodes = _until(lambda r: "/tracker" in r.stdout.split(), "node", "list")
    assert nodes.returncode == 0 and "/tracker" in nodes.stdout.split(), nodes.stdout
    want = "/tracker/peg/pose [geometry_msgs/msg/PoseStamped]"
    listed = _until(lambda r: want in r.stdout.splitlines(), "topic", "list", "-t")
    assert want in listed.stdout.splitlines(), listed.stdout
    want = "Type: geometry_msgs/msg/PoseStamped\nPublisher count: 1\n"
    info = _until(lambda r: want in r.stdout, "topic", "info", "/tracker/peg/pose")
    assert want in info.stdout, info.stdout
    hz = run_apo("topic", "hz", "/tracker/peg/pose", "--timeout", "6")
    assert hz.returncode == 0 and "average rate: " in hz.stdout and "\tmin: " in hz.stdout, hz.stdout
