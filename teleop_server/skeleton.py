"""A tracked skeleton frame: named 3-D points in the camera optical frame (SPEC section 3).

Camera optical frame: x right in the image, y down, z forward away from the camera; metres.
Names are anatomical (the operator's own left and right).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from teleop_server.errors import SkeletonError

Vector3 = npt.NDArray[np.float64]
"""A point or direction, shape (3,), float64."""

NITE_JOINT_NAMES: tuple[str, ...] = (
    "head",
    "neck",
    "torso",
    "left_shoulder",
    "left_elbow",
    "left_hand",
    "right_shoulder",
    "right_elbow",
    "right_hand",
    "left_hip",
    "left_knee",
    "left_foot",
    "right_hip",
    "right_knee",
    "right_foot",
)
"""The 15 points of the NiTE skeleton (thesis figure 3.11)."""

CUSTOM_JOINT_NAMES: tuple[str, ...] = (
    "left_wrist",
    "left_fingertip",
    "right_wrist",
    "right_fingertip",
)
"""The four custom hand points of thesis 4.2.1."""

JOINT_NAMES: tuple[str, ...] = NITE_JOINT_NAMES + CUSTOM_JOINT_NAMES
_JOINT_NAME_SET = frozenset(JOINT_NAMES)
SIDES: tuple[str, ...] = ("left", "right")


def _as_cloud(side: str, value: object) -> npt.NDArray[np.float64]:
    cloud = np.asarray(value, dtype=np.float64)
    if cloud.ndim != 2 or cloud.shape[1] != 3:
        raise SkeletonError(f"hand_points[{side!r}] must be N x 3, got shape {cloud.shape}")
    if not np.all(np.isfinite(cloud)):
        raise SkeletonError(f"hand_points[{side!r}] has a non-finite coordinate")
    cloud.setflags(write=False)
    return cloud


@dataclass(frozen=True, slots=True, kw_only=True)
class SkeletonFrame:
    """One tracker frame.

    `t_s` is the frame time in seconds from the start of the recording (pacing uses it);
    `joints` maps names of JOINT_NAMES to read-only (3,) arrays in metres, camera optical frame;
    `hand_points` optionally maps "left"/"right" to an N x 3 hand point cloud (camera frame).
    A point the tracker did not see is simply absent.
    """

    t_s: float
    joints: Mapping[str, Vector3]
    hand_points: Mapping[str, npt.NDArray[np.float64]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not math.isfinite(self.t_s):
            raise SkeletonError(f"frame time t must be finite, got {self.t_s!r}")
        names = tuple(self.joints)
        unknown = [name for name in names if name not in _JOINT_NAME_SET]
        if unknown:
            raise SkeletonError(f"unknown joint name {unknown[0]!r}")
        # One array for all points and one finiteness check: a frame is built up to 1000 times a
        # second in the server, and per-point numpy calls cost more than the retargeting itself.
        try:
            stacked = np.array([self.joints[name] for name in names], dtype=np.float64)
        except (ValueError, TypeError) as exc:
            bad = next(
                (n for n in names if np.shape(self.joints[n]) != (3,)), names[0] if names else "?"
            )
            raise SkeletonError(f"point {bad!r} must be 3 finite numbers") from exc
        if names and stacked.shape != (len(names), 3):
            bad = next(n for n in names if np.shape(self.joints[n]) != (3,))
            raise SkeletonError(
                f"point {bad!r} must have 3 coordinates, got shape {np.shape(self.joints[bad])}"
            )
        if not np.isfinite(stacked).all():
            bad_row = int(np.flatnonzero(~np.isfinite(stacked).all(axis=1))[0])
            raise SkeletonError(
                f"point {names[bad_row]!r} has a non-finite coordinate: {stacked[bad_row].tolist()}"
            )
        stacked.setflags(write=False)
        joints: dict[str, Vector3] = dict(zip(names, stacked, strict=True))
        clouds: dict[str, npt.NDArray[np.float64]] = {}
        for side, value in self.hand_points.items():
            if side not in SIDES:
                raise SkeletonError(f"hand_points side must be 'left' or 'right', got {side!r}")
            clouds[side] = _as_cloud(side, value)
        object.__setattr__(self, "t_s", float(self.t_s))
        object.__setattr__(self, "joints", MappingProxyType(joints))
        object.__setattr__(self, "hand_points", MappingProxyType(clouds))

    def point(self, name: str) -> Vector3 | None:
        """The named point, or None when the tracker did not see it."""
        return self.joints.get(name)


@dataclass(frozen=True, slots=True, kw_only=True)
class CapturedFrame(SkeletonFrame):
    """A frame estimated from a camera or video image: when the image was captured (grabbed from
    the camera, or decoded from the file) and when its pose estimate was done, both
    `time.monotonic_ns()`; the frame log records them beside the packet's send time."""

    capture_ns: int
    estimated_ns: int


def _other_side(name: str) -> str:
    for side, other in (("left_", "right_"), ("right_", "left_")):
        if name.startswith(side):
            return other + name[len(side) :]
    return name


def mirrored_frame(frame: SkeletonFrame) -> SkeletonFrame:
    """The operator's mirror image (SPEC 4's `--mirror` for a robot that imitates the whole
    body): every point reflected through the robot-aligned XZ plane (the camera's x negated)
    and the sides swapped (the left hand becomes a right hand). Times and captures are kept."""
    flip = np.array([-1.0, 1.0, 1.0])
    joints = {_other_side(name): point * flip for name, point in frame.joints.items()}
    clouds = {
        ("right" if side == "left" else "left"): cloud * flip
        for side, cloud in frame.hand_points.items()
    }
    if isinstance(frame, CapturedFrame):
        return CapturedFrame(
            t_s=frame.t_s, joints=joints, hand_points=clouds,
            capture_ns=frame.capture_ns, estimated_ns=frame.estimated_ns,
        )  # fmt: skip
    return SkeletonFrame(t_s=frame.t_s, joints=joints, hand_points=clouds)
