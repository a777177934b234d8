"""Small helpers shared by the APO nodes: typed parameters, QoS from the registry, main()."""

import os
import sys

from apo_msgs_py import topics


class ParameterProblem(Exception):
    """A parameter value the node cannot use (the node logs it and exits 2)."""


def declare(node, name, default, description, read_only=True):
    """Declare a parameter with a typed default; return its value coerced to the default's type.

    ``-p gain:=1`` on a float parameter is accepted (dynamic typing + coercion), and a value that
    cannot be coerced raises ParameterProblem naming the parameter.
    """
    from rcl_interfaces.msg import ParameterDescriptor

    desc = ParameterDescriptor(description=description, read_only=read_only, dynamic_typing=True)
    value = node.declare_parameter(name, default, desc).value
    try:
        if isinstance(default, bool):
            if isinstance(value, str):
                if value.lower() not in ("true", "false"):
                    raise ValueError(value)
                return value.lower() == "true"
            return bool(value)
        if isinstance(default, float):
            return float(value)
        if isinstance(default, int):
            if isinstance(value, float) and not value.is_integer():
                raise ValueError(value)
            return int(value)
        if isinstance(default, (list, tuple)):
            return [str(v) for v in (value if isinstance(value, (list, tuple)) else str(value).split(","))]
        return str(value)
    except (TypeError, ValueError):
        raise ParameterProblem(f"parameter {name}: {value!r} is not a {type(default).__name__}") from None


def subscribe(node, topic, callback, raw=False, qos=None):
    """Subscription with the registry's type and QoS (or ``qos``); incompatible QoS is logged as an error."""
    from rclpy.event_handler import SubscriptionEventCallbacks

    def incompatible(event):
        node.get_logger().error(f"incompatible QoS on {topic.name}: publisher offers a policy this "
                                f"{topic.qos} subscriber cannot accept (policy id {event.last_policy_kind})")

    return node.create_subscription(topic.msg_class(), topic.name, callback, qos or topic.qos_profile(), raw=raw,
                                    event_callbacks=SubscriptionEventCallbacks(incompatible_qos=incompatible))


def publisher(node, topic):
    """Publisher with the registry's type and QoS; incompatible QoS is logged as an error."""
    from rclpy.event_handler import PublisherEventCallbacks

    def incompatible(event):
        node.get_logger().error(f"incompatible QoS on {topic.name}: a subscriber requests a policy this "
                                f"{topic.qos} publisher does not offer (policy id {event.last_policy_kind})")

    return node.create_publisher(topic.msg_class(), topic.name, topic.qos_profile(),
                                 event_callbacks=PublisherEventCallbacks(incompatible_qos=incompatible))


def changed_scene(node, msg, current):
    """The scene of a ``scene`` message when it is valid and differs from ``current``, else None
    (a bad scene is logged as an error naming the topic)."""
    from apo_contacts.errors import InputError
    from apo_contacts.scene import scene_from_json
    from apo_msgs_py import convert as cv

    try:
        scene = scene_from_json(cv.json_from_msg(msg), source="topic scene")
    except (cv.MappingError, InputError) as e:
        node.get_logger().error(f"bad scene on `scene`: {e}")
        return None
    if current is not None and scene.to_json() == current.to_json():
        return None
    return scene


def now_s(node):
    """The node clock in seconds (sim time when use_sim_time is set)."""
    return node.get_clock().now().nanoseconds * 1e-9


def run(make_node, args=None):
    """The Jazzy main idiom: init, spin, clean exit on Ctrl-C/SIGTERM; returns an exit code.

    ``make_node()`` builds the node; ParameterProblem or an InputError from it exits 2 with one line.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from apo_contacts.errors import InputError

    rclpy.init(args=args if args is not None else sys.argv)
    node = None
    try:
        executor = SingleThreadedExecutor()  # before the node: a signal then finds it complete
        node = make_node()
        executor.add_node(node)
        executor.spin()
        return 0
    except (ParameterProblem, InputError) as e:
        name = node.get_name() if node else os.path.basename(sys.argv[0] or "node")
        print(f"{name}: error: {e}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except Exception:
        if not rclpy.ok():  # Ctrl-C/SIGTERM while the node was being built: rcl calls fail then
            return 0
        raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


__all__ = ["declare", "subscribe", "publisher", "run", "now_s", "ParameterProblem", "topics"]
