"""Per-tick timing records and the statistics computed from them after the run.

`TickRecorder` writes one row per tick into preallocated numpy arrays: release, start and end
times (ns), the time of each part of the tick (`PARTS`), the newest applied ``seq`` and the
target, command and measured joints. `record` allocates nothing: it stores scalars and copies
three (6,) rows into existing memory.

Allocation happens only in whole chunks: the first chunk of `capacity_ticks` rows is made (and
touched, so its pages are resident before `mlockall` and the loop) by the constructor; when a run
without a fixed duration fills it, `record` makes one more chunk of `chunk_ticks` rows
(`GROWTH_CHUNK_TICKS` by default). That happens once every `chunk_ticks` ticks, after the tick's
end time was taken (outside the timed part, but inside the period), and is counted in `chunks`.

The statistics of a finished run are computed vectorised: wake latency = start - release,
execution = end - start, a deadline miss is a tick that ends after its next release (release +
period). The live deadline accounting of the run is `lpc.deadlines.Deadlines`'.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lpc.errors import ConfigError
from protocol.packet import VALUE_COUNT

__all__ = [
    "GROWTH_CHUNK_TICKS",
    "PARTS",
    "PERCENTILE_KEYS",
    "PERCENTILE_METHOD",
    "TickLog",
    "TickRecorder",
    "deadline_miss_mask",
    "deadline_misses",
    "max_consecutive_misses",
    "percentiles_us",
]

PARTS: tuple[str, ...] = ("decode", "ik", "interp", "sim", "state")
"""The timed parts of a tick, in order: read+decode, inverse kinematics, interpolator, pybullet."""
PERCENTILE_KEYS: tuple[str, ...] = ("p50", "p90", "p99", "p999", "max")
_PERCENTILES = [50.0, 90.0, 99.0, 99.9]
PERCENTILE_METHOD: Final = "linear"
"""numpy's default (Hyndman & Fan type 7): interpolates between the two nearest samples."""
# Rows per chunk when a run without a fixed duration fills its record (~210 kB). A chunk is made
# after the end of a tick's timed part and takes ~0.1 ms here, well inside the slack of even the
# 0.4 ms period; one chunk of 10 minutes at 2 ms (300,000 ticks, 60 MB) took 52 ms: 25 periods
# without a command.
GROWTH_CHUNK_TICKS = 1024
JOINTS = VALUE_COUNT  # a packet's six values are the six joints the loop drives
NS_PER_US = 1_000.0


def percentiles_us(samples_ns: ArrayLike) -> dict[str, float]:
    """p50, p90, p99, p999 and max of `samples_ns` (nanoseconds), in microseconds.

    Percentiles by numpy's ``linear`` method (`PERCENTILE_METHOD`). An empty input gives 0.0 for
    every key (a run without ticks has no latency to report, and JSON has no NaN); the report's
    tick count says that there was nothing to measure.
    """
    values = np.asarray(samples_ns, dtype=np.float64).ravel()
    if values.size == 0:
        return dict.fromkeys(PERCENTILE_KEYS, 0.0)
    points = np.percentile(values, _PERCENTILES, method=PERCENTILE_METHOD)
    result = {key: float(v) / NS_PER_US for key, v in zip(PERCENTILE_KEYS, points, strict=False)}
    result["max"] = float(values.max()) / NS_PER_US
    return result


def deadline_miss_mask(
    release_ns: NDArray[np.int64], end_ns: NDArray[np.int64], period_ns: int
) -> NDArray[np.bool_]:
    """True where a tick ended after its next release (release + period)."""
    return np.asarray(end_ns, dtype=np.int64) > np.asarray(release_ns, dtype=np.int64) + period_ns


def deadline_misses(
    release_ns: NDArray[np.int64], end_ns: NDArray[np.int64], period_ns: int
) -> int:
    """How many ticks ended after their next release."""
    return int(np.count_nonzero(deadline_miss_mask(release_ns, end_ns, period_ns)))


def max_consecutive_misses(miss_mask: ArrayLike) -> int:
    """The longest run of consecutive True values (consecutive recorded ticks that missed)."""
    mask = np.asarray(miss_mask, dtype=np.bool_).ravel()
    if not mask.any():
        return 0
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.diff(padded)
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    return int((ends - starts).max())


@dataclass(frozen=True, slots=True, kw_only=True)
class TickLog:
    """The contiguous arrays of a finished run (``TickRecorder.log()``) and their statistics."""

    period_ns: int
    release_ns: NDArray[np.int64]
    start_ns: NDArray[np.int64]
    end_ns: NDArray[np.int64]
    part_ns: NDArray[np.int64]
    """(ticks, len(PARTS)) int64: the time of each part of each tick."""
    seq: NDArray[np.uint64]
    target: NDArray[np.float64]
    cmd: NDArray[np.float64]
    meas: NDArray[np.float64]
    override_pct: NDArray[np.float64]
    """The speed override in force in each tick, percent (100 without an override)."""

    def __len__(self) -> int:
        return int(self.release_ns.shape[0])

    @property
    def wake_latency_ns(self) -> NDArray[np.int64]:
        return self.start_ns - self.release_ns

    @property
    def exec_ns(self) -> NDArray[np.int64]:
        return self.end_ns - self.start_ns

    @property
    def applying_mask(self) -> NDArray[np.bool_]:
        """True where a tick applied a new packet: its applied seq differs from the tick
        before's (the first tick: from 0, the seq before any packet)."""
        seq = self.seq
        return np.asarray(seq != np.concatenate(([np.uint64(0)], seq[:-1])), dtype=np.bool_)

    @property
    def miss_mask(self) -> NDArray[np.bool_]:
        return deadline_miss_mask(self.release_ns, self.end_ns, self.period_ns)

    @property
    def deadline_misses(self) -> int:
        return int(np.count_nonzero(self.miss_mask))

    @property
    def max_consecutive_misses(self) -> int:
        return max_consecutive_misses(self.miss_mask)

    def part(self, name: str) -> NDArray[np.int64]:
        """The times (ns) of one part of the tick, by its name in `PARTS`."""
        return self.part_ns[:, PARTS.index(name)]

    def summary(self) -> dict[str, Any]:
        """Counts and percentiles (µs) in the report's shape."""
        return {
            "ticks": len(self),
            "deadline_misses": self.deadline_misses,
            "max_consecutive_misses": self.max_consecutive_misses,
            "wake_latency_us": percentiles_us(self.wake_latency_ns),
            "exec_time_us": percentiles_us(self.exec_ns),
            "parts_us": {name: percentiles_us(self.part(name)) for name in PARTS},
        }


class _Chunk:
    __slots__ = (
        "cmd",
        "end_ns",
        "meas",
        "override_pct",
        "part_ns",
        "release_ns",
        "seq",
        "start_ns",
        "target",
    )

    def __init__(self, rows: int) -> None:
        # Filled at once so the pages are resident now (and locked by mlockall) rather than
        # faulted in on first write inside a tick.
        self.release_ns = np.empty(rows, dtype=np.int64)
        self.start_ns = np.empty(rows, dtype=np.int64)
        self.end_ns = np.empty(rows, dtype=np.int64)
        self.part_ns = np.empty((rows, len(PARTS)), dtype=np.int64)
        self.seq = np.empty(rows, dtype=np.uint64)
        self.target = np.empty((rows, JOINTS), dtype=np.float64)
        self.cmd = np.empty((rows, JOINTS), dtype=np.float64)
        self.meas = np.empty((rows, JOINTS), dtype=np.float64)
        self.override_pct = np.empty(rows, dtype=np.float64)
        for array in self._arrays():
            array.fill(0)

    def _arrays(self) -> tuple[NDArray[Any], ...]:
        return (
            self.release_ns,
            self.start_ns,
            self.end_ns,
            self.part_ns,
            self.seq,
            self.target,
            self.cmd,
            self.meas,
            self.override_pct,
        )


class TickRecorder:
    """Preallocated per-tick records of a run; see the module docstring for when it allocates."""

    __slots__ = ("_chunk", "_chunk_index", "_chunk_ticks", "_chunks", "period_ns", "ticks")

    def __init__(
        self, capacity_ticks: int, *, period_ns: int, chunk_ticks: int = GROWTH_CHUNK_TICKS
    ) -> None:
        if capacity_ticks <= 0:
            raise ConfigError(f"capacity_ticks must be positive, got {capacity_ticks}")
        if period_ns <= 0:
            raise ConfigError(f"period_ns must be positive, got {period_ns}")
        if chunk_ticks <= 0:
            raise ConfigError(f"chunk_ticks must be positive, got {chunk_ticks}")
        self._chunk_ticks = chunk_ticks
        self.period_ns = period_ns
        self._chunk = _Chunk(capacity_ticks)
        self._chunks: list[_Chunk] = [self._chunk]
        self._chunk_index = 0
        self.ticks = 0
        """Ticks recorded."""

    @property
    def chunks(self) -> int:
        """Chunks allocated so far (1 + the growths)."""
        return len(self._chunks)

    def record(
        self,
        release_ns: int,
        start_ns: int,
        end_ns: int,
        seq: int,
        decode_ns: int,
        ik_ns: int,
        interp_ns: int,
        sim_ns: int,
        target: NDArray[np.float64],
        cmd: NDArray[np.float64],
        meas: NDArray[np.float64],
        *,
        state_ns: int = 0,
        override_pct: float = 100.0,
    ) -> None:
        """Store one tick (a new chunk first when the current one is full)."""
        chunk = self._chunk
        i = self._chunk_index
        if i == chunk.release_ns.shape[0]:
            chunk = self._chunk = _Chunk(self._chunk_ticks)
            self._chunks.append(chunk)
            i = 0
        self._chunk_index = i + 1
        chunk.release_ns[i] = release_ns
        chunk.start_ns[i] = start_ns
        chunk.end_ns[i] = end_ns
        parts = chunk.part_ns
        parts[i, 0] = decode_ns
        parts[i, 1] = ik_ns
        parts[i, 2] = interp_ns
        parts[i, 3] = sim_ns
        parts[i, 4] = state_ns
        chunk.seq[i] = seq
        chunk.target[i] = target
        chunk.cmd[i] = cmd
        chunk.meas[i] = meas
        chunk.override_pct[i] = override_pct
        self.ticks += 1

    def log(self) -> TickLog:
        """The stored ticks as contiguous arrays (copies; call after the run)."""
        used = [(c, c.release_ns.shape[0]) for c in self._chunks[:-1]]
        used.append((self._chunks[-1], self._chunk_index))
        return TickLog(
            period_ns=self.period_ns,
            **{
                name: np.concatenate([getattr(c, name)[:n] for c, n in used])
                for name in _Chunk.__slots__
            },
        )
