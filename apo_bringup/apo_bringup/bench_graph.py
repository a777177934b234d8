"""``apo bench graph``: latency through the node graph and the fastest loss-free replay rate.

Starts tracker, contact_detector and path_modeler as processes and drives them from the
benchmark's own node with the bundled bag's poses:

1. latency: poses published one at a time every ``--period-ms`` on ``logged/peg/pose``;
   per pose, the wall time until its contact set (``contacts``) and until the segmentation
   that includes it (``model/segments``) arrive; and after ``demo/end``, the time from the
   last pose to the full model (``model/json``). Median and p99 over ``--reps`` demonstrations.
2. replay: the bag played (with the Player of ``apo bag play``) at increasing rates; a rate
   passes when every pose's contact set arrives and the model holds every observation.
"""

import os
import statistics
import time

from apo_bringup import launch
from apo_bringup.cli_launch import bundled_bag
from apo_contacts.cli_bench import machine_line
from apo_msgs_py import bag as bagio
from apo_msgs_py import convert as cv
from apo_msgs_py import graph, topics

DISCOVERY_TIMEOUT_S = 30.0
MODEL_TIMEOUT_S = 60.0


def register(parser):
    """Node graph: pose -> contact set / segmentation latency, model latency, max replay rate."""
    parser.add_argument("--reps", type=int, default=3, help="demonstrations for the latency figures")
    parser.add_argument("--period-ms", type=float, default=50.0, help="pose period in the latency run")
    parser.add_argument("--rates", type=float, nargs="+", default=[1, 4, 16, 64, 256, 1024])
    parser.add_argument("--bag", default=None)
    parser.set_defaults(func=run)


def pct(values, q):
    s = sorted(values)
    return s[min(len(s) - 1, int(round(q * (len(s) - 1))))] if s else float("nan")


class Rig:
    """The bench node: publishers of the bag's topics, receivers of the graph's outputs."""

    def __init__(self, node, records):
        self.node = node
        self.records = records
        self.pose_topic = "/" + topics.logged_pose("peg").name
        pose_t, scene_t, end_t = topics.logged_pose("peg"), topics.SCENE, topics.DEMO_END
        self.pub_pose = node.create_publisher(pose_t.msg_class(), self.pose_topic, pose_t.qos_profile())
        self.pub_end = node.create_publisher(end_t.msg_class(), "/demo/end", end_t.qos_profile())
        self.pub_scene = node.create_publisher(scene_t.msg_class(), "/scene", scene_t.qos_profile())
        self.poses = [raw for name, _, _, raw in records if name == self.pose_topic]
        self.end = [raw for name, _, _, raw in records if name == "/demo/end"][-1]
        self.pub_scene.publish([raw for name, _, _, raw in records if name == "/scene"][-1])
        self.contact_rx, self.segment_rx, self.model = {}, {}, None
        self.model_rx = None
        deep = lambda t: topics.qos_profile(t.qos, depth=200)  # noqa: E731
        node.create_subscription(topics.CONTACTS.msg_class(), "/contacts", self.on_contacts, deep(topics.CONTACTS))
        node.create_subscription(topics.MODEL_SEGMENTS.msg_class(), "/model/segments", self.on_segments,
                                 deep(topics.MODEL_SEGMENTS))
        node.create_subscription(topics.MODEL_JSON.msg_class(), "/model/json", self.on_model, deep(topics.MODEL_JSON))

    def reset(self):
        self.contact_rx, self.segment_rx, self.model, self.model_rx = {}, {}, None, None

    def on_contacts(self, msg):
        self.contact_rx[cv.contact_set_from_msg(msg)["index"]] = time.perf_counter()

    def on_segments(self, msg):
        s = cv.segments_from_msg(msg)
        if not s["final"]:
            self.segment_rx.setdefault(s["observations"] - 1, time.perf_counter())

    def on_model(self, msg):
        self.model, self.model_rx = cv.json_from_msg(msg), time.perf_counter()

    def wait(self, cond, timeout):
        return graph.spin_for(self.node, timeout, until=cond) and cond()


def latency_run(rig, period_s):
    """One paced demonstration; (contact latencies, segmentation latencies, model latency) in ms."""
    rig.reset()
    tx = {}
    for i, raw in enumerate(rig.poses):
        tx[i] = time.perf_counter()
        rig.pub_pose.publish(raw)
        rig.wait(lambda i=i: i in rig.segment_rx, period_s)
        rig.wait(lambda: False, max(0.0, tx[i] + period_s - time.perf_counter()))
    rig.pub_end.publish(rig.end)
    if not rig.wait(lambda: rig.model is not None, MODEL_TIMEOUT_S):
        raise RuntimeError("no model/json")
    last = len(rig.poses) - 1
    c = [1e3 * (rig.contact_rx[i] - tx[i]) for i in tx if i in rig.contact_rx]
    s = [1e3 * (rig.segment_rx[i] - tx[i]) for i in tx if i in rig.segment_rx]
    return c, s, 1e3 * (rig.model_rx - tx[last]), len(c)


def replay_run(rig, path, rate):
    """Play the bag at ``rate``; (all poses modeled?, contact sets received, wall s)."""
    from apo_msgs_py.player import Player

    rig.reset()
    player = Player(rig.node, path, [rig.pose_topic, "/demo/end"], rate)
    start = time.perf_counter()
    player.play_once()  # publishes without spinning: the graph's outputs queue up meanwhile
    n = len(rig.poses)
    # the queued model can be taken before queued contact sets: wait for both (or the timeout)
    ok = rig.wait(lambda: rig.model is not None and len(rig.contact_rx) >= n, MODEL_TIMEOUT_S)
    got = len(rig.contact_rx)
    return ok and got == n and len(rig.model["observations"]) == n, got, time.perf_counter() - start


def offline_build_ms(records):
    """Wall ms of the core's final model on the bag's poses (what path_modeler runs at the end)."""
    from rclpy.serialization import deserialize_message

    from apo_contacts.scene import scene_from_json
    from apo_cspace.incremental import IncrementalModeler
    from apo_msgs_py.cli_bag import poses_of

    scene_raw = [raw for name, _, _, raw in records if name == "/scene"][-1]
    scene = scene_from_json(cv.json_from_msg(deserialize_message(scene_raw, topics.SCENE.msg_class())))
    t, poses = poses_of(records, "/" + topics.logged_pose("peg").name)
    inc = IncrementalModeler(scene)
    for ti, q in zip(t, poses, strict=True):
        inc.add(ti, q)
    start = time.perf_counter()
    inc.finish()
    return 1e3 * (time.perf_counter() - start)


def run(args):
    bag = args.bag or bundled_bag()
    records = bagio.read_bag(bag)
    launch.confine_discovery()
    procs = launch.graph_procs(executor=False)
    launcher = launch.Launcher(procs, echo=False).start()
    print(machine_line())
    print(f"graph: {', '.join(p.name for p in procs)} (separate processes), ROS_DOMAIN_ID="
          f"{os.environ.get('ROS_DOMAIN_ID', '0')}, bag {bag}")
    try:
        with graph.tool_node("bench") as node:
            rig = Rig(node, records)
            from apo_msgs_py.player import wait_for_subscribers

            missing = wait_for_subscribers(node, {"/logged/peg/pose": 1, "/tracker/peg/pose": 1,
                                                  "/contacts": 2, "/demo/end": 1}, DISCOVERY_TIMEOUT_S)
            if missing:
                raise RuntimeError(f"graph not up: no subscriber on {missing}")
            rig.wait(lambda: False, 1.0)
            cs, ss, ms = [], [], []
            for _ in range(args.reps):
                c, s, m, n = latency_run(rig, args.period_ms * 1e-3)
                cs += c
                ss += s
                ms.append(m)
                if n != len(rig.poses):
                    print(f"  warning: {len(rig.poses) - n} contact sets missing in a latency run")
            n = len(rig.poses)
            print(f"latency over {args.reps} x {n} poses, paced every {args.period_ms:g} ms (wall clock, ms):")
            print(f"  pose -> contact set:           median {statistics.median(cs):7.2f}  p99 {pct(cs, 0.99):7.2f}")
            print(f"  pose -> updated segmentation:  median {statistics.median(ss):7.2f}  p99 {pct(ss, 0.99):7.2f}")
            print(f"  last pose -> full model:       median {statistics.median(ms):7.1f}  max {max(ms):7.1f}")
            build = offline_build_ms(records)
            print(f"  of which the modeling core (IncrementalModeler.finish = build_model, in this process): "
                  f"{build:.1f}")
            span = (records[-1][2] - records[0][2]) * 1e-9
            best = None
            print(f"replay of the {span:.2f} s bag through the graph:")
            for rate in args.rates:
                ok, got, wall = replay_run(rig, bag, rate)
                print(f"  rate {rate:5g}: {'ok  ' if ok else 'LOST'} {got}/{n} contact sets, {wall:6.2f} s to the model")
                if not ok:
                    break
                best = rate
            print(f"fastest loss-free replay: {best:g}x real time" if best else "no loss-free rate")
    finally:
        launcher.stop()
    return 0
