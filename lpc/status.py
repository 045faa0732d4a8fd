"""The live one-line status of a run on a terminal (ticks, misses, wake p99, link, modality).

A separate thread wakes every `STATUS_INTERVAL_S`, reads the loop's counters and the newest
ticks' wake latencies, formats one line and rewrites it in place. The control thread never
formats or writes anything: the status thread holds the interpreter lock for a few tens of
microseconds four times a second, and it is started before the real-time set-up so it stays at
normal priority. Off when the stream is not a terminal.
"""

from __future__ import annotations

import threading
from typing import Protocol, TextIO

import numpy as np
import numpy.typing as npt

# Four updates a second: readable, and a negligible share of the control thread's time.
STATUS_INTERVAL_S = 0.25


class LoopCounters(Protocol):
    """What the status line reads from the loop (attributes, read without locking)."""

    ticks: int
    watchdog_holds: int
    holding: bool
    wake_ring_ns: npt.NDArray[np.int64]
    """The newest wake latencies (ns), written by the loop at ``tick % len``."""

    @property
    def deadline_misses(self) -> int: ...

    @property
    def applied(self) -> int: ...

    @property
    def link_up(self) -> bool: ...

    @property
    def modality_name(self) -> str: ...


def format_status(loop: LoopCounters, period_s: float) -> str:
    """The status text for the loop's current counters."""
    k = loop.ticks
    ring = loop.wake_ring_ns
    n = min(k, ring.shape[0])
    wake_p99 = f"{float(np.percentile(ring[:n], 99.0)) / 1000.0:7.1f}" if n else "      -"
    link = "up  " if loop.link_up else "down"
    hold = " HOLD" if loop.holding else ""
    return (
        f"t={k * period_s:8.2f}s ticks={k:<8d} misses={loop.deadline_misses:<5d} "
        f"wake p99(1s)={wake_p99}us link={link} applied={loop.applied:<7d} "
        f"holds={loop.watchdog_holds:<3d} {loop.modality_name}{hold}"
    )


class StatusLine:
    """Rewrites one status line on `stream` from a thread; a no-op when `enabled` is False."""

    def __init__(
        self,
        loop: LoopCounters,
        *,
        period_s: float,
        stream: TextIO,
        enabled: bool | None = None,
    ) -> None:
        self._loop = loop
        self._period_s = period_s
        self._stream = stream
        self.enabled = stream.isatty() if enabled is None else enabled
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        if not self.enabled or self._thread is not None:
            return
        self._thread = threading.Thread(target=self._run, name="c5g-status", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the thread and end the line (a final update, then a newline)."""
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join()
        self._thread = None
        self._write()
        self._stream.write("\n")
        self._stream.flush()

    def _run(self) -> None:
        while not self._stop.wait(STATUS_INTERVAL_S):
            self._write()

    def _write(self) -> None:
        self._stream.write("\r" + format_status(self._loop, self._period_s) + "\x1b[K")
        self._stream.flush()

    def __enter__(self) -> StatusLine:
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()
