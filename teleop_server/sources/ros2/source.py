"""ROS 2 as a live source: ``teleop-server --source ros2:TOPIC``, over zenoh (rmw_zenoh's format)
or, with ``--ros rclpy``, through a real rclpy node on the user's middleware (Fast DDS by default).

Three kinds of topic, told apart by the topic's last name:

- joint commands (any topic, e.g. ``/position_controller/commands``, as the C5G Open ROS 2
  driver's position controller takes them): std_msgs/Float64MultiArray, six joint positions in
  radians. Each message becomes one ``j`` packet as it is, unfiltered, no retargeting. A message
  with other than six values, with a non-finite value, or that is no Float64MultiArray is
  counted by kind, logged once per kind, and never sent;
- ``.../joint_trajectory`` (e.g. ``/joint_trajectory_controller/joint_trajectory``, the topic
  ``joint_trajectory_controller`` listens on): trajectory_msgs/JointTrajectory, each point a
  ``j`` packet at its ``time_from_start`` (`teleop_server.sources.ros2.trajectory`: the joint names
  matched to the robot's, a trajectory with unknown or missing joints rejected with one line);
  a new trajectory replaces the one in progress, as the controller does;
- ``.../skeleton`` (e.g. ``/operator/skeleton``): visualization_msgs/MarkerArray as
  ``teleop-bridge`` publishes it (the convention of `ros2_wire.markers`): the joints marker
  names its points in its ``text``; the points are robot-aligned and lifted, turned back into
  a SPEC 3 frame (camera optical frame) that goes through retargeting and the filter like any
  tracker's.

Who may command. On zenoh: the subscription is of exactly one key,
``<domain>/<topic>/<type>/<hash>`` (no wildcard: another topic, type or domain never matches),
and a sample without rmw_zenoh's attachment is dropped; the zenoh session listens on loopback
unless told otherwise, and ``--zenoh-config`` brings zenoh's TLS and access control. Through
rclpy: the node is in its domain alone (``--ros-domain-id``) and discovers only this machine's
nodes (``--ros-discovery-range localhost``, ROS_AUTOMATIC_DISCOVERY_RANGE) unless told
otherwise; SROS2's ``ROS_SECURITY_*`` pass through to rcl as the environment has them.
"""

from __future__ import annotations

import asyncio
import logging
import math
import time
from collections import Counter
from collections.abc import AsyncGenerator
from typing import Any, Literal

import numpy as np

from protocol import VALUE_COUNT, Mode
from teleop_server.errors import Ros2Error
from teleop_server.skeleton import SkeletonFrame
from teleop_server.sources.ros2.trajectory import Trajectory, TrajectoryRejected, plan
from teleop_server.sources.spec import ROS2_PREFIX, CommandKind, SourceSpec, command_kind

__all__ = ["ROS2_PREFIX", "Item", "Ros2Source", "Transport", "command_kind"]

logger = logging.getLogger(__name__)

QUEUE_ITEMS = 1024
"""Items waiting for the producer; beyond, the oldest is dropped (only the newest matters)."""
Item = SkeletonFrame | tuple[Mode, tuple[float, ...]]
Transport = Literal["zenoh", "rclpy"]
TYPES: dict[CommandKind, str] = {
    "commands": "std_msgs/msg/Float64MultiArray",
    "trajectory": "trajectory_msgs/msg/JointTrajectory",
    "skeleton": "visualization_msgs/msg/MarkerArray",
}
NODE_NAME = "teleop_server"


class _End:
    """The queue's last item: the source was stopped."""


_END = _End()


class Ros2Source:
    """A live source: ``async for item in source`` subscribes (opening the node if `open` was not
    called) and yields the items the transport's callbacks queue (a packet for a joint command or
    a trajectory's point when due, a frame for a skeleton) until `stop` or `close`; the iteration
    ends with the summary logged and the source closed."""

    def __init__(
        self,
        spec: SourceSpec,
        *,
        domain_id: int,
        transport: Transport = "zenoh",
        discovery_range: str | None = "localhost",
        connect: tuple[str, ...] = (),
        listen: tuple[str, ...] = (),
        config_file: Any = None,
    ) -> None:
        from ros2_wire.rmw_zenoh import NodeName
        from ros2_wire.session import ZenohSettings

        if spec.command_kind is None:
            raise Ros2Error(f"{spec}: not a ROS 2 topic (expected {ROS2_PREFIX}/absolute/topic)")
        self.topic = spec.topic
        self.name = str(spec)
        self.kind: CommandKind = spec.command_kind
        self.skeleton = self.kind == "skeleton"
        self.type_name = TYPES[self.kind]
        self.transport = transport
        self.discovery_range = discovery_range
        self._settings = ZenohSettings(connect=connect, listen=listen, config_file=config_file)
        try:
            self._node_name = NodeName(domain_id=domain_id, namespace="/", name=NODE_NAME)
        except ValueError as exc:
            raise Ros2Error(str(exc)) from exc
        self.received = 0
        self.trajectories = 0
        self.replaced = 0
        self.rejected: Counter[str] = Counter()
        self._joint_names: tuple[str, ...] = ()
        self._node: Any = None
        self._subscription: Any = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._queue: asyncio.Queue[Item | _End] | None = None
        self._player: asyncio.Task[None] | None = None

    def open(self) -> None:
        """Open the zenoh session or the rclpy node (at start, before the server listens);
        Ros2Error when it cannot (an endpoint that does not answer, an address in use, a bad
        file; rclpy not importable, an unknown RMW_IMPLEMENTATION, rcl refusing the node)."""
        from ros2_wire.errors import RclpyError, ZenohSessionError

        if self._node is not None:
            return
        try:
            if self.transport == "rclpy":
                from ros2_wire.rclpy_node import RclpyNode

                self._node = RclpyNode(self._node_name, discovery_range=self._range())
            else:
                from ros2_wire.session import open_node

                self._node = open_node(self._settings, self._node_name)
        except (ZenohSessionError, RclpyError) as exc:
            raise Ros2Error(_one_line(str(exc))) from exc

    def _range(self) -> Any:
        from ros2_wire.rclpy_node import DISCOVERY_RANGES

        value = self.discovery_range
        if value is not None and value not in DISCOVERY_RANGES:
            raise Ros2Error(f"discovery range {value!r}: one of {', '.join(DISCOVERY_RANGES)}")
        return value

    async def __aiter__(self) -> AsyncGenerator[Item, None]:
        """The items as they arrive, until `stop` or `close`; then the summary is logged and the
        source closed (also when the consumer stops iterating)."""
        queue = self._start(asyncio.get_running_loop())
        try:
            while not isinstance(item := await queue.get(), _End):
                yield item
        finally:
            logger.info("%s: %s", self.name, self.summary())
            self.close()

    def stop(self) -> None:
        """End the iteration after the items already queued (from the event loop's thread)."""
        if self._queue is not None:
            self._offer(_END)

    def _start(self, loop: asyncio.AbstractEventLoop) -> asyncio.Queue[Item | _End]:
        """Subscribe (opening the node if `open` was not called); items go to the queue."""
        from ros2_wire.rmw_zenoh import QosProfile
        from ros2_wire.types import message_type

        if self.kind == "trajectory":
            from comau_description.profile import load_profile

            self._joint_names = tuple(load_profile().joint_names)
        self.open()
        self._loop = loop
        self._queue = asyncio.Queue(QUEUE_ITEMS)
        if self.transport == "rclpy":
            from ros2_wire.errors import RclpyError

            try:
                self._subscription = self._node.subscription(
                    self.topic, self.type_name, QosProfile(), self._on_cdr
                )
            except RclpyError as exc:
                raise Ros2Error(_one_line(str(exc))) from exc
            where = (
                f"through rclpy ({self._node.middleware}, domain {self._node_name.domain_id}, "
                f"discovery range {self.discovery_range or 'as the environment says'})"
            )
        else:
            mtype = message_type(self.type_name)
            self._subscription = self._node.subscription(
                self.topic, mtype, QosProfile(), lambda cdr, _attachment: self._on_cdr(cdr)
            )
            where = f"on key {self._subscription.key}, zenoh {self._settings.describe()}"
        logger.info("ros2 source: %s (%s) %s", self.topic, self.type_name, where)
        return self._queue

    @property
    def key(self) -> str:
        """The zenoh key subscribed to (empty through rclpy or before `start`)."""
        return str(getattr(self._subscription, "key", "")) if self._subscription else ""

    def _on_cdr(self, cdr: bytes) -> None:
        """The transport's thread: decode, check, hand to the event loop."""
        self.received += 1
        if self.kind == "trajectory":
            trajectory = self._trajectory(cdr)
            if trajectory is not None and self._loop is not None:
                self._loop.call_soon_threadsafe(self._play, trajectory)
            return
        item = self._skeleton(cdr) if self.skeleton else self._command(cdr)
        if item is not None and self._loop is not None:
            self._loop.call_soon_threadsafe(self._offer, item)

    def _play(self, trajectory: Trajectory) -> None:
        """The event loop: the new trajectory replaces the one in progress."""
        self.trajectories += 1
        if self._player is not None and not self._player.done():
            self._player.cancel()
            self.replaced += 1
        self._player = None
        if trajectory.points and self._loop is not None:
            self._player = self._loop.create_task(self._run(trajectory))

    async def _run(self, trajectory: Trajectory) -> None:
        """Each point's packet when it is due (never before: the wake-up is checked)."""
        for point in trajectory.points:
            while (remaining_ns := point.due_ns - time.monotonic_ns()) > 0:
                await asyncio.sleep(remaining_ns / 1e9)
            self._offer((Mode.JOINTS, point.positions_rad))

    def _offer(self, item: Item | _End) -> None:
        queue = self._queue
        if queue is None:  # not started: nothing would take the item
            return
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
        if len(values) != VALUE_COUNT:
            self._reject("wrong_length", f"a message of {len(values)} values, not {VALUE_COUNT}")
            return None
        if not all(math.isfinite(v) for v in values):
            self._reject("non_finite", f"a non-finite joint position {values}")
            return None
        return (Mode.JOINTS, tuple(values))

    def _trajectory(self, cdr: bytes) -> Trajectory | None:
        from ros2_wire.errors import MessageTypeError
        from ros2_wire.types import decode

        received_mono_ns, received_wall_ns = time.monotonic_ns(), time.time_ns()
        try:
            message = decode(self.type_name, cdr)
        except MessageTypeError as exc:
            self._reject("undecodable", f"a message that is no JointTrajectory ({exc})")
            return None
        try:
            return plan(
                message,
                self._joint_names,
                received_mono_ns=received_mono_ns,
                received_wall_ns=received_wall_ns,
            )
        except TrajectoryRejected as exc:
            self._reject(exc.kind, str(exc))
            return None

    def _skeleton(self, cdr: bytes) -> Item | None:
        from ros2_wire.errors import MessageTypeError
        from ros2_wire.markers import SKELETON_POINTS_MARKER, camera_point
        from ros2_wire.types import MARKER_ARRAY, decode
        from teleop_server.errors import SkeletonError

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
        played = (
            f" ({self.trajectories} trajectories, {self.replaced} replaced in progress)"
            if self.kind == "trajectory"
            else ""
        )
        return f"{self.received} messages received{played}, rejected: {rejected}"

    def close(self) -> None:
        """Release the node or session; an iteration in progress ends (idempotent)."""
        self.stop()
        if self._player is not None:
            self._player.cancel()
            self._player = None
        if self._node is not None:
            self._node.close()
            self._node = None


def _one_line(text: str) -> str:
    import re

    return " ".join(re.sub(r" at /\S+\.rs:\d+\.?", "", text).split())
