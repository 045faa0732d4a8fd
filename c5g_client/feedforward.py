"""Velocity feed-forward: the target's velocity, estimated from the packet stream, handed to Ruckig.

Without it Ruckig is given each target with zero target velocity and brakes towards every one of
them: a robot that follows a moving operator stops 30 times a second in intent and trails by
about 0.2 s behind its target. `VelocityFeedForward` wraps a `RuckigInterpolator` and gives each
new target a target velocity, so that Ruckig arrives at it moving as the target moves and carries
on at that velocity (Ruckig extrapolates a finished trajectory at its final velocity) until the
next packet comes.

The estimate. Packets carry no time. A packet's arrival is the tick at which the loop applied it
(counted by `step`, one per period); the stream's interval is the running mean of the arrival
intervals, and each packet's frame number is the previous one's plus the elapsed ticks over that
mean, rounded (a frame that gave no packet counts). The velocity is the slope over the last
`window` + 1 targets against their frame numbers times the mean interval, per joint: a packet a
few ticks late (a loaded machine) moves it by little. The target is given `lead` intervals ahead
along it (`DEFAULT_LEAD`).

Its bounds, in this order, per joint:

1. the velocity limit (Ruckig is given nothing it may not reach; under the speed override, the
   scaled limits);
2. a stop within `overshoot_deg`: a target that stops is passed by the distance covered while the
   robot still extrapolates (the lead and the stall time) plus the jerk-limited braking distance
   (`stopping_distance_rad`, an upper bound); the estimate is capped to the speed at which that
   sum is `overshoot_deg` (`speed_for_distance`);
3. the joint limits: a velocity towards a limit from which that same distance would pass the
   limit is dropped to zero (the command must stay inside the limits).

Degrading to no feed-forward: a joint whose slope is beyond its velocity limit (a jump: a new
operator, a restarted server, eq. 4.10's sign switch) gets no velocity; a packet more than
`STALL_INTERVALS` mean intervals (at most `MAX_STALL_S`) after the previous one starts the
estimate again (zero velocity until the next packet); that long after the last packet without a
new one, the last target is given again with zero velocity (the plain interpolator's stop at it);
`hold` and `reset` forget the history. A packet's work is a few float operations per joint on
preallocated lists (no numpy call); a tick without one adds a counter to Ruckig's step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np

from c5g_client.errors import ConfigError
from c5g_client.interpolators.base import JOINT_COUNT, FloatArray
from c5g_client.interpolators.protocol import Interpolator
from c5g_client.interpolators.ruckig_online import RuckigInterpolator
from c5g_client.limits import JointLimits
from lpc.override import limit_scales

FeedForwardName = Literal["auto", "none", "velocity"]
FEEDFORWARD_NAMES: tuple[FeedForwardName, ...] = ("auto", "none", "velocity")
"""`auto` (the client's default): velocity with the Ruckig interpolator, none with the others."""


def feedforward_in_effect(name: str, interpolator: str) -> str:
    """What `name` means with `interpolator`: "velocity" or "none" ("auto" resolved)."""
    if name == "auto":
        return "velocity" if interpolator == "ruckig" else "none"
    return name


_ROUND_OFF = 1e-9
"""Relative slack on the overshoot bound for the joint-limit check's shortcut: round-off only."""
STALL_INTERVALS = 2.0
"""No packet for this many of the stream's intervals (67 ms at 30 Hz): the target has stopped
coming; stop at the last one."""
INTERVAL_SMOOTHING = 0.05
"""Weight of each new arrival interval in the stream's mean interval (about the last 20)."""
MAX_STALL_S = 0.1
"""The stall time is never longer than this, whatever the interval."""
DEFAULT_WINDOW = 8
"""Intervals the slope spans (8: about 267 ms at 30 Hz, smoothing the estimate of a noisy
stream; chosen from the interpolator study)."""
DEFAULT_LEAD = 6.0
"""The target is given this many intervals ahead along its velocity (chosen from the study):
the delays behind the operator that a constant velocity explains, the server's filter (about one
frame for the default One Euro filter at speed), the estimate's own (half its window) and the
robot's catch-up under its jerk limit (about two frames), are predicted away."""
DEFAULT_OVERSHOOT_DEG = 10.0
"""How far past a target that stops the feed-forward may carry the robot (per joint)."""


def stopping_distance_rad(
    speed_rad_s: float, max_acceleration: float, max_jerk: float, coast_s: float
) -> float:
    """An upper bound of the distance covered from `speed_rad_s` (zero acceleration) coasting
    `coast_s`, then braking to a standstill within the acceleration and jerk limits:
    `v c + v^2 / (2 a) + v a / (2 j)` (the S-curve's exact distance is `v (a/j + v/a) / 2` above
    `v = a^2/j` and `v sqrt(v/j)` below it, never more than this)."""
    v = abs(speed_rad_s)
    return v * coast_s + v * v / (2.0 * max_acceleration) + v * max_acceleration / (2.0 * max_jerk)


def speed_for_distance(
    distance_rad: float, max_acceleration: float, max_jerk: float, coast_s: float
) -> float:
    """The speed whose `stopping_distance_rad` is `distance_rad` (the positive root of the
    quadratic)."""
    b = coast_s + max_acceleration / (2.0 * max_jerk)
    return max_acceleration * (math.sqrt(b * b + 2.0 * distance_rad / max_acceleration) - b)


class VelocityFeedForward:
    """A `RuckigInterpolator` given each target with its estimated velocity (module docstring).

    The interpolator interface of the control loop; `set_target` takes the target of a new packet.
    Counters: `estimates` (targets given a velocity), `restarts` (jumps and stalls that started
    the estimate again), `stall_stops` (stops at the last target because packets stopped coming).
    """

    __slots__ = (
        "_bounds",
        "_count",
        "_head",
        "_history_frame",
        "_history_values",
        "_inner",
        "_interval_ticks",
        "_last_target",
        "_last_tick",
        "_lead",
        "_limits",
        "_max_stall_ticks",
        "_moving",
        "_overshoot_rad",
        "_period_s",
        "_stall_ticks",
        "_tick",
        "_velocity",
        "_velocity_scale",
        "_window",
        "estimates",
        "restarts",
        "stall_stops",
    )

    def __init__(
        self,
        inner: RuckigInterpolator,
        limits: JointLimits,
        period_s: float,
        *,
        window: int = DEFAULT_WINDOW,
        lead: float = DEFAULT_LEAD,
        overshoot_deg: float = DEFAULT_OVERSHOOT_DEG,
    ) -> None:
        if not (math.isfinite(lead) and lead >= 0.0):
            raise ConfigError(f"feed-forward lead must be >= 0 intervals, got {lead!r}")
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise ConfigError(f"feed-forward window must be an integer >= 1, got {window!r}")
        if not (math.isfinite(overshoot_deg) and overshoot_deg > 0.0):
            raise ConfigError(f"feed-forward overshoot must be positive, got {overshoot_deg!r}")
        if not period_s > 0.0:
            raise ConfigError(f"period_s must be positive, got {period_s}")
        self._inner = inner
        self._period_s = period_s
        self._window = window
        self._limits = tuple(
            zip(
                [float(x) for x in limits.max_velocity_rad_s],
                [float(x) for x in limits.max_acceleration_rad_s2],
                [float(x) for x in limits.max_jerk_rad_s3],
                [float(x) for x in limits.position_min_rad],
                [float(x) for x in limits.position_max_rad],
                strict=True,
            )
        )
        """Per joint: (velocity, acceleration, jerk limit, lower, upper position limit)."""
        self._lead = float(lead)
        self._overshoot_rad = math.radians(overshoot_deg)
        self._bounds: tuple[tuple[float, ...], ...] = ()
        self._max_stall_ticks = max(2, round(MAX_STALL_S / period_s))
        self._stall_ticks = self._max_stall_ticks
        # A ring of the last window + 1 targets (values and the tick they came at).
        self._history_values = [[0.0] * JOINT_COUNT for _ in range(window + 1)]
        self._history_frame = [0] * (window + 1)
        self._head = 0
        self._count = 0
        self._velocity = [0.0] * JOINT_COUNT
        self._last_target = [0.0] * JOINT_COUNT
        self._moving = False  # the last target was given a non-zero velocity
        self._tick = 0
        self._last_tick = 0
        self._interval_ticks = 0.0
        self._velocity_scale = 1.0
        self._scale_bounds(1.0, 1.0)
        self.estimates = 0
        self.restarts = 0
        self.stall_stops = 0

    def _scale_bounds(self, velocity_scale: float, accel_scale: float) -> None:
        """The per-joint terms of the estimate's bounds under the override's scales, computed
        once here rather than for each packet (each the same expression as in
        `stopping_distance_rad` and `speed_for_distance`, so the same floats): the velocity
        limit and its scaled value, the scaled acceleration, ``a / (2 j)``, ``2 d / a`` (d the
        overshoot bound), ``2 a``, ``2 j`` and the position limits."""
        overshoot = self._overshoot_rad
        # A velocity within the cap stops within the overshoot bound (the cap is the speed whose
        # stopping distance is that bound), so a target at least this far inside its limits
        # passes the joint-limit check without computing the distance (the same decision).
        margin = overshoot * (1.0 + _ROUND_OFF)
        bounds = []
        for vmax, acc_max, jerk_max, lower, upper in self._limits:
            a_max, j_max = acc_max * accel_scale, jerk_max * accel_scale
            bounds.append((
                vmax, vmax * velocity_scale, a_max, a_max / (2.0 * j_max),
                2.0 * overshoot / a_max, 2.0 * a_max, 2.0 * j_max, lower, upper,
                lower + margin, upper - margin,
            ))  # fmt: skip
        self._bounds = tuple(bounds)
        self._velocity_scale = velocity_scale

    @property
    def inner(self) -> RuckigInterpolator:
        return self._inner

    @property
    def period_s(self) -> float:
        """The period one `step` advances (the inner interpolator's too)."""
        return self._period_s

    @property
    def position(self) -> FloatArray:
        return self._inner.position

    @property
    def velocity(self) -> FloatArray:
        return self._inner.velocity

    @property
    def acceleration(self) -> FloatArray:
        return self._inner.acceleration

    @property
    def target(self) -> FloatArray:
        return self._inner.target

    def reset(
        self,
        position: FloatArray,
        velocity: FloatArray | None = None,
        acceleration: FloatArray | None = None,
    ) -> None:
        self._inner.reset(position, velocity, acceleration)
        self._count = 0
        self._moving = False

    def set_override(self, fraction: float) -> None:
        """The speed override: the inner interpolator's limits scale, and so do the bounds here
        (the velocity limit by the velocity scale, the stopping distance's acceleration and
        jerk by theirs)."""
        self._inner.set_override(fraction)
        self._scale_bounds(*limit_scales(fraction))

    def hold(self) -> None:
        self._inner.hold()
        self._count = 0
        self._moving = False

    def step(self) -> None:
        self._tick += 1
        if self._moving and self._tick - self._last_tick > self._stall_ticks:
            # Packets stopped coming: stop at the last target, as without feed-forward.
            self._moving = False
            self.stall_stops += 1
            self._count = 0
            self._inner.set_target(self._last_target)
        self._inner.step()

    def set_target(self, position: FloatArray | Sequence[float]) -> None:
        tick = self._tick
        values = (
            position.tolist() if isinstance(position, np.ndarray) else list(map(float, position))
        )
        if not all(map(math.isfinite, values)):
            return  # never used: the link rejects non-finite packets first
        size = self._window + 1
        head, count = self._head, self._count
        frame = 0
        if count:
            elapsed = tick - self._last_tick
            if elapsed <= 0:  # a second target in the same tick replaces the first
                head = (head - 1) % size
                count -= 1
                frame = self._history_frame[(head + 1) % size]
            elif elapsed > self._stall_ticks:
                self.restarts += 1
                count = 0
            else:
                frame = self._history_frame[head] + self._frames_since(elapsed)
        head = (head + 1) % size
        self._history_values[head] = values
        self._last_target = values
        self._history_frame[head] = frame
        if count < size:
            count += 1
        self._head, self._count = head, count
        self._last_tick = tick
        if count < 2 or self._interval_ticks <= 0.0:
            self._moving = False
            self._inner.set_target(position)
            return
        oldest = (head - count + 1) % size  # count <= size: the window's oldest target
        interval_s = self._interval_ticks * self._period_s
        coast_s = (self._lead + STALL_INTERVALS) * interval_s
        lead_s = self._lead * interval_s
        dt = (frame - self._history_frame[oldest]) * interval_s
        velocity: list[float] = []
        aimed: list[float] = []
        moving = False
        sqrt = math.sqrt
        # The bounds of the module docstring, per joint, inlined (`speed_for_distance`,
        # `stopping_distance_rad`) on the terms `_scale_bounds` keeps: one packet's estimate is
        # the tick's largest Python work, and its cost is on the deadline path.
        for p, o, bound in zip(values, self._history_values[oldest], self._bounds, strict=True):
            vmax, vcap, a_max, a_over_2j, two_d_over_a, two_a, two_j, lower, upper, low, high = (
                bound
            )
            v = (p - o) / dt
            if abs(v) > vmax:
                v = 0.0  # faster than the robot can go: a jump, not a motion to follow
            else:
                b = coast_s + a_over_2j
                cap = a_max * (sqrt(b * b + two_d_over_a) - b)
                if vcap < cap:
                    cap = vcap
                v = cap if v > cap else -cap if v < -cap else v
            if v != 0.0:
                if low <= p <= high:
                    moving = True
                else:
                    speed = abs(v)
                    reach = speed * coast_s + speed * speed / two_a + speed * a_max / two_j
                    if (v > 0.0 and p + reach > upper) or (v < 0.0 and p - reach < lower):
                        v = 0.0  # it could not stop inside the joint limits
                    else:
                        moving = True
            velocity.append(v)
            aimed.append(p + v * lead_s)
        self._velocity = velocity
        self._moving = moving
        if not moving:
            self._inner.set_target(position)
            return
        self.estimates += 1
        # Finite floats in new lists, the velocity within the limits in force: the trusted entry.
        self._inner.set_moving_target(aimed, velocity)

    def _frames_since(self, elapsed_ticks: int) -> int:
        """Frames since the previous packet, from the arrival ticks: the elapsed ticks over the
        stream's mean interval, rounded (2 when one frame gave no packet). The mean interval is
        an average of the arrivals (`INTERVAL_SMOOTHING`), so that a packet a few ticks late,
        as a loaded machine delivers them, moves the estimate by little; it sets the stall time
        too."""
        mean = self._interval_ticks
        if mean <= 0.0:
            mean = float(elapsed_ticks)
        # Conditionals, not min() and max(): each of those costs about a round() (per packet).
        frames = round(elapsed_ticks / mean)
        if frames < 1:
            frames = 1
        mean += INTERVAL_SMOOTHING * (elapsed_ticks / frames - mean)
        self._interval_ticks = mean
        stall = round(STALL_INTERVALS * mean)
        high = self._max_stall_ticks
        self._stall_ticks = 2 if stall < 2 else stall if stall < high else high
        return frames


def with_feedforward(
    name: str,
    interpolator: Interpolator,
    limits: JointLimits,
    period_s: float,
    *,
    window: int = DEFAULT_WINDOW,
    lead: float = DEFAULT_LEAD,
    overshoot_deg: float = DEFAULT_OVERSHOOT_DEG,
) -> Interpolator:
    """`interpolator` as it is ("none"), or wrapped in `VelocityFeedForward` ("velocity", Ruckig
    only: ConfigError for another interpolator or an unknown name); "auto" is "velocity" for a
    `RuckigInterpolator` and "none" for the others."""
    if name == "auto":
        name = "velocity" if isinstance(interpolator, RuckigInterpolator) else "none"
    if name == "none":
        return interpolator
    if name != "velocity":
        raise ConfigError(
            f"unknown feed-forward {name!r}: choose one of {', '.join(FEEDFORWARD_NAMES)}"
        )
    if not isinstance(interpolator, RuckigInterpolator):
        raise ConfigError("--feedforward velocity needs --interpolator ruckig")
    return VelocityFeedForward(
        interpolator, limits, period_s, window=window, lead=lead, overshoot_deg=overshoot_deg
    )
