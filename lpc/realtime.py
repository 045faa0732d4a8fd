"""Best-effort real-time set-up of the loop's process, undone on exit.

`realtime_session(settings)` is a context manager; inside it, as far as the system allows:

- SCHED_FIFO at `priority` (``sched_setscheduler``; needs CAP_SYS_NICE or an RLIMIT_RTPRIO);
- ``mlockall(MCL_CURRENT | MCL_FUTURE)`` through ctypes: no page fault stalls a tick;
- CPU affinity to one CPU (default: the last one, away from where the kernel and most interrupts
  tend to land on CPU 0);
- the garbage collector frozen (``gc.freeze``: the objects made so far leave its generations) and
  disabled: no collection pauses inside the loop;
- ``/dev/cpu_dma_latency`` written 0 (a 4-byte int) and kept open for the run, as cyclictest does:
  the CPU stays out of deep C-states, whose exit latency otherwise adds to every wake-up.

The scheduling policy and the affinity are set for the calling thread (the loop's); threads
started inside the session inherit them, threads started before keep theirs (start a status or
receiver thread first to keep it at SCHED_OTHER on every CPU). ``mlockall`` is for the
whole process.

Each step that cannot be had (no privilege, no such file) is skipped with one line in
`SchedulingReport.notes`; the run goes on. The yielded report says what was actually obtained.
On exit everything is restored: the previous scheduling policy and priority, ``munlockall``, the
previous affinity, the GC state, and the PM QoS request is dropped by closing the file.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import gc
import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field

from pydantic import BaseModel, ConfigDict, Field

from lpc.errors import ConfigError

__all__ = ["CPU_DMA_LATENCY_PATH", "RealtimeSettings", "SchedulingReport", "realtime_session"]

CPU_DMA_LATENCY_PATH = "/dev/cpu_dma_latency"
MCL_CURRENT = 1  # <sys/mman.h>
MCL_FUTURE = 2
PRIORITY_MIN = 1  # SCHED_FIFO priorities on Linux are 1..99
PRIORITY_MAX = 99
DEFAULT_PRIORITY = 80  # as cyclictest -p 80: above the kernel's threaded IRQs (50)


class RealtimeSettings(BaseModel):
    """What to ask for. Every step is on by default; `realtime=False` turns all of them off."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    realtime: bool = True
    """Master switch: False = SCHED_OTHER and nothing else changed."""
    priority: int = Field(default=DEFAULT_PRIORITY, ge=PRIORITY_MIN, le=PRIORITY_MAX)
    cpu: int | None = Field(default=None, ge=0)
    """The CPU to pin the process to; None = the last CPU the process may run on."""
    mlock: bool = True
    dma_latency: bool = True
    freeze_gc: bool = True


@dataclass(frozen=True, slots=True, kw_only=True)
class SchedulingReport:
    """What was obtained (the report's ``scheduling`` section)."""

    policy: str
    """``SCHED_FIFO`` or ``SCHED_OTHER``."""
    priority: int
    mlockall: bool
    cpu_affinity: list[int]
    gc_frozen: bool
    cpu_dma_latency_us: int | None
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if self.policy not in ("SCHED_FIFO", "SCHED_OTHER"):
            raise ConfigError(f"unknown scheduling policy {self.policy!r}")
        if self.policy == "SCHED_FIFO" and not PRIORITY_MIN <= self.priority <= PRIORITY_MAX:
            raise ConfigError(f"a SCHED_FIFO priority is 1..99, got {self.priority}")

    def as_dict(self) -> dict[str, object]:
        return {
            "policy": self.policy,
            "priority": self.priority,
            "mlockall": self.mlockall,
            "cpu_affinity": list(self.cpu_affinity),
            "gc_frozen": self.gc_frozen,
            "cpu_dma_latency_us": self.cpu_dma_latency_us,
            "notes": list(self.notes),
        }


def _libc() -> ctypes.CDLL | None:
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    except OSError:
        return None


def _mlockall(libc: ctypes.CDLL | None) -> str | None:
    """None on success, else why not."""
    if libc is None or not hasattr(libc, "mlockall"):
        return "mlockall: not available"
    if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
        return f"mlockall: {os.strerror(ctypes.get_errno())}"
    return None


def _current_affinity() -> set[int] | None:
    if not hasattr(os, "sched_getaffinity"):
        return None
    return set(os.sched_getaffinity(0))


@contextlib.contextmanager
def realtime_session(settings: RealtimeSettings | None = None) -> Iterator[SchedulingReport]:
    """Apply `settings` as far as possible, yield what was obtained, restore on exit."""
    settings = settings if settings is not None else RealtimeSettings()
    notes: list[str] = []
    libc = _libc()
    with contextlib.ExitStack() as undo:
        # Scheduling policy.
        policy, priority = "SCHED_OTHER", 0
        if settings.realtime and hasattr(os, "sched_setscheduler"):
            old_policy = os.sched_getscheduler(0)
            old_param = os.sched_getparam(0)
            try:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(settings.priority))
            except OSError as exc:
                notes.append(f"SCHED_FIFO {settings.priority}: {exc.strerror or exc}")
            else:
                policy, priority = "SCHED_FIFO", settings.priority
                undo.callback(_restore_scheduler, old_policy, old_param)
        elif settings.realtime:
            notes.append("SCHED_FIFO: not available on this system")

        # Memory locking.
        locked = False
        if settings.realtime and settings.mlock:
            failure = _mlockall(libc)
            if failure is None:
                locked = True
                if libc is not None:
                    undo.callback(libc.munlockall)
            else:
                notes.append(failure)

        # CPU affinity.
        before = _current_affinity()
        affinity = sorted(before) if before is not None else []
        if settings.realtime and before is not None:
            cpu = settings.cpu if settings.cpu is not None else max(before)
            try:
                os.sched_setaffinity(0, {cpu})
            except OSError as exc:
                notes.append(f"CPU affinity {{{cpu}}}: {exc.strerror or exc}")
            else:
                affinity = [cpu]
                undo.callback(os.sched_setaffinity, 0, before)

        # Garbage collector.
        frozen = False
        if settings.realtime and settings.freeze_gc:
            was_enabled = gc.isenabled()
            gc.collect()  # start from a clean heap: fewer objects left for after the run
            gc.freeze()
            gc.disable()
            frozen = True
            undo.callback(_restore_gc, was_enabled)

        # PM QoS: keep the CPUs out of deep idle states.
        dma_latency_us: int | None = None
        if settings.realtime and settings.dma_latency:
            try:
                fd = os.open(CPU_DMA_LATENCY_PATH, os.O_WRONLY | os.O_CLOEXEC)
            except OSError as exc:
                notes.append(f"{CPU_DMA_LATENCY_PATH}: {exc.strerror or exc}")
            else:
                undo.callback(os.close, fd)  # closing drops the request
                try:
                    os.write(fd, struct.pack("=i", 0))
                except OSError as exc:
                    notes.append(f"{CPU_DMA_LATENCY_PATH}: {exc.strerror or exc}")
                else:
                    dma_latency_us = 0

        yield SchedulingReport(
            policy=policy,
            priority=priority,
            mlockall=locked,
            cpu_affinity=affinity,
            gc_frozen=frozen,
            cpu_dma_latency_us=dma_latency_us,
            notes=tuple(notes),
        )


def _restore_scheduler(policy: int, param: os.sched_param) -> None:
    with contextlib.suppress(OSError):
        os.sched_setscheduler(0, policy, param)


def _restore_gc(was_enabled: bool) -> None:
    gc.unfreeze()
    if was_enabled:
        gc.enable()
