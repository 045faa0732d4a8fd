"""Waiting for absolute monotonic deadlines inside an event loop, to tens of microseconds.

asyncio's and uvloop's timers have millisecond granularity (epoll and libuv time out in whole
ms), so a frame paced with `asyncio.sleep` wakes up to a millisecond late: a whole period at
1 kHz. On Linux a `timerfd` armed with an absolute CLOCK_MONOTONIC deadline (the clock of
`time.monotonic_ns`) wakes the loop's poll when the deadline passes, within the kernel's timer
slack, without spinning. Elsewhere (or if the timerfd cannot be created) the loop's own timers
are used, and `kind` says which.
"""

from __future__ import annotations

import asyncio
import ctypes
import os
import sys
import time
from collections.abc import Callable
from types import TracebackType

_CLOCK_MONOTONIC = 1
_TFD_TIMER_ABSTIME = 1
_NS_PER_S = 1_000_000_000


class _Timespec(ctypes.Structure):
    _fields_ = (("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long))


class _Itimerspec(ctypes.Structure):
    _fields_ = (("it_interval", _Timespec), ("it_value", _Timespec))


class DeadlineTimer:
    """`await sleep_until(deadline_ns)` on the monotonic clock; never returns early."""

    def __init__(self, loop: asyncio.AbstractEventLoop, *, use_timerfd: bool = True) -> None:
        self._loop = loop
        self._fd = -1
        self._waiter: asyncio.Future[None] | None = None
        self._settime: Callable[..., int] | None = None
        if use_timerfd and sys.platform.startswith("linux"):
            self._open_timerfd()

    def _open_timerfd(self) -> None:
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            create = libc.timerfd_create
            settime = libc.timerfd_settime
        except (OSError, AttributeError):
            return
        create.argtypes = (ctypes.c_int, ctypes.c_int)
        create.restype = ctypes.c_int
        settime.argtypes = (
            ctypes.c_int,
            ctypes.c_int,
            ctypes.POINTER(_Itimerspec),
            ctypes.POINTER(_Itimerspec),
        )
        settime.restype = ctypes.c_int
        fd = int(create(_CLOCK_MONOTONIC, os.O_NONBLOCK | os.O_CLOEXEC))
        if fd < 0:
            return
        try:
            self._loop.add_reader(fd, self._expired)
        except (NotImplementedError, RuntimeError):  # a loop without add_reader
            os.close(fd)
            return
        self._fd = fd
        self._settime = settime

    @property
    def kind(self) -> str:
        """ "timerfd" (microsecond wake-ups) or "loop timer" (millisecond granularity)."""
        return "timerfd" if self._fd >= 0 else "loop timer"

    async def sleep_until(self, deadline_ns: int) -> None:
        """Return once `time.monotonic_ns() >= deadline_ns`."""
        while (remaining_ns := deadline_ns - time.monotonic_ns()) > 0:
            if self._fd < 0 or self._settime is None:
                await asyncio.sleep(remaining_ns / _NS_PER_S)
                continue
            spec = _Itimerspec()
            spec.it_value.tv_sec, spec.it_value.tv_nsec = divmod(deadline_ns, _NS_PER_S)
            if self._settime(self._fd, _TFD_TIMER_ABSTIME, ctypes.byref(spec), None) != 0:
                await asyncio.sleep(remaining_ns / _NS_PER_S)
                continue
            waiter = self._loop.create_future()
            self._waiter = waiter
            try:
                await waiter
            finally:
                self._waiter = None

    def _expired(self) -> None:
        try:
            os.read(self._fd, 8)  # the expiry count; reading re-arms the readiness
        except BlockingIOError:
            return
        waiter = self._waiter
        if waiter is not None and not waiter.done():
            waiter.set_result(None)

    def close(self) -> None:
        if self._fd >= 0:
            self._loop.remove_reader(self._fd)
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> DeadlineTimer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
