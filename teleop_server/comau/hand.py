"""Hand geometry of thesis 4.2.1: the wrist orientation quaternion and the PCA hand direction.

Everything here works in the **camera optical frame** (x right, y down, z forward, metres), as
the thesis's custom tracker does: the PCA direction and the wrist/fingertip points are computed
from the camera-frame hand point cloud, and the wrist quaternion is the rotation *in the camera
frame* that takes the camera z axis onto the wrist-to-fingertip direction (SPEC section 4,
joint 4). The retargeter changes frame afterwards; a proper rotation leaves every dot and triple
product unchanged.

Pure functions and one small value type, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from skeleton.vectors import DEGENERATE_NORM_M
from teleop_server.errors import RetargetError

Quaternion = tuple[float, float, float, float]
"""(qx, qy, qz, qw), unit norm, the order of thesis eq. 4.9."""


MIN_CLOUD_POINTS = 2
"""The sample covariance of thesis eq. 4.1 divides by n - 1: it needs at least two points."""

EIGENVALUE_TIE_RELATIVE = 1e-9
"""Largest two covariance eigenvalues closer than this (relative) have no unique principal axis."""


@dataclass(frozen=True, slots=True, kw_only=True)
class HandSegment:
    """The hand recovered from a point cloud (thesis 4.2.1 steps 2-5), camera frame, metres.

    `direction` is the unit principal axis signed away from the elbow; `wrist = centroid - L/2 d`
    and `fingertip = centroid + L/2 d` (`L` the hand length).
    """

    centroid: tuple[float, float, float]
    direction: tuple[float, float, float]
    wrist: tuple[float, float, float]
    fingertip: tuple[float, float, float]

    def __post_init__(self) -> None:
        values = (*self.centroid, *self.direction, *self.wrist, *self.fingertip)
        if len(values) != 12 or not all(math.isfinite(v) for v in values):
            raise RetargetError(f"hand segment needs four finite 3-vectors, got {values}")
        norm = math.sqrt(sum(c * c for c in self.direction))
        if abs(norm - 1.0) > 1e-9:
            raise RetargetError(f"hand direction must be a unit vector, |d| = {norm}")


def wrist_quaternion(direction: tuple[float, float, float]) -> Quaternion | None:
    """The wrist frame orientation of thesis 4.2.1 step 6, camera frame.

    The rotation taking the camera z axis `(0, 0, 1)` onto the unit direction `d` (normalised
    here): axis `z × d = (-d_y, d_x, 0)` normalised, angle `acos(z · d) = acos(d_z)` (evaluated
    as `atan2(|z × d|, z · d)`, the same angle, well-conditioned near ±z); axis x when `z × d = 0`
    (d = ±z). Returns (qx, qy, qz, qw), or None when `d` is shorter than `DEGENERATE_NORM_M` (no
    direction to rotate onto).
    """
    dx, dy, dz = direction
    norm = math.sqrt(dx * dx + dy * dy + dz * dz)
    if norm < DEGENERATE_NORM_M:
        return None
    dx, dy, dz = dx / norm, dy / norm, dz / norm
    axis_norm = math.hypot(dx, dy)  # |z × d| = sin(angle)
    # acos(z · d) computed as atan2(|z × d|, z · d): the same angle, without acos's loss of all
    # precision near d = ±z (where a 1e-9 tilt would round to no rotation at all).
    half_angle = 0.5 * math.atan2(axis_norm, dz)
    sin_half = math.sin(half_angle)
    cos_half = math.cos(half_angle)
    if axis_norm == 0.0:
        return (sin_half, 0.0, 0.0, cos_half)  # d = ±z: axis x (SPEC section 4)
    # The axis normalised from components scaled to 1 first: for subnormal d_x, d_y (a hand a
    # hair off ±z) their quotient by |z × d| rounds to a vector of length up to sqrt(2).
    scale = max(abs(dx), abs(dy))
    ux, uy = dx / scale, dy / scale
    unit = math.hypot(ux, uy)
    return (-uy / unit * sin_half, ux / unit * sin_half, 0.0, cos_half)


def principal_direction(
    cloud: npt.NDArray[np.float64],
    elbow: npt.NDArray[np.float64] | None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None:
    """Centroid and unit principal axis of a hand point cloud (thesis eqs. 4.1-4.2), camera frame.

    The axis is the eigenvector of the largest eigenvalue of the sample covariance
    `Σ = 1/(n-1) Σ_k (x_k - μ)(x_k - μ)^T`, signed so that it points away from the elbow,
    `d · (μ - elbow) > 0` (SPEC section 4; the thesis leaves the sign open).

    Returns None when no direction can be had: fewer than `MIN_CLOUD_POINTS` points, a cloud with
    no spread (largest variance below `DEGENERATE_NORM_M`²), no unique largest eigenvalue, no elbow
    to sign it by, or `|d · (μ - elbow)|` below `DEGENERATE_NORM_M` (sign undecidable).
    """
    count = cloud.shape[0]
    if count < MIN_CLOUD_POINTS or elbow is None:
        return None
    centroid = cloud.sum(axis=0) / count  # = mean(axis=0), without its per-call overhead
    centred = cloud - centroid
    covariance = centred.T @ centred  # (3, 3); the 1/(n-1) scale does not move the eigenvectors
    covariance /= count - 1
    eigenvalues, eigenvectors = np.linalg.eigh(covariance)  # ascending eigenvalues
    largest = float(eigenvalues[2])
    if largest < DEGENERATE_NORM_M * DEGENERATE_NORM_M:
        return None
    if largest - float(eigenvalues[1]) <= EIGENVALUE_TIE_RELATIVE * largest:
        return None
    direction = eigenvectors[:, 2].copy()
    away = float(direction @ (centroid - elbow))
    if abs(away) < DEGENERATE_NORM_M:
        return None
    if away < 0.0:
        direction = -direction
    return centroid, direction


def hand_segment_from_cloud(
    cloud: npt.NDArray[np.float64],
    elbow: npt.NDArray[np.float64] | None,
    hand_length_m: float,
) -> HandSegment | None:
    """Wrist and fingertip from a hand point cloud (thesis 4.2.1 step 5), camera frame.

    `wrist = μ - L/2 d`, `fingertip = μ + L/2 d` with `μ` the centroid, `d` the signed principal
    axis of `principal_direction` and `L` the hand length. None when `principal_direction` is None.
    """
    found = principal_direction(cloud, elbow)
    if found is None:
        return None
    centroid, direction = found
    half = 0.5 * hand_length_m * direction
    c = centroid.tolist()
    d = direction.tolist()
    w = (centroid - half).tolist()
    f = (centroid + half).tolist()
    return HandSegment(
        centroid=(c[0], c[1], c[2]),
        direction=(d[0], d[1], d[2]),
        wrist=(w[0], w[1], w[2]),
        fingertip=(f[0], f[1], f[2]),
    )
