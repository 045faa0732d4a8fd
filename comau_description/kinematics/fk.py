"""Forward kinematics of an OPW arm: the flange pose (position in metres, 3x3 rotation in the base
frame, z the flange normal) for the robot's joint values."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from comau_description.kinematics.geometry import OpwConstants, OpwGeometry, opw_constants
from comau_description.kinematics.rotations import FloatArray, floats, zyz

Vec3 = tuple[float, float, float]
Rotation = tuple[float, float, float, float, float, float, float, float, float]


def flange_position_m(q: Sequence[float], k: OpwConstants) -> tuple[float, float, float]:
    """The flange position alone (metres) for joint values ``q``, in scalar ``math`` (no array):
    the form for the control loop. The same as ``forward(q, geometry)[0]``."""
    t1, t2, t3, t4, t5 = (
        s * v + o for s, v, o in zip(k.signs[:5], q[:5], k.offsets[:5], strict=True)
    )
    s1, c1 = math.sin(t1), math.cos(t1)
    t23 = t2 + t3
    s23, c23 = math.sin(t23), math.cos(t23)
    arm_x = k.c2 * math.sin(t2) + k.kappa * math.sin(t23 + k.psi3) + k.a1
    arm_z = k.c2 * math.cos(t2) + k.kappa * math.cos(t23 + k.psi3) + k.c1
    s5 = math.sin(t5)
    e13, e23, e33 = math.cos(t4) * s5, math.sin(t4) * s5, math.cos(t5)  # Rz Ry Rz's third column
    return (
        arm_x * c1 - k.b * s1 + k.c4 * (c1 * c23 * e13 - s1 * e23 + c1 * s23 * e33),
        arm_x * s1 + k.b * c1 + k.c4 * (s1 * c23 * e13 + c1 * e23 + s1 * s23 * e33),
        arm_z + k.c4 * (c23 * e33 - s23 * e13),
    )


def forward(q_rad: npt.ArrayLike, geometry: OpwGeometry) -> tuple[FloatArray, FloatArray]:
    """The flange pose for joint values ``q_rad``: (position_m (3,), rotation (3, 3))."""
    k = opw_constants(geometry)
    q = floats(q_rad, 6)
    t1, t2, t3, t4, t5, t6 = (s * v + o for s, v, o in zip(k.signs, q, k.offsets, strict=True))
    s1, c1 = math.sin(t1), math.cos(t1)
    t23 = t2 + t3
    s23, c23 = math.sin(t23), math.cos(t23)
    arm_x = k.c2 * math.sin(t2) + k.kappa * math.sin(t23 + k.psi3) + k.a1
    arm_z = k.c2 * math.cos(t2) + k.kappa * math.cos(t23 + k.psi3) + k.c1
    wx, wy = arm_x * c1 - k.b * s1, arm_x * s1 + k.b * c1
    # R_0c = Rz(t1) @ Ry(t23); R = R_0c @ Rz(t4) @ Ry(t5) @ Rz(t6)
    e11, e12, e13, e21, e22, e23, e31, e32, e33 = zyz(t4, t5, t6)
    u, v, w = c1 * c23, c1 * s23, s1 * c23
    x, y = s1 * s23, -s1
    r = (
        (u * e11 + y * e21 + v * e31, u * e12 + y * e22 + v * e32, u * e13 + y * e23 + v * e33),
        (w * e11 + c1 * e21 + x * e31, w * e12 + c1 * e22 + x * e32, w * e13 + c1 * e23 + x * e33),
        (c23 * e31 - s23 * e11, c23 * e32 - s23 * e12, c23 * e33 - s23 * e13),
    )
    c4 = k.c4
    position = np.array((wx + c4 * r[0][2], wy + c4 * r[1][2], arm_z + c4 * r[2][2]))
    return position, np.array(r, dtype=np.float64)


def forearm_rotation(q1_rad: float, q2_rad: float, q3_rad: float, k: OpwConstants) -> Rotation:
    """`R_0c = Rz(θ1) Ry(θ2 + θ3)`, row-major: the forearm frame in the base frame for the arm's
    joints (θ = sign * q + offset). Its z column is the forearm axis (joint 4's, from the elbow
    towards the wrist); the flange's z in it is `(cos θ4 sin θ5, sin θ4 sin θ5, cos θ5)`."""
    t1 = k.signs[0] * q1_rad + k.offsets[0]
    t23 = k.signs[1] * q2_rad + k.offsets[1] + k.signs[2] * q3_rad + k.offsets[2]
    s1, c1 = math.sin(t1), math.cos(t1)
    s23, c23 = math.sin(t23), math.cos(t23)
    return (c1 * c23, -s1, c1 * s23, s1 * c23, c1, s1 * s23, -s23, 0.0, c23)


def arm_axes(q: Sequence[float], k: OpwConstants) -> tuple[Vec3, Vec3]:
    """(forearm axis, flange z), unit vectors in the base frame, for joint values ``q``: where
    the robot's forearm and its hand point (SPEC 4's arm error compares them with the
    operator's reach and hand)."""
    r = forearm_rotation(q[0], q[1], q[2], k)
    t4 = k.signs[3] * q[3] + k.offsets[3]
    t5 = k.signs[4] * q[4] + k.offsets[4]
    s5 = math.sin(t5)
    e13, e23, e33 = math.cos(t4) * s5, math.sin(t4) * s5, math.cos(t5)
    forearm = (r[2], r[5], r[8])
    flange_z = (
        r[0] * e13 + r[1] * e23 + r[2] * e33,
        r[3] * e13 + r[4] * e23 + r[5] * e33,
        r[6] * e13 + r[7] * e23 + r[8] * e33,
    )
    return forearm, flange_z
