"""``apo node list|info`` on rclpy, with ros2cli's (jazzy) options, texts and exit codes."""

import sys

from apo_msgs_py import graph
from apo_msgs_py.cli_topic import fail


def register(parser):
    """Nodes on the live graph: list, info."""
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    p = sub.add_parser("list", help="Output a list of available nodes")
    graph.add_discovery_arguments(p)
    p.add_argument("-a", "--all", action="store_true", help="Display all nodes even hidden ones")
    p.add_argument("-c", "--count-nodes", action="store_true", help="Only display the number of nodes discovered")
    p.set_defaults(func=run_list)
    p = sub.add_parser("info", help="Output information about a node")
    graph.add_discovery_arguments(p)
    p.add_argument("node_name", help="Node name to request information")
    p.add_argument("--include-hidden", action="store_true",
                   help="Display hidden topics, services, and actions as well")
    p.set_defaults(func=run_info)
    parser.set_defaults(func=lambda args: parser.print_help() or 2)


def full_names(node, include_hidden=False):
    """Fully qualified names of the nodes on the graph (with repeats, as the graph has them)."""
    return [ns + ("" if ns.endswith("/") else "/") + name for name, ns in node.get_node_names_and_namespaces()
            if include_hidden or (name and not name.startswith("_"))]


def split_name(full):
    """(name, namespace) of a node name, made absolute."""
    full = full if full.startswith("/") else "/" + full
    ns, name = full.rsplit("/", 1)
    return name, ns or "/"


def run_list(args):
    with graph.session("node", args.spin_time, args.use_sim_time) as node:
        names = full_names(node, args.all)
    if args.count_nodes:
        print(len(names))
    elif names:
        if len(set(names)) < len(names):
            print("WARNING: Be aware that there are nodes in the graph that share an exact name, which can "
                  "have unintended side effects.", file=sys.stderr)
        print(*sorted(names), sep="\n")
    return 0


def _hidden(name):
    return any(part.startswith("_") for part in name.split("/"))


def _block(title, rows, include_hidden):
    rows = [(n, t) for n, t in rows if include_hidden or not _hidden(n)]
    print(f"  {title}:")
    print(*[f"    {n}: {', '.join(t)}" for n, t in rows], sep="\n")  # an empty block prints an empty line


def run_info(args):
    from rclpy.action import get_action_client_names_and_types_by_node, get_action_server_names_and_types_by_node

    with graph.session("node", args.spin_time, args.use_sim_time) as node:
        count = full_names(node, args.include_hidden).count(args.node_name)
        if count > 1:
            print(f'There are {count} nodes in the graph with the exact name "{args.node_name}". '
                  "You are seeing information about only one of them.", file=sys.stderr)
        if not count:
            return fail(f"Unable to find node '{args.node_name}'")
        name, ns = split_name(args.node_name)
        print(args.node_name)
        h = args.include_hidden
        _block("Subscribers", node.get_subscriber_names_and_types_by_node(name, ns), h)
        _block("Publishers", node.get_publisher_names_and_types_by_node(name, ns), h)
        _block("Service Servers", node.get_service_names_and_types_by_node(name, ns), h)
        _block("Service Clients", node.get_client_names_and_types_by_node(name, ns), h)
        _block("Action Servers", get_action_server_names_and_types_by_node(node, name, ns), h)
        _block("Action Clients", get_action_client_names_and_types_by_node(node, name, ns), h)
    return 0
