"""The camera optical frame and the robot-aligned frame of thesis 4.2.3.3, defined once.

A skeleton arrives in the tracker's **camera optical frame** (SPEC 3): x right in the image, y
down, z forward, away from the camera. Retargeting, the drawings of the operator and the ROS 2
markers work in the **robot-aligned** frame (SPEC 4): ``X = -z, Y = x, Z = -y``: X towards the
camera, Y to the operator's left, Z up. It is a proper rotation (det = +1), the robot's own base
frame when the robot stands where the operator stands and faces the camera (same heading).

`to_robot_frame` / `to_camera_frame` take one point or many (numpy); `robot_aligned` /
`camera_aligned` take one point as plain floats (the per-frame path, no array made).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

__all__ = [
    "CAMERA_TO_ROBOT",
    "AxesError",
    "camera_aligned",
    "robot_aligned",
    "to_camera_frame",
    "to_robot_frame",
]

Vec3 = tuple[float, float, float]

CAMERA_TO_ROBOT = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
"""Thesis 4.2.3.3 as a matrix: (X, Y, Z) = CAMERA_TO_ROBOT @ (x, y, z) = (-z, x, -y); det = +1."""
CAMERA_TO_ROBOT.setflags(write=False)


class AxesError(ValueError):
    """A point that is not three coordinates."""


def _points(p: npt.ArrayLike) -> npt.NDArray[np.float64]:
    points = np.asarray(p, dtype=np.float64)
    if points.ndim == 0 or points.shape[-1] != 3:
        raise AxesError(f"a point needs 3 coordinates, got shape {points.shape}")
    return points


def to_robot_frame(p_camera: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Camera optical frame to robot-aligned frame: `X = -z, Y = x, Z = -y`.

    Takes one point (3,) or many (..., 3); returns a new float64 array of the same shape.
    """
    robot: npt.NDArray[np.float64] = _points(p_camera) @ CAMERA_TO_ROBOT.T
    return robot


def to_camera_frame(p_robot: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The inverse of `to_robot_frame`: `x = Y, y = -Z, z = -X`."""
    camera: npt.NDArray[np.float64] = _points(p_robot) @ CAMERA_TO_ROBOT
    return camera


def robot_aligned(point: Sequence[float]) -> Vec3:
    """`to_robot_frame` of one point, as Python floats."""
    x, y, z = point
    return (-float(z), float(x), -float(y))


def camera_aligned(point: Sequence[float]) -> Vec3:
    """`to_camera_frame` of one point, as Python floats."""
    x, y, z = point
    return (float(y), -float(z), -float(x))
