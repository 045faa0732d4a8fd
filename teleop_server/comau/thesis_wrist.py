"""The thesis's wrist (eqs. 4.9-4.12, `--wrist thesis`), kept exactly as the thesis writes it.

Joint 4 from the orientation of the wrist frame, a quaternion in the camera frame
(`teleop_server.comau.hand.wrist_quaternion`); joint 5 from the hand's bend against the operator's
arm, robot-aligned. Their signs switch when the hand crosses a plane, so they jump by up to 150°
in a frame, and they measure the hand against the operator's forearm, not the robot's: the
continuous wrist (`teleop_server.comau.wrist`) is the default.
"""

from __future__ import annotations

import math

from skeleton.vectors import DEGENERATE_NORM_M, Vec3, clip_unit, norm
from teleop_server.comau.hand import wrist_quaternion

__all__ = ["joint4_rad", "joint5_rad", "wrist_quaternion"]


def joint4_rad(quaternion: tuple[float, float, float, float]) -> float:
    """Eqs. 4.9-4.10 from the wrist quaternion (qx, qy, qz, qw) of `hand.wrist_quaternion`.

    `theta_q = asin(-2 (qy qw - qx qz))` (argument clipped),
    `psi_q = atan2(2 (qy qz + qx qw), qx^2 + qy^2 - qz^2 - qw^2)`;
    `q4 = theta_q` if `psi_q >= 0` else `-theta_q`.

    For a unit camera-frame direction d this is `theta_q = -asin(d_x)`,
    `psi_q = atan2(-d_y, -d_z)`; robot-aligned (D = to_robot_frame(d)): `q4 = -asin(D_Y)` when
    `atan2(D_Z, D_X) >= 0` (hand level or pointing up), else `+asin(D_Y)`: the hand's sideways
    angle, its sign switched between a hand pointing up and down (the thesis's two cases).
    """
    qx, qy, qz, qw = quaternion
    theta_q = math.asin(clip_unit(-2.0 * (qy * qw - qx * qz)))  # eq. 4.9
    # + 0.0 turns a -0.0 numerator into +0.0: psi_q on its boundary is +pi (atan2's own range),
    # not -pi, so the sign test below never depends on the sign of a zero.
    psi_q = math.atan2(2.0 * (qy * qz + qx * qw) + 0.0, qx * qx + qy * qy - qz * qz - qw * qw)
    return theta_q if psi_q >= 0.0 else -theta_q  # eq. 4.10


def joint5_rad(arm: Vec3, shoulder_line: Vec3, hand: Vec3) -> float | None:
    """Eqs. 4.11-4.12: the hand's bend against the arm.

    `a = wrist - shoulder`, `s` = shoulder line, `h = fingertip - wrist`;
    `psi' = acos(a · h / (|a| |h|))` (clipped); `q5 = psi'` if `h · (a × s) >= 0` else `-psi'`.
    None (hold) when `a`, `s` or `h` is shorter than `DEGENERATE_NORM_M`.
    """
    a_len = norm(arm)
    h_len = norm(hand)
    if a_len < DEGENERATE_NORM_M or h_len < DEGENERATE_NORM_M:
        return None
    if norm(shoulder_line) < DEGENERATE_NORM_M:
        return None
    ax, ay, az = arm
    sx, sy, sz = shoulder_line
    hx, hy, hz = hand
    cosine = (ax * hx + ay * hy + az * hz) / (a_len * h_len)
    psi = math.acos(clip_unit(cosine))  # eq. 4.11
    triple = hx * (ay * sz - az * sy) + hy * (az * sx - ax * sz) + hz * (ax * sy - ay * sx)
    return psi if triple >= 0.0 else -psi  # eq. 4.12
