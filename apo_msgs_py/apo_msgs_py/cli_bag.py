"""``apo bag info|play|record|reindex|export|generate``: rosbag2 MCAP bag folders (like ``ros2 bag``)."""

import datetime
import math
import sys
import time
from pathlib import Path

from apo_contacts.errors import InputError
from apo_msgs_py import bag as bagio

PAD = 19  # rosbag2's label column


def register(parser):
    """Bags: info, play, record, reindex (rosbag2 folders: metadata.yaml v9 + MCAP), export, generate."""
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    p = sub.add_parser("info", help="print what a bag holds (what ros2 bag info prints)")
    p.add_argument("bag")
    p.add_argument("-t", "--topic-name", action="store_true", help="Only display topic names.")
    p.set_defaults(func=run_info)
    p = sub.add_parser("reindex", help="rebuild metadata.yaml and a complete MCAP file of a bag whose recorder died")
    p.add_argument("bag")
    p.set_defaults(func=run_reindex)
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
    p = sub.add_parser("record", help="record topics into a new bag (chunked MCAP; a killed recording "
                                      "loses its last chunk, apo bag reindex completes it)")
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
    """rosbag2's file size text: B without decimals, then KiB .. TiB with one."""
    units, i, x = ["B", "KiB", "MiB", "GiB", "TiB"], 0, float(n)
    while x >= 1024 and i < 4:
        x, i = x / 1024, i + 1
    return f"{x:.0f} {units[i]}" if i == 0 else f"{x:.1f} {units[i]}"


def _secs(ns):
    """``S.NNNNNNNNN`` (nine digits, as rosbag2 prints times in seconds)."""
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def _when(ns):
    """rosbag2's time point: ``Mon dd YYYY HH:MM:SS.NNNNNNNNN (S.NNNNNNNNN)`` in local time."""
    t = time.localtime(ns // 1_000_000_000)
    return f"{time.strftime('%b %e %Y', t)} {time.strftime('%H:%M:%S', t)}.{ns % 1_000_000_000:09d} ({_secs(ns)})"


def _is_service_event(name, type_name):
    return "/srv/" in type_name and type_name.endswith("_Event") and name.endswith("/_service_event")


def info_metadata(info):
    """What ``ros2 bag info`` reports on: metadata.yaml when the bag has one (rosbag2 reads only
    that), else the scan of the MCAP file (as rosbag2's storage reports a bare file)."""
    meta = info["metadata"]
    if meta:
        rows = [(r["topic_metadata"]["name"], r["topic_metadata"]["type"], int(r["message_count"]),
                 r["topic_metadata"].get("serialization_format", "cdr"))
                for r in meta.get("topics_with_message_count") or []]
        return {"files": list(meta.get("relative_file_paths") or []), "storage": meta.get("storage_identifier", ""),
                "distro": meta.get("ros_distro") or "unknown", "duration": int(meta["duration"]["nanoseconds"]),
                "start": int(meta["starting_time"]["nanoseconds_since_epoch"]),
                "count": int(meta.get("message_count", 0)), "topics": rows}
    return {"files": [info["file"].name], "storage": "mcap", "distro": "unknown",
            "duration": info["end_ns"] - info["start_ns"], "start": info["start_ns"], "count": info["count"],
            "topics": [(t.name, t.type, t.count, "cdr") for t in info["topics"]]}


def format_info(info):
    """The text ``ros2 bag info`` prints for a BagReader.info() dict (rosbag2_py's
    format_bag_meta_data: labels padded to 19, times to the nanosecond, services apart)."""
    m = info_metadata(info)
    pad = " " * PAD
    services = [(n[: -len("/_service_event")], t[: -len("_Event")], c, f) for n, t, c, f in m["topics"]
                if _is_service_event(n, t)]
    plain = [r for r in m["topics"] if not _is_service_event(r[0], r[1])]
    lines = ["", f"{'Files:':<{PAD}}" + (m["files"][0] if m["files"] else "")]
    lines += [pad + f for f in m["files"][1:]]
    lines += [f"{'Bag size:':<{PAD}}{_size(info['bag_size'])}", f"{'Storage id:':<{PAD}}{m['storage']}",
              f"{'ROS Distro:':<{PAD}}{m['distro']}", f"{'Duration:':<{PAD}}{_secs(m['duration'])}s",
              f"{'Start:':<{PAD}}{_when(m['start'])}", f"{'End:':<{PAD}}{_when(m['start'] + m['duration'])}",
              f"{'Messages:':<{PAD}}{m['count'] - sum(c for _, _, c, _ in services)}"]
    rows = [f"Topic: {n} | Type: {t} | Count: {c} | Serialization Format: {f}" for n, t, c, f in plain]
    lines.append(f"{'Topic information:':<{PAD}}" + (rows[0] if rows else ""))
    lines += [pad + r for r in rows[1:]]
    lines.append(f"{'Service:':<{PAD}}{len(services)}")
    rows = [f"Service: {n} | Type: {t} | Event Count: {c} | Serialization Format: {f}" for n, t, c, f in services]
    lines.append("Service information: " + (rows[0] if rows else ""))
    lines += [" " * (PAD + 2) + r for r in rows[1:]]
    return "\n".join(lines)


def run_info(args):
    from apo_msgs_py.bagcheck import check_mcap

    info = bagio.BagReader(args.bag).info()
    check = check_mcap(info["file"])  # CRCs and structure: what the stream reader cannot see
    if args.topic_name:
        for n, t, _, _ in info_metadata(info)["topics"]:
            if not _is_service_event(n, t):
                print(n, flush=True)
    else:
        print(format_info(info), flush=True)
    meta = info["metadata"]
    if meta and int(meta.get("message_count", 0)) != info["count"] and not info["damage"]:
        print(f"apo bag info: note: {args.bag}: {bagio.METADATA} lists {meta.get('message_count')} messages, "
              f"the MCAP file holds {info['count']} (apo bag reindex rewrites it)", file=sys.stderr, flush=True)
    if info["damage"]:
        raise bagio.BagError(args.bag, f"{info['damage']}; {info['count']} messages before it are readable "
                                       "(apo bag reindex keeps them and completes the file)")
    if not check.whole:  # CRCs and structure the stream reader did not see
        raise bagio.BagError(args.bag, check.summary(), info["file"].name)
    return 0


def run_reindex(args):
    n, damage = bagio.reindex(args.bag)
    lost = f"; {damage}: the rest of the file is lost" if damage else ""
    print(f"[INFO] [apo_bag_reindex]: {args.bag}: {n} messages indexed{lost}", flush=True)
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
    wanted = {graph.absolute(t) for t in args.topics}
    with graph.tool_node("record") as node:
        rec = bagio.Recorder(out, custom_data={"apo.recorder": "apo bag record"})
        subs = {}
        t0 = time.monotonic()

        def add(name, type_name, offered):
            try:
                cls = topics.msg_class(type_name)
                bagio.msgdef(type_name)
            except (ValueError, KeyError):
                print(f"apo bag record: {name}: unknown message type {type_name!r}, not recorded",
                      file=sys.stderr, flush=True)
                subs[name] = None
                return
            # stored: what each publisher offers (as rosbag2 does); subscribed: compatible with all
            rec.add_topic(name, type_name, [bagio.rclpy_qos_dict(i.qos_profile) for i in offered])
            qos = graph.subscription_qos(node, name, topics.qos_profile(topics.STREAM))

            def on_msg(raw, name=name):
                rec.write(name, node.get_clock().now().nanoseconds, raw)

            subs[name] = node.create_subscription(cls, name, on_msg, qos, raw=True)
            print(f"[INFO] [apo_bag_record]: Subscribed to topic '{name}'", flush=True)

        def poll():
            for name, types in graph.topic_types(node).items():
                if name in subs or (not args.all and name not in wanted) or name in ("/rosout", "/parameter_events"):
                    continue
                offered = node.get_publishers_info_by_topic(name)
                if offered:  # a topic is recorded once it has a publisher (its QoS is known then)
                    add(name, types[0], offered)
            rec.tick()
            done = args.max_messages and rec.message_count >= args.max_messages
            return bool(done or (args.duration and time.monotonic() - t0 >= args.duration))

        print(f"[INFO] [apo_bag_record]: Recording to '{out}'", flush=True)
        try:
            while graph.ok():
                if poll():
                    break
                if not graph.spin_for(node, 0.1):
                    break
        except KeyboardInterrupt:  # Ctrl-C / SIGTERM is how a recording ends: exit 0, like rosbag2
            pass
        except Exception:
            if graph.ok():
                raise  # rcl calls fail once Ctrl-C shut the context down: that is a stop too
        finally:
            rec.close()
        print(f"[INFO] [apo_bag_record]: recorded {rec.message_count} messages on "
              f"{len(rec.topics)} topics to '{out}'", flush=True)
    return 0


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
