"""ROS 2 messages of the robot and the operator, as the dicts `ros2_wire.types` encodes to CDR:
`sensor_msgs/JointState`, `tf2_msgs/TFMessage` and the operator's `visualization_msgs/MarkerArray`.
The live bridge (`ros2_bridge`) and the MCAP export (`visual.mcap_export`) build them here, so
a run's file and the live topics carry the same messages.

- `joint_state_message`: the robot's joints at one instant;
- `tf_message`: every link relative to its parent, of a posed body (a robot with a floating base
  adds ``world`` → ``base_footprint`` → its root link);
- `skeleton_markers`: the operator's stick figure in the robot-aligned frame (bones, the driving
  arm in red, the joints as named spheres: `ros2_wire.markers` reads them back).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from lpc.bullet import pybullet
from ros2_wire.markers import OPERATOR_LIFT_M, SKELETON_POINTS_MARKER
from skeleton.axes import robot_aligned
from skeleton.bones import bone_segments

__all__ = [
    "FOOTPRINT_FRAME",
    "WORLD_FRAME",
    "LinkFrame",
    "PosedBody",
    "joint_state_message",
    "skeleton_markers",
    "tf_message",
]

WORLD_FRAME = "world"
FOOTPRINT_FRAME = "base_footprint"
"""A floating base's floor point and heading on the floor (REP 120's name), the root's parent."""
LINE_LIST = 5
SPHERE_LIST = 7
NS_PER_S = 1_000_000_000
Points = Mapping[str, tuple[float, float, float]]


class LinkFrame(Protocol):
    """A link frame in the world: position (m) and quaternion (x, y, z, w); the root link's
    parent is ``""``."""

    @property
    def name(self) -> str: ...

    @property
    def parent(self) -> str: ...

    @property
    def position_m(self) -> tuple[float, float, float]: ...

    @property
    def quaternion_xyzw(self) -> tuple[float, float, float, float]: ...


class PosedBody(Protocol):
    """A robot in a pose (`robot_body.links.RobotLinks`): its link frames, root first, and for a
    floating base its floor point and heading."""

    @property
    def floating(self) -> bool: ...

    @property
    def floor_pose(self) -> tuple[float, float, float]: ...

    def link_poses(self) -> Sequence[LinkFrame]: ...


@dataclass(frozen=True, slots=True)
class _Frame:
    name: str
    parent: str
    position_m: tuple[float, float, float]
    quaternion_xyzw: tuple[float, float, float, float]


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // NS_PER_S, "nanosec": ns % NS_PER_S}


def joint_state_message(
    ns: int, positions: Sequence[float], velocities: Sequence[float], names: Sequence[str]
) -> dict[str, Any]:
    """A sensor_msgs/JointState stamped `ns`: the joints `names` at positions (rad), velocities
    (rad/s) if given (``()``: none)."""
    return {
        "header": {"stamp": _stamp(ns), "frame_id": ""},
        "name": list(names),
        "position": [float(v) for v in positions],
        "velocity": [float(v) for v in velocities],
        "effort": [],
    }


def _point(p: Sequence[float]) -> dict[str, float]:
    x, y, z = robot_aligned(p)
    return {"x": x, "y": y, "z": z + OPERATOR_LIFT_M}


def _marker(
    ns: int,
    marker_id: int,
    kind: int,
    points: list[dict[str, float]],
    rgba: tuple[float, float, float, float],
    width_m: float,
    text: str = "",
) -> dict[str, Any]:
    return {
        "header": {"stamp": _stamp(ns), "frame_id": WORLD_FRAME},
        "ns": "operator",
        "id": marker_id,
        "type": kind,
        "action": 0,
        "pose": {
            "position": {"x": 0.0, "y": 0.0, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        },
        "scale": {"x": width_m, "y": width_m, "z": width_m},
        "color": dict(zip("rgba", rgba, strict=True)),
        "lifetime": {"sec": 0, "nanosec": 0},
        "frame_locked": False,
        "points": points,
        "colors": [],
        "texture_resource": "",
        "texture": {"header": {"stamp": _stamp(0), "frame_id": ""}, "format": "", "data": []},
        "uv_coordinates": [],
        "text": text,
        "mesh_resource": "",
        "mesh_file": {"filename": "", "data": []},
        "mesh_use_embedded_materials": False,
    }


def skeleton_markers(ns: int, points: Points, arm: str) -> dict[str, Any]:
    """The MarkerArray of one skeleton frame: bones, the driving arm, the joints.

    The joints marker (id 2, a SPHERE_LIST) names its points, in order, in its ``text`` field
    (comma-separated SPEC 3 names), which a sphere list otherwise leaves unused: a reader gets the
    SPEC 3 frame back (`ros2_wire.markers`; ``teleop-server --source ros2:...``).
    """
    body: list[dict[str, float]] = []
    driving: list[dict[str, float]] = []
    for a, b, on_arm in bone_segments(points, arm):
        (driving if on_arm else body).extend((_point(a), _point(b)))
    joints = [_point(p) for p in points.values()]
    return {
        "markers": [
            _marker(ns, 0, LINE_LIST, body, (0.35, 0.35, 0.40, 1.0), 0.02),
            _marker(ns, 1, LINE_LIST, driving, (0.85, 0.15, 0.15, 1.0), 0.035),
            _marker(
                ns,
                SKELETON_POINTS_MARKER,
                SPHERE_LIST,
                joints,
                (0.2, 0.2, 0.25, 1.0),
                0.05,
                text=",".join(points),
            ),
        ]
    }


def _relative(parent: LinkFrame, child: LinkFrame) -> tuple[Sequence[float], Sequence[float]]:
    inv_pos, inv_orn = pybullet.invertTransform(parent.position_m, parent.quaternion_xyzw)
    return pybullet.multiplyTransforms(inv_pos, inv_orn, child.position_m, child.quaternion_xyzw)  # type: ignore[no-any-return]


def _transform(
    ns: int, parent: str, child: str, position: Sequence[float], rotation: Sequence[float]
) -> dict[str, Any]:
    return {
        "header": {"stamp": _stamp(ns), "frame_id": parent},
        "child_frame_id": child,
        "transform": {
            "translation": dict(zip("xyz", (float(v) for v in position), strict=True)),
            "rotation": dict(zip("xyzw", (float(v) for v in rotation), strict=True)),
        },
    }


def tf_message(ns: int, world: PosedBody) -> dict[str, Any]:
    """Each link relative to its parent in the world's current body; a floating base's root
    under ``base_footprint`` under ``world`` (the module docstring)."""
    root, *links = world.link_poses()
    by_name = {p.name: p for p in (root, *links)}
    transforms = []
    if world.floating:
        x, y, yaw = world.floor_pose
        footprint = _Frame(
            name=FOOTPRINT_FRAME,
            parent=WORLD_FRAME,
            position_m=(x, y, 0.0),
            quaternion_xyzw=(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)),
        )
        transforms.append(
            _transform(ns, WORLD_FRAME, FOOTPRINT_FRAME, footprint.position_m,
                       footprint.quaternion_xyzw)
        )  # fmt: skip
        transforms.append(_transform(ns, FOOTPRINT_FRAME, root.name, *_relative(footprint, root)))
    for pose in links:
        parent = by_name.get(pose.parent)
        position: Sequence[float] = pose.position_m
        rotation: Sequence[float] = pose.quaternion_xyzw
        if parent is not None:
            position, rotation = _relative(parent, pose)
        transforms.append(_transform(ns, pose.parent, pose.name, position, rotation))
    return {"transforms": transforms}
