"""The send log: one line per packet, for frame-to-socket latency measurement.

Each line is ``seq frame_ns sent_ns``: the packet's sequence number, the monotonic time in
nanoseconds when its skeleton frame entered the pipeline, and the monotonic time when its bytes
had been handed to the transport of every connected client that keeps up (a client that is
behind gets them from its backlog later, or never: see `teleop_server.fanout`).
``sent_ns - frame_ns`` is the server's frame-to-socket latency: retargeting, filter, packing and
fan-out.

The event loop only formats a short string per packet and appends it to a list; whole batches go
to a writer thread, so a slow disk never blocks the loop (file writes release the GIL).
"""

from __future__ import annotations

import queue
import threading
from pathlib import Path
from types import TracebackType

from teleop_server.errors import ServerError

BATCH_LINES = 512
"""Lines handed to the writer thread at once: ~0.5 s at 1 kHz, a few kB per write."""

_STOP = None


class SendLog:
    """A line-per-packet log written by a background thread; use as a context manager."""

    __slots__ = ("_batch", "_error", "_file", "_path", "_queue", "_thread", "lines")

    def __init__(self, path: str | Path) -> None:
        self._path = Path(path)
        try:
            self._file = self._path.open("w", encoding="ascii", buffering=1 << 16)
        except OSError as exc:
            raise ServerError(f"cannot write the send log {self._path}: {exc.strerror}") from exc
        self._batch: list[str] = []
        self._queue: queue.SimpleQueue[list[str] | None] = queue.SimpleQueue()
        self._error: OSError | None = None
        self.lines = 0
        self._thread = threading.Thread(target=self._write_batches, name="send-log", daemon=True)
        self._thread.start()

    @property
    def path(self) -> Path:
        return self._path

    def record(self, seq: int, frame_ns: int, sent_ns: int) -> None:
        """Log one packet; cheap enough for the hot path (no I/O here)."""
        batch = self._batch
        batch.append(f"{seq} {frame_ns} {sent_ns}\n")
        if len(batch) >= BATCH_LINES:
            self._queue.put(batch)
            self._batch = []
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
                f"cannot write the send log {self._path}: {self._error.strerror}"
            ) from self._error

    def _write_batches(self) -> None:
        while True:
            batch = self._queue.get()
            if batch is _STOP:
                return
            if self._error is not None:
                continue
            try:
                self._file.write("".join(batch))
            except OSError as exc:
                self._error = exc

    def __enter__(self) -> SendLog:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
