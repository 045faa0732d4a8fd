"""The LPC's state stream as ROS 2 messages, each encoded once into CDR for every transport.

One `StateTopics` per bridge. Message content comes from the MCAP exporter's builders
(`ros2_wire.messages`: ``joint_state_message``, ``tf_message``, ``skeleton_markers``), so a live
``/joint_states`` and an exported one are the same message:

- ``joint_states``: sensor_msgs/JointState, measured positions and the commanded velocities (the
  state stream carries no measured velocity), one per state message;
- ``c5g/target``: sensor_msgs/JointState, the applied target;
- ``tf``: tf2_msgs/TFMessage, every URDF link relative to its parent at the measured joints (a
  robot with a floating base, the NAO: its other joints in their posture and its base on the
  floor where the stream's floor pose puts it, `robot_body.body.LiveBody`);
- ``robot_description``: std_msgs/String, the URDF (transient local: latched);
- ``diagnostics``: diagnostic_msgs/DiagnosticArray, the link, modality (``NONE`` for a robot
  without the C5G's), override, misses;
- ``operator/skeleton``: visualization_msgs/MarkerArray of a skeleton frame (``--frames``).

Stamps: the tick's release time (the client's monotonic clock) mapped to the wall clock
(`ClockMap`).
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from protocol.state import StateMessage
from ros2_bridge.robots import RobotKit
from ros2_wire import types
from ros2_wire.rmw_zenoh import Durability, QosProfile

__all__ = ["TOPICS", "ClockMap", "StateTopics", "TopicSpec"]

CLOCK_SAME_HOST_WINDOW_NS = 1_000_000_000
"""A state message that arrives within 1 s after its release mapped through this machine's own
clocks comes from this machine: its monotonic clock is ours."""
DIAGNOSTIC_OK, DIAGNOSTIC_WARN, DIAGNOSTIC_ERROR = 0, 1, 2


@dataclass(frozen=True, slots=True, kw_only=True)
class TopicSpec:
    """One topic: its name (relative: resolved in the node's namespace), type and QoS."""

    name: str
    type_name: str
    qos: QosProfile


JOINT_STATES = TopicSpec(name="joint_states", type_name=types.JOINT_STATE, qos=QosProfile())
TARGET = TopicSpec(name="c5g/target", type_name=types.JOINT_STATE, qos=QosProfile())
TF = TopicSpec(name="tf", type_name=types.TF_MESSAGE, qos=QosProfile(depth=100))
ROBOT_DESCRIPTION = TopicSpec(
    name="robot_description",
    type_name=types.STRING,
    qos=QosProfile(durability=Durability.TRANSIENT_LOCAL, depth=1),
)
DIAGNOSTICS = TopicSpec(name="diagnostics", type_name=types.DIAGNOSTIC_ARRAY, qos=QosProfile())
SKELETON = TopicSpec(name="operator/skeleton", type_name=types.MARKER_ARRAY, qos=QosProfile())
TOPICS: tuple[TopicSpec, ...] = (JOINT_STATES, TARGET, TF, ROBOT_DESCRIPTION, DIAGNOSTICS)
"""The state's topics (``operator/skeleton`` only with a frame log)."""


class ClockMap:
    """The client's monotonic release time to the wall clock, in ns.

    On the client's own machine the offset is this machine's ``time_ns - monotonic_ns``, exact.
    A message from another machine (its monotonic clock is not ours) is mapped with the offset of
    its arrival instead: wall clock at the first arrival minus its release, kept from then on
    (so stamps keep the client's tick spacing exactly).
    """

    __slots__ = ("_offset_ns", "same_host")

    def __init__(self) -> None:
        self._offset_ns: int | None = None
        self.same_host = True

    def wall_ns(self, release_ns: int) -> int:
        offset = self._offset_ns
        if offset is None:
            arrival = time.time_ns()
            local = time.time_ns() - time.monotonic_ns()
            late = arrival - (release_ns + local)
            self.same_host = 0 <= late < CLOCK_SAME_HOST_WINDOW_NS
            offset = local if self.same_host else arrival - release_ns
            self._offset_ns = offset
        return release_ns + offset


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def heading_name(mirror: bool | None) -> str | None:
    """How the robot follows the operator, as the frame log says (None: not known yet)."""
    if mirror is None:
        return None
    return "mirror" if mirror else "same heading"


def diagnostic_array(
    ns: int, state: StateMessage, *, robot: RobotKit, client: str, heading: str | None = None
) -> dict[str, Any]:
    """One DiagnosticStatus of the LPC: level from the link and the fault, the state as values
    (and `heading`, how the robot follows the operator, when the frame log has said it)."""
    if state.faulted:
        level, message = DIAGNOSTIC_ERROR, "faulted: stopped and holding, needs a reset"
    elif not state.link_up:
        level, message = DIAGNOSTIC_WARN, "link to the server down"
    elif state.holding:
        level, message = DIAGNOSTIC_WARN, "holding (watchdog or lost link)"
    else:
        level, message = DIAGNOSTIC_OK, "following"
    values = {
        "modality": state.modality.name,
        "link": "up" if state.link_up else "down",
        "holding": str(state.holding).lower(),
        "faulted": str(state.faulted).lower(),
        "override_pct": f"{state.override_pct:g}",
        "deadline_misses": str(state.deadline_misses),
        "tick": str(state.tick),
        "applied_seq": str(state.seq),
        "state_stream": client,
    }
    if heading is not None:
        values["heading"] = heading
    return {
        "header": {"stamp": _stamp(ns), "frame_id": ""},
        "status": [
            {
                "level": level,
                "name": f"lpc: {robot.name}",
                "message": message,
                "hardware_id": robot.model,
                "values": [{"key": k, "value": v} for k, v in values.items()],
            }
        ],
    }


class StateTopics:
    """Encodes each state message's topics (CDR bytes, by topic spec)."""

    def __init__(self, robot: RobotKit, *, client: str) -> None:
        from robot_body.body import LiveBody
        from robot_body.links import RobotLinks

        self.robot = robot
        self.client = client
        self.clock = ClockMap()
        self._types = {spec.type_name: types.message_type(spec.type_name) for spec in TOPICS}
        self._types[SKELETON.type_name] = types.message_type(SKELETON.type_name)
        self._world = RobotLinks(robot.description)
        self._body = LiveBody(robot.description)

    def close(self) -> None:
        self._world.close()

    def message_type(self, spec: TopicSpec) -> types.MessageType:
        return self._types[spec.type_name]

    def robot_description(self) -> bytes:
        return self._types[types.STRING].encode({"data": self.robot.urdf})

    def state(self, state: StateMessage) -> Iterator[tuple[TopicSpec, bytes, int]]:
        """(topic, CDR, stamp ns) of joint_states, c5g/target and tf, each encoded when it is
        asked for: the caller sends joint_states before tf (the costly one) is computed."""
        from ros2_wire.messages import joint_state_message, tf_message

        ns = self.clock.wall_ns(state.release_ns)
        names = self.robot.joint_names
        joint_state = self._types[types.JOINT_STATE].encode
        message = joint_state_message(ns, state.measured_rad, state.velocity_rad_s, names)
        yield JOINT_STATES, joint_state(message), ns
        yield TARGET, joint_state(joint_state_message(ns, state.target_rad, (), names)), ns
        self._world.set_body(self._body.at(state))
        yield TF, self._types[types.TF_MESSAGE].encode(tf_message(ns, self._world)), ns

    def diagnostics(self, state: StateMessage, heading: str | None = None) -> bytes:
        ns = self.clock.wall_ns(state.release_ns)
        message = diagnostic_array(ns, state, robot=self.robot, client=self.client, heading=heading)
        return self._types[types.DIAGNOSTIC_ARRAY].encode(message)

    def skeleton(self, ns: int, points: Mapping[str, Sequence[float]], arm: str) -> bytes:
        from ros2_wire.messages import skeleton_markers

        frame = {k: (float(p[0]), float(p[1]), float(p[2])) for k, p in points.items()}
        return self._types[types.MARKER_ARRAY].encode(skeleton_markers(ns, frame, arm))
