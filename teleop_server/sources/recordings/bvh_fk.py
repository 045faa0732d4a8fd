"""BVH motion: hierarchy and channels parsed by the `bvh` library, forward kinematics here.

The `bvh` package (PyPI `bvh`) tokenises the file into a tree of nodes and the motion rows; it
computes no positions. This module validates what it found and computes the world position of
every joint and End Site, for every frame at once (numpy, vectorised over frames).

BVH conventions used (the de-facto standard of the Biovision format):

- a joint's local transform is `T(translation) · R_1 · R_2 · R_3`, where `R_i` are the elementary
  rotations of its rotation channels **in the order the CHANNELS line lists them** (so
  `Zrotation Xrotation Yrotation` is `Rz · Rx · Ry`), angles in degrees, right-handed;
- the translation is the joint's OFFSET; a position channel (`Xposition`...) replaces the offset's
  component on that axis (the root's position channels are its absolute position);
- an End Site is a point at its OFFSET in its parent joint's frame; it is named `JOINT/End`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import bvh
import numpy as np
import numpy.typing as npt

from teleop_server.errors import SourceError
from teleop_server.sources.recordings.text_file import read_recording_text

FloatArray = npt.NDArray[np.float64]

END_SITE_SUFFIX = "/End"
"""An End Site is named after its joint: `LeftWrist/End`."""

_ROTATION_AXES = {"Xrotation": 0, "Yrotation": 1, "Zrotation": 2}
_POSITION_AXES = {"Xposition": 0, "Yposition": 1, "Zposition": 2}


@dataclass(frozen=True, slots=True, kw_only=True)
class BvhPoint:
    """A joint or End Site of the hierarchy, in depth-first order (parents first)."""

    name: str
    parent: int
    """Index of the parent in `BvhMotion.points`, -1 for the root."""
    offset: tuple[float, float, float]
    channels: tuple[str, ...]
    channel_start: int
    """Index of this joint's first channel in a motion row."""


@dataclass(frozen=True, slots=True, kw_only=True)
class BvhMotion:
    """The parsed file: hierarchy, frame time and raw channel values (file units, degrees)."""

    path: Path
    points: tuple[BvhPoint, ...]
    frame_time_s: float
    channels: FloatArray
    """Shape (frames, channel count)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.frame_time_s) and self.frame_time_s > 0.0):
            raise SourceError(f"{self.path}: Frame Time must be positive, got {self.frame_time_s}")
        if self.channels.ndim != 2 or self.channels.shape[0] == 0:
            raise SourceError(f"{self.path}: no motion frames")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(point.name for point in self.points)

    @property
    def frame_count(self) -> int:
        return int(self.channels.shape[0])

    def world_positions(self) -> FloatArray:
        """World positions of every point, shape (frames, points, 3), in file units."""
        return self._finite(forward_kinematics(self.points, self.channels))

    def rest_positions(self) -> FloatArray:
        """Positions with every channel zero (the offsets alone), shape (points, 3)."""
        zeros = np.zeros((1, self.channels.shape[1]))
        rest: FloatArray = self._finite(forward_kinematics(self.points, zeros))[0]
        return rest

    def _finite(self, positions: FloatArray) -> FloatArray:
        """Finite offsets and channels can still overflow once composed (OFFSET 1e308)."""
        if not np.isfinite(positions).all():
            raise SourceError(
                f"{self.path}: the joint positions overflow (OFFSET or position values too large)"
            )
        return positions


def _elementary_rotations(axis: int, angle_deg: FloatArray) -> FloatArray:
    """Right-handed rotations about one axis, shape (frames, 3, 3)."""
    angle = np.radians(angle_deg)
    cos, sin = np.cos(angle), np.sin(angle)
    rotation = np.zeros((angle.shape[0], 3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    rotation[:, axis, axis] = 1.0
    rotation[:, i, i] = cos
    rotation[:, j, j] = cos
    rotation[:, i, j] = -sin
    rotation[:, j, i] = sin
    return rotation


def forward_kinematics(points: tuple[BvhPoint, ...], channels: FloatArray) -> FloatArray:
    """World positions (frames, points, 3) from the hierarchy and the channel values.

    Values large enough to overflow give inf/NaN positions, without a warning: the caller checks.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return _forward_kinematics(points, channels)


def _forward_kinematics(points: tuple[BvhPoint, ...], channels: FloatArray) -> FloatArray:
    frames = channels.shape[0]
    positions = np.empty((frames, len(points), 3))
    rotations = np.empty((frames, len(points), 3, 3))
    for index, point in enumerate(points):
        translation = np.broadcast_to(np.asarray(point.offset), (frames, 3)).copy()
        local = np.broadcast_to(np.eye(3), (frames, 3, 3)).copy()
        for k, channel in enumerate(point.channels):
            values = channels[:, point.channel_start + k]
            if channel in _POSITION_AXES:
                translation[:, _POSITION_AXES[channel]] = values
            else:
                local = local @ _elementary_rotations(_ROTATION_AXES[channel], values)
        if point.parent < 0:
            positions[:, index] = translation
            rotations[:, index] = local
        else:
            parent_rotation = rotations[:, point.parent]
            positions[:, index] = positions[:, point.parent] + np.einsum(
                "fij,fj->fi", parent_rotation, translation
            )
            rotations[:, index] = parent_rotation @ local
    return positions


def _floats(path: Path, what: str, tokens: list[str], count: int) -> tuple[float, ...]:
    if len(tokens) != count:
        raise SourceError(f"{path}: {what} needs {count} numbers, got {len(tokens)}")
    try:
        values = tuple(float(token) for token in tokens)
    except ValueError as exc:
        raise SourceError(f"{path}: {what} has a bad number: {' '.join(tokens)}") from exc
    if not all(math.isfinite(value) for value in values):
        raise SourceError(f"{path}: {what} has a non-finite number: {' '.join(tokens)}")
    return values


def _child_values(node: bvh.BvhNode, key: str) -> list[str] | None:
    for child in node.children:
        if child.value and child.value[0] == key:
            return list(child.value[1:])
    return None


def _walk(path: Path, root: bvh.BvhNode) -> tuple[BvhPoint, ...]:
    """The hierarchy in depth-first order, parents first; iterative, so that no depth of a
    hostile file can exhaust the interpreter's stack (a real skeleton is a few dozen deep)."""
    points: list[BvhPoint] = []
    channel_count = 0
    stack: list[tuple[bvh.BvhNode, int, str]] = [(root, -1, "")]
    while stack:
        node, parent, parent_name = stack.pop()
        point = _point(path, node, parent, parent_name, channel_count)
        index = len(points)
        points.append(point)
        channel_count += len(point.channels)
        children = [c for c in node.children if c.value and c.value[0] in ("JOINT", "End")]
        stack.extend((child, index, point.name) for child in reversed(children))
    return tuple(points)


def _point(
    path: Path, node: bvh.BvhNode, parent: int, parent_name: str, channel_start: int
) -> BvhPoint:
    """One joint or End Site, validated."""
    is_end = node.value[0] == "End"
    name = parent_name + END_SITE_SUFFIX if is_end else " ".join(node.value[1:])
    if not name:
        raise SourceError(f"{path}: a joint has no name")
    offset_tokens = _child_values(node, "OFFSET")
    if offset_tokens is None:
        raise SourceError(f"{path}: {name} has no OFFSET")
    offset = _floats(path, f"OFFSET of {name}", offset_tokens, 3)
    channels: tuple[str, ...] = ()
    if not is_end:
        tokens = _child_values(node, "CHANNELS")
        if tokens is None:
            raise SourceError(f"{path}: joint {name} has no CHANNELS")
        try:
            declared = int(tokens[0])
        except (IndexError, ValueError) as exc:
            raise SourceError(f"{path}: CHANNELS of {name} has no channel count") from exc
        channels = tuple(tokens[1:])
        if declared != len(channels):
            raise SourceError(
                f"{path}: CHANNELS of {name} declares {declared} channels but lists {len(channels)}"
            )
        unknown = [c for c in channels if c not in _ROTATION_AXES and c not in _POSITION_AXES]
        if unknown:
            raise SourceError(f"{path}: joint {name} has unknown channels {unknown}")
    return BvhPoint(
        name=name,
        parent=parent,
        offset=(offset[0], offset[1], offset[2]),
        channels=channels,
        channel_start=channel_start,
    )


def _motion_line_numbers(text: str) -> list[int]:
    """1-based line numbers of the motion rows, in the order the `bvh` library lists them."""
    numbers: list[int] = []
    seen_frame_time = False
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if seen_frame_time and words:
            numbers.append(number)
        elif words[:2] == ["Frame", "Time:"]:
            seen_frame_time = True
    return numbers


def load_bvh_motion(path: str | Path) -> BvhMotion:
    """Parse a BVH file; raise `SourceError` naming the file (and line) if it is malformed."""
    path = Path(path)
    text = read_recording_text(path)
    if not text.endswith("\n"):
        text += "\n"  # the library drops a last line without a line break
    try:
        parsed = bvh.Bvh(text)
        roots = list(parsed.root.filter("ROOT"))
        frame_count = parsed.nframes
        frame_time_s = parsed.frame_time
    except (LookupError, ValueError, AttributeError) as exc:
        raise SourceError(f"{path}: not a valid BVH file ({exc or type(exc).__name__})") from exc
    if len(roots) != 1:
        raise SourceError(f"{path}: expected one ROOT joint, found {len(roots)}")
    points = _walk(path, roots[0])
    width = sum(len(point.channels) for point in points)
    # the library keeps a whitespace-only line as a row of one empty token: not a frame
    rows: list[list[str]] = [row for row in parsed.frames if row != [""]]
    if len(rows) != frame_count:
        raise SourceError(
            f"{path}: the header says {frame_count} frames, the file has {len(rows)} (truncated?)"
        )
    line_numbers = _motion_line_numbers(text)
    channels = np.empty((len(rows), width))
    for index, row in enumerate(rows):
        where = f"{path}:{line_numbers[index]}" if index < len(line_numbers) else f"{path}"
        if len(row) != width:
            raise SourceError(f"{where}: expected {width} channel values, got {len(row)}")
        try:
            channels[index] = [float(token) for token in row]
        except ValueError as exc:
            raise SourceError(f"{where}: bad number in motion row") from exc
        if not np.all(np.isfinite(channels[index])):
            raise SourceError(f"{where}: non-finite number in motion row")
    return BvhMotion(path=path, points=points, frame_time_s=frame_time_s, channels=channels)
