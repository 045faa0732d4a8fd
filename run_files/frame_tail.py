"""The frame log followed as it grows (``teleop-server --frame-log``), for the live view and the
bridge: a daemon thread keeps the newest skeletons by packet seq; nothing blocks the caller."""

from __future__ import annotations

import contextlib
import json
import threading
from pathlib import Path

from run_files.frame_log import record_points

__all__ = ["FrameLogTail"]

TAIL_POLL_S = 0.02
"""How often the end of the log is read again when nothing new was there."""
REOPEN_S = 1.0
"""How long to wait before opening the log again when it cannot be opened (not written yet)."""
SKELETONS_KEPT = 256

Points = dict[str, tuple[float, float, float]]


class FrameLogTail:
    """Follows a growing frame log; `skeleton(seq)` is the frame of that packet, if read."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._frames: dict[int, Points] = {}
        self._newest_seq = 0
        self.mirror: bool | None = None
        """The run's heading as the log says it (None before a record is read; True: the
        robot is the operator's mirror image)."""
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="frame-log", daemon=True)

    def start(self) -> FrameLogTail:
        self._thread.start()
        return self

    @property
    def newest_seq(self) -> int:
        """The newest packet seq read from the log (0 before any)."""
        return self._newest_seq

    def skeleton(self, seq: int | None = None) -> Points | None:
        """The frame of packet `seq` (None: the newest one read)."""
        return self._frames.get(self._newest_seq if seq is None else seq)

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                with self.path.open("r", encoding="ascii") as log:
                    self._follow(log)
            except OSError:
                self._stop.wait(REOPEN_S)

    def _follow(self, log: object) -> None:
        partial = ""
        while not self._stop.is_set():
            chunk = log.read()  # type: ignore[attr-defined]
            if not chunk:
                self._stop.wait(TAIL_POLL_S)
                continue
            lines = (partial + chunk).split("\n")
            partial = lines.pop()
            for line in lines:
                with contextlib.suppress(ValueError, KeyError, TypeError):
                    record = json.loads(line)
                    seq = int(record["seq"])
                    self._frames[seq] = record_points(record)
                    self._newest_seq = max(self._newest_seq, seq)
                    self.mirror = record.get("mirror") is True
            while len(self._frames) > SKELETONS_KEPT:
                del self._frames[min(self._frames)]

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=1.0)
