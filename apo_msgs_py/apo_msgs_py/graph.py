"""rclpy plumbing for the command-line tools: a short-lived tool node, spinning, discovery."""

import contextlib
import os
import sys
import time


@contextlib.contextmanager
def tool_node(verb, use_sim_time=False):
    """An initialised rclpy context and a node named ``_apo_<verb>_<pid>`` (hidden like ros2cli's).

    Ctrl-C and SIGTERM shut the context down (rclpy's handlers); ``rclpy.ok()`` then turns False.
    """
    import rclpy
    from rclpy.parameter import Parameter

    rclpy.init(args=[sys.argv[0]])
    node = None
    try:
        node = rclpy.create_node(f"_apo_{verb}_{os.getpid()}",
                                 parameter_overrides=[Parameter("use_sim_time", value=use_sim_time)])
        yield node
    except Exception:
        if rclpy.ok():
            raise
        raise KeyboardInterrupt from None  # rcl calls fail once Ctrl-C/SIGTERM shut the context down
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


def ok():
    import rclpy

    return rclpy.ok()


def spin_for(node, seconds, until=lambda: False):
    """Spin ``node`` for up to ``seconds`` (None: forever) or until ``until()``; False if shut down."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    end = None if seconds is None else time.monotonic() + seconds
    try:
        while rclpy.ok() and not until():
            left = 0.05 if end is None else min(0.05, end - time.monotonic())
            if left <= 0:
                break
            rclpy.spin_once(node, timeout_sec=left)
    except (KeyboardInterrupt, ExternalShutdownException):
        return False
    return rclpy.ok()


def topic_types(node, include_hidden=False):
    """{topic name: [type, ...]} currently on the graph."""
    return {name: types for name, types in node.get_topic_names_and_types()
            if include_hidden or not any(part.startswith("_") for part in name.split("/"))}


def wait_for_topic(node, name, timeout_s):
    """Poll discovery (it is asynchronous) for ``name``; its types, or [] after the timeout."""
    end = time.monotonic() + timeout_s
    while True:
        types = topic_types(node, True).get(name)
        if types or time.monotonic() >= end or not spin_for(node, 0.05):
            return types or []


def absolute(name):
    """Fully qualified topic name, as tools show it."""
    return name if name.startswith("/") else "/" + name


def offered_qos(node, name, fallback):
    """A subscription QoS compatible with every publisher on ``name`` (like rosbag2's adaptation):
    reliable only if all offer reliable, transient local only if all offer it."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    infos = node.get_publishers_info_by_topic(name)
    if not infos:
        return fallback
    reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(100, fallback.depth),
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
