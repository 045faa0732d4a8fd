"""The operator's stick figure: the bones of the NiTE skeleton (SPEC 3) by point name, and the
driving arm's. Drawn by the video, the live view, the MCAP export and the ROS 2 markers alike.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

__all__ = ["BONES", "arm_bones", "bone_segments"]

_SIDE_BONES = (
    ("shoulder", "elbow"),
    ("elbow", "wrist"),
    ("wrist", "fingertip"),
    ("elbow", "hand"),
    ("hip", "knee"),
    ("knee", "foot"),
)
BONES: tuple[tuple[str, str], ...] = (
    ("head", "neck"),
    ("neck", "left_shoulder"),
    ("neck", "right_shoulder"),
    ("neck", "torso"),
    ("torso", "left_hip"),
    ("torso", "right_hip"),
    ("left_hip", "right_hip"),
    *((f"{side}_{a}", f"{side}_{b}") for side in ("left", "right") for a, b in _SIDE_BONES),
)
"""Segments of the stick figure, by point name."""


def arm_bones(arm: str) -> frozenset[tuple[str, str]]:
    """The bones of the driving arm (`left` or `right`): shoulder to fingertip."""
    return frozenset(
        bone
        for bone in BONES
        if bone[0].startswith(f"{arm}_") and "hip" not in bone[0] and "knee" not in bone[0]
    )


def bone_segments(
    points: Mapping[str, Sequence[float]], arm: str
) -> Iterator[tuple[Sequence[float], Sequence[float], bool]]:
    """Each bone whose two points the frame has: (start, end, on the driving arm)."""
    driving = arm_bones(arm)
    for a, b in BONES:
        if a in points and b in points:
            yield points[a], points[b], (a, b) in driving
