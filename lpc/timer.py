"""The periodic release of the control loop: release ``k`` at ``t0 + k * period`` on the monotonic
clock, a sleep until shortly before it, then a short spin (SPEC section 6).

Missed releases are skipped, never run in a burst: when a tick overran so far that the next
release is a period or more in the past, the releases that can no longer be met are counted in
`PeriodicTimer.skipped_releases` and the timer waits for the first release not yet past.
A release that is late by less than a period is run at once (a late tick, not a skipped one).

The default method and spin margin come from ``benchmarks/bench_timer.py`` on the 2-core VMs
this was written on: ``clock_nanosleep(TIMER_ABSTIME)`` followed by a spin of the last
``DEFAULT_SPIN_NS`` gives the lowest median wake-up latency, with or without the real-time
set-up; the spin is also where the loop's dry tick runs (see the figures beside
`DEFAULT_SPIN_NS`).

`wait` allocates nothing but Python ints.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from lpc.clock import Clock, NanosleepClock, SleepClock, TimerfdClock
from lpc.errors import ConfigError

__all__ = ["DEFAULT_METHOD", "DEFAULT_SPIN_NS", "METHODS", "Method", "PeriodicTimer", "make_clock"]

Method = Literal["nanosleep+spin", "nanosleep", "sleep+spin", "sleep", "timerfd+spin", "timerfd"]
METHODS: tuple[Method, ...] = (
    "nanosleep+spin",
    "nanosleep",
    "sleep+spin",
    "sleep",
    "timerfd+spin",
    "timerfd",
)
DEFAULT_METHOD: Method = "nanosleep+spin"
# Wake from the sleep this long before the release and spin the rest. Measured on the 2-core VMs
# (benchmarks/bench_timer.py, rows interleaved): the median wake-up latency of clock_nanosleep
# alone is 23-28 us with the real-time set-up and 77-123 us without; a spin of 100 us brings it
# to 1.7-3.3 us in both cases, where 50 us is not enough without SCHED_FIFO (p50 28-85 us). The
# loop's dry tick (lpc.warm) runs at the start of the spin and takes up to ~100 us itself
# (it runs with the cold caches it is there to warm): with 100 us the median wake-up rose to 69 us,
# with 200 us it is 1.4 us (benchmarks/bench_client_tick.py). 200 us is 10 % of a core at 2 ms.
# The tails (p99 and beyond) are the hypervisor's steal time there and are alike for every method.
DEFAULT_SPIN_NS = 200_000


def make_clock(method: Method) -> Clock:
    """The clock that sleeps the way `method` names (the ``+spin`` part is the timer's)."""
    base = method.removesuffix("+spin")
    if base == "nanosleep":
        return NanosleepClock()
    if base == "sleep":
        return SleepClock()
    if base == "timerfd":
        return TimerfdClock()
    raise ConfigError(f"unknown timer method {method!r}; choose one of {', '.join(METHODS)}")


class PeriodicTimer:
    """Absolute periodic releases on a monotonic clock.

    ``timer.start()`` fixes release 0 at the current time (or at `t0_ns`); each ``timer.wait()``
    returns the release time (ns) of the tick about to run, after sleeping until `spin_ns` before
    it and spinning the rest. With ``method="nanosleep"`` (or any method without ``+spin``) or
    ``spin_ns=0`` there is no spin. `clock` overrides the method's clock (a `FakeClock` in tests).
    """

    __slots__ = (
        "_clock",
        "_next_index",
        "_period_ns",
        "_spin_ns",
        "_started",
        "_t0_ns",
        "before_spin",
        "late_ticks",
        "method",
        "skipped_releases",
        "ticks",
    )

    def __init__(
        self,
        period_ns: int,
        *,
        clock: Clock | None = None,
        spin_ns: int = DEFAULT_SPIN_NS,
        method: Method = DEFAULT_METHOD,
    ) -> None:
        if period_ns <= 0:
            raise ConfigError(f"the period must be positive, got {period_ns} ns")
        if method not in METHODS:
            raise ConfigError(
                f"unknown timer method {method!r}; choose one of {', '.join(METHODS)}"
            )
        if not method.endswith("+spin"):
            spin_ns = 0
        if not 0 <= spin_ns < period_ns:
            raise ConfigError(f"spin_ns must be in [0, period) = [0, {period_ns}), got {spin_ns}")
        self._period_ns = period_ns
        self._spin_ns = spin_ns
        self.method = method
        self._clock: Clock = clock if clock is not None else make_clock(method)
        self._t0_ns = 0
        self._next_index = 0
        self._started = False
        self.before_spin: Callable[[], object] | None = None
        """Called when a sleep ends, before the spin to the release (work that keeps the tick's
        code and data warm; it must be shorter than the spin). Not called when the wait started
        inside the spin window or late."""
        self.ticks = 0
        """Releases returned by `wait`."""
        self.skipped_releases = 0
        """Releases that were more than a period past when waited for, and so never run."""
        self.late_ticks = 0
        """Releases that were already past (by less than a period) when waited for."""

    @property
    def clock(self) -> Clock:
        return self._clock

    @property
    def period_ns(self) -> int:
        return self._period_ns

    @property
    def spin_ns(self) -> int:
        return self._spin_ns

    @property
    def t0_ns(self) -> int:
        return self._t0_ns

    def start(self, t0_ns: int | None = None) -> int:
        """Fix release 0 at `t0_ns` (default: now) and reset the counters; returns t0."""
        self._t0_ns = self._clock.now_ns() if t0_ns is None else t0_ns
        self._next_index = 0
        self.ticks = 0
        self.skipped_releases = 0
        self.late_ticks = 0
        self._started = True
        return self._t0_ns

    def wait(self) -> int:
        """Wait for the next release and return its time (ns). See the module docstring for what
        happens to releases that are already past."""
        if not self._started:
            self.start()
        clock = self._clock
        period_ns = self._period_ns
        index = self._next_index
        release_ns = self._t0_ns + index * period_ns
        now_ns = clock.now_ns()
        late_ns = now_ns - release_ns
        if late_ns >= period_ns:
            # Overrun: the releases that cannot be met any more are skipped; aim at the first
            # release that is not in the past (ceil division), never run the lost ones in a burst.
            skip = -(-late_ns // period_ns)
            self.skipped_releases += skip
            index += skip
            release_ns += skip * period_ns
            late_ns -= skip * period_ns
        elif late_ns > 0:
            self.late_ticks += 1  # late by less than a period: run it now
        if late_ns < 0:
            wake_ns = release_ns - self._spin_ns
            if now_ns < wake_ns:
                clock.sleep_until_ns(wake_ns)
                # Only after a sleep: woken inside the spin window, there is no time to spare
                # (and the caches are still warm from the work that ran up to now).
                if self.before_spin is not None and self._spin_ns:
                    self.before_spin()
            if self._spin_ns:
                clock.spin_until_ns(release_ns)
        self._next_index = index + 1
        self.ticks += 1
        return release_ns
