"""The deadline accounting of a run (SPEC section 6), in one place: releases, misses, skipped
releases, the consecutive count and the C5G timeout fault.

`Deadlines` wraps the loop's `PeriodicTimer` (which owns the period and decides which releases
are skipped) and the run's duration:

- `wait()` is the next release, or `END` once the run's duration is over. Releases that the last
  wait skipped at or after the end are not the run's: `skipped_releases` leaves them out, so that
  ``ticks + skipped_releases`` is the number of releases in the duration.
- `account(release_ns, end_ns)` counts one tick: a **deadline miss** is a tick that ends after its
  next release (``end > release + period``); `max_consecutive_misses` is the longest run of missed
  ticks in a row.
- The C5G's count of **missed cycles** is the cycles in a row without a timely answer: the late
  ticks and the releases skipped after them (one overrun of three periods is three lost cycles).
  With `fault_after_misses` N, `account` returns True exactly once, at the first tick by which N
  such cycles came in a row: the timeout fault is due. An overrun can skip several releases at
  once, so the count may jump past N; the fault is still the one of N (`fault_detail`).

Nothing here allocates in a tick beyond Python ints.
"""

from __future__ import annotations

from typing import Final

from lpc.components import TimerLike
from lpc.errors import ConfigError

__all__ = ["END", "Deadlines"]

END: Final = -1
"""What `Deadlines.wait` returns once the run's duration is over (releases are never negative)."""


class Deadlines:
    """Releases of one run and their accounting; see the module docstring."""

    __slots__ = (
        "_duration_ns",
        "_end_ns",
        "_fault_after",
        "_releases_in_run",
        "_skipped_after_end",
        "_skipped_seen",
        "_streak",
        "_timer",
        "consecutive_misses",
        "deadline_misses",
        "fault_due",
        "max_consecutive_misses",
        "period_ns",
        "t0_ns",
    )

    def __init__(
        self,
        timer: TimerLike,
        *,
        duration_ns: int | None = None,
        fault_after_misses: int | None = None,
    ) -> None:
        if duration_ns is not None and duration_ns <= 0:
            raise ConfigError(f"the run's duration must be positive, got {duration_ns} ns")
        if fault_after_misses is not None and fault_after_misses < 1:
            raise ConfigError(f"fault_after_misses must be at least 1, got {fault_after_misses}")
        self._timer = timer
        self.period_ns: int = timer.period_ns
        """The loop's period: the timer's, read here once for everything downstream."""
        self._fault_after = fault_after_misses or 0
        self._releases_in_run = 0 if duration_ns is None else -(-duration_ns // self.period_ns)
        self._duration_ns = duration_ns
        self._end_ns: int | None = None
        self.t0_ns = 0
        self._skipped_after_end = 0
        self._skipped_seen = 0
        self._streak = 0
        self.deadline_misses = 0
        self.consecutive_misses = 0
        """Missed ticks in a row up to the newest one (0 after one that met its deadline)."""
        self.max_consecutive_misses = 0
        self.fault_due = False
        """True from the tick at which the timeout fault came due."""

    @property
    def fault_after_misses(self) -> int | None:
        return self._fault_after or None

    @property
    def fault_detail(self) -> str:
        """The timeout fault's detail: the configured count, which is what was exceeded."""
        return f"{self._fault_after} consecutive missed cycles"

    @property
    def skipped_releases(self) -> int:
        """Releases of the run never run (a tick overran them), without those past its end."""
        return int(self._timer.skipped_releases) - self._skipped_after_end

    @property
    def duration_ticks(self) -> int | None:
        """Releases in the run's duration (None: no duration)."""
        return self._releases_in_run if self._duration_ns is not None else None

    def start(self, t0_ns: int) -> int:
        """Release 0 at `t0_ns`; returns it."""
        self.t0_ns = t0 = self._timer.start(t0_ns)
        if self._duration_ns is not None:
            self._end_ns = t0 + self._duration_ns
        self._skipped_seen = self._timer.skipped_releases
        return t0

    def wait(self) -> int:
        """Wait for the next release and return it (ns), or `END` when it is past the run."""
        release = self._timer.wait()
        end_ns = self._end_ns
        if end_ns is not None and release >= end_ns:
            index = (release - self.t0_ns) // self.period_ns
            self._skipped_after_end = max(0, index - self._releases_in_run)
            return END
        return release

    def account(self, release_ns: int, end_ns: int) -> bool:
        """Count the tick released at `release_ns` that ended at `end_ns`; True when the timeout
        fault comes due with it (once a run)."""
        lost = self._timer.skipped_releases - self._skipped_seen
        self._skipped_seen += lost
        streak = self._streak + lost
        if end_ns > release_ns + self.period_ns:
            self.deadline_misses += 1
            self.consecutive_misses += 1
            if self.consecutive_misses > self.max_consecutive_misses:
                self.max_consecutive_misses = self.consecutive_misses
            streak += 1
            self._streak = streak
        else:
            self.consecutive_misses = 0
            self._streak = 0
        if self._fault_after and streak >= self._fault_after and not self.fault_due:
            self.fault_due = True
            return True
        return False
