"""What the robot's limits cost: the arm error of the nearest path within them.

The mapping's values (unfiltered) follow the operator exactly outside the singular bands
(`measurement.analysis.arm_error`); a robot cannot, where they move faster or accelerate harder than
its joints. Here each of joints 1-5 of the values, clamped to the joint's position limits, is
replaced by the path within the joint's speed and acceleration limits (ROBOT.md) with the least
RMS distance to it from `start_s` on, the whole target known in advance and no delay
(`measurement.analysis.followable`); the arm error of those paths against the operator is the
figure.

It is the arm error of one followable path: the nearest in joint space, joint by joint. A path
chosen for the arm error itself (trading one joint against another) could do a little better, so
this is an estimate of the least error from above, not a proof of it; the robot's own RMS
divided by it says how much more the chain loses than the limits force (1.0: nothing more).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from comau_description.profile import RobotProfile, load_profile
from measurement.analysis.arm_error import ErrorFigures, hand_error_deg, reach_error_deg
from measurement.analysis.followable import followable_path_deg

__all__ = ["ArmBound", "arm_bound"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class ArmBound:
    """The followable path's arm error from `start_s` on, and the path (radians)."""

    reach: ErrorFigures | None
    hand: ErrorFigures | None
    path_rad: FloatArray


def arm_bound(
    values_rad: npt.ArrayLike,
    t_s: npt.ArrayLike,
    reach: npt.ArrayLike,
    hand: npt.ArrayLike,
    *,
    start_s: float,
    mirror: bool = False,
    profile: RobotProfile | None = None,
) -> ArmBound:
    """`ArmBound` of the mapping's values at times `t_s` against the operator's `v` and `h`."""
    robot = profile or load_profile()
    q = np.clip(
        np.asarray(values_rad, dtype=np.float64), robot.position_min_rad, robot.position_max_rad
    )
    times = np.asarray(t_s, dtype=np.float64)
    velocity = np.degrees(robot.max_velocity_rad_s)
    acceleration = np.degrees(robot.max_acceleration_rad_s2)
    path = q.copy()
    for joint in range(5):
        degrees = followable_path_deg(
            np.degrees(q[:, joint]), times, float(acceleration[joint]), start_s,
            float(velocity[joint]),
        )  # fmt: skip
        path[:, joint] = np.radians(degrees)
    tail = times >= times[0] + start_s
    v = np.asarray(reach, dtype=np.float64).reshape(-1, 3)
    h = np.asarray(hand, dtype=np.float64).reshape(-1, 3)
    return ArmBound(
        reach=ErrorFigures.of(reach_error_deg(path[tail], v[tail], mirror=mirror, profile=robot)),
        hand=ErrorFigures.of(hand_error_deg(path[tail], h[tail], mirror=mirror, profile=robot)),
        path_rad=path,
    )
