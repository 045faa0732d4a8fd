"""BASELINE ONLY: the client's tick as it was before the loop was restructured, kept so that
`bench_client_tick.py` can run it beside the current one in the same process and the same minutes.

This is a frozen copy of ``ControlLoop.run`` and of the part of ``TickRecorder.record`` that ran in
every tick, as they stood before the tick was split into named steps (the deadline accounting
then split between the recorder, the timer and the loop). It is not used by the product and is not
to be changed, except to keep it importable: its only job is to be the "before" figure.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

JOINTS = 6
LEGACY_SPIN_NS = 100_000
"""The timer's spin before each release at the time."""
WAKE_RING_TICKS = 512
WAKE_RING_MASK = WAKE_RING_TICKS - 1
PARTS = 4


class LegacySettings:
    """The loop settings of the time (integer nanoseconds)."""

    def __init__(
        self,
        *,
        period_ns: int,
        stale_timeout_ns: int,
        duration_ns: int | None,
        fault_after_misses: int | None = None,
    ) -> None:
        self.period_ns = period_ns
        self.stale_timeout_ns = stale_timeout_ns
        self.duration_ns = duration_ns
        self.fault_after_misses = fault_after_misses


class LegacyRecorder:
    """The per-tick record of the time: preallocated rows, the live consecutive-miss count."""

    def __init__(self, capacity_ticks: int, *, period_ns: int) -> None:
        self.period_ns = period_ns
        self.release_ns = np.zeros(capacity_ticks, dtype=np.int64)
        self.start_ns = np.zeros(capacity_ticks, dtype=np.int64)
        self.end_ns = np.zeros(capacity_ticks, dtype=np.int64)
        self.part_ns = np.zeros((capacity_ticks, PARTS), dtype=np.int64)
        self.seq = np.zeros(capacity_ticks, dtype=np.uint64)
        self.target = np.zeros((capacity_ticks, JOINTS))
        self.cmd = np.zeros((capacity_ticks, JOINTS))
        self.meas = np.zeros((capacity_ticks, JOINTS))
        self._index = 0
        self._max_ticks: int | None = None
        self.consecutive_misses = 0
        self.ticks = 0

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
    ) -> int:
        if end_ns > release_ns + self.period_ns:
            self.consecutive_misses += 1
        else:
            self.consecutive_misses = 0
        i = self._index
        if i == self.release_ns.shape[0]:
            raise RuntimeError("the baseline recorder is sized for the whole run")
        self._index = i + 1
        self.release_ns[i] = release_ns
        self.start_ns[i] = start_ns
        self.end_ns[i] = end_ns
        parts = self.part_ns
        parts[i, 0] = decode_ns
        parts[i, 1] = ik_ns
        parts[i, 2] = interp_ns
        parts[i, 3] = sim_ns
        self.seq[i] = seq
        self.target[i] = target
        self.cmd[i] = cmd
        self.meas[i] = meas
        self.ticks += 1
        return self.consecutive_misses

    @property
    def stored(self) -> int:
        return self._index


class LegacyLoop:
    """The loop of the time, with the same injected parts as `ControlLoop`."""

    def __init__(
        self,
        *,
        settings: LegacySettings,
        clock: Any,
        timer: Any,
        link: Any,
        stage: Any,
        interpolator: Any,
        sim: Any,
        capacity_ticks: int,
    ) -> None:
        self.settings = settings
        self._clock = clock
        self._timer = timer
        self._link = link
        self._stage = stage
        self._interp = interpolator
        self._sim = sim
        self.recorder = LegacyRecorder(capacity_ticks, period_ns=settings.period_ns)
        self._target = np.zeros(JOINTS)
        self._candidate = np.zeros(JOINTS)
        self._measured = np.zeros(JOINTS)
        self.wake_ring_ns = np.zeros(WAKE_RING_TICKS, dtype=np.int64)
        self.ticks = 0
        self.deadline_misses = 0
        self.max_consecutive_misses = 0
        self.watchdog_holds = 0
        self.holding = True
        self.faulted = False
        self.applied_seq = 0
        self._stop = False
        self._events: list[tuple[str, int, int]] = []
        self.t0_ns = 0
        self._skipped_after_end = 0

    def seed(self) -> None:
        self._sim.read_positions(self._measured)
        self._interp.reset(self._measured.copy())
        self._target[:] = self._measured
        self._stage.enter(self._measured)

    def run(self) -> None:
        """Tick until the duration is over or `request_stop()`; then call `summary()`."""
        self.seed()
        settings = self.settings
        clock = self._clock
        timer = self._timer
        link = self._link
        stage = self._stage
        interp = self._interp
        sim = self._sim
        record = self.recorder.record
        wake_ring = self.wake_ring_ns
        target = self._target
        candidate = self._candidate
        measured = self._measured
        events = self._events
        stale_ns = settings.stale_timeout_ns
        fault_after = settings.fault_after_misses or 0
        # Release 0 one period from now: the first tick is a release like any other, not one
        # already late by the set-up.
        t0 = timer.start(clock.now_ns() + settings.period_ns)
        self.t0_ns = t0
        end_of_run_ns = None
        releases_in_run = 0
        if settings.duration_ns is not None:
            end_of_run_ns = t0 + settings.duration_ns
            releases_in_run = -(-settings.duration_ns // settings.period_ns)
        last_valid_ns = t0
        counters = link.counters
        disconnects_seen = counters.disconnects
        skipped_seen = timer.skipped_releases
        streak = 0
        k = 0
        while not self._stop:
            release = timer.wait()
            if end_of_run_ns is not None and release >= end_of_run_ns:
                # Releases the last wait skipped at or after the end were not part of the run.
                index = (release - t0) // settings.period_ns
                self._skipped_after_end = max(0, index - releases_in_run)
                break
            start = clock.now_ns()
            # 1. link: read, decode, the newest valid packet of this tick.
            packet = link.poll(start)
            t_decode = clock.now_ns()
            # 2. target: modality gate, IK, modality, limits.
            new_target = False
            if packet is not None:
                if self.faulted or stage.listening:
                    link.mark_ignored()
                elif stage.compute(packet, target, interp.position, candidate):
                    target[:] = candidate
                    new_target = True
                    link.mark_applied()
                    self.applied_seq = packet.seq
                    last_valid_ns = start
                    self.holding = False
                else:
                    # No IK solution: rejected (the stage counts it as ik_unreachable), the
                    # last target is kept. The operator is still sending: the watchdog is fed.
                    link.mark_rejected()
                    last_valid_ns = start
            t_ik = clock.now_ns()
            # 3. the interpolator: a new target from the current state at once; the watchdog
            # (no valid packet for the stale timeout, or no link) turns it into a smooth stop.
            if new_target:
                interp.set_target(target)
            if counters.disconnects != disconnects_seen:
                disconnects_seen = counters.disconnects
                events.append(("link_loss", k, release))
            if not self.holding and (not link.connected or start - last_valid_ns > stale_ns):
                interp.hold()
                self.holding = True
                self.watchdog_holds += 1
                events.append(("watchdog_hold", k, release))
            interp.step()
            t_interp = clock.now_ns()
            # 4. command, simulate one period, measure.
            position = interp.position
            sim.command(position)
            sim.step()
            sim.read_positions(measured)
            end = clock.now_ns()
            # 5. record (preallocated), then the deadline accounting.
            consecutive = record(
                release, start, end, self.applied_seq,
                t_decode - start, t_ik - t_decode, t_interp - t_ik, end - t_interp,
                target, position, measured,
            )  # fmt: skip
            wake_ring[k & WAKE_RING_MASK] = start - release
            k += 1
            self.ticks = k
            # The C5G's count: cycles in a row without a timely answer, the late ticks and the
            # releases skipped after them (an overrun of three periods is three lost cycles).
            lost = timer.skipped_releases - skipped_seen
            skipped_seen += lost
            streak += lost
            if consecutive:
                self.deadline_misses += 1
                if consecutive > self.max_consecutive_misses:
                    self.max_consecutive_misses = consecutive
                streak += 1
            missed_cycles = streak
            if not consecutive:
                streak = 0
            if fault_after and missed_cycles >= fault_after and not self.faulted:
                self._raise_timeout_fault(k - 1, release, missed_cycles)

    def _raise_timeout_fault(self, tick: int, release_ns: int, consecutive: int) -> None:
        self.faulted = True
        if not self.holding:
            self._interp.hold()
            self.holding = True
        self._events.append(("fault", tick, release_ns))
