"""ROS 2 as a live source: ``teleop-server --source ros2:TOPIC`` over zenoh (rmw_zenoh's format).

Two kinds of topic, told apart by the topic's last name:

- joint commands (any topic, e.g. ``/position_controller/commands``, as the C5G Open ROS 2
  driver's position controller takes them): std_msgs/Float64MultiArray, six joint positions in
  radians. Each message becomes one ``j`` packet as it is, unfiltered, no retargeting. A message
  with other than six values, with a non-finite value, or that is no Float64MultiArray is
  counted by kind, logged once per kind, and never sent;
- ``.../skeleton`` (e.g. ``/operator/skeleton``): visualization_msgs/MarkerArray as
  ``teleop-bridge`` publishes it (the convention of `ros2_wire.markers`): the joints marker
  names its points in its ``text``; the points are robot-aligned and lifted, turned back into
  a SPEC 3 frame (camera optical frame) that goes through retargeting and the filter like any
  tracker's.

Who may command: the subscription is of exactly one key, ``<domain>/<topic>/<type>/<hash>``
(no wildcard: another topic, type or domain never matches), and a sample without rmw_zenoh's
attachment is dropped; the zenoh session listens on loopback unless told otherwise, and
``--zenoh-config`` brings zenoh's TLS and access control.
"""

from __future__ import annotations

import asyncio
import logging
import math
import time
from collections import Counter
from typing import Any

import numpy as np

from protocol import Mode
from teleop_server.errors import SourceError
from teleop_server.skeleton import SkeletonFrame

__all__ = ["ROS2_PREFIX", "Item", "Ros2Source", "is_ros2_spec"]

logger = logging.getLogger(__name__)

ROS2_PREFIX = "ros2:"
JOINT_COUNT = 6
QUEUE_ITEMS = 1024
"""Items waiting for the producer; beyond, the oldest is dropped (only the newest matters)."""
Item = SkeletonFrame | tuple[Mode, tuple[float, ...]]


def is_ros2_spec(spec: str) -> bool:
    return spec.startswith(ROS2_PREFIX)


def _topic(spec: str) -> str:
    topic = spec[len(ROS2_PREFIX) :]
    if not topic.startswith("/") or topic.endswith("/") or "//" in topic or " " in topic:
        raise SourceError(
            f"{spec!r}: expected ros2:/absolute/topic, e.g. ros2:/position_controller/commands"
        )
    return topic


class Ros2Source:
    """A live source: `start(loop)` opens the session and returns the queue of items (a packet
    for a joint command, a frame for a skeleton) that zenoh's callbacks fill."""

    def __init__(
        self,
        spec: str,
        *,
        domain_id: int,
        connect: tuple[str, ...] = (),
        listen: tuple[str, ...] = (),
        config_file: Any = None,
    ) -> None:
        from ros2_wire.rmw_zenoh import NodeName
        from ros2_wire.session import ZenohSettings

        self.topic = _topic(spec)
        self.name = spec
        self.skeleton = self.topic.rsplit("/", 1)[-1] == "skeleton"
        self._settings = ZenohSettings(connect=connect, listen=listen, config_file=config_file)
        try:
            self._node_name = NodeName(domain_id=domain_id, namespace="/", name="teleop_server")
        except ValueError as exc:
            raise SourceError(str(exc)) from exc
        self.received = 0
        self.rejected: Counter[str] = Counter()
        self._node: Any = None
        self._subscription: Any = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._queue: asyncio.Queue[Item] | None = None

    def open(self) -> None:
        """Open the zenoh session (at start, before the server listens); SourceError when it
        cannot (an endpoint that does not answer, an address in use, a bad file)."""
        from ros2_wire.errors import ZenohSessionError
        from ros2_wire.session import open_node

        if self._node is not None:
            return
        try:
            self._node = open_node(self._settings, self._node_name)
        except ZenohSessionError as exc:
            raise SourceError(_one_line(str(exc))) from exc

    def start(self, loop: asyncio.AbstractEventLoop) -> asyncio.Queue[Item]:
        """Subscribe (opening the session if `open` was not called); items go to the queue."""
        from ros2_wire.rmw_zenoh import QosProfile
        from ros2_wire.types import FLOAT64_MULTI_ARRAY, MARKER_ARRAY, message_type

        self.open()
        self._loop = loop
        self._queue = asyncio.Queue(QUEUE_ITEMS)
        mtype = message_type(MARKER_ARRAY if self.skeleton else FLOAT64_MULTI_ARRAY)
        self._subscription = self._node.subscription(
            self.topic, mtype, QosProfile(), self._on_message
        )
        logger.info(
            "ros2 source: %s (%s) on key %s, zenoh %s",
            self.topic,
            mtype.name,
            self._subscription.key,
            self._settings.describe(),
        )
        return self._queue

    @property
    def key(self) -> str:
        return str(self._subscription.key) if self._subscription is not None else ""

    def _on_message(self, cdr: bytes, attachment: Any) -> None:
        """zenoh's thread: decode, check, hand to the event loop."""
        self.received += 1
        item = self._skeleton(cdr) if self.skeleton else self._command(cdr)
        if item is not None and self._loop is not None:
            self._loop.call_soon_threadsafe(self._offer, item)

    def _offer(self, item: Item) -> None:
        queue = self._queue
        assert queue is not None
        if queue.full():
            queue.get_nowait()
        queue.put_nowait(item)

    def _reject(self, kind: str, detail: str) -> None:
        self.rejected[kind] += 1
        if self.rejected[kind] == 1:
            logger.warning(
                "ros2 source %s: %s: not sent (further ones counted, not logged)",
                self.topic,
                detail,
            )

    def _command(self, cdr: bytes) -> Item | None:
        from ros2_wire.errors import MessageTypeError
        from ros2_wire.types import FLOAT64_MULTI_ARRAY, decode

        try:
            values = [float(v) for v in decode(FLOAT64_MULTI_ARRAY, cdr).data]
        except MessageTypeError as exc:
            self._reject("undecodable", f"a message that is no Float64MultiArray ({exc})")
            return None
        if len(values) != JOINT_COUNT:
            self._reject("wrong_length", f"a message of {len(values)} values, not {JOINT_COUNT}")
            return None
        if not all(math.isfinite(v) for v in values):
            self._reject("non_finite", f"a non-finite joint position {values}")
            return None
        return (Mode.JOINTS, tuple(values))

    def _skeleton(self, cdr: bytes) -> Item | None:
        from ros2_wire.errors import MessageTypeError
        from ros2_wire.markers import SKELETON_POINTS_MARKER, camera_point
        from ros2_wire.types import MARKER_ARRAY, decode
        from teleop_server.skeleton import SkeletonError

        try:
            markers = decode(MARKER_ARRAY, cdr).markers
        except MessageTypeError as exc:
            self._reject("undecodable", f"a message that is no MarkerArray ({exc})")
            return None
        marker = next((m for m in markers if m.id == SKELETON_POINTS_MARKER), None)
        names = marker.text.split(",") if marker is not None and marker.text else []
        if marker is None or len(names) != len(marker.points):
            self._reject("no_points", "a MarkerArray without the named points marker")
            return None
        joints = {}
        for name, p in zip(names, marker.points, strict=True):
            joints[name] = np.array(camera_point(p.x, p.y, p.z))
        try:
            return SkeletonFrame(t_s=time.monotonic(), joints=joints)
        except SkeletonError as exc:
            self._reject("bad_frame", f"a skeleton that is no SPEC 3 frame ({exc})")
            return None

    def summary(self) -> str:
        rejected = ", ".join(f"{n} {k}" for k, n in sorted(self.rejected.items())) or "none"
        return f"{self.received} messages received, rejected: {rejected}"

    def close(self) -> None:
        if self._node is not None:
            self._node.close()
            self._node = None


def _one_line(text: str) -> str:
    import re

    return " ".join(re.sub(r" at /\S+\.rs:\d+\.?", "", text).split())
