"""cyclictest as the reference: building its command line, running it, and turning its latency
histogram into the same samples and percentiles as the Python rows.

cyclictest prints min/avg/max only, unless asked for a histogram (``-h N``): then one line per
microsecond bucket (``000123 000045``: 45 wake-ups with a latency of 123 µs) and a trailer with
the overflows (wake-ups beyond N µs) and the maximum. The percentiles here are computed from the
histogram with microsecond resolution; overflows count at the reported maximum.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from lpc.stats import percentiles_us
from measurement.errors import LogError

__all__ = [
    "CYCLICTEST_HISTOGRAM_US",
    "CyclictestResult",
    "cyclictest_command",
    "parse_cyclictest",
    "run_cyclictest",
]

CYCLICTEST_HISTOGRAM_US = 20_000  # ten 2 ms periods: anything beyond is an overflow at the max
NS_PER_US = 1_000
_BUCKET = re.compile(r"^(\d{6,})\s+(\d+)\s*$")
_TRAILER = re.compile(r"^#\s*(Total|Min Latencies|Avg Latencies|Max Latencies|Histogram Overflows):"
                      r"\s*(\d+)")  # fmt: skip
INSTALL_HINT = "apt-get install rt-tests"


@dataclass(frozen=True, slots=True, kw_only=True)
class CyclictestResult:
    """One cyclictest thread's wake-up latencies."""

    latency_ns: NDArray[np.int64]
    """One sample per wake-up (µs resolution, in ns), overflows at the maximum."""
    max_us: int
    overflows: int

    def __post_init__(self) -> None:
        if self.overflows < 0 or self.max_us < 0:
            raise LogError("cyclictest counts cannot be negative")

    @property
    def ticks(self) -> int:
        return int(self.latency_ns.shape[0])

    def percentiles_us(self) -> dict[str, float]:
        return percentiles_us(self.latency_ns)


def cyclictest_command(
    *,
    interval_us: int,
    loops: int,
    priority: int | None,
    cpu: int | None,
    histogram_us: int = CYCLICTEST_HISTOGRAM_US,
    executable: str = "cyclictest",
) -> list[str]:
    """``cyclictest -p P -i I -m -l N -q -h H [-a CPU]``; `priority` None runs it at SCHED_OTHER."""
    command = [executable]
    if priority is not None:
        command += ["-p", str(priority)]
    command += ["-i", str(interval_us), "-m", "-l", str(loops), "-q", "-h", str(histogram_us)]
    if cpu is not None:
        command += ["-a", str(cpu)]
    return command


def parse_cyclictest(text: str) -> CyclictestResult:
    """The histogram output of one cyclictest thread (``-q -h N``) as samples."""
    buckets: list[int] = []
    counts: list[int] = []
    trailer: dict[str, int] = {}
    for line in text.splitlines():
        bucket = _BUCKET.match(line)
        if bucket is not None:
            count = int(bucket.group(2))
            if count:
                buckets.append(int(bucket.group(1)))
                counts.append(count)
            continue
        field = _TRAILER.match(line)
        if field is not None and field.group(1) not in trailer:
            trailer[field.group(1)] = int(field.group(2))
    if "Max Latencies" not in trailer:
        raise LogError("no cyclictest histogram in this output (was it run with -h?)")
    max_us = trailer["Max Latencies"]
    overflows = trailer.get("Histogram Overflows", 0)
    values = np.repeat(np.asarray(buckets, dtype=np.int64), np.asarray(counts, dtype=np.int64))
    if overflows:
        values = np.concatenate([values, np.full(overflows, max_us, dtype=np.int64)])
    return CyclictestResult(latency_ns=values * NS_PER_US, max_us=max_us, overflows=overflows)


def run_cyclictest(command: Sequence[str], *, timeout_s: float) -> CyclictestResult | str:
    """Run cyclictest; its result, or a one-line reason why there is none."""
    if shutil.which(command[0]) is None:
        return f"unavailable: cyclictest not found ({INSTALL_HINT})"
    try:
        done = subprocess.run(
            list(command), capture_output=True, text=True, timeout=timeout_s, check=False
        )
    except subprocess.TimeoutExpired:
        return f"unavailable: cyclictest did not finish within {timeout_s:.0f} s"
    if done.returncode != 0:
        reason = (done.stderr.strip().splitlines() or [f"exit code {done.returncode}"])[-1]
        return f"unavailable: cyclictest failed: {reason}"
    try:
        return parse_cyclictest(done.stdout)
    except ValueError as exc:  # a LogError, or a number that does not parse
        return f"unavailable: {exc}"
