"""The server's frame log (``teleop-server --frame-log FILE``): its writer and its reader.

One JSON object per packet, so that a run can be replayed (`teleop-render`, `teleop-export`):
``{"seq": 1, "t": 0.033, "joints": {"neck": [x, y, z], ...}, "sent_ns": ...}``, the skeleton
frame the packet was computed from (points in metres, camera optical frame, SPEC 3; ``t`` the
frame's time in its source) and when the packet was sent (the send log's ``sent_ns``);
``"mirror": true`` when the server ran with ``--mirror`` (the robot the operator's mirror image,
SPEC 4; absent: the same heading), so that the tools that replay or watch a run say which. A
frame estimated from a camera or video image (one with ``capture_ns`` and ``estimated_ns``, the
server's `CapturedFrame`) also has ``capture_ns`` (the image grabbed or decoded) and
``estimated_ns`` (its pose estimate done): ``sent_ns - capture_ns`` is the capture-to-packet
latency. Joined to the send log and the client's CSV by ``seq``.

`FrameLog.record` is on the server's send path: it appends a reference to the (immutable) frame,
no formatting and no I/O (`run_files.batched`).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

from run_files.batched import BatchedLog
from run_files.errors import FileFormatError

__all__ = [
    "FRAME_DECIMALS",
    "FrameLog",
    "LoggedFrame",
    "Points",
    "frame_record",
    "is_mirrored",
    "read_frame_log",
    "record_points",
]

FRAME_DECIMALS = 5
"""Frame log coordinates: 10 µm, far below any tracker's noise."""

Points = Mapping[str, tuple[float, float, float]]
"""A skeleton frame's points by name, metres, camera optical frame."""


class LoggedFrame(Protocol):
    """What the frame log reads of a skeleton frame (the server's `SkeletonFrame`)."""

    @property
    def t_s(self) -> float: ...

    @property
    def joints(self) -> Mapping[str, Iterable[float]]: ...


def frame_record(
    seq: int, frame: LoggedFrame, sent_ns: int | None = None, *, mirror: bool = False
) -> dict[str, Any]:
    """The frame log's JSON object for one packet."""
    record: dict[str, Any] = {
        "seq": seq,
        "t": round(frame.t_s, 6),
        "joints": {
            name: [round(float(v), FRAME_DECIMALS) for v in point]
            for name, point in frame.joints.items()
        },
    }
    capture_ns = getattr(frame, "capture_ns", None)
    if capture_ns is not None:
        record["capture_ns"] = capture_ns
        record["estimated_ns"] = getattr(frame, "estimated_ns")  # noqa: B009 - set with capture_ns
    if sent_ns is not None:
        record["sent_ns"] = sent_ns
    if mirror:
        record["mirror"] = True
    return record


def _frame_line(item: tuple[int, LoggedFrame, int | None]) -> str:
    return json.dumps(frame_record(*item), separators=(",", ":")) + "\n"


def _mirrored_frame_line(item: tuple[int, LoggedFrame, int | None]) -> str:
    return json.dumps(frame_record(*item, mirror=True), separators=(",", ":")) + "\n"


class FrameLog(BatchedLog[tuple[int, LoggedFrame, int | None]]):
    """The skeleton frame of each packet, one JSON line; use as a context manager."""

    __slots__ = ()

    def __init__(self, path: str | Path, *, mirror: bool = False) -> None:
        super().__init__(path, "frame log", _mirrored_frame_line if mirror else _frame_line)

    def record(self, seq: int, frame: LoggedFrame, sent_ns: int | None = None) -> None:
        """Log one packet's frame (and when it was sent); a reference only (frames are
        immutable), no I/O here."""
        self._append((seq, frame, sent_ns))

    def __enter__(self) -> FrameLog:
        return self


def is_mirrored(records: Sequence[Mapping[str, Any]]) -> bool:
    """Whether a frame log's run had the robot as the operator's mirror image."""
    return bool(records) and records[0].get("mirror") is True


def record_points(record: Mapping[str, Any]) -> dict[str, tuple[float, float, float]]:
    """A frame log record's points as float triples; ValueError, TypeError or IndexError for a
    bad point, KeyError when it has no joints."""
    return {
        str(name): (float(p[0]), float(p[1]), float(p[2])) for name, p in record["joints"].items()
    }


def read_frame_log(path: str | Path) -> Sequence[dict[str, Any]]:
    """The frame log's objects in order; FileFormatError (a ValueError) with the line number for
    a bad line (OSError when the file cannot be opened)."""
    records = []
    with Path(path).open(encoding="ascii") as lines:
        for number, line in enumerate(lines, 1):
            try:
                record = json.loads(line)
                if not isinstance(record, dict) or not isinstance(record.get("seq"), int):
                    raise ValueError("not a frame record")
                if not isinstance(record.get("joints"), dict):
                    raise ValueError("no joints")
            except ValueError as exc:
                raise FileFormatError(f"{path}:{number}: {exc}") from exc
            records.append(record)
    return records
