"""The running bridge: the state stream in, ROS 2 topics out on zenoh, through rclpy and Foxglove.

A separate process, an ordinary observer of ``c5g-client --state-port`` (``stream_feed``'s
`StreamFeed`, the live view's reader): it never touches the client's 2 ms loop, and a client that
is not there or goes away is waited for and reconnected to, with one line each time.

One core, its transports chosen by the configuration (``--ros``): zenoh in rmw_zenoh's format
(`ros2_wire.session`), a real rclpy node on the user's middleware (`ros2_wire.rclpy_node`), or
both; Foxglove beside either. Each message is encoded once and the same CDR bytes go to every
transport.

Threads: the feed's thread encodes and publishes each state message as it arrives (one encoding,
the same CDR to every transport); the caller's thread (`run`) reports the link, publishes
the diagnostics at their rate, resends latched messages to new Foxglove subscribers and the
operator's skeleton from the frame log.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any, Protocol

from protocol.state import StateMessage, state_reader
from ros2_bridge.config import BridgeConfig
from ros2_bridge.foxglove_server import FoxgloveServer
from ros2_bridge.robots import robot_kit
from ros2_bridge.topics import (
    DIAGNOSTICS,
    ROBOT_DESCRIPTION,
    SKELETON,
    TOPICS,
    StateTopics,
    TopicSpec,
    heading_name,
)
from ros2_wire.errors import MessageUnavailable
from ros2_wire.rclpy_node import RclpyNode, RclpyPublisher
from ros2_wire.rmw_zenoh import QosProfile
from ros2_wire.session import RosNode, RosPublisher, ZenohSettings, open_node
from ros2_wire.types import FLOAT64_MULTI_ARRAY, message_type
from run_files.frame_tail import FrameLogTail
from stream_feed.address import parse_address
from stream_feed.feed import StreamFeed

__all__ = ["PACKET", "Bridge", "BridgeStats"]

PACKET = TopicSpec(name="teleop/packet", type_name=FLOAT64_MULTI_ARRAY, qos=QosProfile())
"""The server's packets: layout label the mode (``j``/``i``), the six values."""
POLL_S = 0.02
SKELETON_BURST = 64
"""At most this many skeleton frames published per poll (the frame log is written in bursts)."""


class TopicPublisher(Protocol):
    """What the core needs of a transport's publisher: CDR bytes in."""

    def publish(self, cdr: bytes) -> int: ...


class BridgeStats:
    """Counts, read by the caller's thread."""

    def __init__(self) -> None:
        self.states = 0
        self.packets = 0
        self.skeletons = 0
        self.diagnostics = 0


class Bridge:
    """Opens everything in `__init__` (errors are `BridgeError`s); `run()` until the deadline."""

    def __init__(self, config: BridgeConfig, *, say: Callable[[str], None]) -> None:
        self.config = config
        self._say = say
        self.stats = BridgeStats()
        self._latest: StateMessage | None = None
        self._lock = threading.Lock()
        self._closers: list[Callable[[], None]] = []
        self.notes: list[str] = []
        """What the start says beyond the topics (a topic one transport cannot carry)."""
        try:
            self._open(config)
        except BaseException:
            self.close()
            raise

    def _open(self, config: BridgeConfig) -> None:
        kit = robot_kit(config.robot)
        self.topics = StateTopics(kit, client=config.client)
        self._closers.append(self.topics.close)
        self.foxglove: FoxgloveServer | None = None
        if config.foxglove:
            self.foxglove = FoxgloveServer(host=config.foxglove_host, port=config.foxglove_port)
            self._closers.append(self.foxglove.close)
        self.zenoh_settings = ZenohSettings(
            connect=config.zenoh_connect,
            listen=config.zenoh_listen,
            config_file=config.zenoh_config,
        )
        self.node: RosNode | None = None
        self.ros_node: RclpyNode | None = None
        if config.uses_zenoh:
            self.node = open_node(self.zenoh_settings, config.node)
            self._closers.append(self.node.close)
        if config.uses_rclpy:
            self.ros_node = RclpyNode(config.node)
            self._closers.append(self.ros_node.close)
        specs = list(TOPICS)
        if config.frames is not None:
            specs.append(SKELETON)
        if config.server is not None:
            specs.append(PACKET)
        self.publishers: dict[TopicSpec, RosPublisher] = {}
        """zenoh's publishers."""
        self.rclpy_publishers: dict[TopicSpec, RclpyPublisher] = {}
        self._outputs: dict[TopicSpec, tuple[TopicPublisher, ...]] = {}
        self.topic_names: dict[TopicSpec, str] = {}
        for spec in specs:
            mtype = message_type(spec.type_name)
            topic = config.node.resolve(spec.name)
            outputs: list[TopicPublisher] = []
            if self.node is not None:
                self.publishers[spec] = self.node.publisher(spec.name, mtype, spec.qos)
                outputs.append(self.publishers[spec])
            if self.ros_node is not None:
                try:
                    publisher = self.ros_node.publisher(spec.name, spec.type_name, spec.qos)
                except MessageUnavailable as exc:
                    self.notes.append(
                        f"not through rclpy: {config.node.resolve(spec.name)} ({exc})"
                    )
                else:
                    self.rclpy_publishers[spec] = publisher
                    outputs.append(publisher)
            self.topic_names[spec] = topic
            self._outputs[spec] = tuple(outputs)
            if self.foxglove is not None:
                latched = spec == ROBOT_DESCRIPTION
                self.foxglove.advertise(topic, mtype, latched=latched)
        self.state_feed: StreamFeed[Any, StateMessage] = StreamFeed(
            parse_address(config.client, "--client"),
            state_reader,
            lambda r: r.next_message(),
            lambda r: r.broken,
            name="state-feed",
            on_message=self._on_state,
        )
        self._closers.append(self.state_feed.close)
        self.packet_feed: StreamFeed[Any, Any] | None = None
        if config.server is not None:
            from protocol import PacketStream

            self.packet_feed = StreamFeed(
                parse_address(config.server, "--server"),
                PacketStream,
                _newest_packet,
                lambda s: s.framing_lost,
                name="packet-feed",
                on_message=self._on_packet,
            )
            self._closers.append(self.packet_feed.close)
        self.frames: FrameLogTail | None = None
        if config.frames is not None:
            self.frames = FrameLogTail(config.frames)
            self._closers.append(self.frames.close)

    # --- the feeds' threads ---------------------------------------------------------------

    def _publish(self, spec: TopicSpec, cdr: bytes, ns: int) -> None:
        for publisher in self._outputs[spec]:
            publisher.publish(cdr)
        if self.foxglove is not None:
            self.foxglove.log(self.topic_names[spec], cdr, ns)

    def _on_state(self, state: StateMessage) -> None:
        for spec, cdr, ns in self.topics.state(state):
            self._publish(spec, cdr, ns)
        with self._lock:
            self._latest = state
            self.stats.states += 1

    def _on_packet(self, packet: Any) -> None:
        message = {
            "layout": {
                "dim": [{"label": str(packet.mode.value), "size": 6, "stride": 6}],
                "data_offset": 0,
            },
            "data": [float(v) for v in packet.values],
        }
        self._publish(PACKET, message_type(FLOAT64_MULTI_ARRAY).encode(message), time.time_ns())
        self.stats.packets += 1

    # --- the caller's thread --------------------------------------------------------------

    def run(self, duration_s: float | None, stop: threading.Event) -> None:
        """Publish until `duration_s` has passed or `stop` is set."""
        description = self.topics.robot_description()
        self._publish(ROBOT_DESCRIPTION, description, time.time_ns())
        if self.foxglove is not None:
            self.foxglove.latch(self.topic_names[ROBOT_DESCRIPTION], description, time.time_ns())
        self.state_feed.start()
        if self.packet_feed is not None:
            self.packet_feed.start()
        if self.frames is not None:
            self.frames.start()
        deadline = None if duration_s is None else time.monotonic() + duration_s
        period_s = 1.0 / self.config.diagnostics_rate_hz
        next_diagnostics = time.monotonic() + period_s
        link = _LinkReporter(self.config.client, self._say)
        skeleton_seq: int | None = None
        heading: str | None = None
        while not stop.is_set() and (deadline is None or time.monotonic() < deadline):
            stop.wait(POLL_S)
            link.report(self.state_feed.stats())
            if self.foxglove is not None:
                self.foxglove.resend_latched(time.time_ns())
            now = time.monotonic()
            with self._lock:
                latest = self._latest
            if now >= next_diagnostics:
                next_diagnostics += period_s * max(1, int((now - next_diagnostics) / period_s) + 1)
                if latest is not None:
                    cdr = self.topics.diagnostics(latest, heading)
                    self._publish(DIAGNOSTICS, cdr, self.topics.clock.wall_ns(latest.release_ns))
                    self.stats.diagnostics += 1
            if self.frames is not None:
                skeleton_seq = self._skeleton(self.frames, skeleton_seq)
                said = heading_name(self.frames.mirror)
                if said is not None and said != heading:
                    heading = said
                    self._say(f"the robot follows the operator: {heading} (the frame log)")

    def _skeleton(self, frames: FrameLogTail, published_seq: int | None) -> int | None:
        """Every frame the log has shown since the last one published, in order."""
        newest = frames.skeleton()
        seq = frames.newest_seq
        if newest is None or seq == published_seq:
            return published_seq
        first = seq if published_seq is None else published_seq + 1
        for s in range(max(first, seq - SKELETON_BURST + 1), seq + 1):
            points = frames.skeleton(s)
            if points is not None:
                ns = time.time_ns()
                self._publish(SKELETON, self.topics.skeleton(ns, points, self.config.arm), ns)
                self.stats.skeletons += 1
        return seq

    def close(self) -> None:
        for closer in reversed(self._closers):
            try:
                closer()
            except Exception:  # closing is best effort: the rest must still close
                continue
        self._closers.clear()


def _newest_packet(stream: Any) -> Any:
    packet = stream.take()
    if packet is not None:
        stream.mark_applied()
    return packet


class _LinkReporter:
    """One line per change of the state stream's link: waiting, connected, lost."""

    def __init__(self, address: str, say: Callable[[str], None]) -> None:
        self._address = address
        self._say = say
        self._connects = 0
        self._connected = False
        self._waiting_said = False

    def report(self, stats: Any) -> None:
        if stats.connects > self._connects or (stats.connected and not self._connected):
            self._connects = stats.connects
            self._connected = True
            again = " again" if stats.connects > 1 else ""
            self._say(f"state stream {self._address}: connected{again}")
        elif self._connected and not stats.connected:
            self._connected = False
            reason = stats.last_error or "closed"
            self._say(f"state stream {self._address}: lost ({reason}); reconnecting")
        elif not self._connected and not self._waiting_said and stats.last_error:
            self._waiting_said = True
            self._say(
                f"state stream {self._address}: not there ({stats.last_error}); "
                "waiting for the client"
            )
