"""``apo param list|get|set|dump`` over the nodes' parameter services (rclpy's
AsyncParameterClient), with ros2cli's (jazzy) options, texts and exit codes."""

import re
import sys
import time

from apo_msgs_py import graph
from apo_msgs_py.cli_node import full_names
from apo_msgs_py.cli_topic import fail

SERVICE_WAIT_S = 5.0  # ros2param waits this long for a node's parameter services
TYPE_NAMES = ("not set", "boolean", "integer", "double", "string", "byte array", "boolean array",
              "integer array", "double array", "string array")  # by rcl_interfaces ParameterType value


def register(parser):
    """Parameters of the nodes on the live graph: list, get, set, dump."""
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    p = sub.add_parser("list", help="Output a list of available parameters")
    graph.add_discovery_arguments(p)
    p.add_argument("node_name", nargs="?", help="Name of the ROS node")
    p.add_argument("--filter", nargs=1, help="Only parameters matching this regex (re syntax)")
    p.add_argument("--include-hidden-nodes", action="store_true", help="Consider hidden nodes as well")
    p.add_argument("--param-prefixes", nargs="+", default=[], help="Only parameters with these prefixes")
    p.add_argument("--param-type", action="store_true", help="Print parameter types with parameter names")
    p.set_defaults(func=run_list)
    for verb, helptext in (("get", "Get parameter"), ("set", "Set parameter"),
                           ("dump", "Show all of the parameters of a node in a YAML file format")):
        p = sub.add_parser(verb, help=helptext)
        graph.add_discovery_arguments(p)
        p.add_argument("node_name", help="Name of the ROS node")
        p.add_argument("--include-hidden-nodes", action="store_true", help="Consider hidden nodes as well")
        if verb != "dump":
            p.add_argument("parameter_name", help="Name of the parameter")
        if verb == "set":
            p.add_argument("value", help="Value of the parameter (YAML)")
        if verb == "get":
            p.add_argument("--hide-type", action="store_true", help="Hide the type information")
        p.add_argument("--timeout", metavar="N", type=int, default=1,
                       help="Wait for N seconds until node becomes available (default 1 sec)")
        p.set_defaults(func={"get": run_get, "set": run_set, "dump": run_dump}[verb])
    parser.set_defaults(func=lambda args: parser.print_help() or 2)


def absolute(name):
    return name if name.startswith("/") else "/" + name


class ServiceError(Exception):
    pass


def call(node, target, method, *a):
    """Call one of ``target``'s parameter services; its response (ServiceError when unavailable)."""
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(node, target)
    if not client.wait_for_services(timeout_sec=SERVICE_WAIT_S):
        raise ServiceError(f"Wait for service timed out waiting for parameter services for node {target}")
    future = getattr(client, method)(*a)
    graph.spin_for(node, None, until=future.done)
    if future.result() is None:
        raise ServiceError(f"Exception while calling service of node {target}: {future.exception()}")
    return future.result()


def _wait_for_node(node, name, hidden, timeout_s):
    end = time.monotonic() + timeout_s
    while name not in full_names(node, hidden):
        if time.monotonic() >= end or not graph.spin_for(node, 0.1):
            return False
    return True


def run_list(args):
    with graph.session("param", args.spin_time, args.use_sim_time) as node:
        names = sorted(set(full_names(node, args.include_hidden_nodes)))
        if args.node_name:
            wanted = absolute(args.node_name)
            if wanted not in names:
                return fail("Node not found")
            names = [wanted]
        pattern = re.compile(args.filter[0]) if args.filter else None
        for target in names:
            try:
                found = sorted(call(node, target, "list_parameters", args.param_prefixes).result.names)
            except ServiceError as e:
                print(e, file=sys.stderr if "Exception" in str(e) else sys.stdout)
                continue
            if pattern is not None:
                found = [n for n in found if pattern.match(n)]
            if not args.node_name and found:
                print(f"{target}:")
            kinds = {}
            if args.param_type and found:
                for d in call(node, target, "describe_parameters", found).descriptors:
                    kinds[d.name] = TYPE_NAMES[d.type]
            for n in found:
                print(f"  {n} (type: {kinds[n]})" if args.param_type else f"  {n}")
    return 0


_GET_LABELS = {1: ("Boolean value is:", "bool_value"), 2: ("Integer value is:", "integer_value"),
               3: ("Double value is:", "double_value"), 4: ("String value is:", "string_value"),
               5: ("Byte values are:", "byte_array_value"), 6: ("Boolean values are:", "bool_array_value"),
               7: ("Integer values are:", "integer_array_value"), 8: ("Double values are:", "double_array_value"),
               9: ("String values are:", "string_array_value")}


def run_get(args):
    with graph.session("param", args.spin_time, args.use_sim_time) as node:
        if not _wait_for_node(node, absolute(args.node_name), args.include_hidden_nodes, args.timeout):
            return fail("Node not found")
        try:
            values = call(node, absolute(args.node_name), "get_parameters", [args.parameter_name]).values
        except ServiceError as e:
            return fail(str(e))
    if not values:
        return fail("Parameter not set")
    v = values[0]
    if v.type == 0:
        print("Parameter not set.")
        return 0
    if v.type not in _GET_LABELS:
        return fail(f"Unknown parameter type '{v.type}'")
    label, attr = _GET_LABELS[v.type]
    value = getattr(v, attr)
    if v.type in (7, 8):
        value = value.tolist()
    print(value if args.hide_type else f"{label} {value}")
    return 0


def run_set(args):
    from rcl_interfaces.msg import Parameter
    from rclpy.parameter import get_parameter_value

    with graph.session("param", args.spin_time, args.use_sim_time) as node:
        if not _wait_for_node(node, absolute(args.node_name), args.include_hidden_nodes, args.timeout):
            return fail("Node not found")
        param = Parameter(name=args.parameter_name, value=get_parameter_value(string_value=args.value))
        try:
            result = call(node, absolute(args.node_name), "set_parameters", [param]).results[0]
        except ServiceError as e:
            return fail(str(e))
    text = ("Set parameter successful" if result.successful else "Setting parameter failed") + (
        ": " + result.reason if result.reason else "")
    print(text, file=sys.stdout if result.successful else sys.stderr)
    return 0


def nest(params, name, value):
    """Put ``value`` at the dotted ``name`` in nested dicts (ros2 param dump's layout)."""
    head, dot, rest = name.partition(".")
    if dot:
        nest(params.setdefault(head, {}), rest, value)
    else:
        params[name] = value


def run_dump(args):
    import yaml
    from rclpy.parameter import parameter_value_to_python

    target = absolute(args.node_name)
    with graph.session("param", args.spin_time, args.use_sim_time) as node:
        if not _wait_for_node(node, target, args.include_hidden_nodes, args.timeout):
            return fail("Node not found")
        try:
            names = sorted(call(node, target, "list_parameters", []).result.names)
            values = call(node, target, "get_parameters", names).values
        except ServiceError as e:
            print(e, file=sys.stderr)
            return 0
    params = {}
    for n, v in zip(names, values, strict=True):
        nest(params, n, parameter_value_to_python(v))
    print(yaml.dump({target: {"ros__parameters": params}}, default_flow_style=False))
    return 0
