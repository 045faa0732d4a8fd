"""Small 3-vector helpers on plain float tuples, shared by the retargeting kits (the per-frame path:
no numpy array is made for three numbers)."""

from __future__ import annotations

import math

__all__ = [
    "DEGENERATE_NORM_M",
    "Vec3",
    "angle_between_rad",
    "clip_unit",
    "cross",
    "dot",
    "norm",
    "sub",
]

Vec3 = tuple[float, float, float]

DEGENERATE_NORM_M = 1e-6
"""A vector shorter than this (1 µm) carries no direction, only rounding: three orders of magnitude
below the millimetre resolution of a depth-camera skeleton tracker."""


def clip_unit(value: float) -> float:
    """acos/asin arguments are clipped to [-1, 1] (SPEC section 4)."""
    return 1.0 if value > 1.0 else -1.0 if value < -1.0 else value


def sub(p: Vec3, q: Vec3) -> Vec3:
    """`p - q`."""
    return (p[0] - q[0], p[1] - q[1], p[2] - q[2])


def dot(p: Vec3, q: Vec3) -> float:
    return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]


def cross(p: Vec3, q: Vec3) -> Vec3:
    return (p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0])


def norm(v: Vec3) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def angle_between_rad(p: Vec3, q: Vec3) -> float:
    """The angle between two vectors in [0, π] (well-conditioned near 0 and π; any lengths)."""
    c = cross(p, q)
    return math.atan2(norm(c), dot(p, q))
