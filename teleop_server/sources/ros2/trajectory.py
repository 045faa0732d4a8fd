"""A ``trajectory_msgs/JointTrajectory`` as the robot's joint targets, in time (sans-IO).

What ``joint_trajectory_controller`` and MoveIt send: joint names, and points of positions
reached at ``time_from_start`` after the header's stamp. `plan` checks one decoded message
against the robot's joint names and turns it into a `Trajectory`: each point's six positions in
the robot's joint order, with the monotonic time it is due. Playing it (a ``j`` packet per point
at its time, a new trajectory replacing the one in progress) is the source's business
(`teleop_server.sources.ros2.source`); this module reads no clock and does no I/O.

The rules, as the controller has them:

- the names must be exactly the robot's joints, in any order: an unknown name or a missing joint
  rejects the whole trajectory;
- every point has one position per name, finite; ``time_from_start`` never negative and
  increasing from point to point;
- a header stamp of zero starts the trajectory when it arrives; another stamp (the wall clock,
  as ROS stamps are) starts it then; a point already due when it arrives is due at once;
- velocities, accelerations and efforts are not used: the LPC interpolates between the targets
  it receives (its own profile, SPEC 2's ``j`` packet carries positions only);
- no points: the trajectory in progress stops where it is (an empty `Trajectory`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["Trajectory", "TrajectoryPoint", "TrajectoryRejected", "plan"]

NS_PER_S = 1_000_000_000


class TrajectoryRejected(ValueError):
    """A trajectory that is not played: `kind` names the rule it breaks (a counter's key)."""

    def __init__(self, kind: str, detail: str) -> None:
        super().__init__(detail)
        self.kind = kind


@dataclass(frozen=True, slots=True, kw_only=True)
class TrajectoryPoint:
    """Six joint positions (rad, the robot's order) due at `due_ns` (the monotonic clock)."""

    due_ns: int
    positions_rad: tuple[float, ...]


@dataclass(frozen=True, slots=True, kw_only=True)
class Trajectory:
    """The points of one trajectory, in time order; none: stop the one in progress."""

    points: tuple[TrajectoryPoint, ...]


def _duration_ns(duration: Any) -> int:
    return int(duration.sec) * NS_PER_S + int(duration.nanosec)


def plan(
    message: Any,
    joint_names: Sequence[str],
    *,
    received_mono_ns: int,
    received_wall_ns: int,
) -> Trajectory:
    """The `Trajectory` of a decoded JointTrajectory (fields as rosbags decodes them) for a robot
    of `joint_names`, received at these two clocks' times; TrajectoryRejected when a rule breaks."""
    names = [str(n) for n in message.joint_names]
    unknown = [n for n in names if n not in joint_names]
    missing = [n for n in joint_names if n not in names]
    if unknown or missing or len(set(names)) != len(names):
        parts = []
        if unknown:
            parts.append(f"unknown joints {unknown}")
        if missing:
            parts.append(f"missing joints {missing}")
        if len(set(names)) != len(names):
            parts.append(f"repeated joints {names}")
        raise TrajectoryRejected(
            "joint_names",
            f"a trajectory of {', '.join(parts)} (the robot's: {', '.join(joint_names)})",
        )
    order = [names.index(n) for n in joint_names]
    stamp_ns = _duration_ns(message.header.stamp)
    # A stamp in the past: the points' times still count from it; those already due are due at
    # once (below).
    start_ns = received_mono_ns + (stamp_ns - received_wall_ns) if stamp_ns else received_mono_ns
    points: list[TrajectoryPoint] = []
    previous_ns = -1
    for index, point in enumerate(message.points):
        positions = [float(v) for v in point.positions]
        if len(positions) != len(names):
            raise TrajectoryRejected(
                "bad_point",
                f"a trajectory whose point {index} has {len(positions)} positions "
                f"for {len(names)} joints",
            )
        if not all(math.isfinite(v) for v in positions):
            raise TrajectoryRejected(
                "non_finite", f"a trajectory whose point {index} is not finite: {positions}"
            )
        offset_ns = _duration_ns(point.time_from_start)
        if offset_ns < 0 or offset_ns <= previous_ns:
            raise TrajectoryRejected(
                "bad_times",
                f"a trajectory whose time_from_start does not increase at point {index} "
                f"({offset_ns / NS_PER_S:.6f} s)",
            )
        previous_ns = offset_ns
        points.append(
            TrajectoryPoint(
                due_ns=max(received_mono_ns, start_ns + offset_ns),
                positions_rad=tuple(positions[i] for i in order),
            )
        )
    return Trajectory(points=tuple(points))
