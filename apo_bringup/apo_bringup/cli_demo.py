"""``apo demo``: replay the bundled pose bag through the whole node graph and report.

Starts tracker, contact_detector, path_modeler and (when installed) executor as separate
processes with ``use_sim_time``, replays the bag with ``/clock`` in another, follows the
topics, prints progress and a summary, and writes the results into a new output folder:
model.json, observations.csv, scene.json, execution.json (when an executor ran), the model's
pictures, summary.txt and the nodes' logs. The folder appears only when complete.
"""

import datetime
import json
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from apo_bringup import launch
from apo_bringup.cli_launch import add_graph_options, bundled_bag, discovery, parse_params, play_proc
from apo_contacts.contacts import Contact, format_contact_set
from apo_contacts.errors import InputError
from apo_msgs_py import bag as bagio
from apo_msgs_py import convert as cv
from apo_msgs_py import graph, topics

FINAL_STATES = ("done", "refused", "stopped", "failed")
PROGRESS_EVERY = 8  # observations between progress lines
MAX_STATE_LINES = 12
MATCH_TIMEOUT_S = 60.0  # node start-up (imports) on a loaded 2-core machine takes several seconds
POSE_TOPIC = "/" + topics.logged_pose("peg").name  # the observations of a pose bag


def register(parser):
    """Replay the bundled bag through the node graph: model the path, execute it, write results."""
    parser.add_argument("--bag", default=None, help="pose bag (default: bags/peg_in_hole_poses)")
    parser.add_argument("--rate", type=float, default=1.0, help="replay rate (default 1: real time)")
    parser.add_argument("--output", default=None, help="output folder to create (default ./apo-demo-<time>)")
    parser.add_argument("--no-executor", action="store_true", help="leave the executor out")
    parser.add_argument("--timeout", type=float, default=300.0, help="give up after this many seconds")
    add_graph_options(parser)
    parser.set_defaults(func=run)


class Monitor:
    """Follows the graph's topics from the demo's own node and prints progress."""

    def __init__(self, node, out):
        self.out = out
        self.t0 = time.monotonic()
        self.contacts, self.model, self.status, self.n_segments = [], None, None, 0
        self.last_pose_rx = self.model_rx = None
        self.states = []
        sub = node.create_subscription
        self.contacts_sub = sub(topics.CONTACTS.msg_class(), "/contacts", self.on_contacts, topics.CONTACTS.qos_profile())
        sub(topics.MODEL_SEGMENTS.msg_class(), "/model/segments", self.on_segments, topics.MODEL_SEGMENTS.qos_profile())
        sub(topics.MODEL_JSON.msg_class(), "/model/json", self.on_model, topics.MODEL_JSON.qos_profile())
        sub(topics.EXECUTOR_STATUS.msg_class(), "/executor/status", self.on_status, topics.EXECUTOR_STATUS.qos_profile())
        pose = topics.logged_pose("peg")
        sub(pose.msg_class(), POSE_TOPIC, self.on_pose, pose.qos_profile())

    def matched(self):
        """True once the monitor's contact-set reader has matched a publisher."""
        return self.contacts_sub.get_publisher_count() > 0

    def say(self, text):
        self.out(f"[{time.monotonic() - self.t0:6.2f} s] {text}")

    def on_pose(self, _msg):
        self.last_pose_rx = time.monotonic()

    def on_contacts(self, msg):
        obs = cv.contact_set_from_msg(msg)
        obs["rx"] = time.monotonic()
        if obs["index"] % PROGRESS_EVERY == 0:
            self.say(f"observation {obs['index']:3d} (t = {obs['t']:.3f} s): contacts {format_contact_set(obs['contacts'])}")
        self.contacts.append(obs)

    def on_segments(self, msg):
        segs = cv.segments_from_msg(msg)
        if not segs["final"] and len(segs["segments"]) != self.n_segments:
            self.n_segments = len(segs["segments"])
            self.say(f"segments so far after {segs['observations']} observations: "
                     + " ".join(s["feature"] for s in segs["segments"]))

    def on_model(self, msg):
        self.model = cv.json_from_msg(msg)
        self.model_rx = time.monotonic()
        self.say(f"model: {len(self.model['segments'])} segments, {len(self.model['path'])} path samples")

    def on_status(self, msg):
        st = cv.execution_status_from_msg(msg)
        if not self.states or self.states[-1] != st["state"]:
            reason = st["fields"].get("reason")
            self.say(f"executor: {st['state']}" + (f" ({reason})" if reason else ""))
        self.states.append(st["state"])
        self.status = st


def summary_lines(bag, mon, scene_name, timing):
    lines = [f"apo demo: {bag} (scene {scene_name})", "segments:"]
    for k, s in enumerate(mon.model["segments"]):
        a, b = s["observations"]
        cs = format_contact_set(frozenset(Contact.from_json(c) for c in s["contacts"]))
        lines.append(f"  s{k}: {s['feature']:<14} dim {s['dimension']}  obs {a:>3}-{b:<3}  {cs}")
    counts = {}
    for obs in mon.contacts:
        label = format_contact_set(obs["contacts"])
        counts[label] = counts.get(label, 0) + 1
    lines.append(f"contact states detected: {len(counts)} distinct in {len(mon.contacts)} observations "
                 f"(most frequent first):")
    top = sorted(counts.items(), key=lambda kv: -kv[1])
    lines += [f"  {n:3d} x {label}" for label, n in top[:MAX_STATE_LINES]]
    if len(top) > MAX_STATE_LINES:
        lines.append(f"  ... and {len(top) - MAX_STATE_LINES} more")
    lines.append("timing:")
    lines += [f"  {k}: {v}" for k, v in timing.items()]
    if mon.status:
        f = mon.status["fields"]
        extra = [f"{k} {f[k]}" for k in ("success", "jammed") if k in f]
        if "final_error" in f:
            extra.append(f"final error {f['final_error']}")
        if f.get("reason"):
            extra.append(f"reason: {f['reason']}")
        lines.append(f"execution: {mon.status['state']}" + "".join(", " + e for e in extra))
    else:
        lines.append("execution: no executor in the graph")
    return lines


def run(args):
    from apo_contacts.outputs import check_output_dir
    from apo_msgs_py.bagexport import require_whole, scene_json_of

    for name in ("rate", "timeout"):
        value = getattr(args, name)
        if not (isinstance(value, float) and math.isfinite(value) and value > 0):
            raise InputError(f"--{name}", None, "must be a positive number")
    bag = Path(args.bag) if args.bag else bundled_bag()
    info = bagio.BagReader(bag).info()
    if info["damage"]:
        raise bagio.BagError(bag, info["damage"])
    require_whole(bag)  # CRCs and structure too
    scene_json = scene_json_of(bag)  # the scene checker's rules
    out = Path(args.output or datetime.datetime.now().strftime("apo-demo-%Y%m%d-%H%M%S"))
    if out.exists():
        raise InputError(out, None, "exists already (not overwriting)")
    check_output_dir(out, "output folder")
    discovery_range, source = discovery(args)
    executor = False if args.no_executor else launch.has_module("apo_execution.executor_node")
    params = parse_params(args.param)
    procs = launch.graph_procs(use_sim_time=True, executor=executor, params=params)
    print(f"apo demo: replaying {bag} at rate {args.rate:g} through "
          f"{', '.join(p.name for p in procs)} (ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}, "
          f"DDS discovery range {discovery_range} ({source}))", flush=True)
    if args.no_executor:
        print("apo demo: executor left out (--no-executor): running without it", flush=True)
    elif not executor:
        print("apo demo: no executor node (apo_execution.executor_node): running without it", flush=True)
    launcher = launch.Launcher(procs, echo=False, out=sys.stderr)
    with graph.tool_node("demo", use_sim_time=False) as node:
        mon = Monitor(node, lambda s: print(s, flush=True))
        launcher.start()
        try:
            # the player waits for the nodes' subscriptions; the monitor's own reader must have
            # matched the contact detector too, or it misses the first contact sets
            graph.spin_for(node, MATCH_TIMEOUT_S, until=lambda: mon.matched() or not launcher.poll())
            launcher.add(play_proc(bag, args.rate, watchers=1))
            def finished():
                if not launcher.poll():
                    return True
                if mon.model is None:
                    return False
                return not executor or (mon.status is not None and mon.status["state"] in FINAL_STATES)

            graph.spin_for(node, args.timeout, until=finished)
        finally:
            launcher.stop()
    if launcher.died is not None:
        print("\n".join(f"[{launcher.died.label}] {line}" for line in launcher.died.lines[-20:]), file=sys.stderr)
        print(f"apo demo: error: node {launcher.died.name} died; nothing written", file=sys.stderr)
        return 1
    if mon.model is None:
        print(f"apo demo: error: no model within {args.timeout:g} s; nothing written", file=sys.stderr)
        return 1
    observed = _logged_poses(bag)
    modeled = len(mon.model.get("observations", []))
    if modeled != len(observed[0]):
        print(f"apo demo: error: the graph modeled {modeled} of the bag's {len(observed[0])} observations "
              f"({len(mon.contacts)} contact sets seen); nothing written", file=sys.stderr)
        return 1
    lat = [1e3 * (c["rx"] - mon.t0) for c in mon.contacts]
    timing = {"observations": len(mon.contacts), "bag span s": f"{(info['end_ns'] - info['start_ns']) * 1e-9:.3f}",
              "model after last pose ms": f"{1e3 * (mon.model_rx - mon.last_pose_rx):.1f}" if mon.last_pose_rx else "n/a",
              "replay wall s": f"{(max(lat) - min(lat)) * 1e-3:.3f}" if lat else "n/a"}
    lines = summary_lines(bag, mon, scene_json.get("name", "?"), timing)
    _write_outputs(out, observed, scene_json, mon, lines, launcher.procs)
    print("\n".join(lines), flush=True)
    print(f"apo demo: wrote {out}/ (model.json, observations.csv, scene.json, pictures, summary.txt, logs/)")
    return 0


def _logged_poses(bag):
    """(t (N,), poses (N, 3)) of the bag's logged poses: the observations the graph should model."""
    from apo_msgs_py.cli_bag import poses_of

    return poses_of(bagio.read_bag(bag, [POSE_TOPIC]), POSE_TOPIC)


def _write_outputs(out, observed, scene_json, mon, lines, procs):
    from apo_contacts.scene import scene_from_json
    from apo_cspace.io import write_observations

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        (tmp / "model.json").write_text(json.dumps(mon.model, indent=1) + "\n")
        (tmp / "scene.json").write_text(json.dumps(scene_json, indent=1) + "\n")
        t, poses = observed
        write_observations(str(tmp / "observations.csv"), t, poses)
        if mon.status is not None:
            (tmp / "execution.json").write_text(json.dumps({"state": mon.status["state"], **mon.status["fields"]},
                                                           indent=1) + "\n")
        try:
            from apo_cspace.plot import plot_model

            pictures = plot_model(scene_from_json(scene_json), mon.model, poses, str(tmp))
            lines.append("pictures: " + ", ".join(os.path.basename(p) for p in pictures))
        except ImportError as e:
            lines.append(f"pictures: none ({e})")
        (tmp / "logs").mkdir()
        for p in procs:
            (tmp / "logs" / f"{p.label}.log").write_text("\n".join(p.lines) + "\n")
        (tmp / "summary.txt").write_text("\n".join(lines) + "\n")
        os.replace(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

