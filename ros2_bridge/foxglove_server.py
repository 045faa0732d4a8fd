"""The read-only Foxglove WebSocket server (the `foxglove-sdk` package's, not a protocol of ours).

Every topic is a channel with its ROS 2 schema (encoding ``ros2msg``, the definition text) and
its messages in CDR (``cdr``), the same bytes that go to zenoh: Foxglove's 3D panel reads
tf2_msgs/TFMessage, visualization_msgs/MarkerArray and a std_msgs/String ``robot_description``
(the URDF, drawn from its primitives) natively, so no Foxglove-specific schema serves better.

Read-only: the server advertises no capability (no client publish, no services, no parameters),
so a Foxglove client can subscribe and nothing else. ``robot_description`` is latched: a client
that subscribes to it is sent the URDF (the WebSocket protocol has no latching of its own).
"""

from __future__ import annotations

import errno
import socket
import threading
from typing import Any

from foxglove.websocket import ServerListener

from ros2_bridge.errors import FoxgloveServerError
from ros2_wire.types import MessageType

__all__ = ["FoxgloveServer", "check_port_free"]

SERVER_NAME = "teleop-bridge"


def check_port_free(host: str, port: int) -> None:
    """FoxgloveServerError naming the reason when `host:port` cannot be listened on."""
    if port == 0:
        return
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError as exc:
            reason = "in use" if exc.errno == errno.EADDRINUSE else exc.strerror
            raise FoxgloveServerError(f"cannot serve Foxglove on {host}:{port}: {reason}") from exc


class _Listener(ServerListener):
    """Notes a subscription to a latched channel, for the bridge to resend its message."""

    def __init__(self, latched_topics: set[str]) -> None:
        self._latched = latched_topics
        self.resend = threading.Event()
        self.subscriptions = 0

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.subscriptions += 1
        if channel.topic in self._latched:
            self.resend.set()


class FoxgloveServer:
    """Channels by topic; `log(topic, cdr, ns)` sends a message to the subscribed clients."""

    def __init__(self, *, host: str, port: int) -> None:
        import foxglove

        check_port_free(host, port)
        self._context = foxglove.Context()
        self._channels: dict[str, Any] = {}
        self._latched: dict[str, bytes] = {}
        self._listener = _Listener(set())
        try:
            self._server = foxglove.start_server(
                name=SERVER_NAME,
                host=host,
                port=port,
                capabilities=[],
                server_listener=self._listener,
                context=self._context,
            )
        except Exception as exc:  # the SDK raises its own error types for bind failures
            raise FoxgloveServerError(f"cannot serve Foxglove on {host}:{port}: {exc}") from exc
        self.host = host
        self.port = int(self._server.port)

    def advertise(self, topic: str, mtype: MessageType, *, latched: bool = False) -> None:
        import foxglove

        schema = foxglove.Schema(
            name=mtype.name, encoding="ros2msg", data=mtype.definition.encode()
        )
        self._channels[topic] = foxglove.Channel(
            topic, schema=schema, message_encoding="cdr", context=self._context
        )
        if latched:
            self._listener._latched.add(topic)

    def log(self, topic: str, cdr: bytes, ns: int) -> None:
        self._channels[topic].log(cdr, log_time=ns)

    def latch(self, topic: str, cdr: bytes, ns: int) -> None:
        """Send `cdr` now and again whenever a client subscribes to `topic`."""
        self._latched[topic] = cdr
        self.log(topic, cdr, ns)

    def resend_latched(self, ns: int) -> None:
        """Called from the bridge's loop: the latched messages to new subscribers."""
        if self._listener.resend.is_set():
            self._listener.resend.clear()
            for topic, cdr in self._latched.items():
                self.log(topic, cdr, ns)

    @property
    def subscriptions(self) -> int:
        return self._listener.subscriptions

    def close(self) -> None:
        self._server.stop()
