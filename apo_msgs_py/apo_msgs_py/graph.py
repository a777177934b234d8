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
        node = rclpy.create_node(f"_apo_{verb}_{os.getpid()}", start_parameter_services=False,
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


@contextlib.contextmanager
def session(verb, spin_time=None, use_sim_time=False):
    """``tool_node`` after ``discover``: a node that has seen the whole graph."""
    with tool_node(verb, use_sim_time) as node:
        discover(node, SPIN_TIME_S if spin_time is None else spin_time)
        yield node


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


def absolute(name):
    """Fully qualified topic name, as tools show it."""
    return name if name.startswith("/") else "/" + name


def subscription_qos(node, name, fallback):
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


# --- discovery -------------------------------------------------------------------------------

SPIN_TIME_S = 0.5  # ros2cli's --spin-time default (DirectNode, no daemon)
# Fast DDS's default participant announcement period (leaseDuration_announcementperiod): every
# live participant announces itself to all its peers (ours included) at least this often, so a
# participant not heard of after that long is not there.
ANNOUNCE_S = 3.0
STABLE_S = 1.0  # then the graph must be consistent and unchanged this long
DISCOVERY_MAX_S = 15.0  # give up waiting for a settled graph after this long


def add_discovery_arguments(parser):
    """ros2cli's DirectNode options: --spin-time, -s/--use-sim-time (and --no-daemon, accepted)."""
    parser.add_argument("--spin-time", type=float, default=SPIN_TIME_S,
                        help="Spin time in seconds to wait for discovery (at least; then until "
                             f"every participant had time to announce itself ({ANNOUNCE_S:g} s) and "
                             f"the graph is consistent and unchanged for {STABLE_S:g} s, at most "
                             f"{DISCOVERY_MAX_S:g} s)")
    parser.add_argument("-s", "--use-sim-time", action="store_true", help="Enable ROS simulation time")
    parser.add_argument("--no-daemon", action="store_true", help="Accepted for ros2cli habits (there is no daemon)")


UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"  # rmw's node name of an endpoint whose node is not known yet


def graph_state(node):
    """What this node sees of the graph: nodes, topics with types and endpoints, services."""
    nodes = sorted(node.get_node_names_and_namespaces())
    topic_rows = []
    for name, types in sorted(node.get_topic_names_and_types()):
        ends = [(i.node_namespace, i.node_name, bytes(i.endpoint_gid))
                for i in (*node.get_publishers_info_by_topic(name), *node.get_subscriptions_info_by_topic(name))]
        topic_rows.append((name, tuple(types), tuple(sorted(ends))))
    return nodes, topic_rows, sorted(node.get_service_names_and_types())


def consistent(node, state):
    """True when the two halves of discovery agree: every endpoint's node is known (rmw learns
    nodes from each participant's ``ros_discovery_info``, endpoints from DDS endpoint discovery;
    either can come first) and every node other than this one has discovered endpoints."""
    nodes, topic_rows, _ = state
    if any(name == UNKNOWN_NODE for _, _, ends in topic_rows for _, name, _ in ends):
        return False
    from rclpy.node import NodeNameNonExistentError

    me = (node.get_namespace(), node.get_name())
    for name, ns in nodes:
        if (ns, name) == me:
            continue
        # publications and subscriptions are discovered separately: a ROS node always publishes
        # (/rosout, /parameter_events), and one that is not a hidden tool node reads too (a
        # subscription or its parameter services)
        try:
            if not node.get_publisher_names_and_types_by_node(name, ns):
                return False
            if not name.startswith("_") and not (node.get_subscriber_names_and_types_by_node(name, ns)
                                                 or node.get_service_names_and_types_by_node(name, ns)):
                return False
        except NodeNameNonExistentError:  # it left between the listing and the question: not settled
            return False
    return True


def discover(node, spin_time=SPIN_TIME_S, announce_s=ANNOUNCE_S, stable_s=STABLE_S, max_s=DISCOVERY_MAX_S):
    """Spin ``node`` until it has seen the whole graph: at least ``spin_time`` (ros2cli's 0.5 s)
    and ``announce_s`` (every participant announces itself that often), then until its view is
    ``consistent`` and unchanged for ``stable_s``; at most ``max_s`` in all.

    Discovery is asynchronous and there is no daemon: a fresh participant learns the others one
    by one, and each one's nodes and endpoints separately; on a busy machine answers to its own
    first announcements can be lost or late, and a fixed short spin sees part of a graph.
    Returns True if the graph settled, False at ``max_s`` or on shutdown.
    """
    start = time.monotonic()
    floor = max(spin_time, announce_s)
    seen, changed = None, start
    while spin_for(node, 0.1):
        now = time.monotonic()
        state = graph_state(node)
        if state != seen:
            seen, changed = state, now
        elif now - start >= floor and now - changed >= stable_s and consistent(node, state):
            return True
        if now - start >= max(max_s, floor):
            return False
    return False
