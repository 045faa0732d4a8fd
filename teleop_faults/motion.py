"""The peer's joint motion: a smooth sinusoid around the calibration pose."""

from __future__ import annotations

import math

# The Smart5 SiX calibration pose (thesis 3.1.1.3): 0, 0, -90°, 0, +90°, 0.
CALIBRATION_POSE_RAD = (0.0, 0.0, -math.pi / 2, 0.0, math.pi / 2, 0.0)
# Share of the amplitude each joint moves, and its phase: every joint moves, none in step with
# another, and the wrist joints with little room (joint 5 at +90° of ±130°) move least.
JOINT_WEIGHTS = (1.0, 0.6, 0.6, 1.0, 0.5, 1.0)
JOINT_PHASES_RAD = tuple(j * math.pi / 6 for j in range(6))


def motion_values(t_s: float, amplitude_rad: float, motion_period_s: float) -> tuple[float, ...]:
    """The joint target at time `t_s`: a sinusoid around the calibration pose, in the limits."""
    w = 2.0 * math.pi / motion_period_s
    return tuple(
        home + amplitude_rad * weight * math.sin(w * t_s + phase)
        for home, weight, phase in zip(
            CALIBRATION_POSE_RAD, JOINT_WEIGHTS, JOINT_PHASES_RAD, strict=True
        )
    )
