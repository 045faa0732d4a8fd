"""A real ROS 2 node for the tests, run as its own process through rclpy (the ``ros2`` extra's
Kilted wheels, Fast DDS by default): an ordinary ROS 2 user's subscriber or publisher, built with
rclpy's own message classes, nothing of the project.

    python -m tests.rclpy_peer listen --domain 7 --seconds 5 --out FILE.jsonl
    python -m tests.rclpy_peer publish --domain 7 --topic /position_controller/commands \\
        --type std_msgs/msg/Float64MultiArray --messages FILE.json

``listen`` subscribes to the bridge's topics with their QoS (``/robot_description`` transient
local, so a latched message published before this process started is seen), as an ordinary
subscriber: the middleware's type support deserializes each message into rclpy's own class. One
JSON line per message: topic, the message as plain JSON (field names as rclpy has them), the
receive time (wall clock, ns). It says ``listening`` once every topic named by ``--wait-for`` has
a publisher matched.

``publish`` publishes each message of a JSON file (a list of ``{"message": {...}, "after_s": S}``,
fields as rclpy's classes take them, ``after_s`` the wait before it; ``"stamp_after_s": T`` sets
the header's stamp to the wall clock T seconds after publishing, and prints it on stdout) once a
subscriber is matched, then says ``published``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

MATCH_TIMEOUT_S = 20.0
SETTLE_S = 1.0
"""After a subscriber is matched, before the first message: discovery done both ways."""
TOPICS = {
    "/joint_states": ("sensor_msgs/msg/JointState", False, 10),
    "/c5g/target": ("sensor_msgs/msg/JointState", False, 10),
    "/robot_description": ("std_msgs/msg/String", True, 1),
    "/diagnostics": ("diagnostic_msgs/msg/DiagnosticArray", False, 10),
    "/teleop/packet": ("std_msgs/msg/Float64MultiArray", False, 10),
    "/operator/skeleton": ("visualization_msgs/msg/MarkerArray", False, 10),
}


def _class(type_name: str) -> Any:
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _qos(transient_local: bool, depth: int) -> Any:
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if transient_local
        else DurabilityPolicy.VOLATILE,
    )


def _fill(message: Any, fields: dict[str, Any]) -> Any:
    """A rclpy message from plain JSON (nested messages as objects, lists of them as lists)."""
    for key, value in fields.items():
        current = getattr(message, key)
        if isinstance(value, dict):
            _fill(current, value)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            # e.g. "sequence<trajectory_msgs/JointTrajectoryPoint>"
            spec = message.get_fields_and_field_types()[key]
            package, _, name = spec.split("<", 1)[1].rstrip(">").split(",")[0].partition("/")
            cls = _class(f"{package}/msg/{name}")
            setattr(message, key, [_fill(cls(), v) for v in value])
        else:
            setattr(message, key, value)
    return message


def _plain(value: Any) -> Any:
    """A rclpy message (or one of its fields) as plain JSON."""
    if hasattr(value, "get_fields_and_field_types"):
        return {name: _plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if isinstance(value, bytes):  # a byte field is one byte, as rosbags' decoder: its number
        return value[0] if len(value) == 1 else list(value)
    if isinstance(value, str):
        return value
    if hasattr(value, "tolist"):  # numpy arrays
        return value.tolist()
    if isinstance(value, list | tuple) or hasattr(value, "typecode"):  # lists, array.array
        return [_plain(v) for v in value]
    return value


def _listen(args: argparse.Namespace, node: Any) -> int:
    out = open(args.out, "w", encoding="utf-8")  # noqa: SIM115
    subscriptions = {}
    for topic, (type_name, latched, depth) in TOPICS.items():

        def on_message(message: Any, topic: str = topic) -> None:
            t_recv_ns = time.time_ns()
            record = {"topic": topic, "message": _plain(message), "t_recv_ns": t_recv_ns}
            out.write(json.dumps(record) + "\n")

        subscriptions[topic] = node.create_subscription(
            _class(type_name), topic, on_message, _qos(latched, depth)
        )
    import rclpy

    deadline = time.monotonic() + MATCH_TIMEOUT_S
    waiting = set(args.wait_for)
    while waiting and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
        waiting = {t for t in waiting if subscriptions[t].get_publisher_count() == 0}
    print("listening" if not waiting else f"no publisher of {sorted(waiting)}", file=sys.stderr)
    sys.stderr.flush()
    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    out.close()
    return 0


def _publish(args: argparse.Namespace, node: Any) -> int:
    import rclpy

    cls = _class(args.type)
    publisher = node.create_publisher(cls, args.topic, _qos(False, 10))
    deadline = time.monotonic() + args.match_timeout_s
    while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    matched = publisher.get_subscription_count() > 0
    # This side matching first does not mean the subscriber has matched this publisher yet:
    # what is published meanwhile arrives at once when it has (a burst, not at its times).
    settle_end = time.monotonic() + (SETTLE_S if matched else 0.0)
    while time.monotonic() < settle_end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print("matched" if matched else "no subscriber", file=sys.stderr, flush=True)
    if args.wait_line:
        sys.stdin.readline()
    with open(args.messages, encoding="utf-8") as file:
        items = json.load(file)
    for item in items:
        time.sleep(float(item.get("after_s", 0.0)))
        message = _fill(cls(), item["message"])
        if "stamp_after_s" in item:  # header.stamp: the wall clock then, said on stdout
            stamp_ns = time.time_ns() + round(float(item["stamp_after_s"]) * 1e9)
            message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 10**9)
            print(json.dumps({"stamp_ns": stamp_ns}), flush=True)
        publisher.publish(message)
    rclpy.spin_once(node, timeout_sec=0.2)
    print("published", file=sys.stderr, flush=True)
    time.sleep(args.linger_s)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="A ROS 2 node of the tests (rclpy).")
    parser.add_argument("role", choices=("listen", "publish"))
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--out", default=None)
    parser.add_argument("--wait-for", nargs="*", default=[])
    parser.add_argument("--topic", default=None)
    parser.add_argument("--type", default=None)
    parser.add_argument("--messages", default=None)
    parser.add_argument("--wait-line", action="store_true", help="publish after a stdin line")
    parser.add_argument("--linger-s", type=float, default=0.5)
    parser.add_argument("--name", default="test_peer")
    parser.add_argument("--match-timeout-s", type=float, default=MATCH_TIMEOUT_S)
    args = parser.parse_args(argv)
    import rclpy

    os.environ.pop("ROS_DOMAIN_ID", None)
    rclpy.init(domain_id=args.domain)
    node = rclpy.create_node(args.name)
    try:
        return _listen(args, node) if args.role == "listen" else _publish(args, node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
