"""NAO arm imitation (paper IV.B, eqs. 1-4), in NAO's joint conventions.

The arm is a stick: shoulder, elbow and hand points of the tracked skeleton, in the robot-aligned
frame of SPEC section 4 (X towards the camera, i.e. the operator's front; Y the operator's left;
Z up). With unit vectors:

- ``ShoulderPitch = -asin(u_SE · up)`` (eqs. 2-4 with the paper's change to NAO's space): 0 with
  the upper arm horizontal, positive downwards, +π/2 hanging;
- ``ShoulderRoll = π/2 - acos(u_LR · u_SE)`` (eq. 1 turned by -π/2): 0 with the upper arm in the
  sagittal plane, positive towards the operator's left. That is away from the body for the left
  arm and towards it for the right, exactly NAO's convention for both (its roll axes point up);
- ``LElbowRoll = acos(u_ES · u_EH) - π`` (the elbow's inner angle turned by -π): 0 straight,
  negative bent; ``RElbowRoll`` is its mirror, positive bent.

`u_LR` runs from the right to the left shoulder, `u_SE` from the shoulder to the elbow, `u_ES` and
`u_EH` from the elbow to the shoulder and to the hand. acos/asin arguments are clipped to [-1, 1].
ElbowYaw and WristYaw are not driven (the tracker does not see them); the NAO side keeps them at its
posture's values and clamps every angle to NAO's limits.

Holding: an arm whose elbow or hand is missing, or whose vectors are degenerate (shorter than
`DEGENERATE_NORM_M`), keeps its previous three values; before any, the hanging arm.
"""

from __future__ import annotations

import math

from protocol.layouts import ARM_VALUE_NAMES, LEFT_ARM, RIGHT_ARM
from skeleton.axes import robot_aligned
from skeleton.vectors import DEGENERATE_NORM_M, Vec3, clip_unit, sub
from teleop_server.skeleton import SkeletonFrame

HALF_PI = 0.5 * math.pi

__all__ = ["ARM_VALUE_NAMES", "HANGING_ARMS_RAD", "ArmRetargeter", "arm_angles_rad"]

HANGING_ARMS_RAD: tuple[float, ...] = (HALF_PI, 0.0, 0.0, HALF_PI, 0.0, 0.0)
"""Both arms hanging straight: the values held before an arm has been seen."""


def _unit(v: Vec3) -> Vec3 | None:
    length = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if length < DEGENERATE_NORM_M:
        return None
    return (v[0] / length, v[1] / length, v[2] / length)


def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def arm_angles_rad(
    *, side: str, left_shoulder: Vec3, right_shoulder: Vec3, elbow: Vec3, hand: Vec3
) -> tuple[float, float, float] | None:
    """(ShoulderPitch, ShoulderRoll, ElbowRoll) of one arm, robot-aligned points in metres.

    None when the shoulder line, the upper arm or the forearm is degenerate.
    """
    shoulder = left_shoulder if side == "left" else right_shoulder
    u_lr = _unit(sub(left_shoulder, right_shoulder))
    u_se = _unit(sub(elbow, shoulder))
    u_eh = _unit(sub(hand, elbow))
    if u_lr is None or u_se is None or u_eh is None:
        return None
    pitch = -math.asin(clip_unit(u_se[2]))  # eq. 4: the upper arm's height, up = (0, 0, 1)
    roll = HALF_PI - math.acos(clip_unit(_dot(u_lr, u_se)))  # eq. 1
    u_es = (-u_se[0], -u_se[1], -u_se[2])
    inner = math.acos(clip_unit(_dot(u_es, u_eh)))  # π for a straight arm
    elbow_roll = inner - math.pi if side == "left" else math.pi - inner
    return pitch, roll, elbow_roll


class ArmRetargeter:
    """Skeleton frames to the six raw arm angles of an `a` packet, one frame at a time.

    `step(frame)` returns the six values in ``protocol.layouts.ARM_VALUE_NAMES``' order
    (radians), or None when the frame has no shoulders (no arm can
    be computed). A valid frame where one arm is not seen holds that arm's last values.
    """

    __slots__ = ("_held",)

    def __init__(self) -> None:
        self._held = list(HANGING_ARMS_RAD)

    def reset(self) -> None:
        """A new run: both arms back to hanging."""
        self._held = list(HANGING_ARMS_RAD)

    def step(self, frame: SkeletonFrame) -> tuple[float, ...] | None:
        joints = frame.joints
        left_c = joints.get("left_shoulder")
        right_c = joints.get("right_shoulder")
        if left_c is None or right_c is None:
            return None
        left = robot_aligned(left_c)
        right = robot_aligned(right_c)
        held = self._held
        for values, side in ((LEFT_ARM, "left"), (RIGHT_ARM, "right")):
            elbow_c = joints.get(f"{side}_elbow")
            hand_c = joints.get(f"{side}_hand")
            if elbow_c is None or hand_c is None:
                continue
            angles = arm_angles_rad(
                side=side,
                left_shoulder=left,
                right_shoulder=right,
                elbow=robot_aligned(elbow_c),
                hand=robot_aligned(hand_c),
            )
            if angles is not None:
                held[values] = angles
        return tuple(held)
