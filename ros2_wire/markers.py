"""The operator's skeleton as a visualization_msgs/MarkerArray: the convention a reader relies on.

The bridge (and the MCAP export) draw the skeleton as three markers in the ``world`` frame, the
points robot-aligned (thesis 4.2.3.3: X = -z, Y = x, Z = -y of the camera) and lifted by
`OPERATOR_LIFT_M`; the joints marker, id `SKELETON_POINTS_MARKER` (a SPHERE_LIST), names its
points in order, comma-separated, in its ``text`` field, which a sphere list otherwise leaves
unused. So a reader (``teleop-server --source ros2:/operator/skeleton``) gets SPEC 3's named
points back in the camera optical frame.
"""

from __future__ import annotations

__all__ = ["OPERATOR_LIFT_M", "SKELETON_POINTS_MARKER", "camera_point"]

OPERATOR_LIFT_M = 1.1
"""Skeleton points are relative to the camera: this lifts the operator's feet to the floor."""
SKELETON_POINTS_MARKER = 2
"""The id of the skeleton's joints marker, whose ``text`` names its points."""


def camera_point(x: float, y: float, z: float) -> tuple[float, float, float]:
    """A marker point (robot-aligned, lifted) back in the camera optical frame."""
    return (y, -(z - OPERATOR_LIFT_M), -x)
