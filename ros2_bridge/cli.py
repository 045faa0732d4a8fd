"""`teleop-bridge`: the LPC's state stream as ROS 2 topics, on zenoh and in Foxglove.

    teleop-bridge --client HOST:PORT [--server HOST:PORT] [--frames FILE] [--namespace /robot1]
                  [--ros zenoh|rclpy|both|auto]
                  [--zenoh-connect ENDPOINT | --zenoh-listen ENDPOINT] [--zenoh-config FILE]
                  [--ros-domain-id N] [--foxglove-port N | --no-foxglove]

Exit codes: 0 stopped (SIGINT, SIGTERM or ``--duration``); 2 it cannot start: a bad flag, a zenoh
endpoint that cannot be reached, a port or address in use, a bad zenoh configuration, rclpy
not importable (``--ros rclpy``), an unknown ``RMW_IMPLEMENTATION``. Errors are
one line on stderr, never a traceback. A state stream that is not there, or goes away, is not an
error: the bridge says so and waits for it.
"""

from __future__ import annotations

import re
import sys
import threading
from collections.abc import Sequence

from ros2_bridge.config import BridgeConfig
from ros2_bridge.errors import BridgeError
from ros2_wire.errors import Ros2WireError
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine
from teleop_cli.signals import interrupt_on_signals, signal_name

PROG = "teleop-bridge"
EXIT_OK = 0

COMMAND_LINE = ModelCommandLine(
    BridgeConfig,
    prog=PROG,
    description="Publish the emulated LPC's state stream as ROS 2 topics: on zenoh in "
    "rmw_zenoh's wire format (ROS 2 Lyrical, rmw_zenoh_cpp 0.10.5), so ROS 2 nodes see "
    "/joint_states, /tf, /robot_description, /c5g/target and /diagnostics without a ROS "
    "installation here; or (--ros rclpy) as a real ROS 2 node on the default middleware; "
    "and on Foxglove's WebSocket protocol. Every flag is a key of the --config file.",
)

_RUST_LOCATION = re.compile(r" at /\S+\.rs:\d+\.?")


def say(text: str) -> None:
    print(f"{PROG}: {text}", file=sys.stderr, flush=True)


def one_line(text: str) -> str:
    """zenoh's messages name the Rust source line: not for the user."""
    return " ".join(_RUST_LOCATION.sub("", text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run `teleop-bridge`; returns the exit code."""
    try:
        with interrupt_on_signals():
            parsed = COMMAND_LINE.parse(list(sys.argv[1:] if argv is None else argv))
            if parsed.print_config:
                sys.stdout.write(COMMAND_LINE.as_toml(parsed.config))
                return EXIT_OK
            return _run(parsed.config)
    except UsageError as exc:
        print(f"{PROG}: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except (BridgeError, Ros2WireError) as exc:
        print(f"{PROG}: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        say(f"stopped by {signal_name(exc)}")
        return EXIT_OK
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else EXIT_OK


def _run(config: BridgeConfig) -> int:
    from ros2_bridge.bridge import Bridge

    bridge = Bridge(config, say=say)
    stop = threading.Event()
    try:
        name = config.node.resolve(config.node_name)
        if config.ros == "auto":
            say(f"--ros auto: {config.transport}")
        if bridge.node is not None:
            topics = ", ".join(p.topic for p in bridge.publishers.values())
            say(
                f"node {name} in domain {config.ros_domain_id} on zenoh "
                f"({bridge.zenoh_settings.describe()}, zid {bridge.node.zid}): {topics}"
            )
        if bridge.ros_node is not None:
            topics = ", ".join(p.topic for p in bridge.rclpy_publishers.values())
            say(
                f"node {name} in domain {config.ros_domain_id} through rclpy "
                f"({bridge.ros_node.middleware}): {topics}"
            )
        for note in bridge.notes:
            say(note)
        if bridge.foxglove is not None:
            say(f"Foxglove: ws://{bridge.foxglove.host}:{bridge.foxglove.port}")
        try:
            bridge.run(config.duration_s, stop)
        except KeyboardInterrupt as exc:
            say(f"stopped by {signal_name(exc)}")
        stats, feed = bridge.stats, bridge.state_feed.stats()
        say(
            f"{stats.states} state messages bridged ({feed.connects} connects, "
            f"{feed.errors} bad messages), {stats.diagnostics} diagnostics, "
            f"{stats.packets} packets, {stats.skeletons} skeletons"
        )
    finally:
        stop.set()
        bridge.close()
    return EXIT_OK
