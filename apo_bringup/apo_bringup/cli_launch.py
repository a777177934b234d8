"""``apo launch [graph|demo]``: start the node graph as separate processes (like ``ros2 launch``)."""

import math
import sys
from pathlib import Path

from apo_bringup import launch
from apo_contacts.errors import InputError

BUNDLED_BAG = "peg_in_hole_poses"


def bags_dir():
    """The bundled bags: the checkout's bags/ (development install), else the installed
    share/apo_bringup/bags (colcon install, found through the ament index)."""
    checkout = Path(__file__).resolve().parents[2] / "bags"
    if checkout.is_dir():
        return checkout
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        return Path(get_package_share_directory("apo_bringup")) / "bags"
    except PackageNotFoundError:
        return checkout


def bundled_bag():
    """The bundled pose bag (bags/peg_in_hole_poses)."""
    return bags_dir() / BUNDLED_BAG


def register(parser):
    """Launch the node graph (graph) or the graph plus a replay of the bundled bag (demo)."""
    parser.add_argument("what", nargs="?", choices=["graph", "demo"], default="graph",
                        help="graph: the nodes; demo: the nodes with use_sim_time plus apo bag play --clock")
    parser.add_argument("--bag", default=None, help="bag to replay for demo (default: the bundled pose bag)")
    parser.add_argument("--rate", type=float, default=1.0, help="replay rate for demo")
    parser.add_argument("--use-sim-time", action="store_true", help="graph: nodes follow /clock")
    parser.add_argument("--no-executor", action="store_true", help="leave the executor out")
    add_graph_options(parser)
    parser.set_defaults(func=run)


def add_graph_options(parser):
    parser.add_argument("--discovery-range", type=str.upper, choices=launch.DISCOVERY_RANGES, default=None,
                        help="DDS discovery range of the graph (default: $ROS_AUTOMATIC_DISCOVERY_RANGE when set, "
                             "else LOCALHOST: nothing leaves this machine)")
    parser.add_argument("-p", "--param", action="append", default=[], metavar="NODE:NAME:=VALUE",
                        help="a node parameter, e.g. path_modeler:sigma_m:=0.0005 (repeatable)")


def parse_params(items):
    """{node: {name: value text}} of NODE:NAME:=VALUE items (InputError naming a bad one)."""
    out = {}
    for item in items:
        head, sep, value = item.partition(":=")
        node, _, name = head.partition(":")
        if not (sep and node and name):
            raise InputError("--param", item, "expected NODE:NAME:=VALUE")
        out.setdefault(node, {})[name] = value
    return out


# After the readers show on the graph, writers between two *other* nodes (tracker ->
# contact_detector) may still be matching: on a loaded 2-core machine a 0.5 s settle lost the
# first two poses of a demo once. A volatile reader never gets what was sent before its match.
SETTLE_S = 2.0


def play_proc(bag, rate, watchers=0):
    """The bag player process; it starts once the graph (and ``watchers`` extra listeners of
    ``/contacts``, such as apo demo's monitor) are subscribed, so no early pose is lost."""
    argv = [sys.executable, "-m", "apo_contacts.cli", "bag", "play", str(bag), "--clock", "--rate", str(rate),
            "--wait-for-subscribers", "/logged/peg/pose", "/tracker/peg/pose", f"/contacts:{1 + watchers}",
            "/demo/end", "/scene:2",
            "--delay", str(SETTLE_S)]
    return launch.Proc("player", argv, may_exit=True)


def discovery(args):
    """Confine the graph's DDS discovery (launch.confine_discovery); InputError on a bad range."""
    try:
        return launch.confine_discovery(args.discovery_range)
    except ValueError as e:
        raise InputError(launch.DISCOVERY_ENV, None, str(e)) from None


def run(args):
    if not (math.isfinite(args.rate) and args.rate > 0):
        raise InputError("--rate", None, "must be a positive number")
    value, source = discovery(args)
    print(f"[INFO] [launch]: DDS discovery range {value} ({source})", flush=True)
    sim = args.use_sim_time or args.what == "demo"
    procs = launch.graph_procs(use_sim_time=sim, executor=False if args.no_executor else None,
                               params=parse_params(args.param))
    if args.no_executor:
        print("[INFO] [launch]: executor left out (--no-executor)", flush=True)
    elif not any(p.name == "executor" for p in procs):
        print("[WARNING] [launch]: no executor node installed (apo_execution.executor_node); "
              "launching without it", flush=True)
    if args.what == "demo":
        bag = Path(args.bag) if args.bag else bundled_bag()
        if not bag.exists():
            raise InputError(bag, None, "no such bag folder")
        procs.append(play_proc(bag, args.rate))
    return launch.Launcher(procs).start().wait()
