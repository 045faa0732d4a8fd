"""A log written by a background thread: items in the hot path, lines on disk.

The writer's thread only appends an item per record to a list (a reference is enough when the
item is immutable); whole batches go to a writer thread that formats and writes them, so neither
formatting nor a slow disk holds up the caller.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Generic, TypeVar

from run_files.errors import LogWriteError

__all__ = ["BATCH_AGE_S", "BATCH_LINES", "BatchedLog"]

BATCH_LINES = 512
"""Lines handed to the writer thread at once: ~0.5 s at 1 kHz, a few kB per write."""
BATCH_AGE_S = 0.2
"""A batch older than this goes to the writer anyway (and reaches the file): at a tracker's
30 Hz, 512 lines would be 17 s, and the live view follows the frame log as it grows."""

_STOP = None
Item = TypeVar("Item")


class BatchedLog(Generic[Item]):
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
            raise LogWriteError(f"cannot write the {what} {self._path}: {exc.strerror}") from exc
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
        """Write what is left, stop the thread and close the file; LogWriteError on failure."""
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
            raise LogWriteError(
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
