"""The server's send log (``teleop-server --send-log FILE``): its writer and its reader.

One line ``seq frame_ns sent_ns`` per packet: the packet's sequence number, the monotonic time in
nanoseconds when its skeleton frame entered the pipeline, and the monotonic time when its bytes
had been handed to the transport of every connected client that keeps up (a client that is
behind gets them from its backlog later, or never: see `teleop_server.serving.fanout`).
``sent_ns - frame_ns`` is the server's frame-to-socket latency: retargeting, filter, packing and
fan-out. Joined to the frame log and the client's CSV by ``seq``.

`SendLog.record` is on the server's send path: it appends a tuple, no formatting and no I/O
(`run_files.batched`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from run_files.batched import BatchedLog
from run_files.errors import FileFormatError

__all__ = ["SendLog", "SendRecords", "read_send_log"]

IntArray = npt.NDArray[np.int64]


def _send_line(item: tuple[int, int, int]) -> str:
    return f"{item[0]} {item[1]} {item[2]}\n"


class SendLog(BatchedLog[tuple[int, int, int]]):
    """``seq frame_ns sent_ns`` per packet; use as a context manager."""

    __slots__ = ()

    def __init__(self, path: str | Path) -> None:
        super().__init__(path, "send log", _send_line)

    def record(self, seq: int, frame_ns: int, sent_ns: int) -> None:
        """Log one packet; cheap enough for the hot path (no I/O, no formatting here)."""
        self._append((seq, frame_ns, sent_ns))

    def __enter__(self) -> SendLog:
        return self


@dataclass(frozen=True, slots=True, kw_only=True)
class SendRecords:
    """The server's send log as arrays, one row per packet, in the order written."""

    seq: IntArray
    frame_ns: IntArray
    sent_ns: IntArray

    def __post_init__(self) -> None:
        n = self.seq.shape[0]
        if self.seq.ndim != 1 or self.frame_ns.shape != (n,) or self.sent_ns.shape != (n,):
            raise FileFormatError("send log columns must be 1-D arrays of one length")
        if n and np.any(np.diff(self.seq) <= 0):
            raise FileFormatError("send log seq must be strictly increasing")

    def __len__(self) -> int:
        return int(self.seq.shape[0])


def read_send_log(path: str | Path) -> SendRecords:
    """The send log's ``seq frame_ns sent_ns`` lines; FileFormatError naming the file if it is
    missing or malformed."""
    try:
        text = Path(path).read_text(encoding="ascii")
    except (OSError, UnicodeDecodeError) as exc:
        raise FileFormatError(f"cannot read the send log {path}: {exc}") from exc
    lines = text.splitlines()
    for number, line in enumerate(lines, start=1):
        if len(line.split()) != 3:
            raise FileFormatError(f"{path}:{number}: expected 'seq frame_ns sent_ns', got {line!r}")
    try:
        data = np.array(text.split(), dtype=np.int64).reshape(-1, 3)
    except ValueError as exc:
        raise FileFormatError(f"{path}: not integers: {exc}") from exc
    return SendRecords(
        seq=np.ascontiguousarray(data[:, 0]),
        frame_ns=np.ascontiguousarray(data[:, 1]),
        sent_ns=np.ascontiguousarray(data[:, 2]),
    )
