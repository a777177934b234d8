"""``apo bag info|play|record|export|generate``: rosbag2 MCAP bag folders (like ``ros2 bag``)."""

import datetime
import math
import sys
import time
from pathlib import Path

from apo_contacts.errors import InputError
from apo_msgs_py import bag as bagio

PAD = 19  # rosbag2's label column


def register(parser):
    """Bags: info, play, record (rosbag2 folders: metadata.yaml v9 + MCAP), export, generate."""
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    p = sub.add_parser("info", help="print what a bag holds (ros2 bag info layout)")
    p.add_argument("bag")
    p.set_defaults(func=run_info)
    p = sub.add_parser("play", help="replay a bag onto the graph")
    p.add_argument("bag")
    p.add_argument("-r", "--rate", type=float, default=1.0, help="rate factor (default 1)")
    p.add_argument("-l", "--loop", action="store_true", help="play again and again")
    p.add_argument("--topics", nargs="+", default=None, help="only these topics")
    p.add_argument("--clock", type=float, nargs="?", const=100.0, default=0.0, metavar="HZ",
                   help="publish /clock (default 100 Hz when given)")
    p.add_argument("-d", "--delay", type=float, default=0.0, help="seconds to wait before playing")
    p.add_argument("--wait-for-subscribers", nargs="*", default=None, metavar="TOPIC[:N]",
                   help="wait (up to --wait-timeout) until these topics (default: all played) have N "
                        "subscribers (default 1), then --delay")
    p.add_argument("--wait-timeout", type=float, default=10.0)
    p.set_defaults(func=run_play)
    p = sub.add_parser("record", help="record topics into a new bag (crash-safe)")
    p.add_argument("topics", nargs="*", help="topics to record")
    p.add_argument("-a", "--all", action="store_true", help="record every topic that appears")
    p.add_argument("-o", "--output", default=None, help="bag folder (default rosbag2_YYYY_MM_DD-HH_MM_SS)")
    p.add_argument("--max-messages", type=int, default=0, help="stop after this many messages (0: never)")
    p.add_argument("--duration", type=float, default=0.0, help="stop after this many seconds (0: never)")
    p.set_defaults(func=run_record)
    p = sub.add_parser("export", help="write a pose topic as an observation CSV and the scene JSON")
    p.add_argument("bag")
    p.add_argument("--topic", default="/logged/peg/pose", help="PoseStamped topic (default /logged/peg/pose)")
    p.add_argument("--csv", required=True, help="observation CSV to write (t,x,y,theta)")
    p.add_argument("--scene", default=None, help="also write the bag's scene JSON here")
    p.add_argument("--allow-damaged", action="store_true", help="export the readable part of a damaged bag")
    p.set_defaults(func=run_export)
    p = sub.add_parser("generate", help="write a pose bag of a generated demonstration (apo_cspace.synth)")
    p.add_argument("--builtin", default="peg-in-hole", help="bundled demonstration name")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--output", required=True, help="bag folder to write")
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=run_generate)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)


# --- info ------------------------------------------------------------------------------------

def _size(n):
    units, i, x = ["B", "KiB", "MiB", "GiB", "TiB"], 0, float(n)
    while x >= 1024 and i < 4:
        x, i = x / 1024, i + 1
    return f"{x:.0f} {units[i]}" if i == 0 else f"{x:.1f} {units[i]}"


def _secs(ns):
    return f"{ns // 1_000_000_000}.{(ns % 1_000_000_000) // 1_000_000}"


def _when(ns):
    d = datetime.datetime.fromtimestamp(ns // 1_000_000_000)
    return f"{d.strftime('%b %e %Y %H:%M:%S')}.{(ns % 1_000_000_000) // 1_000_000} ({_secs(ns)})"


def format_info(info):
    """The ros2 bag info text of a BagReader.info() dict."""
    meta = info["metadata"] or {}
    lines = ["", f"{'Files:':<{PAD}}{info['file'].name}", f"{'Bag size:':<{PAD}}{_size(info['size'])}",
             f"{'Storage id:':<{PAD}}mcap", f"{'ROS Distro:':<{PAD}}{meta.get('ros_distro') or 'unknown'}",
             f"{'Duration:':<{PAD}}{_secs(info['end_ns'] - info['start_ns'])}s",
             f"{'Start:':<{PAD}}{_when(info['start_ns'])}", f"{'End:':<{PAD}}{_when(info['end_ns'])}",
             f"{'Messages:':<{PAD}}{info['count']}"]
    rows = [f"Topic: {t.name} | Type: {t.type} | Count: {t.count} | Serialization Format: cdr"
            for t in info["topics"]]
    lines.append(f"{'Topic information:':<{PAD}}" + (rows[0] if rows else ""))
    lines += [" " * PAD + r for r in rows[1:]]
    if meta and meta.get("message_count") != info["count"]:
        lines.append(f"{'Note:':<{PAD}}metadata.yaml lists {meta.get('message_count')} messages, "
                     f"the MCAP file holds {info['count']} readable")
    return "\n".join(lines)


def run_info(args):
    from apo_msgs_py.bagcheck import check_mcap

    info = bagio.BagReader(args.bag).info()
    check = check_mcap(info["file"])  # CRCs and structure: what the stream reader cannot see
    print(format_info(info), flush=True)
    if info["damage"]:
        raise bagio.BagError(args.bag, f"{info['damage']}; {info['count']} messages before it are readable")
    if not check.whole:
        raise bagio.BagError(args.bag, check.summary(), info["file"].name)
    return 0


# --- play ------------------------------------------------------------------------------------

def run_play(args):
    from apo_msgs_py import graph
    from apo_msgs_py.player import Player, parse_wanted, wait_for_subscribers

    if not (math.isfinite(args.rate) and args.rate > 0):
        raise InputError("--rate", None, "must be a positive number")
    names = [graph.absolute(t) for t in args.topics] if args.topics else None
    with graph.tool_node("play") as node:
        player = Player(node, args.bag, names, args.rate, args.clock)
        stop = lambda: not graph.ok()  # noqa: E731
        if args.wait_for_subscribers is not None:
            wanted = parse_wanted(args.wait_for_subscribers, player.topic_names)
            missing = wait_for_subscribers(node, wanted, args.wait_timeout, stop, own=player.pubs)
            if missing:
                print(f"apo bag play: no subscriber on {', '.join(missing)} after {args.wait_timeout} s; "
                      "playing anyway", file=sys.stderr, flush=True)
        if args.delay > 0:
            time.sleep(args.delay)
        info = player.info
        count = sum(t.count for t in info["topics"] if t.name in player.pubs)
        print(f"[INFO] [apo_bag_play]: playing {args.bag}: {count} messages on "
              f"{len(player.pubs)} topics over {(info['end_ns'] - info['start_ns']) * 1e-9:.3f} s "
              f"at rate {args.rate:g}", flush=True)
        while True:
            n = player.play_once(stop)
            if stop() or not args.loop:
                break
        print(f"[INFO] [apo_bag_play]: done: published {player.played + (n if stop() else 0)} messages",
              flush=True)
        graph.spin_for(node, 0.2)  # let reliable writers hand over the last samples
    return 0


# --- record ----------------------------------------------------------------------------------

def run_record(args):
    from apo_msgs_py import graph, topics

    if not args.topics and not args.all:
        raise InputError("apo bag record", None, "name topics to record or give --all")
    out = args.output or datetime.datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
    if Path(out).exists():
        raise InputError(out, None, "exists already (not overwriting)")
    from apo_contacts.outputs import check_output

    check_output(out, "bag folder")  # its parent writable, before the graph starts
    wanted = [graph.absolute(t) for t in args.topics]
    with graph.tool_node("record") as node:
        rec = bagio.Recorder(out, custom_data={"apo.recorder": "apo bag record"})
        subs = {}
        t0 = time.monotonic()

        def add(name, type_name):
            try:
                cls = topics.msg_class(type_name)
                bagio.msgdef(type_name)
            except (ValueError, KeyError):
                print(f"apo bag record: {name}: unknown message type {type_name!r}, not recorded",
                      file=sys.stderr, flush=True)
                subs[name] = None
                return
            reg = topics.lookup(name)
            qos = graph.offered_qos(node, name, reg.qos_profile() if reg else topics.qos_profile(topics.STREAM))
            rec.add_topic(name, type_name, _qos_dict(qos))

            def on_msg(raw, name=name):
                rec.write(name, node.get_clock().now().nanoseconds, raw)

            subs[name] = node.create_subscription(cls, name, on_msg, qos, raw=True)
            print(f"[INFO] [apo_bag_record]: subscribed to topic '{name}'", flush=True)

        def poll():
            for name, types in graph.topic_types(node).items():
                if name in subs or (not args.all and name not in wanted) or name in ("/rosout", "/parameter_events"):
                    continue
                add(name, types[0])
            done = args.max_messages and rec.message_count >= args.max_messages
            return bool(done or (args.duration and time.monotonic() - t0 >= args.duration))

        print(f"[INFO] [apo_bag_record]: recording to '{out}'", flush=True)
        try:
            while graph.ok():
                if poll():
                    break
                if not graph.spin_for(node, 0.1):
                    break
        finally:
            rec.close()
        print(f"[INFO] [apo_bag_record]: recorded {rec.message_count} messages on "
              f"{len(rec.topics)} topics to '{out}'", flush=True)
    return 0


def _qos_dict(q):
    d = bagio.qos_dict(bagio.topics.STREAM)
    d.update(history=q.history.name.lower(), depth=int(q.depth), reliability=q.reliability.name.lower(),
             durability=q.durability.name.lower())
    return d


# --- export / generate -----------------------------------------------------------------------

def run_export(args):
    from apo_msgs_py import bagexport, graph

    topic = graph.absolute(args.topic)
    n, check = bagexport.export(args.bag, topic, args.csv, args.scene, args.allow_damaged)
    if not check.whole:
        print(f"apo bag export: warning: {args.bag}: {check.summary()}; exported the readable part",
              file=sys.stderr)
    print(f"apo bag export: {n} observations from {topic} -> {args.csv}")
    return 0


def poses_of(records, topic):
    """(t list, poses (N,3)) of the PoseStamped messages on ``topic`` (bagexport.poses_of)."""
    from apo_msgs_py.bagexport import poses_of as checked

    return checked(records, topic)


def run_generate(args):
    from apo_cspace.synth import generate, load_builtin
    from apo_msgs_py.demo_bag import write_demo_bag

    try:
        scene, motion = load_builtin(args.builtin)
    except KeyError as e:
        raise InputError("--builtin", None, str(e.args[0])) from None
    demo = generate(scene, motion, rng=args.seed)
    desc = (f"apo_cspace.synth.generate(load_builtin({args.builtin!r}), rng={args.seed}, "
            f"sigma_xy={demo.sigma_xy}, sigma_theta={demo.sigma_theta})")
    path = write_demo_bag(args.output, demo, desc, overwrite=args.overwrite)
    check = bagio.BagReader(path).info()
    print(f"apo bag generate: {args.output}: {len(demo.t)} frames, {check['count']} messages "
          f"({demo.t[-1] - demo.t[0]:.3f} s)")
    return 0
