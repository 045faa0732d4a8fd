"""Where the Comau's arm points, by its full forward kinematics (`comau_description.kinematics.fk
.forward`, the OPW form of ROBOT.md that pybullet's URDF matches): what the mapping's tests check
a pose against, independently of the retargeter's own forearm frame."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from comau_description.kinematics.fk import forward
from comau_description.profile import load_profile

GEOMETRY = load_profile().geometry


def forearm_axis(q: Sequence[float]) -> np.ndarray:
    """Joint 4's axis: the flange's z with joints 4-6 at zero (a straight wrist)."""
    _, rotation = forward((q[0], q[1], q[2], 0.0, 0.0, 0.0), GEOMETRY)
    return np.asarray(rotation[:, 2])


def flange_z(q: Sequence[float]) -> np.ndarray:
    """The flange's approach axis."""
    _, rotation = forward(tuple(q[:6]), GEOMETRY)
    return np.asarray(rotation[:, 2])


def angle_deg(a: Sequence[float], b: Sequence[float]) -> float:
    """The angle between two vectors, degrees."""
    p, r = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return math.degrees(math.atan2(np.linalg.norm(np.cross(p, r)), float(np.dot(p, r))))


def elevation_deg(a: Sequence[float]) -> float:
    """A direction's angle above the horizontal, degrees."""
    return math.degrees(math.atan2(a[2], math.hypot(a[0], a[1])))
