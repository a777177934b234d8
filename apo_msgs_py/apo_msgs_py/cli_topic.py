"""``apo topic list|echo|hz|info`` and ``apo node list`` on rclpy (output like the ros2 CLI)."""

import math
import sys
import time

from apo_contacts.errors import InputError
from apo_msgs_py import graph, topics
from apo_msgs_py.msgyaml import TRUNCATE, to_yaml

DISCOVERY_S = 5.0  # discovery is asynchronous: poll this long before saying "no such topic"


def register(parser):
    """Topics on the live graph: list, echo, hz, info."""
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    p = sub.add_parser("list", help="topics on the graph")
    p.add_argument("-t", "--show-types", action="store_true")
    p.add_argument("--include-hidden-topics", action="store_true")
    p.set_defaults(func=run_list)
    p = sub.add_parser("echo", help="print messages as YAML, separated by ---")
    p.add_argument("topic")
    p.add_argument("type", nargs="?", help="message type (default: from the graph or the registry)")
    p.add_argument("--once", action="store_true", help="print one message and exit")
    p.add_argument("--times", "-n", type=int, default=0, help="exit after this many messages")
    p.add_argument("--timeout", type=float, default=0.0, help="give up after this many seconds (0: never)")
    p.add_argument("--truncate-length", type=int, default=TRUNCATE)
    p.add_argument("--full-length", "-f", action="store_true")
    p.add_argument("--no-arr", action="store_true", help="do not print array fields")
    p.set_defaults(func=run_echo)
    p = sub.add_parser("hz", help="print the receive rate of a topic")
    p.add_argument("topic")
    p.add_argument("--window", "-w", type=int, default=10000)
    p.add_argument("--timeout", type=float, default=0.0, help="exit after this many seconds (0: never)")
    p.set_defaults(func=run_hz)
    p = sub.add_parser("info", help="type and publisher/subscription counts of a topic")
    p.add_argument("topic")
    p.add_argument("-v", "--verbose", action="store_true")
    p.set_defaults(func=run_info)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)


def register_node(parser):
    """Nodes on the live graph: list."""
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    p = sub.add_parser("list", help="nodes on the graph")
    p.add_argument("-a", "--all", action="store_true", help="also hidden nodes")
    p.set_defaults(func=run_node_list)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)


def _settle(node, stable_s=0.6):
    """Wait for discovery (asynchronous, and no daemon here; it takes 2-3 s on a loaded machine):
    until another node has been seen and the graph has not changed for ``stable_s``, at most
    DISCOVERY_S."""
    start = time.monotonic()
    seen, changed = None, start
    while time.monotonic() - start < DISCOVERY_S:
        graph.spin_for(node, 0.05)
        now = time.monotonic()
        nodes = sorted(node.get_node_names_and_namespaces())
        state = (sorted(node.get_topic_names_and_types()), nodes)
        if state != seen:
            seen, changed = state, now
        if len(nodes) > 1 and now - changed >= stable_s:
            break


def run_list(args):
    with graph.tool_node("topic") as node:
        _settle(node)
        for name, types in sorted(graph.topic_types(node, args.include_hidden_topics).items()):
            print(f"{name} [{', '.join(types)}]" if args.show_types else name, flush=True)
    return 0


def run_node_list(args):
    with graph.tool_node("node") as node:
        _settle(node)
        names = set()
        for name, ns in node.get_node_names_and_namespaces():
            if args.all or not name.startswith("_"):
                names.add(ns.rstrip("/") + "/" + name)
        for n in sorted(names):
            print(n, flush=True)
    return 0


def _resolve(node, topic, type_name=None, wait_s=DISCOVERY_S):
    """(absolute name, message class): the given type, else the graph's, else the registry's."""
    name = graph.absolute(topic)
    if not type_name:
        types = graph.wait_for_topic(node, name, wait_s)
        if types:
            type_name = types[0]
        elif topics.lookup(name):
            type_name = topics.lookup(name).type
        else:
            raise InputError(name, None, "no such topic on the graph (and no type given)")
    try:
        return name, topics.msg_class(type_name)
    except ValueError as e:
        raise InputError(name, None, str(e)) from None


def _qos(node, name):
    reg = topics.lookup(name)
    return graph.offered_qos(node, name, reg.qos_profile() if reg else topics.qos_profile(topics.STREAM))


def run_echo(args):
    from rclpy.serialization import deserialize_message

    limit = 1 if args.once else args.times
    truncate = None if args.full_length else args.truncate_length
    with graph.tool_node("echo") as node:
        name, cls = _resolve(node, args.topic, args.type)
        count = [0]

        def on_msg(raw):
            if limit and count[0] >= limit:
                return
            msg = deserialize_message(raw, cls)
            if args.no_arr:
                for f, t in msg.get_fields_and_field_types().items():
                    if t.startswith("sequence") or "[" in t:
                        setattr(msg, f, type(getattr(msg, f))())
            sys.stdout.write(to_yaml(msg, truncate) + "\n---\n")
            sys.stdout.flush()
            count[0] += 1

        node.create_subscription(cls, name, on_msg, _qos(node, name), raw=True)
        end = time.monotonic() + args.timeout if args.timeout else None
        graph.spin_for(node, None, until=lambda: bool(limit and count[0] >= limit)
                       or (end is not None and time.monotonic() > end))
    return 0


def hz_line(stamps):
    """The two ros2 topic hz lines for receive times (s), or None with fewer than two."""
    if len(stamps) < 2:
        return None
    d = [b - a for a, b in zip(stamps[:-1], stamps[1:], strict=True)]
    mean = sum(d) / len(d)
    std = math.sqrt(sum((x - mean) ** 2 for x in d) / len(d))
    rate = 1.0 / mean if mean > 0 else float("inf")
    return (f"average rate: {rate:.3f}\n"
            f"\tmin: {min(d):.3f}s max: {max(d):.3f}s std dev: {std:.5f}s window: {len(stamps)}")


def run_hz(args):
    with graph.tool_node("hz") as node:
        name, cls = _resolve(node, args.topic)
        stamps = []

        def on_msg(_raw):
            stamps.append(time.monotonic())
            del stamps[:-args.window - 1]

        node.create_subscription(cls, name, on_msg, _qos(node, name), raw=True)
        start, last = time.monotonic(), len(stamps)
        while graph.spin_for(node, 1.0):
            if len(stamps) != last:
                line = hz_line(stamps)
                if line:
                    print(line, flush=True)
                last = len(stamps)
            if args.timeout and time.monotonic() - start >= args.timeout:
                break
    return 0


def run_info(args):
    with graph.tool_node("topic") as node:
        name = graph.absolute(args.topic)
        types = graph.wait_for_topic(node, name, DISCOVERY_S)
        if not types:
            raise InputError(name, None, "no such topic on the graph")
        _settle(node)
        pubs, subs = node.get_publishers_info_by_topic(name), node.get_subscriptions_info_by_topic(name)
        print(f"Type: {', '.join(types)}")
        print(f"Publisher count: {len(pubs)}")
        if args.verbose:
            _endpoints(pubs, "PUBLISHER")
        print(f"Subscription count: {len(subs)}")
        if args.verbose:
            _endpoints(subs, "SUBSCRIPTION")
    return 0


def _endpoints(infos, kind):
    for i in infos:
        q = i.qos_profile
        print(f"\nNode name: {i.node_name}\nNode namespace: {i.node_namespace}\nTopic type: {i.topic_type}\n"
              f"Topic type hash: {i.topic_type_hash}\nEndpoint type: {kind}\n"
              f"QoS profile:\n  Reliability: {q.reliability.name}\n  History (Depth): {q.history.name} ({q.depth})\n"
              f"  Durability: {q.durability.name}\n")
