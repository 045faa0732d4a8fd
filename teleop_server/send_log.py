"""The send log and the frame log: one line per packet, written by a background thread.

Send log (``--send-log FILE``), one line ``seq frame_ns sent_ns`` per packet: the packet's
sequence number, the monotonic time in nanoseconds when its skeleton frame entered the pipeline,
and the monotonic time when its bytes had been handed to the transport of every connected client
that keeps up (a client that is behind gets them from its backlog later, or never: see
`teleop_server.serving.fanout`). ``sent_ns - frame_ns`` is the server's frame-to-socket latency:
retargeting, filter, packing and fan-out.

Frame log (``--frame-log FILE``), one JSON object per packet, so that a run can be replayed
(`teleop-render`, `teleop-export`): ``{"seq": 1, "t": 0.033, "joints": {"neck": [x, y, z], ...},
"sent_ns": ...}``, the skeleton frame the packet was computed from (points in metres, camera
optical frame, SPEC 3; ``t`` the frame's time in its source) and when the packet was sent (the
send log's ``sent_ns``); ``"mirror": true`` when the server ran with ``--mirror`` (the robot the
operator's mirror image, SPEC 4; absent: the same heading), so that the tools that replay or
watch a run say which. A frame estimated from a camera or video image (`CapturedFrame`) also
has ``capture_ns`` (the image grabbed or decoded) and ``estimated_ns`` (its pose estimate done):
``sent_ns - capture_ns`` is the capture-to-packet latency. Joined to the send log and the
client's CSV by ``seq``.

The event loop only appends a tuple per packet to a list (frames are immutable, so a reference is
enough); whole batches go to a writer thread that formats and writes them, so neither formatting
nor a slow disk holds up the loop.
"""

from __future__ import annotations

import json
import queue
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Generic, TypeVar

from teleop_server.errors import LogFormatError, ServerError
from teleop_server.skeleton import CapturedFrame, SkeletonFrame

BATCH_LINES = 512
"""Lines handed to the writer thread at once: ~0.5 s at 1 kHz, a few kB per write."""
BATCH_AGE_S = 0.2
"""A batch older than this goes to the writer anyway (and reaches the file): at a tracker's
30 Hz, 512 lines would be 17 s, and the live view follows the frame log as it grows."""
FRAME_DECIMALS = 5
"""Frame log coordinates: 10 µm, far below any tracker's noise."""

_STOP = None
Item = TypeVar("Item")


class _BatchedLog(Generic[Item]):
    """Items in the hot path, lines on disk: a writer thread formats and writes whole batches."""

    __slots__ = (
        "_batch", "_batch_since_s", "_error", "_file", "_format", "_path", "_queue", "_thread",
        "_what", "lines",
    )  # fmt: skip

    def __init__(self, path: str | Path, what: str, format_item: Callable[[Item], str]) -> None:
        self._path = Path(path)
        self._what = what
        self._format = format_item
        try:
            self._file = self._path.open("w", encoding="ascii", buffering=1 << 16)
        except OSError as exc:
            raise ServerError(f"cannot write the {what} {self._path}: {exc.strerror}") from exc
        self._batch: list[Item] = []
        self._batch_since_s = time.monotonic()
        self._queue: queue.SimpleQueue[list[Item] | None] = queue.SimpleQueue()
        self._error: OSError | None = None
        self.lines = 0
        self._thread = threading.Thread(target=self._write_batches, name=what, daemon=True)
        self._thread.start()

    @property
    def path(self) -> Path:
        return self._path

    def _append(self, item: Item) -> None:
        batch = self._batch
        batch.append(item)
        now_s = time.monotonic()
        if len(batch) >= BATCH_LINES or now_s - self._batch_since_s >= BATCH_AGE_S:
            self._queue.put(batch)
            self._batch = []
            self._batch_since_s = now_s
        self.lines += 1

    def close(self) -> None:
        """Write what is left, stop the thread and close the file; raises ServerError on failure."""
        if not self._thread.is_alive() and self._file.closed:
            return
        if self._batch:
            self._queue.put(self._batch)
            self._batch = []
        self._queue.put(_STOP)
        self._thread.join()
        try:
            self._file.close()
        except OSError as exc:
            self._error = self._error or exc
        if self._error is not None:
            raise ServerError(
                f"cannot write the {self._what} {self._path}: {self._error.strerror}"
            ) from self._error

    def _write_batches(self) -> None:
        fmt = self._format
        while True:
            batch = self._queue.get()
            if batch is _STOP:
                return
            if self._error is not None:
                continue
            try:
                self._file.write("".join([fmt(item) for item in batch]))
                self._file.flush()
            except OSError as exc:
                self._error = exc

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def _send_line(item: tuple[int, int, int]) -> str:
    return f"{item[0]} {item[1]} {item[2]}\n"


class SendLog(_BatchedLog[tuple[int, int, int]]):
    """``seq frame_ns sent_ns`` per packet; use as a context manager."""

    __slots__ = ()

    def __init__(self, path: str | Path) -> None:
        super().__init__(path, "send log", _send_line)

    def record(self, seq: int, frame_ns: int, sent_ns: int) -> None:
        """Log one packet; cheap enough for the hot path (no I/O, no formatting here)."""
        self._append((seq, frame_ns, sent_ns))

    def __enter__(self) -> SendLog:
        return self


def frame_record(
    seq: int, frame: SkeletonFrame, sent_ns: int | None = None, *, mirror: bool = False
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
    if isinstance(frame, CapturedFrame):
        record["capture_ns"] = frame.capture_ns
        record["estimated_ns"] = frame.estimated_ns
    if sent_ns is not None:
        record["sent_ns"] = sent_ns
    if mirror:
        record["mirror"] = True
    return record


def _frame_line(item: tuple[int, SkeletonFrame, int | None]) -> str:
    return json.dumps(frame_record(*item), separators=(",", ":")) + "\n"


def _mirrored_frame_line(item: tuple[int, SkeletonFrame, int | None]) -> str:
    return json.dumps(frame_record(*item, mirror=True), separators=(",", ":")) + "\n"


class FrameLog(_BatchedLog[tuple[int, SkeletonFrame, int | None]]):
    """The skeleton frame of each packet, one JSON line; use as a context manager."""

    __slots__ = ()

    def __init__(self, path: str | Path, *, mirror: bool = False) -> None:
        super().__init__(path, "frame log", _mirrored_frame_line if mirror else _frame_line)

    def record(self, seq: int, frame: SkeletonFrame, sent_ns: int | None = None) -> None:
        """Log one packet's frame (and when it was sent); a reference only (frames are
        immutable), no I/O here."""
        self._append((seq, frame, sent_ns))

    def __enter__(self) -> FrameLog:
        return self


def is_mirrored(records: Sequence[dict[str, Any]]) -> bool:
    """Whether a frame log's run had the robot as the operator's mirror image."""
    return bool(records) and records[0].get("mirror") is True


def read_frame_log(path: str | Path) -> Sequence[dict[str, Any]]:
    """The frame log's objects in order; LogFormatError (a ValueError) with the line number for
    a bad line."""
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
                raise LogFormatError(f"{path}:{number}: {exc}") from exc
            records.append(record)
    return records
