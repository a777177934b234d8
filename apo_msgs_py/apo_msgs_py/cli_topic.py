"""``apo topic list|echo|hz|info`` on rclpy, with ros2cli's (jazzy) options, texts and exit codes.

Every verb first waits for discovery (``graph.discover``: there is no daemon). An error is one
line on stderr and exit code 1, as ros2cli prints it (``Unknown topic '/nope'``).
"""

import sys
import time

from apo_msgs_py import graph, topics
from apo_msgs_py.msgyaml import TRUNCATE, to_csv, to_yaml

QOS_PROFILES = ("unknown", "system_default", "sensor_data", "services_default", "parameters",
                "parameter_events", "action_status_default", "best_available")


def fail(message):
    """ros2cli's way out of a verb: the message on stderr, exit code 1."""
    print(message, file=sys.stderr, flush=True)
    return 1


def register(parser):
    """Topics on the live graph: list, echo, hz, info."""
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    p = sub.add_parser("list", help="Output a list of available topics")
    graph.add_discovery_arguments(p)
    p.add_argument("-t", "--show-types", action="store_true", help="Additionally show the topic type")
    p.add_argument("-c", "--count-topics", action="store_true", help="Only display the number of topics discovered")
    p.add_argument("--include-hidden-topics", action="store_true", help="Consider hidden topics as well")
    p.add_argument("-v", "--verbose", action="store_true", help="List full details about each topic")
    p.set_defaults(func=run_list)

    p = sub.add_parser("echo", help="Output messages from a topic (YAML blocks separated by ---)")
    graph.add_discovery_arguments(p)
    p.add_argument("topic_name")
    p.add_argument("message_type", nargs="?", help="message type (default: from the graph, else the APO registry)")
    _qos_arguments(p)
    p.add_argument("--csv", action="store_true", help="Output all recursive fields separated by commas")
    p.add_argument("--field", default=None, help="Echo a selected field of a message ('.' selects sub-fields)")
    p.add_argument("--full-length", "-f", action="store_true", help="Output all elements of arrays, bytes and strings")
    p.add_argument("--truncate-length", "-l", type=_unsigned, default=TRUNCATE,
                   help=f"The length to truncate arrays, bytes, and string to (default: {TRUNCATE})")
    p.add_argument("--no-arr", action="store_true", help="Don't print array fields of messages")
    p.add_argument("--no-str", action="store_true", help="Don't print string fields of messages")
    p.add_argument("--flow-style", action="store_true", help="Print collections in the flow style")
    p.add_argument("--no-lost-messages", action="store_true", help="Don't report when a message is lost")
    p.add_argument("--raw", action="store_true", help="Echo the raw binary representation")
    p.add_argument("--filter", dest="filter_expr", default=None,
                   help="Python expression over m (the message): print only messages where it is true")
    p.add_argument("--once", action="store_true", help="Print the first message received and then exit.")
    p.add_argument("--times", "-n", type=int, default=0, help="exit after this many messages (APO)")
    p.add_argument("--timeout", type=_positive, default=None, help="Set a timeout in seconds for waiting")
    p.set_defaults(func=run_echo)

    p = sub.add_parser("hz", help="Print the average receiving rate to screen")
    graph.add_discovery_arguments(p)
    p.add_argument("topic_name")
    p.add_argument("--window", "-w", dest="window_size", type=_positive_int, default=10000,
                   help="window size, in # of messages, for calculating rate (default: 10000)")
    p.add_argument("--wall-time", dest="use_wtime", action="store_true",
                   help="calculates rate using wall time (when no clock is published in simulation)")
    p.add_argument("--timeout", type=float, default=0.0, help="exit after this many seconds (0: never; APO)")
    p.set_defaults(func=run_hz)

    p = sub.add_parser("info", help="Print information about a topic")
    graph.add_discovery_arguments(p)
    p.add_argument("topic_name")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="node name, namespace, type, type hash, GID and QoS of each endpoint")
    p.set_defaults(func=run_info)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)


def _unsigned(text):
    import argparse

    if not text.isdigit():
        raise argparse.ArgumentTypeError("value must be non-negative integer")
    return int(text)


def _positive_int(text):
    import argparse

    try:
        value = int(text)
    except ValueError:
        value = -1
    if value <= 0:
        raise argparse.ArgumentTypeError("value must be a positive integer")
    return value


def _positive(text):
    import argparse

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError("Expects a floating point number") from None
    if value <= 0.0:
        raise argparse.ArgumentTypeError("Value must be positive")
    return value


def _qos_arguments(p):
    p.add_argument("--qos-profile", choices=QOS_PROFILES, default="sensor_data",
                   help="Quality of service preset profile to subscribe with (default: sensor_data)")
    p.add_argument("--qos-depth", metavar="N", type=int, help="Queue size (overrides the profile's)")
    p.add_argument("--qos-history", choices=("system_default", "keep_last", "keep_all", "unknown"))
    p.add_argument("--qos-reliability", choices=("system_default", "reliable", "best_effort", "unknown",
                                                 "best_available"),
                   help="default: compatible with the running publishers")
    p.add_argument("--qos-durability", choices=("system_default", "transient_local", "volatile", "unknown",
                                                "best_available"),
                   help="default: compatible with the running publishers")


def _session(args, verb):
    """The tool node of a verb, after discovery."""
    return graph.session(verb, args.spin_time, args.use_sim_time)


# --- list / info -------------------------------------------------------------------------------

def run_list(args):
    with _session(args, "topic") as node:
        rows = [(name, types, node.count_publishers(name) if args.verbose else 0,
                 node.count_subscribers(name) if args.verbose else 0)
                for name, types in sorted(graph.topic_types(node, args.include_hidden_topics).items())]
    if args.count_topics:
        print(len(rows))
    elif rows and args.verbose:
        print(_list_verbose(rows, True))
        print(_list_verbose(rows, False))
    else:
        for name, types, _, _ in rows:
            print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _list_verbose(rows, publishers):
    """ros2 topic list -v's block: a heading, then `` * name [types] N publisher(s)`` lines."""
    out = ("Published" if publishers else "Subscribed") + " topics:\n"
    for name, types, pubs, subs in rows:
        n = pubs if publishers else subs
        if n:
            out += f" * {name} [{', '.join(types)}] {n} {'publisher' if publishers else 'subscriber'}{'s' if n > 1 else ''}\n"
    return out


def run_info(args):
    with _session(args, "topic") as node:
        types = graph.topic_types(node, True).get(args.topic_name)
        if not types:
            return fail(f"Unknown topic '{args.topic_name}'")
        end = "\n\n" if args.verbose else "\n"
        print(f"Type: {types[0] if len(types) == 1 else types}", end=end)
        print(f"Publisher count: {node.count_publishers(args.topic_name)}", end=end)
        if args.verbose:
            for info in node.get_publishers_info_by_topic(args.topic_name):
                print(info, end=end)  # rclpy's TopicEndpointInfo text, as ros2cli prints it
        print(f"Subscription count: {node.count_subscribers(args.topic_name)}", end=end)
        if args.verbose:
            for info in node.get_subscriptions_info_by_topic(args.topic_name):
                print(info, end=end)
    return 0


# --- echo --------------------------------------------------------------------------------------

class ToolError(Exception):
    """A ros2cli RuntimeError: its text goes to stderr, exit code 1."""


def expand(node, name):
    """A topic name as ros2cli expands it (relative to the tool node's namespace, ``/``)."""
    from rclpy.expand_topic_name import expand_topic_name
    from rclpy.validate_full_topic_name import validate_full_topic_name

    try:
        full = expand_topic_name(name, node.get_name(), node.get_namespace())
        validate_full_topic_name(full)
    except Exception as e:  # rclpy raises ValueError / InvalidTopicNameException
        raise ToolError(str(e)) from None
    return full


def message_class(node, name, type_name=None):
    """The message class of a topic: the given type, else the graph's (one type only), else the
    APO registry's (ros2cli has no registry: it gives up there)."""
    if type_name:
        try:
            return topics.msg_class(type_name)
        except ValueError:
            raise ToolError("The passed message type is invalid") from None
    types = graph.topic_types(node, True).get(name)
    if types and len(types) > 1:
        raise ToolError(f"Cannot echo topic '{name}', as it contains more than one type: [{', '.join(types)}]")
    if not types:
        known = topics.lookup(name)
        if known is None:
            print(f"WARNING: topic [{name}] does not appear to be published yet", flush=True)
            raise ToolError("Could not determine the type for the passed topic")
        print(f"WARNING: topic [{name}] does not appear to be published yet; waiting with its APO registry "
              f"type {known.type}", file=sys.stderr, flush=True)
        types = [known.type]
    try:
        return topics.msg_class(types[0])
    except ValueError:
        raise ToolError(f"The message type '{types[0]}' is invalid") from None


def preset(name):
    from rclpy.qos import QoSPresetProfiles

    return QoSPresetProfiles.get_from_short_key(name)


def choose_qos(node, name, args):
    """ros2cli's subscription QoS: the preset (default sensor_data, depth 5) with every override
    given, or else reliability and durability adapted to the publishers' offered QoS (reliable
    only if all offer it, transient local only if all do). With no publisher yet, an APO topic's
    registry profile stands for what its publishers will offer."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    profile = preset(args.qos_profile)
    overrides = (args.qos_reliability, args.qos_durability, args.qos_depth, args.qos_history)
    if any(v is not None for v in overrides):
        if args.qos_history:
            profile.history = HistoryPolicy.get_from_short_key(args.qos_history)
        if args.qos_durability:
            profile.durability = DurabilityPolicy.get_from_short_key(args.qos_durability)
        if args.qos_reliability:
            profile.reliability = ReliabilityPolicy.get_from_short_key(args.qos_reliability)
        if args.qos_depth is not None and args.qos_depth >= 0:
            profile.depth = args.qos_depth
        elif profile.durability == DurabilityPolicy.TRANSIENT_LOCAL and profile.depth == 0:
            profile.depth = 1
        return profile
    offered = [i.qos_profile for i in node.get_publishers_info_by_topic(name)]
    if not offered:
        known = topics.lookup(name)
        if known is None:
            return profile
        offered = [known.qos_profile()]
    reliable = sum(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = sum(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    if reliable == len(offered):
        profile.reliability = ReliabilityPolicy.RELIABLE
    else:
        if reliable:
            print("Some, but not all, publishers are offering QoSReliabilityPolicy.RELIABLE. Falling back to "
                  "QoSReliabilityPolicy.BEST_EFFORT as it will connect to all publishers")
        profile.reliability = ReliabilityPolicy.BEST_EFFORT
    if latched == len(offered):
        profile.durability = DurabilityPolicy.TRANSIENT_LOCAL
    else:
        if latched:
            print("Some, but not all, publishers are offering QoSDurabilityPolicy.TRANSIENT_LOCAL. Falling back "
                  "to QoSDurabilityPolicy.VOLATILE as it will connect to all publishers")
        profile.durability = DurabilityPolicy.VOLATILE
    return profile


class Printer:
    """Formats one received message as ros2 topic echo does (YAML block, CSV line, raw, a field)."""

    def __init__(self, args):
        self.args = args
        self.truncate = None if args.full_length else args.truncate_length
        self.field = None
        if args.field is not None:
            self.field = [f for f in args.field.split(".") if f]
            if not self.field:
                raise ToolError(f"Invalid field value '{args.field}'")
        self.filter = eval("lambda m: " + args.filter_expr) if args.filter_expr else None  # noqa: S307 (ros2cli's --filter)

    def text(self, msg):
        """The text to print for ``msg`` (None: filtered out)."""
        sub = msg
        for f in self.field or ():
            try:
                sub = getattr(sub, f)
            except AttributeError as e:
                raise ToolError(f"Invalid field '{'.'.join(self.field)}': {e}") from None
        if self.filter is not None and not self.filter(sub):
            return None
        a = self.args
        if not hasattr(sub, "__slots__"):  # raw bytes or a primitive field
            return f"{sub}\n---\n"
        if a.csv:
            return to_csv(sub, self.truncate, a.no_arr, a.no_str) + "\n"
        return to_yaml(sub, self.truncate, a.no_arr, a.no_str, a.flow_style) + "---\n"


def _lost(status):
    print(f"A message was lost!!!\n\ttotal count change:{status.total_count_change}"
          f"\n\ttotal count: {status.total_count}", end="---\n", flush=True)


def _subscribe(node, cls, name, callback, qos, raw, report_lost):
    """The echo subscription; with ``report_lost`` it reports lost messages as ros2cli does (where
    the middleware supports the event)."""
    from rclpy.event_handler import SubscriptionEventCallbacks, UnsupportedEventTypeError

    events = SubscriptionEventCallbacks(message_lost=_lost) if report_lost else None
    try:
        return node.create_subscription(cls, name, callback, qos, event_callbacks=events, raw=raw)
    except UnsupportedEventTypeError:
        return node.create_subscription(cls, name, callback, qos, raw=raw)


def run_echo(args):
    try:
        printer = Printer(args)
        limit = 1 if args.once else args.times
        with _session(args, "echo") as node:
            name = expand(node, args.topic_name)
            qos = choose_qos(node, name, args)
            cls = message_class(node, name, args.message_type)
            count = [0]
            errors = []

            def on_msg(msg):
                if (limit and count[0] >= limit) or errors:
                    return
                try:
                    text = printer.text(msg)
                except ToolError as e:
                    errors.append(e)
                    return
                if text is not None:
                    sys.stdout.write(text)
                    sys.stdout.flush()
                    count[0] += 1

            _subscribe(node, cls, name, on_msg, qos, args.raw, report_lost=not args.no_lost_messages)
            end = time.monotonic() + args.timeout if args.timeout else None
            graph.spin_for(node, None, until=lambda: bool(errors) or bool(limit and count[0] >= limit)
                           or (end is not None and time.monotonic() > end))
            if errors:
                raise errors[0]
    except ToolError as e:
        return fail(str(e))
    return 0


# --- hz ----------------------------------------------------------------------------------------

class HzMeter:
    """ros2 topic hz's statistics: receive times on a clock (ns), the window counted in intervals
    between consecutive messages; a line at most once per second of that clock, and none until
    the second call after the first interval (ros2cli's ``get_hz``)."""

    def __init__(self, window=10000):
        self.window = window
        self.t0, self.tn, self.last_printed = -1, 0, 0
        self.intervals = []

    def add(self, now_ns):
        """Record a message received at ``now_ns`` (0: the clock has not started or was reset)."""
        if now_ns == 0:
            if self.intervals:
                print("time has reset, resetting counters", flush=True)
                self.intervals = []
            return
        if self.t0 < 0 or self.t0 > now_ns:
            self.t0 = self.tn = now_ns
            self.intervals = []
            return
        self.intervals.append(now_ns - self.tn)
        self.tn = now_ns
        del self.intervals[:-self.window]

    def line(self):
        """The two hz lines, or None when there is nothing new to report."""
        if not self.intervals:
            return None
        if self.last_printed == 0:
            self.last_printed = self.tn
            return None
        if self.tn < self.last_printed + 1_000_000_000:
            return None
        d = self.intervals
        n = len(d)
        mean = sum(d) / n
        rate = 1.0 / mean if mean > 0 else 0
        std = (sum((x - mean) ** 2 for x in d) / n) ** 0.5
        self.last_printed = self.tn
        return (f"average rate: {rate * 1e9:.3f}\n"
                f"\tmin: {min(d) * 1e-9:.3f}s max: {max(d) * 1e-9:.3f}s std dev: {std * 1e-9:.5f}s window: {n}")


def run_hz(args):
    from rclpy.clock import Clock, ClockType
    from rclpy.qos import qos_profile_sensor_data

    try:
        with _session(args, "hz") as node:
            name = expand(node, args.topic_name)
            start = time.monotonic()
            if name not in graph.topic_types(node, True):  # ros2cli's hz waits for the topic to appear
                print(f"WARNING: topic [{name}] does not appear to be published yet", flush=True)
                if not graph.spin_for(node, args.timeout or None, until=lambda: name in graph.topic_types(node, True)):
                    return 0
                if name not in graph.topic_types(node, True):
                    return 0  # --timeout passed
            cls = message_class(node, name)
            meter = HzMeter(args.window_size)
            clock = Clock(clock_type=ClockType.SYSTEM_TIME) if args.use_wtime else node.get_clock()
            node.create_subscription(cls, name, lambda _raw: meter.add(clock.now().nanoseconds),
                                     qos_profile_sensor_data, raw=True)
            while graph.spin_for(node, 0.05):
                line = meter.line()
                if line:
                    print(line, flush=True)
                if args.timeout and time.monotonic() - start >= args.timeout:
                    break
    except ToolError as e:
        return fail(str(e))
    return 0
