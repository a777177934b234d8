"""Replay a bag onto the graph (like ``ros2 bag play``): timed by log time, /clock, rate, loop."""

import time

from apo_msgs_py import bag as bagio
from apo_msgs_py import topics

CLOCK_HZ_DEFAULT = 100.0


class Player:
    """Publishes a bag's messages from ``node`` with their recorded QoS, offered reliable.

    A reliable writer serves best-effort and reliable readers alike, so a replay is never the
    lossy link (a reader that asks for best effort still gets best effort). Recorded
    best-effort images replayed best effort lose one image of most stereo pairs through Fast
    DDS's shared-memory segment (see ``apo_perception.tracker_node``). Topics the registry
    keeps transient local are offered so even if recorded volatile (an older bag): such a
    writer serves volatile readers too, and the registry's readers ask for it.

    topic_names : subset to play (None: all); clock_hz : publish /clock (0: never), also
    stamped with each message's log time just before it goes out.
    """

    def __init__(self, node, path, topic_names=None, rate=1.0, clock_hz=0.0, log=print):
        from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        if not rate > 0:
            raise ValueError("rate must be positive")
        self.node, self.rate, self.clock_hz, self.log = node, rate, clock_hz, log
        self.path = path
        self.reader = bagio.BagReader(path)
        self.info = self.reader.info()  # scan once: topics, types, damage
        names = {t.name for t in self.info["topics"]}  # fully qualified, as the reader gives them
        topic_names = [bagio.qualified(t) for t in topic_names] if topic_names else None
        if topic_names:
            missing = sorted(set(topic_names) - names)
            if missing:
                raise bagio.BagError(path, f"no topic {', '.join(missing)} in the bag (has {', '.join(sorted(names))})")
        self.topic_names = list(topic_names) if topic_names else sorted(names)
        self.pubs = {}
        for t in self.info["topics"]:
            if t.name not in self.topic_names:
                continue
            try:
                cls = topics.msg_class(t.type)
            except ValueError:
                raise bagio.BagError(path, f"topic {t.name}: unknown message type {t.type!r}") from None
            qos = bagio.rclpy_qos(t.qos[0]) if t.qos else topics.lookup(t.name).qos_profile() if topics.lookup(
                t.name) else topics.qos_profile(topics.STREAM)
            qos.reliability = ReliabilityPolicy.RELIABLE
            known = topics.lookup(t.name)
            if known is not None and known.qos_profile().durability == DurabilityPolicy.TRANSIENT_LOCAL:
                qos.durability = DurabilityPolicy.TRANSIENT_LOCAL  # serves volatile readers too
            self.pubs[t.name] = node.create_publisher(cls, t.name, qos)
        self.clock_pub = node.create_publisher(Clock, "/clock", topics.qos_profile(topics.CLOCK)) if clock_hz else None
        self._clock_msg = Clock
        self.played = 0

    def _clock(self, t_ns):
        if self.clock_pub is not None:
            msg = self._clock_msg()
            msg.clock.sec, msg.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
            self.clock_pub.publish(msg)

    def play_once(self, stop=lambda: False):
        """Play the bag once; returns the number of messages published (stops early if ``stop()``)."""
        start_ns = self.info["start_ns"]
        wall0 = time.monotonic()
        n = 0
        next_clock = 0.0
        period = 1.0 / self.clock_hz if self.clock_hz else None
        for topic, _, t_ns, raw in self.reader.messages(self.topic_names):
            due = wall0 + (t_ns - start_ns) * 1e-9 / self.rate
            while True:
                now = time.monotonic()
                if stop():
                    return n
                if period and now >= next_clock:
                    self._clock(start_ns + (now - wall0) * self.rate * 1e9 if now < due else t_ns)
                    next_clock = now + period
                if now >= due:
                    break
                time.sleep(min(due - now, period or 0.05, 0.05))
            self._clock(t_ns)
            self.pubs[topic].publish(bytes(raw))
            n += 1
        self.played += n
        if self.reader.damage:
            raise bagio.BagError(self.path, f"{self.reader.damage}; played the {n} messages before it")
        return n


def wait_for_subscribers(node, wanted, timeout_s, stop=lambda: False, own=None):
    """Wait until each topic has its number of subscribers.

    wanted : {topic: minimum count}; own : {topic: publisher} of this process, counted by
    their DDS matches (the graph can list a reader before this writer has matched it, and
    what is published in between never reaches it); other topics are counted on the graph.
    Returns the topics still short after ``timeout_s``.
    """
    own = own or {}

    def count(name):
        graph_count = node.count_subscribers(name)
        pub = own.get(name) or own.get(name.lstrip("/"))
        return min(graph_count, pub.get_subscription_count()) if pub is not None else graph_count

    end = time.monotonic() + timeout_s
    missing = list(wanted)
    while missing and time.monotonic() < end and not stop():
        missing = [n for n, k in wanted.items() if count(n) < k]
        if missing:
            time.sleep(0.02)
    return missing


def parse_wanted(items, default_topics):
    """{topic: count} of ``TOPIC[:N]`` items (none given: each default topic once)."""
    out = {}
    for item in items or default_topics:
        name, _, n = item.partition(":") if ":" in item else (item, "", "1")
        out["/" + name.lstrip("/")] = int(n) if n.isdigit() else 1
    return out
