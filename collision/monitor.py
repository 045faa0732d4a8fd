"""The monitor's cycle against a live client (thesis 5.2.2's three steps, at ``rate_hz``):

1. take the newest state the client streamed (measured joints, commanded velocity, target, the
   override in force);
2. compute the minimum distance between the robot and the obstacles, now and along the braking
   look-ahead (`collision.distance`, `collision.lookahead`);
3. compute the override (`collision.law`) and send it (`protocol.state.OverrideMessage`).

Cycles run on absolute deadlines of the monotonic clock; between them the socket is waited on
with ``select`` until the next deadline. A cycle without a new state resends the last override
(keeping the client's fail-safe timeout fed only while the monitor is alive). The stream's end
(the client's run is over) ends the monitor normally.
"""

from __future__ import annotations

import math
import select
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from collision.distance import BEYOND, CollisionWorld, Nearest
from collision.errors import MonitorError
from collision.law import FULL_PCT, LawSettings, Trend, next_override, trend_of
from collision.lookahead import FloatArray, LookAhead
from lpc.override import STOP_BELOW_FRACTION
from lpc.stats import percentiles_us
from protocol.errors import ProtocolError
from protocol.state import (
    MessageReader,
    OverrideMessage,
    StateMessage,
    encode_override,
    state_reader,
)

# The step the trend is probed with (rad, on the joint that moves most).
PROBE_STEP_RAD = 0.02
# Slower than this (rad/s, every joint), the way the robot goes is the way to its target.
MOVING_RAD_S = 0.05
# The override below which the client stops the robot (the report's ``stops``).
STOPPED_PCT = 100.0 * STOP_BELOW_FRACTION
RECV_BYTES = 65536
CONNECT_RETRY_S = 0.1
SEND_TIMEOUT_S = 1.0


@dataclass(frozen=True, slots=True, kw_only=True)
class CycleResult:
    override_pct: float
    nearest: Nearest
    lookahead_m: float
    trend: Trend


class OverrideMonitor:
    """Eq. 5.1 over a stream of states; `cycle()` is one monitor cycle (no I/O)."""

    def __init__(self, world: CollisionWorld, lookahead: LookAhead, settings: LawSettings) -> None:
        self._world = world
        self._lookahead = lookahead
        self.settings = settings
        self.override_pct = FULL_PCT
        self._previous: StateMessage | None = None

    def cycle(self, state: StateMessage, dt_s: float) -> CycleResult:
        world = self._world
        q = np.array(state.measured_rad)
        v = np.array(state.velocity_rad_s)
        target = np.array(state.target_rad)
        accel = self._acceleration(state, v)
        now = world.nearest(q)
        stop = self._lookahead.stop_configuration(
            q, v, accel, target, state.override_pct / FULL_PCT
        )
        lookahead_m = min(
            now.distance_m,
            world.nearest((q + stop) / 2).distance_m,
            world.nearest(stop).distance_m,
        )
        trend = self._trend(q, v, target, now)
        self.override_pct = next_override(
            self.settings, self.override_pct, lookahead_m, trend, dt_s
        )
        return CycleResult(
            override_pct=self.override_pct, nearest=now, lookahead_m=lookahead_m, trend=trend
        )

    def _acceleration(self, state: StateMessage, v: FloatArray) -> FloatArray:
        """The commanded acceleration, from this state's velocity and the previous one's."""
        previous, self._previous = self._previous, state
        if previous is None or state.release_ns <= previous.release_ns:
            return np.zeros_like(v)
        dt_s = (state.release_ns - previous.release_ns) / 1e9
        accel: FloatArray = (v - np.array(previous.velocity_rad_s)) / dt_s
        return accel

    def _trend(self, q: FloatArray, v: FloatArray, target: FloatArray, now: Nearest) -> Trend:
        """Is the robot's motion bringing it nearer? The distance one small step along its
        velocity (along the way to its target when it is slow or stopped: a slowed robot still
        goes that way) against the distance now."""
        if now is BEYOND:
            return Trend.STEADY
        way = v if float(np.max(np.abs(v))) >= MOVING_RAD_S else target - q
        largest = float(np.max(np.abs(way)))
        if largest < 1e-9:
            return Trend.STEADY
        step = q + way * (PROBE_STEP_RAD / largest)
        return trend_of(now.distance_m, self._world.nearest(step).distance_m)


@dataclass(slots=True)
class MonitorRun:
    """What a run measured (the ``--report`` JSON)."""

    d_min_m: float
    d_max_m: float
    rate_hz: float
    latency_s: float
    cycles: int = 0
    states: int = 0
    overrides_sent: int = 0
    late_cycles: int = 0
    min_distance_m: float = math.inf
    min_link: str = ""
    min_obstacle: str = ""
    min_lookahead_m: float = math.inf
    min_override_pct: float = FULL_PCT
    time_below_100_s: float = 0.0
    stops: int = 0
    duration_s: float = 0.0
    end: str = ""
    cycle_ns: list[int] = field(default_factory=list)

    def add(self, result: CycleResult, dt_s: float, elapsed_ns: int, previous_pct: float) -> None:
        self.cycles += 1
        self.cycle_ns.append(elapsed_ns)
        if result.nearest.distance_m < self.min_distance_m:
            self.min_distance_m = result.nearest.distance_m
            self.min_link = result.nearest.link
            self.min_obstacle = result.nearest.obstacle
        self.min_lookahead_m = min(self.min_lookahead_m, result.lookahead_m)
        self.min_override_pct = min(self.min_override_pct, result.override_pct)
        if result.override_pct < FULL_PCT:
            self.time_below_100_s += dt_s
        if result.override_pct < STOPPED_PCT <= previous_pct:
            self.stops += 1

    def as_dict(self) -> dict[str, object]:
        def metres(value: float) -> float | None:
            return None if math.isinf(value) else round(value, 6)

        return {
            "cycles": self.cycles,
            "states": self.states,
            "overrides_sent": self.overrides_sent,
            "late_cycles": self.late_cycles,
            "duration_s": round(self.duration_s, 3),
            "rate_hz": self.rate_hz,
            "d_min_m": self.d_min_m,
            "d_max_m": self.d_max_m,
            "lookahead_latency_s": self.latency_s,
            "min_distance_m": metres(self.min_distance_m),
            "min_distance_link": self.min_link,
            "min_distance_obstacle": self.min_obstacle,
            "min_lookahead_m": metres(self.min_lookahead_m),
            "min_override_pct": self.min_override_pct,
            "time_below_100_s": round(self.time_below_100_s, 3),
            "stops": self.stops,
            "cycle_time_us": percentiles_us(self.cycle_ns),
            "end": self.end,
        }


def connect(host: str, port: int, timeout_s: float) -> socket.socket:
    """Connect to the client's state stream, retrying until `timeout_s` (it may be starting)."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            sock = socket.create_connection((host, port), timeout=SEND_TIMEOUT_S)
        except OSError as exc:
            if time.monotonic() >= deadline:
                raise MonitorError(
                    f"cannot connect to the state stream at {host}:{port}: {exc.strerror or exc}"
                ) from exc
            time.sleep(CONNECT_RETRY_S)
            continue
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return sock


def run_monitor(
    sock: socket.socket,
    monitor: OverrideMonitor,
    record: MonitorRun,
    *,
    rate_hz: float,
    duration_s: float | None,
    should_stop: Callable[[], bool],
    on_cycle: Callable[[CycleResult], None] | None = None,
) -> None:
    """Cycle until the stream ends, the duration is over or `should_stop()`."""
    reader = state_reader()
    period_ns = round(1e9 / rate_hz)
    dt_s = period_ns / 1e9
    seq = 0
    newest: StateMessage | None = None
    fresh = False
    start_ns = time.monotonic_ns()
    deadline = start_ns + period_ns
    end_ns = None if duration_s is None else start_ns + round(duration_s * 1e9)
    try:
        while not should_stop():
            now = time.monotonic_ns()
            if end_ns is not None and now >= end_ns:
                record.end = "duration"
                break
            wait_s = max(0.0, (deadline - now) / 1e9)
            readable, _, _ = select.select([sock], [], [], wait_s)
            if readable:
                try:
                    data = sock.recv(RECV_BYTES)
                except ConnectionResetError:
                    data = b""  # the client closed with overrides unread: its run is over
                if not data:
                    record.end = "stream closed by the client"
                    break
                reader.feed(data)
                while (message := _next_state(reader)) is not None:
                    newest = message
                    fresh = True
                    record.states += 1
                continue
            if time.monotonic_ns() < deadline:
                continue
            if newest is not None:
                if fresh:
                    t0 = time.perf_counter_ns()
                    previous = monitor.override_pct
                    result = monitor.cycle(newest, dt_s)
                    record.add(result, dt_s, time.perf_counter_ns() - t0, previous)
                    fresh = False
                    if on_cycle is not None:
                        on_cycle(result)
                seq += 1
                sent = OverrideMessage(seq=seq, override_pct=monitor.override_pct)
                sock.sendall(encode_override(sent))
                record.overrides_sent += 1
            deadline += period_ns
            behind = (time.monotonic_ns() - deadline) // period_ns
            if behind > 0:  # late: skip the missed cycles rather than run them in a burst
                record.late_cycles += int(behind)
                deadline += int(behind) * period_ns
    except OSError as exc:
        raise MonitorError(f"the state stream failed: {exc.strerror or exc}") from exc
    finally:
        record.duration_s = (time.monotonic_ns() - start_ns) / 1e9
    if not record.end:
        record.end = "stopped"


def _next_state(reader: MessageReader[StateMessage]) -> StateMessage | None:
    try:
        return reader.next_message()
    except ProtocolError as exc:
        raise MonitorError(f"not a state stream: {exc}") from exc
