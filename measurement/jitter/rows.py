"""The rows of ``c5g-jitter``: one ``JitterRow`` per way of running a periodic loop, and the
rows measured in this process (the naive sleep and asyncio loops, the project's timer alone).

Wake-up latency is start - release. For the naive rows the release is what the code asked for:
the previous wake-up + one period; their schedule drifts by the latency every tick (reported as
``drift_ms``). A deadline miss is a tick that ends after its next release.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lpc.realtime import RealtimeSettings, SchedulingReport, realtime_session
from lpc.stats import PERCENTILE_KEYS, deadline_misses, percentiles_us
from lpc.timer import PeriodicTimer
from measurement.errors import MeasurementError

ROW_NAMES = ("cyclictest", "naive-sleep", "naive-asyncio", "project-loop", "project-client")
"""The rows, in the table's order (the names are a contract other tools read)."""
NS_PER_MS = 1_000_000


@dataclass(frozen=True, slots=True, kw_only=True)
class JitterRow:
    """One row of the table: the samples of a run, or why there are none."""

    name: str
    latency_ns: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    deadline_misses: int = 0
    skipped_releases: int = 0
    drift_ms: float | None = None
    policy: str = "SCHED_OTHER"
    note: str | None = None
    """Why the row is unavailable (no samples), or a remark."""
    available: bool = True

    def __post_init__(self) -> None:
        if self.name not in ROW_NAMES:
            raise MeasurementError(f"unknown jitter row {self.name!r}")

    @property
    def ticks(self) -> int:
        return int(self.latency_ns.shape[0])

    def as_json(self) -> dict[str, Any]:
        if not self.available:
            wake: dict[str, float | None] = dict.fromkeys(PERCENTILE_KEYS, None)
        else:
            wake = dict(percentiles_us(self.latency_ns))
        return {
            "name": self.name,
            "available": self.available,
            "wake_latency_us": wake,
            "deadline_misses": self.deadline_misses if self.available else None,
            "ticks": self.ticks,
            "skipped_releases": self.skipped_releases,
            "drift_ms": self.drift_ms,
            "policy": self.policy,
            "note": self.note,
        }


def unavailable(name: str, reason: str) -> JitterRow:
    return JitterRow(name=name, available=False, note=reason)


def merge_rows(parts: Sequence[JitterRow]) -> JitterRow:
    """One row from the rounds of a row: samples joined, counts summed; unavailable if any
    round was (with the first reason)."""
    missing = next((p for p in parts if not p.available), None)
    if missing is not None:
        return missing
    drifts = [p.drift_ms for p in parts if p.drift_ms is not None]
    notes = [p.note for p in parts if p.note]
    return JitterRow(
        name=parts[0].name,
        latency_ns=np.concatenate([p.latency_ns for p in parts]),
        deadline_misses=sum(p.deadline_misses for p in parts),
        skipped_releases=sum(p.skipped_releases for p in parts),
        drift_ms=sum(drifts) if drifts else None,
        policy=parts[0].policy,
        note="; ".join(dict.fromkeys(notes)) or None,
    )


def naive_sleep_row(period_ns: int, ticks: int, policy: str) -> JitterRow:
    wake = np.empty(ticks + 1, dtype=np.int64)
    end = np.empty(ticks + 1, dtype=np.int64)
    now = time.monotonic_ns
    period_s = period_ns / 1e9
    wake[0] = end[0] = now()
    for i in range(1, ticks + 1):
        time.sleep(period_s)
        wake[i] = now()
        end[i] = now()
    return _relative_row("naive-sleep", wake, end, period_ns, policy)


def naive_asyncio_row(period_ns: int, ticks: int, policy: str) -> JitterRow:
    try:
        import uvloop
    except ImportError:
        return unavailable("naive-asyncio", "unavailable: uvloop is not installed")
    wake = np.empty(ticks + 1, dtype=np.int64)
    end = np.empty(ticks + 1, dtype=np.int64)
    now = time.monotonic_ns
    period_s = period_ns / 1e9

    async def run() -> None:
        wake[0] = end[0] = now()
        for i in range(1, ticks + 1):
            await asyncio.sleep(period_s)
            wake[i] = now()
            end[i] = now()

    runner = asyncio.Runner(loop_factory=uvloop.new_event_loop)
    with runner:
        runner.run(run())
    return _relative_row("naive-asyncio", wake, end, period_ns, policy)


def _relative_row(
    name: str, wake: NDArray[np.int64], end: NDArray[np.int64], period_ns: int, policy: str
) -> JitterRow:
    """Latency against the release the code asked for (the previous wake-up + a period)."""
    release = wake[:-1] + period_ns
    latency = wake[1:] - release
    drift_ms = float((wake[-1] - wake[0]) - (wake.shape[0] - 1) * period_ns) / NS_PER_MS
    return JitterRow(
        name=name,
        latency_ns=latency,
        deadline_misses=deadline_misses(release, end[1:], period_ns),
        drift_ms=drift_ms,
        policy=policy,
    )


def project_loop_row(period_ns: int, ticks: int, policy: str) -> JitterRow:
    timer = PeriodicTimer(period_ns)
    release = np.empty(ticks, dtype=np.int64)
    start = np.empty(ticks, dtype=np.int64)
    end = np.empty(ticks, dtype=np.int64)
    now = time.monotonic_ns
    timer.start(now() + period_ns)
    for i in range(ticks):
        release[i] = timer.wait()
        start[i] = now()
        end[i] = now()
    return JitterRow(
        name="project-loop",
        latency_ns=start - release,
        deadline_misses=deadline_misses(release, end, period_ns),
        skipped_releases=timer.skipped_releases,
        policy=policy,
    )


def in_session(
    settings: RealtimeSettings,
    row: Callable[[int, int, str], JitterRow],
    period_ns: int,
    ticks: int,
) -> tuple[JitterRow, SchedulingReport]:
    """Run one Python row inside the real-time session (made and undone around it)."""
    with realtime_session(settings) as report:
        result = row(period_ns, ticks, report.policy)
    return result, report
