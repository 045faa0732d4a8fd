"""JSON Lines skeleton recordings (SPEC section 3): reader with exact error positions, writer.

One frame per line, ordered by `t` (seconds)::

    {"t": 0.033, "joints": {"neck": [0.0, -0.35, 2.5], ...}, "hand_points": {"left": [[x, y, z]]}}

The whole file is read and validated when the source opens (recordings are small), so a bad file
fails before anything is sent, with `FILE:LINE: what is wrong`. Blank lines are ignored.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from teleop_server.contracts import RECORDED
from teleop_server.errors import SkeletonError, SourceError
from teleop_server.skeleton import JOINT_NAMES, SIDES, SkeletonFrame
from teleop_server.sources.recordings.text_file import read_recording_text

DEFAULT_DECIMALS = 6
"""Written coordinates are rounded to 1 µm: far below any tracker's noise, and files stay small."""

_TIME_DECIMALS = 9
"""Frame times are written to the nanosecond."""


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _check_vector(value: object, what: str) -> str | None:
    """None when `value` is a list of 3 finite numbers, else what is wrong with it."""
    if not isinstance(value, list) or len(value) != 3 or not all(_is_number(v) for v in value):
        return f"{what} must be a list of 3 numbers, got {json.dumps(value)[:60]}"
    if not all(math.isfinite(v) for v in value):
        return f"{what} has a non-finite number: {json.dumps(value)}"
    return None


def _parse_frame(record: object) -> SkeletonFrame:
    """One decoded line -> frame; raises ValueError with what is wrong."""
    if not isinstance(record, dict):
        raise ValueError("a line must be a JSON object")
    for key in ("t", "joints"):
        if key not in record:
            raise ValueError(f"missing field {key!r}")
    unknown_keys = set(record) - {"t", "joints", "hand_points"}
    if unknown_keys:
        raise ValueError(f"unknown field(s) {sorted(unknown_keys)}")
    t = record["t"]
    if not _is_number(t) or not math.isfinite(t):
        raise ValueError(f"'t' must be a finite number, got {json.dumps(t)}")
    joints = record["joints"]
    if not isinstance(joints, dict):
        raise ValueError("'joints' must be an object of name: [x, y, z]")
    for name, value in joints.items():
        if name not in JOINT_NAMES:
            raise ValueError(f"unknown joint name {name!r}")
        problem = _check_vector(value, f"joint {name!r}")
        if problem:
            raise ValueError(problem)
    clouds: dict[str, Any] = record.get("hand_points", {})
    if not isinstance(clouds, dict):
        raise ValueError("'hand_points' must be an object of side: [[x, y, z], ...]")
    for side, cloud in clouds.items():
        if side not in SIDES:
            raise ValueError(f"hand_points side must be 'left' or 'right', got {side!r}")
        if not isinstance(cloud, list) or not cloud:
            raise ValueError(f"hand_points[{side!r}] must be a non-empty list of points")
        for i, point in enumerate(cloud):
            problem = _check_vector(point, f"hand_points[{side!r}][{i}]")
            if problem:
                raise ValueError(problem)
    try:
        return SkeletonFrame(t_s=float(t), joints=joints, hand_points=clouds)
    except SkeletonError as exc:  # already checked above; kept as a safety net with context
        raise ValueError(str(exc)) from exc


def read_jsonl(path: str | Path) -> tuple[SkeletonFrame, ...]:
    """Every frame of a recording; `SourceError("FILE:LINE: what is wrong")` if a line is bad."""
    path = Path(path)
    text = read_recording_text(path)
    frames: list[SkeletonFrame] = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as exc:
            raise SourceError(f"{path}:{number}: malformed JSON: {exc.msg}") from exc
        except (ValueError, RecursionError) as exc:  # an integer of > 4300 digits, deep nesting
            raise SourceError(f"{path}:{number}: malformed JSON: {exc}") from exc
        try:
            frame = _parse_frame(record)
        except (ValueError, OverflowError) as exc:  # OverflowError: an integer beyond a double
            raise SourceError(f"{path}:{number}: {exc}") from exc
        if frames and frame.t_s < frames[-1].t_s:
            raise SourceError(
                f"{path}:{number}: 't' goes backwards ({frame.t_s} after {frames[-1].t_s})"
            )
        frames.append(frame)
    if not frames:
        raise SourceError(f"{path}: no frames")
    return tuple(frames)


class JsonlSource:
    """A recording loaded and validated at open; `frames()` restarts from the first frame."""

    traits = RECORDED

    def close(self) -> None:
        """Nothing to release: the frames are computed or were read at open."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.name = f"jsonl:{self.path.name}"
        self._frames = read_jsonl(self.path)

    @property
    def frame_count(self) -> int:
        return len(self._frames)

    def frames(self) -> Iterator[SkeletonFrame]:
        return iter(self._frames)


def frame_to_record(
    frame: SkeletonFrame, decimals: int | None = DEFAULT_DECIMALS
) -> dict[str, Any]:
    """The JSON object of one frame (coordinates rounded to `decimals`, None = exact)."""

    def number(value: float) -> float:
        return float(value) if decimals is None else round(float(value), decimals)

    record: dict[str, Any] = {
        "t": frame.t_s if decimals is None else round(frame.t_s, _TIME_DECIMALS),
        "joints": {name: [number(v) for v in point] for name, point in frame.joints.items()},
    }
    if frame.hand_points:
        record["hand_points"] = {
            side: [[number(v) for v in point] for point in cloud]
            for side, cloud in frame.hand_points.items()
        }
    return record


def write_jsonl(
    frames: Iterable[SkeletonFrame], path: str | Path, *, decimals: int | None = DEFAULT_DECIMALS
) -> int:
    """Write frames as JSON Lines; returns the number of frames written."""
    path = Path(path)
    count = 0
    try:
        with path.open("w", encoding="utf-8") as out:
            for frame in frames:
                out.write(json.dumps(frame_to_record(frame, decimals), separators=(",", ":")))
                out.write("\n")
                count += 1
    except OSError as exc:
        raise SourceError(f"{path}: cannot write: {exc}") from exc
    return count
