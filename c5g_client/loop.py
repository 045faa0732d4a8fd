"""The LPC's periodic control loop (SPEC section 6, thesis 4.2.4): one busy thread, one tick per
release of a `PeriodicTimer`.

One tick, in this order:

1. ``link.poll(now)``: read without blocking, decode, keep the newest valid packet (the link
   counts received, superseded, stale, rejected and gaps);
2. the target: modality gate first (LISTEN, or after a timeout fault: the packet is ``ignored``
   and no inverse kinematics is computed for it); a ``j`` packet's values are joint angles, an
   ``i`` packet's pose goes through the inverse kinematics nearest the current command (no
   solution within the limits: counted ``rejected`` and ``ik_unreachable``, the last target is
   kept); the modality turns the values into a joint target (absolute, relative to the position
   held when it was entered, or added to the current target); then the limits policy clamps the
   target to the joint limits (counted ``clamped``; the packet is still ``applied``);
3. a changed target goes to the interpolator at once, from its current state (no stop between);
   the watchdog turns the target into a smooth stop (``hold``) when no valid packet came for the
   stale timeout or the link is down, once per hold episode (``watchdog_holds``); a packet that
   comes back continues from the current state, so there is no jump;
4. the interpolator's ``step`` gives this cycle's command; the simulation takes it, steps one
   period and gives back the measured positions;
5. the times of each part and the tick's values go into the preallocated `TickRecorder`.

The parts timed (the report's ``exec_parts_us``): ``decode`` = step 1, ``ik`` = step 2,
``interp`` = step 3 (Ruckig's update), ``sim`` = step 4 (pybullet). Execution time is the sum,
from the tick's start to the end of step 4; recording comes after it.

Post-mortems: a link loss (the link's ``disconnects`` went up), a watchdog hold and a fault mark
their tick; after the run, the 50 ticks up to each marked one go into the report.

Deadlines: a miss is a tick that ends after the next release; `fault_after_misses` consecutive
missed cycles (late ticks and the releases skipped after them: one overrun of three periods is
three) raise the C5G timeout fault: hold (a smooth stop) and apply no target any more, for the
rest of the run. Nothing in a tick formats a string, logs or touches the disk; the few objects
a tick makes are Python ints and floats, and the GC is frozen and disabled by the real-time
session around the run.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from c5g_client.components import (
    ClockLike,
    InterpolatorLike,
    LinkLike,
    SimLike,
    TargetStage,
    TimerLike,
)
from c5g_client.override import OverrideInForce
from c5g_client.report import (
    JOINTS,
    PACKET_KEYS,
    POST_MORTEM_TICKS,
    Fault,
    PostMortem,
    RunSummary,
)
from c5g_client.state_server import StateServer
from c5g_client.stats import TickLog, TickRecorder
from protocol.state import FLAG_FAULTED, FLAG_HOLDING, FLAG_LINK_UP

# Post-mortems stored in full per run; later events are counted in a note only (each copies
# POST_MORTEM_TICKS rows, and a flapping link must not grow the report without bound).
MAX_POST_MORTEMS = 16
# The live status line's window of wake latencies (a power of two: the index is a mask).
WAKE_RING_TICKS = 512
WAKE_RING_MASK = WAKE_RING_TICKS - 1


@dataclass(frozen=True, slots=True, kw_only=True)
class LoopSettings:
    """What the loop needs of the configuration, in integer nanoseconds."""

    period_ns: int
    stale_timeout_ns: int
    duration_ns: int | None = None
    fault_after_misses: int | None = None
    capacity_ticks: int = 1024

    def __post_init__(self) -> None:
        if self.period_ns <= 0:
            raise ValueError("period_ns must be positive")
        if self.stale_timeout_ns <= 0:
            raise ValueError("stale_timeout_ns must be positive")
        if self.duration_ns is not None and self.duration_ns <= 0:
            raise ValueError("duration_ns must be positive")
        if self.fault_after_misses is not None and self.fault_after_misses < 1:
            raise ValueError("fault_after_misses must be at least 1")
        if self.capacity_ticks < 1:
            raise ValueError("capacity_ticks must be positive")


class ControlLoop:
    """The tick and the run. Components are injected: the real ones from `cli`, fakes in tests.

    Live counters (`ticks`, `deadline_misses`, `applied`, `holding`, ...) are plain attributes a
    status thread may read; `request_stop()` may be called from a signal handler.
    """

    def __init__(
        self,
        *,
        settings: LoopSettings,
        clock: ClockLike,
        timer: TimerLike,
        link: LinkLike,
        stage: TargetStage,
        interpolator: InterpolatorLike,
        sim: SimLike,
        state: StateServer | None = None,
    ) -> None:
        self.settings = settings
        self._clock = clock
        self._timer = timer
        self._link = link
        self._stage = stage
        self._interp = interpolator
        self._sim = sim
        self._state = state
        # The speed override in force: the state stream's (its observers'), else always 100 %.
        self.override = state.override if state is not None else OverrideInForce(1000.0)
        self.recorder = TickRecorder(settings.capacity_ticks, period_ns=settings.period_ns)
        self._target = np.zeros(JOINTS)
        self._candidate = np.zeros(JOINTS)
        self._measured = np.zeros(JOINTS)
        # The newest wake latencies, for the live status line only.
        self.wake_ring_ns = np.zeros(WAKE_RING_TICKS, dtype=np.int64)
        # Live counters.
        self.ticks = 0
        self.deadline_misses = 0
        self.max_consecutive_misses = 0
        self.watchdog_holds = 0
        self.holding = True
        self.faulted = False
        self.applied_seq = 0
        self._stop = False
        self._faults: list[Fault] = []
        self._events: list[tuple[str, int, int]] = []
        self.t0_ns = 0
        self._skipped_after_end = 0

    def request_stop(self) -> None:
        """Ask the loop to end after the current tick (safe from a signal handler)."""
        self._stop = True

    @property
    def link_up(self) -> bool:
        return bool(self._link.connected)

    @property
    def applied(self) -> int:
        return int(self._link.counters.applied)

    @property
    def modality_name(self) -> str:
        return "FAULT" if self.faulted else self._stage.modality_name

    def seed(self) -> None:
        """Seed the interpolator and the target from the measured position (no jump at start)."""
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
        state = self._state
        override = self.override
        applied_fraction = 1.0
        if state is not None:
            state.bind(
                measured_rad=measured,
                commanded_rad=interp.position,
                velocity_rad_s=interp.velocity,
                target_rad=target,
            )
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
            # The state stream: publish, take observers and their overrides in (never blocks).
            if state is not None:
                flags = (
                    (FLAG_HOLDING if self.holding else 0)
                    | (FLAG_FAULTED if self.faulted else 0)
                    | (FLAG_LINK_UP if link.connected else 0)
                )
                state.poll(
                    k, release, start, self.applied_seq, stage.modality_name, flags,
                    self.deadline_misses,
                )  # fmt: skip
                if override.fraction != applied_fraction:
                    applied_fraction = override.fraction
                    interp.set_override(applied_fraction)
            end = clock.now_ns()
            # 5. record (preallocated), then the deadline accounting.
            consecutive = record(
                release, start, end, self.applied_seq,
                t_decode - start, t_ik - t_decode, t_interp - t_ik, end - t_interp,
                target, position, measured, override.pct,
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
        """The C5G timeout: stop smoothly and apply no target until the end of the run."""
        self.faulted = True
        if not self.holding:
            self._interp.hold()
            self.holding = True
        self._events.append(("fault", tick, release_ns))
        self._faults.append(
            Fault(
                kind="timeout",
                tick=tick,
                t_s=(release_ns - self.t0_ns) / 1e9,
                detail=f"{consecutive} consecutive missed cycles",
            )
        )

    def add_fault(self, kind: str, detail: str) -> None:
        """Record a fault that ended the run outside the deadline accounting (an internal error
        out of `run`), so that the report still says what happened and when."""
        tick = max(0, self.ticks - 1)
        release_ns = self._clock.now_ns()
        self.faulted = True
        self._events.append(("fault", tick, release_ns))
        self._faults.append(
            Fault(kind=kind, tick=tick, t_s=(release_ns - self.t0_ns) / 1e9, detail=detail)
        )

    def summary(
        self,
        *,
        scheduling: Mapping[str, object] | None = None,
        interpolator: str = "",
        profile: str = "",
        notes: Sequence[str] = (),
    ) -> RunSummary:
        """What the run produced (call after `run`)."""
        log = self.recorder.log()
        link = self._link
        stage = self._stage
        n = len(log)
        duration_ns = int(log.end_ns[-1]) - self.t0_ns if n else 0
        post_mortems = []
        for kind, tick, release_ns in self._events[:MAX_POST_MORTEMS]:
            rows = slice(max(0, tick + 1 - POST_MORTEM_TICKS), tick + 1)
            post_mortems.append(
                PostMortem(
                    kind=kind,
                    tick=tick,
                    t_s=(release_ns - self.t0_ns) / 1e9,
                    ticks=_slice_log(log, rows),
                    t0_ns=self.t0_ns,
                )
            )
        all_notes = list(notes)
        if len(self._events) > MAX_POST_MORTEMS:
            all_notes.append(
                f"{len(self._events) - MAX_POST_MORTEMS} later post-mortem events not stored"
            )
        counters = link.counters.as_dict()
        packets = {key: counters[key] for key in PACKET_KEYS}
        packets["ik_unreachable"] = stage.ik_unreachable
        packets["clamped"] = stage.clamped
        for key in ("rejected_non_finite", "rejected_bad_mode", "partial_bytes_dropped"):
            if key in counters:
                packets[key] = counters[key]
        return RunSummary(
            period_s=self.settings.period_ns / 1e9,
            duration_s=max(0, duration_ns) / 1e9,
            t0_ns=self.t0_ns,
            trace=log,
            ticks_total=self.ticks,
            deadline_misses=self.deadline_misses,
            max_consecutive_misses=self.max_consecutive_misses,
            skipped_releases=int(self._timer.skipped_releases) - self._skipped_after_end,
            packets=packets,
            link={
                "connects": counters["connects"],
                "disconnects": counters["disconnects"],
                "watchdog_holds": self.watchdog_holds,
            },
            scheduling=dict(scheduling or {}),
            modality=stage.modality_name,
            faults=tuple(self._faults),
            post_mortems=tuple(post_mortems),
            interpolator=interpolator,
            profile=profile,
            notes=tuple(all_notes),
            sections=self._sections(duration_ns),
        )

    def _sections(self, duration_ns: int) -> dict[str, dict[str, float | int]]:
        sections = {"override": self.override.summary(self.t0_ns + duration_ns).as_dict()}
        if self._state is not None:
            sections["state_stream"] = self._state.summary().as_dict()
        return sections


def _slice_log(log: TickLog, rows: slice) -> TickLog:
    return TickLog(
        period_ns=log.period_ns,
        release_ns=log.release_ns[rows],
        start_ns=log.start_ns[rows],
        end_ns=log.end_ns[rows],
        part_ns=log.part_ns[rows],
        seq=log.seq[rows],
        target=log.target[rows],
        cmd=log.cmd[rows],
        meas=log.meas[rows],
        override_pct=log.override_pct[rows],
    )
