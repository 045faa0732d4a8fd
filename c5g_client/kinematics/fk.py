"""Forward kinematics of an OPW arm: the flange pose (position in metres, 3x3 rotation in the base
frame, z the flange normal) for the robot's joint values."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from c5g_client.kinematics.geometry import OpwConstants, OpwGeometry, opw_constants
from c5g_client.kinematics.rotations import FloatArray, floats, zyz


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
