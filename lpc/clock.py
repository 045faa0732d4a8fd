"""The monotonic clock and the ways of sleeping until an absolute time on it.

Every clock here has the same three methods (the `Clock` protocol), so the periodic timer, the loop
and the tests do not care which one is behind it:

- ``now_ns()``: the monotonic time in nanoseconds;
- ``sleep_until_ns(t)``: block until ``t`` (an absolute time; returns at once if it is past);
- ``spin_until_ns(t)``: busy-wait until ``t`` (the last, short part of a wait).

Implementations:

- `NanosleepClock` (the default): ``clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`` through
  ctypes, restarted on EINTR. An absolute sleep cannot drift and does not suffer from the time
  between reading the clock and going to sleep.
- `SleepClock`: ``time.sleep(t - now)``, the plain sleep, for the comparison.
- `TimerfdClock`: a ``timerfd`` armed with ``TFD_TIMER_ABSTIME`` and read, for the comparison.
- `FakeClock`: for tests; time moves only by sleeps, spins and `advance`.

No method allocates beyond Python ints; the ctypes structures are made once per clock.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import os
import time
from typing import Protocol

from lpc.errors import ConfigError, RealtimeError

__all__ = [
    "CLOCK_MONOTONIC",
    "HAVE_CLOCK_NANOSLEEP",
    "HAVE_TIMERFD",
    "TIMER_ABSTIME",
    "Clock",
    "FakeClock",
    "NanosleepClock",
    "SleepClock",
    "TimerfdClock",
    "monotonic_ns",
    "sleep_until_ns",
]

CLOCK_MONOTONIC = 1  # <linux/time.h>
TIMER_ABSTIME = 1  # <linux/time.h>: the request is an absolute time, not an interval
TFD_TIMER_ABSTIME = 1  # <sys/timerfd.h>
TFD_CLOEXEC = os.O_CLOEXEC if hasattr(os, "O_CLOEXEC") else 0o2000000
NS_PER_S = 1_000_000_000

monotonic_ns = time.monotonic_ns
"""The monotonic clock in nanoseconds (CLOCK_MONOTONIC on Linux)."""


class Clock(Protocol):
    """What the periodic timer needs from a clock."""

    def now_ns(self) -> int:
        """The monotonic time in nanoseconds."""

    def sleep_until_ns(self, deadline_ns: int) -> None:
        """Block until `deadline_ns`; return at once if it is already past."""

    def spin_until_ns(self, deadline_ns: int) -> None:
        """Busy-wait until `deadline_ns`."""


class _Timespec(ctypes.Structure):
    _fields_ = (("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long))


class _Itimerspec(ctypes.Structure):
    _fields_ = (("it_interval", _Timespec), ("it_value", _Timespec))


def _load_libc() -> ctypes.CDLL | None:
    name = ctypes.util.find_library("c") or "libc.so.6"
    try:
        return ctypes.CDLL(name, use_errno=True)
    except OSError:
        return None


_LIBC = _load_libc()
HAVE_CLOCK_NANOSLEEP = _LIBC is not None and hasattr(_LIBC, "clock_nanosleep")
HAVE_TIMERFD = _LIBC is not None and hasattr(_LIBC, "timerfd_create")


def _spin_until_ns(deadline_ns: int) -> None:
    clock = time.monotonic_ns
    while clock() < deadline_ns:
        pass


class NanosleepClock:
    """``clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)``; falls back to `SleepClock`'s way
    when libc has no ``clock_nanosleep`` (not Linux)."""

    __slots__ = ("_call", "_ts", "_ts_ref")

    def __init__(self) -> None:
        self._ts = _Timespec()
        self._ts_ref = ctypes.byref(self._ts)
        self._call = _LIBC.clock_nanosleep if HAVE_CLOCK_NANOSLEEP and _LIBC is not None else None

    def now_ns(self) -> int:
        return time.monotonic_ns()

    def sleep_until_ns(self, deadline_ns: int) -> None:
        call = self._call
        if call is None:
            remaining_ns = deadline_ns - time.monotonic_ns()
            if remaining_ns > 0:
                time.sleep(remaining_ns / NS_PER_S)
            return
        ts = self._ts
        ts.tv_sec, ts.tv_nsec = divmod(deadline_ns, NS_PER_S)
        # clock_nanosleep returns the error number (it does not set errno). An absolute request is
        # simply repeated after a signal: no remaining time to compute.
        while call(CLOCK_MONOTONIC, TIMER_ABSTIME, self._ts_ref, None) == errno.EINTR:
            pass

    def spin_until_ns(self, deadline_ns: int) -> None:
        _spin_until_ns(deadline_ns)


class SleepClock:
    """The plain ``time.sleep(deadline - now)`` (a relative sleep to an absolute deadline)."""

    __slots__ = ()

    def now_ns(self) -> int:
        return time.monotonic_ns()

    def sleep_until_ns(self, deadline_ns: int) -> None:
        remaining_ns = deadline_ns - time.monotonic_ns()
        if remaining_ns > 0:
            time.sleep(remaining_ns / NS_PER_S)

    def spin_until_ns(self, deadline_ns: int) -> None:
        _spin_until_ns(deadline_ns)


class TimerfdClock:
    """A ``timerfd`` on CLOCK_MONOTONIC armed for each deadline with ``TFD_TIMER_ABSTIME``, then
    read (the read blocks until it expires). Holds a file descriptor: `close` it (or use ``with``).
    """

    __slots__ = ("_buffers", "_fd", "_settime", "_spec", "_spec_ref")

    def __init__(self) -> None:
        if not HAVE_TIMERFD or _LIBC is None:
            raise RealtimeError("timerfd is not available on this system")
        fd = int(_LIBC.timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC))
        if fd < 0:
            code = ctypes.get_errno()
            raise RealtimeError(f"timerfd_create failed: {os.strerror(code)}")
        self._fd = fd
        self._settime = _LIBC.timerfd_settime
        self._spec = _Itimerspec()
        self._spec_ref = ctypes.byref(self._spec)
        self._buffers = [bytearray(8)]  # the expiration count; reused, never reallocated

    def now_ns(self) -> int:
        return time.monotonic_ns()

    def sleep_until_ns(self, deadline_ns: int) -> None:
        if deadline_ns <= time.monotonic_ns():
            return
        value = self._spec.it_value
        value.tv_sec, value.tv_nsec = divmod(deadline_ns, NS_PER_S)
        self._settime(self._fd, TFD_TIMER_ABSTIME, self._spec_ref, None)
        while True:
            try:
                os.readv(self._fd, self._buffers)
            except InterruptedError:  # pragma: no cover - PEP 475 retries already
                continue
            return

    def spin_until_ns(self, deadline_ns: int) -> None:
        _spin_until_ns(deadline_ns)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> TimerfdClock:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


class FakeClock:
    """A clock for tests: time stands still except through `sleep_until_ns`, `spin_until_ns` and
    `advance`, so a test scripts on-time ticks, late ticks and overruns exactly.

    It counts the calls (`sleeps`, `spins`) so a test can check how a wait was made.
    """

    __slots__ = ("_now_ns", "sleeps", "spins")

    def __init__(self, start_ns: int = 0) -> None:
        self._now_ns = start_ns
        self.sleeps = 0
        self.spins = 0

    def now_ns(self) -> int:
        return self._now_ns

    def sleep_until_ns(self, deadline_ns: int) -> None:
        self.sleeps += 1
        self._now_ns = max(self._now_ns, deadline_ns)

    def spin_until_ns(self, deadline_ns: int) -> None:
        self.spins += 1
        self._now_ns = max(self._now_ns, deadline_ns)

    def advance(self, duration_ns: int) -> None:
        """Let `duration_ns` pass (the work of a tick, a preemption)."""
        if duration_ns < 0:
            raise ConfigError(f"time cannot go back: advance({duration_ns})")
        self._now_ns += duration_ns


_DEFAULT_CLOCK = NanosleepClock()


def sleep_until_ns(deadline_ns: int) -> None:
    """Sleep until the absolute monotonic time `deadline_ns` (``clock_nanosleep`` with
    ``TIMER_ABSTIME``, restarted on EINTR); return at once if it is already past."""
    _DEFAULT_CLOCK.sleep_until_ns(deadline_ns)
