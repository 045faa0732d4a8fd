"""A virtual depth camera in front of a performer: world points -> camera optical frame.

The camera stands `distance_m` in front of the performer (horizontally, from the neck, along the
direction the performer faces in the first frame), at `height_m` above the floor (default: the
height of the performer's torso point, about chest height), looking horizontally at the performer.

Camera optical frame (SPEC section 3): x right in the image, y down, z forward away from the
camera, metres. Since the camera faces the performer, the performer's LEFT is the camera's +x
(image right), their up is -y, and they stand at +z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from teleop_server.errors import SourceError

FloatArray = npt.NDArray[np.float64]

DEFAULT_CAMERA_DISTANCE_M = 2.5
"""A Kinect-class sensor tracks a whole adult best at about 2-3 m (thesis setup: about 2.5 m)."""

_MIN_AXIS_NORM = 1e-6
"""Below this the left-right or up direction is degenerate (points on top of each other)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class CameraPlacement:
    """Where the virtual camera stands, relative to the performer's first frame."""

    distance_m: float = DEFAULT_CAMERA_DISTANCE_M
    height_m: float | None = None
    """Camera height above the floor (the performer's lowest point); None = torso height."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.distance_m) and self.distance_m > 0.0):
            raise SourceError(f"distance_m must be positive, got {self.distance_m}")
        if self.height_m is not None and not math.isfinite(self.height_m):
            raise SourceError(f"height_m must be finite, got {self.height_m}")


@dataclass(frozen=True, slots=True, kw_only=True)
class VirtualCamera:
    """A rigid world -> camera transform: `p_cam = rotation @ (p_world - origin)`."""

    origin_m: FloatArray
    rotation: FloatArray
    """Rows: the camera x, y, z axes expressed in world coordinates."""

    def to_camera(self, points_m: FloatArray) -> FloatArray:
        """World points (..., 3) in metres -> camera optical frame (..., 3)."""
        result: FloatArray = (points_m - self.origin_m) @ self.rotation.T
        return result


def _unit(vector: FloatArray, what: str, where: str) -> FloatArray:
    norm = float(np.linalg.norm(vector))
    if norm < _MIN_AXIS_NORM:
        raise SourceError(f"{where}: cannot place the camera: {what} is degenerate")
    result: FloatArray = vector / norm
    return result


def place_camera(
    *,
    up: FloatArray,
    left_minus_right_m: FloatArray,
    neck_m: FloatArray,
    torso_m: FloatArray,
    floor_m: FloatArray,
    placement: CameraPlacement,
    where: str,
) -> VirtualCamera:
    """The camera for a performer seen in one frame (world coordinates, metres).

    `left_minus_right_m` points from the performer's right side to their left (shoulders, hips);
    `floor_m` is any point on the floor (the lowest point of the body).
    """
    up = _unit(up, "the up direction", where)
    left = left_minus_right_m - np.dot(left_minus_right_m, up) * up
    left = _unit(left, "the performer's left-right direction", where)
    facing = np.cross(left, up)  # a performer facing +z with up +y has their left at +x
    neck_height = float(np.dot(neck_m - floor_m, up))
    height = (
        float(np.dot(torso_m - floor_m, up)) if placement.height_m is None else placement.height_m
    )
    ground_under_neck = neck_m - neck_height * up
    origin = ground_under_neck + placement.distance_m * facing + height * up
    rotation = np.stack([left, -up, -facing])
    return VirtualCamera(origin_m=origin, rotation=rotation)
