"""The LPC's periodic control loop (SPEC section 6, thesis 4.2.4): one busy thread, one tick per
release of the `Deadlines` (the `PeriodicTimer` and the run's deadline accounting).

A tick is the named steps of SPEC section 6, each a method with one job, in this order:

1. ``_link``: ``link.poll(now)`` reads without blocking, decodes, keeps the newest valid packet
   (the link counts received, superseded, stale, rejected and gaps); a link loss is an event;
2. ``_target``: the modality gate first (LISTEN, or after a fault: the packet is ``ignored``, no
   inverse kinematics is computed for it); then the target stage (IK of an ``i`` pose nearest the
   current command, modality, limits clamp); a new target goes to the interpolator at once, from
   its current state (no stop between); a packet with no target (an ``i`` pose in a relative or
   additive modality: the stage counts it in ``ik_unreachable``) is ``rejected`` and the last
   target is kept (an unreachable pose is not: the stage brings it back into the workspace);
3. ``_watchdog``: no valid packet for the stale timeout, or no link, turns the target into a
   smooth stop (``hold``), once per hold episode (``watchdog_holds``); a packet that comes back
   continues from the current state, so there is no jump;
4. the interpolator's ``step``: this cycle's command;
5. the robot: ``_command`` puts the command out (into the buffer the controller takes it from):
   the tick's deadline-relevant work ends here; then ``_plant``, the robot stand-in (pybullet
   for the controller and the arm, which run beside the LPC, not in its callback) takes the
   command, steps one period and gives back the measured positions, in the slack;
   then ``_publish``, in the slack too: the state stream (`lpc.state_server`, with
   ``--state-port``): the tick's state to the observers, their overrides in; a changed override
   in force goes to the interpolator (`set_override`) for the next tick. Like the plant it is
   not the LPC's callback (an observer is served beside the control, not in its deadline), and
   it never blocks;
6. ``_record``: the tick's times and values into the preallocated `TickRecorder`.

The parts timed (the report's ``exec_parts_us``): ``decode`` = step 1, ``ik`` = step 2 (with
the hand-over of a new target to the interpolator), ``interp`` = steps 3, 4 and the command out,
``sim`` = the plant step, after the tick's end, ``state`` = the state stream, after the plant.
Execution time is from the tick's start to the command out (SPEC 6's end of the callback): it is
what the real LPC runs. Then `Deadlines.account`
counts the tick and says when the C5G timeout fault is due (N consecutive missed cycles): the loop
holds (a smooth stop), applies no target any more, and ends the run once the robot stands (zero
command velocity, to round-off: `STANDSTILL_RAD_S`). Why the run ended is `end_reason` (`RunEnd`).

The pass before each release: with a `DryTick` (`lpc.warm`), at the end of each sleep, before
the timer's spin to the release, the link reads ahead what the kernel holds (a `PrefetchingLink`:
the kernel's receive path, not the decoding, which stays in step 1), then one dry pass of the
LPC's work runs on shadow parts, so that the tick finds its code and data in the caches.

Post-mortems: a link loss, a watchdog hold and a fault are events of their tick (`events`); the
report keeps the 50 ticks up to each (`lpc.summary`). Nothing in a tick formats a string,
logs or touches the disk; the few objects a tick makes are Python ints and floats (and a tuple per
event), and the GC is frozen and disabled by the real-time session around the run.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

import numpy as np

from lpc.components import PrefetchingLink
from lpc.deadlines import END, Deadlines
from lpc.errors import ConfigError
from lpc.override import OverrideInForce
from lpc.parts import LoopParts
from lpc.report import Fault
from lpc.stats import GROWTH_CHUNK_TICKS, JOINTS, TickRecorder
from protocol import Packet
from protocol.state import FLAG_FAULTED, FLAG_HOLDING, FLAG_LINK_UP

# Without a state stream nobody sends overrides: the override in force stays 100 %.
_NO_OBSERVER_TIMEOUT_MS = 1000.0

# The live status line's window of wake latencies (a power of two: the index is a mask).
WAKE_RING_TICKS = 512
WAKE_RING_MASK = WAKE_RING_TICKS - 1
# Below this command speed on every joint the robot stands (Ruckig's stop leaves ~1e-15 rad/s of
# round-off, never exactly 0).
STANDSTILL_RAD_S = 1e-9


class RunEnd(enum.StrEnum):
    """Why `ControlLoop.run` returned."""

    DURATION = "duration"
    """The run's duration is over."""
    STOPPED = "stopped"
    """`request_stop()` (SIGINT, SIGTERM)."""
    FAULT = "fault"
    """A fault's smooth stop is complete: the robot stands (a C5G needs a reset now)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class LoopSettings:
    """What the loop needs of the configuration, in integer nanoseconds. The period is the
    timer's; the record holds the whole run when the duration is known, else it grows by chunks
    (`capacity_ticks` overrides the first chunk's size)."""

    stale_timeout_ns: int
    duration_ns: int | None = None
    fault_after_misses: int | None = None
    capacity_ticks: int | None = None

    def __post_init__(self) -> None:
        if self.stale_timeout_ns <= 0:
            raise ConfigError(f"stale_timeout_ns must be positive, got {self.stale_timeout_ns}")
        if self.capacity_ticks is not None and self.capacity_ticks < 1:
            raise ConfigError(f"capacity_ticks must be positive, got {self.capacity_ticks}")


class ControlLoop:
    """The tick and the run, of the `LoopParts` the composition root builds (`lpc.assembly`:
    the real ones, or fakes given to it in tests).

    Live counters (`ticks`, `deadline_misses`, `applied`, `holding`, ...) are plain attributes a
    status thread may read; `request_stop()` may be called from a signal handler.
    """

    def __init__(self, *, settings: LoopSettings, parts: LoopParts[Any, Any]) -> None:
        self.settings = settings
        timer = parts.timer
        self.deadlines = Deadlines(
            timer, duration_ns=settings.duration_ns, fault_after_misses=settings.fault_after_misses
        )
        self.link = link = parts.link
        self.stage = parts.stage
        self._clock = timer.clock
        self._interp = parts.interpolator
        self._sim = parts.sim
        capacity = settings.capacity_ticks
        if capacity is None:
            run_ticks = self.deadlines.duration_ticks
            # Release 0 .. the last one before the end, plus one.
            capacity = GROWTH_CHUNK_TICKS if run_ticks is None else run_ticks + 1
        self.recorder = TickRecorder(capacity, period_ns=self.deadlines.period_ns)
        self._stale_ns = settings.stale_timeout_ns
        self._target_rad = np.zeros(JOINTS)
        self._candidate_rad = np.zeros(JOINTS)
        self._measured_rad = np.zeros(JOINTS)
        self._command_rad = np.zeros(JOINTS)
        self.wake_ring_ns = np.zeros(WAKE_RING_TICKS, dtype=np.int64)
        """The newest wake latencies, for the live status line only."""
        self.ticks = 0
        self.watchdog_holds = 0
        self.holding = True
        self.faulted = False
        self.applied_seq = 0
        self.end_reason: RunEnd | None = None
        self.faults: list[Fault] = []
        self.events: list[tuple[str, int, int]] = []
        """(kind, tick, release_ns) of each link loss, watchdog hold and fault, in order."""
        self._stop = False
        self._newest_packet: Packet | None = None
        self._dry = parts.dry_tick
        self._prefetch = link.prefetch if isinstance(link, PrefetchingLink) else None
        if parts.dry_tick is not None:
            timer.before_spin = self._warm
        self._last_valid_ns = 0
        self._disconnects_seen = 0
        self.state = state = parts.state
        self.override = state.override if state else OverrideInForce(_NO_OBSERVER_TIMEOUT_MS)
        """The speed override in force (the state stream's observers'; else always 100 %)."""
        self._override_applied = 1.0

    def request_stop(self) -> None:
        """Ask the loop to end after the current tick (safe from a signal handler)."""
        self._stop = True

    @property
    def t0_ns(self) -> int:
        return self.deadlines.t0_ns

    @property
    def deadline_misses(self) -> int:
        return self.deadlines.deadline_misses

    @property
    def link_up(self) -> bool:
        return bool(self.link.connected)

    @property
    def applied(self) -> int:
        return int(self.link.counters.applied)

    @property
    def modality_name(self) -> str:
        return "FAULT" if self.faulted else self.stage.modality_name

    def seed(self) -> None:
        """Seed the interpolator and the target from the measured position (no jump at start)."""
        self._sim.read_positions(self._measured_rad)
        self._interp.reset(self._measured_rad.copy())
        self._target_rad[:] = self._measured_rad
        self.stage.enter(self._measured_rad)

    def run(self) -> RunEnd:
        """Tick until the duration is over, `request_stop()`, or a fault's stop is complete."""
        self.seed()
        deadlines, now, interpolate = self.deadlines, self._clock.now_ns, self._interp.step
        if self.state is not None:
            self.state.bind(
                measured_rad=self._measured_rad,
                commanded_rad=self._interp.position,
                velocity_rad_s=self._interp.velocity,
                target_rad=self._target_rad,
            )
        # Release 0 one period from now: the first tick is a release like any other.
        self._last_valid_ns = deadlines.start(now() + deadlines.period_ns)
        self._disconnects_seen = self.link.counters.disconnects
        while not self._stop:
            release = deadlines.wait()
            if release == END:
                return self._end(RunEnd.DURATION)
            start = now()
            packet = self._link(start, release)
            t_link = now()
            self._target(packet, start)
            t_target = now()
            self._watchdog(start, release)
            interpolate()
            self._command()
            end = now()
            self._plant()
            t_plant = now()
            self._publish(start, release)
            self._record(release, start, t_link, t_target, end, t_plant, now())
            if deadlines.account(release, end):
                self._raise_fault("timeout", deadlines.fault_detail, release)
            if self.faulted and self._standing():
                return self._end(RunEnd.FAULT)
        return self._end(RunEnd.STOPPED)

    def _link(self, now_ns: int, release_ns: int) -> Packet | None:
        """Step 1: the newest valid packet of this tick; a link loss is an event."""
        link = self.link
        packet = link.poll(now_ns)
        if packet is not None:
            self._newest_packet = packet
        disconnects = link.counters.disconnects
        if disconnects != self._disconnects_seen:
            self._disconnects_seen = disconnects
            self.events.append(("link_loss", self.ticks, release_ns))
        return packet

    def _target(self, packet: Packet | None, now_ns: int) -> None:
        """Step 2: the packet's joint target, handed to the interpolator when there is one."""
        if packet is None:
            return
        link = self.link
        if self.faulted or self.stage.listening:
            link.mark_ignored()
            return
        # A packet that is valid but unreachable still shows the operator is there: fed.
        self._last_valid_ns = now_ns
        target, candidate = self._target_rad, self._candidate_rad
        if not self.stage.compute(packet, target, self._interp.position, candidate):
            link.mark_rejected()
            return
        target[:] = candidate
        link.mark_applied()
        self.applied_seq = packet.seq
        self.holding = False
        self._interp.set_target(target)

    def _watchdog(self, now_ns: int, release_ns: int) -> None:
        """Step 3: a smooth stop when no valid packet came for the stale timeout, or no link."""
        if self.holding:
            return
        if self.link.connected and now_ns - self._last_valid_ns <= self._stale_ns:
            return
        self._interp.hold()
        self.holding = True
        self.watchdog_holds += 1
        self.events.append(("watchdog_hold", self.ticks, release_ns))

    def _command(self) -> None:
        """Step 5a: the command out, into the buffer the controller takes it from; the tick's
        deadline-relevant work ends here."""
        self._command_rad[:] = self._interp.position

    def _plant(self) -> None:
        """Step 5b: the robot stand-in takes the command, moves one period and its measured
        positions come back. It stands in for the controller and the arm, which run beside the
        LPC, not in its callback: so it runs in the slack, after the tick's end."""
        sim = self._sim
        sim.command(self._command_rad)
        sim.step()
        sim.read_positions(self._measured_rad)

    def _publish(self, now_ns: int, release_ns: int) -> None:
        """Step 5c, in the slack: the state stream's part of the tick (never blocks), then the
        override in force to the interpolator when it changed."""
        state = self.state
        if state is None or self.ticks % state.publish_every_ticks > 1:
            return  # not a tick of the stream: publish and intake are the rate's first two
        flags = (
            (FLAG_HOLDING if self.holding else 0)
            | (FLAG_FAULTED if self.faulted else 0)
            | (FLAG_LINK_UP if self.link.connected else 0)
        )
        state.poll(
            self.ticks, release_ns, now_ns, self.applied_seq, self.stage.modality_name, flags,
            self.deadlines.deadline_misses,
        )  # fmt: skip
        fraction = self.override.fraction
        if fraction != self._override_applied:
            self._override_applied = fraction
            self._interp.set_override(fraction)

    def _record(
        self, release: int, start: int, t_link: int, t_target: int, end: int, t_plant: int,
        t_state: int,
    ) -> None:  # fmt: skip
        """Step 6: the tick into the preallocated record (after its end time was taken)."""
        k = self.ticks
        self.recorder.record(
            release, start, end, self.applied_seq,
            t_link - start, t_target - t_link, end - t_target, t_plant - end,
            self._target_rad, self._interp.position, self._measured_rad,
            state_ns=t_state - t_plant, override_pct=self.override.pct,
        )  # fmt: skip
        self.wake_ring_ns[k & WAKE_RING_MASK] = start - release
        self.ticks = k + 1

    def _raise_fault(self, kind: str, detail: str, release_ns: int) -> None:
        """A C5G fault: stop smoothly and apply no target any more; the run ends once the robot
        stands."""
        tick = max(0, self.ticks - 1)
        self.faulted = True
        if not self.holding:
            self._interp.hold()
            self.holding = True
        self.events.append(("fault", tick, release_ns))
        t_s = (release_ns - self.t0_ns) / 1e9
        self.faults.append(Fault(kind=kind, tick=tick, t_s=t_s, detail=detail))

    def add_fault(self, kind: str, detail: str) -> None:
        """Record a fault that ended the run outside the deadline accounting (an internal error
        out of `run`), so that the report still says what happened and when."""
        self._raise_fault(kind, detail, self._clock.now_ns())

    def _warm(self) -> None:
        """In the timer's spin before a release: the link reads ahead what the kernel holds
        (`lpc.link.Link.prefetch`: the kernel's receive path leaves the tick), then the dry tick
        (`lpc.warm`, after the read: it warms again what the kernel's code displaced), then the
        loop's own arrays of the deadline path written with what they hold (the command buffer
        already holds the command; the candidate is scratch), so that they are in the caches."""
        if self._prefetch is not None:
            self._prefetch()
        if self._dry is not None:
            self._dry.run(self._newest_packet)
        self._command_rad[:] = self._interp.position
        self._candidate_rad[:] = self._target_rad

    def _standing(self) -> bool:
        """The command's velocity is zero (to round-off): the robot stands."""
        return bool(np.abs(self._interp.velocity).max() <= STANDSTILL_RAD_S)

    def _end(self, reason: RunEnd) -> RunEnd:
        self.end_reason = reason
        return reason
