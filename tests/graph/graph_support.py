"""Graph tests: real node processes over Fast DDS, on this machine only, on a domain of our own.

The ROS_DOMAIN_ID (100-199) is chosen per test run from the pid; every process started here
is stopped at the end of its test (by pid).
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

os.environ["ROS_DOMAIN_ID"] = str(100 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
# The nodes and the offline `apo model` must see the same hash seed: at the time of writing the
# modeling core breaks cost ties in set-iteration order, so its segments depend on PYTHONHASHSEED
# (reported to the lead). Pinning it makes the graph-vs-offline comparison about the graph.
os.environ["PYTHONHASHSEED"] = "0"

REPO = Path(__file__).resolve().parents[2]
BUNDLED = REPO / "bags" / "peg_in_hole_poses"
TIMEOUT_S = 90.0  # generous: 2 cores shared by many workers; no test asserts on time


def apo_argv(*args):
    return [sys.executable, "-m", "apo_contacts.cli", *map(str, args)]


def run_apo(*args, timeout=120):
    return subprocess.run(apo_argv(*args), capture_output=True, text=True, timeout=timeout)


class Started:
    """Processes started by a test; ``stop_all`` interrupts them (SIGINT, then SIGKILL)."""

    def __init__(self):
        self.procs = []

    def start(self, argv, **kw):
        p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             start_new_session=True, **kw)
        self.procs.append(p)
        return p

    def stop(self, p, timeout=15.0):
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        return p.returncode

    def stop_all(self):
        for p in self.procs:
            self.stop(p)


@pytest.fixture
def started():
    s = Started()
    yield s
    s.stop_all()


@pytest.fixture(scope="module")
def rclpy_node():
    import rclpy

    rclpy.init()
    node = rclpy.create_node(f"_graph_test_{os.getpid()}")
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def spin_until(node, cond, timeout=TIMEOUT_S):
    import rclpy

    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    return cond()


READER_DEPTH = 200  # keep every message even of latched (depth 1) topics while the test is busy


class Collector:
    """Raw messages received on topics (registry type and QoS policies), in arrival order."""

    def __init__(self, node, names):
        from apo_msgs_py import topics

        self.msgs = {n: [] for n in names}
        self.subs = []
        for n in names:
            t = topics.lookup(n)
            self.subs.append(node.create_subscription(t.msg_class(), "/" + t.name.lstrip("/"),
                                                      lambda raw, n=n: self.msgs[n].append(raw),
                                                      topics.qos_profile(t.qos, depth=READER_DEPTH), raw=True))

    def decoded(self, name):
        from rclpy.serialization import deserialize_message

        from apo_msgs_py import topics

        cls = topics.lookup(name).msg_class()
        return [deserialize_message(raw, cls) for raw in self.msgs[name]]

    def wait_matched(self, node, names, timeout=TIMEOUT_S):
        """Spin until each named subscription has matched a publisher (DDS reader-side match).

        The graph view (``count_publishers``) can list a writer before this reader has matched
        it; messages published in between never reach a volatile reader.
        """
        subs = dict(zip(self.msgs, self.subs, strict=True))
        ok = spin_until(node, lambda: all(subs[n].get_publisher_count() > 0 for n in names), timeout)
        assert ok, "no publisher matched on " + ", ".join(n for n in names if subs[n].get_publisher_count() == 0)

    def drain(self, node, quiet_s=0.3):
        """Take what is still queued: spin until nothing arrived for ``quiet_s``.

        ``spin_once`` runs one callback at a time, so a condition met by one topic can leave
        other topics' messages queued in their readers.
        """
        last, count = time.monotonic(), -1
        while time.monotonic() - last < quiet_s:
            n = sum(map(len, self.msgs.values()))
            if n != count:
                last, count = time.monotonic(), n
            rclpy_spin_once(node, 0.02)


def rclpy_spin_once(node, timeout_s):
    import rclpy

    rclpy.spin_once(node, timeout_sec=timeout_s)
