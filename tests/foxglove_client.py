"""A Foxglove WebSocket protocol client for the tests (subprotocol ``foxglove.sdk.v1``, spoken
with the `websockets` package): server info, advertised channels, subscribe, binary messages.

Protocol: foxglove/ws-protocol ``docs/spec.md``: text frames are JSON with an ``op``; a binary
frame of opcode 0x01 is ``uint8 op, uint32 subscription id, uint64 log time ns, payload`` (LE).
"""

from __future__ import annotations

import json
import struct
import time
from dataclasses import dataclass, field
from typing import Any

from websockets.sync.client import ClientConnection, connect

SUBPROTOCOL = "foxglove.sdk.v1"
"""The SDK server's name for protocol v1 of foxglove/ws-protocol (it refuses other names)."""
MESSAGE_DATA = 0x01
_HEADER = struct.Struct("<BIQ")


@dataclass
class FoxgloveSession:
    connection: ClientConnection
    server_info: dict[str, Any] = field(default_factory=dict)
    channels: dict[str, dict[str, Any]] = field(default_factory=dict)
    subscriptions: dict[int, str] = field(default_factory=dict)
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)

    def _handle(self, frame: str | bytes) -> None:
        if isinstance(frame, bytes):
            op, sub_id, log_time = _HEADER.unpack_from(frame)
            if op == MESSAGE_DATA:
                topic = self.subscriptions[sub_id]
                self.messages.setdefault(topic, []).append((log_time, frame[_HEADER.size :]))
            return
        message = json.loads(frame)
        if message["op"] == "serverInfo":
            self.server_info = message
        elif message["op"] == "advertise":
            for channel in message["channels"]:
                self.channels[channel["topic"]] = channel

    def read(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            try:
                self._handle(self.connection.recv(timeout=left))
            except TimeoutError:
                return

    def wait_for_channels(self, topics: set[str], timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while not topics <= set(self.channels) and time.monotonic() < deadline:
            self.read(0.1)
        missing = topics - set(self.channels)
        assert not missing, f"not advertised: {missing}; advertised {set(self.channels)}"

    def subscribe(self, topics: list[str]) -> None:
        subscriptions = []
        for topic in topics:
            sub_id = len(self.subscriptions) + 1
            self.subscriptions[sub_id] = topic
            subscriptions.append({"id": sub_id, "channelId": self.channels[topic]["id"]})
        self.connection.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))

    def close(self) -> None:
        self.connection.close()


def open_session(url: str, timeout_s: float = 10.0) -> FoxgloveSession:
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            connection = connect(url, subprotocols=[SUBPROTOCOL], open_timeout=2.0)  # type: ignore[list-item]
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)
    session = FoxgloveSession(connection)
    return session
