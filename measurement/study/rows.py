"""One row of the interpolator study: a target stream through one interpolator (with or without
feed-forward), tick by tick as the client's loop runs it, and the figures of its command.

Figures, per row:

- against the operator (`measurement.analysis.tracking.operator_lag`): the operator-to-robot lag
  (the delay that best aligns the command with the operator's unfiltered, continuous joints, clamped
  to the limits, over joints 1-3 that move, and per joint, from `LAG_START_S` on), the RMS error at
  zero delay and at the lag; it includes the filter's delay, the tick and the interpolator
  (offline there is no link);
- against the target in force: RMS and max error (worst joint), the lag (as above, all joints),
  the time to settle within `SETTLE_TOLERANCE_DEG` of the last target, the stops;
- the command itself (finite differences): the peak velocity, acceleration and jerk as a fraction
  of the profile's limits, the samples beyond them (`violations`), and the RMS jerk over the
  joints that move (its roughness: a filter that lets the noise through shows here);
- the arm error (SPEC 4, `measurement.analysis.arm_error`): of the targets sent (the reach and hand
  error, the wrist jumps), and of the command against the operator's reach and hand tick by tick
  from `LAG_START_S`, at the delay that best aligns them (`measurement.analysis.arm_follow`); and
  the lag and RMS error of joints 4 and 5 (from the per-joint figures against the operator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from c5g_client.feedforward import with_feedforward
from c5g_client.interpolators import make_interpolator
from c5g_client.limits import DEFAULT_RELATIVE_TOLERANCE, JointLimits
from c5g_client.profile import RobotProfile
from measurement.analysis.arm_error import ArmFigures
from measurement.analysis.arm_follow import RobotFollowing, robot_following
from measurement.analysis.tracking import (
    LAG_START_S,
    MAX_LAG_S,
    OperatorLag,
    best_lag_ticks,
    operator_lag,
    tracking_error,
)
from measurement.study.target_stream import TickTargets

FloatArray = npt.NDArray[np.float64]

SETTLE_TOLERANCE_DEG = 0.1
"""Settled: every joint within this of the last target (a tenth of a degree: well below what an
operator can see, well above round-off)."""
STANDSTILL_RAD_S = 1e-3
"""Below this speed on every joint (0.06 °/s) the commanded robot stands still."""
FOLLOW_RATIO = 0.8
"""A lag behind the target is reported only if shifting the command by it removes at least a
fifth of the RMS error; otherwise the command does not follow the target and no delay
describes it."""


@dataclass(frozen=True, slots=True, kw_only=True)
class InterpolatorResult:
    """One row of the study's table."""

    source: str
    filter: str
    interpolator: str
    feedforward: str
    operator: OperatorLag
    """Against the operator's unfiltered joints."""
    rms_jerk_deg_s3: float
    """RMS of the command's jerk over the joints of the lag figure and the run: its roughness."""
    rms_error_deg: float
    max_error_deg: float
    lag_s: float | None
    """Behind the target in force. None: no delay describes the command (the best alignment is
    at the edge of the search, or it leaves more than `FOLLOW_RATIO` of the RMS error)."""
    aligned_rms_deg: float
    settle_s: float | None
    """None: not settled by the end of the run."""
    peak_velocity_ratio: float
    peak_acceleration_ratio: float
    peak_jerk_ratio: float | None
    """None for an acceleration-limited profile (infinite jerk limit)."""
    violations: dict[str, int]
    stops: int
    """Times the command came to a standstill while still away from the target in force."""
    arm_sent: ArmFigures | None = None
    """The targets sent: their arm error and wrist jumps (None: not measured)."""
    arm_cmd: RobotFollowing | None = None
    """The command's arm error against the operator at its best delay (None: not measured)."""

    @property
    def wrist_lag_ms(self) -> tuple[float | None, float | None]:
        """Joints 4 and 5's lag behind the operator (ms; None: the joint does not move)."""
        return self.operator.joint_lag_ms[3], self.operator.joint_lag_ms[4]

    @property
    def wrist_rms_deg(self) -> tuple[float, float]:
        """Joints 4 and 5's RMS error against the operator at zero delay (deg)."""
        return self.operator.joint_rms_err_deg[3], self.operator.joint_rms_err_deg[4]

    @property
    def violation_count(self) -> int:
        """Samples beyond the position, velocity, acceleration or jerk limits."""
        return sum(self.violations.values())

    def as_dict(self) -> dict[str, Any]:
        return {
            "source": self.source,
            "filter": self.filter,
            "interpolator": self.interpolator,
            "feedforward": self.feedforward,
            "operator_lag_ms": self.operator.lag_ms,
            "rms_err_deg": self.operator.rms_err_deg,
            "rms_err_at_lag_deg": self.operator.rms_err_at_lag_deg,
            "violations": self.violation_count,
            "peak_v_ratio": self.peak_velocity_ratio,
            "peak_a_ratio": self.peak_acceleration_ratio,
            "peak_j_ratio": self.peak_jerk_ratio,
            "rms_jerk_deg_s3": self.rms_jerk_deg_s3,
            "operator": self.operator.as_dict(),
            "violations_by_kind": dict(self.violations),
            "vs_target": {
                "rms_err_deg": self.rms_error_deg,
                "max_err_deg": self.max_error_deg,
                "lag_ms": None if self.lag_s is None else self.lag_s * 1e3,
                "rms_err_at_lag_deg": self.aligned_rms_deg,
                "settle_s": self.settle_s,
                "stops": self.stops,
            },
            "arm_error": {
                "sent": None if self.arm_sent is None else self.arm_sent.as_dict(),
                "cmd": None if self.arm_cmd is None else self.arm_cmd.as_dict(),
            },
            "wrist": {
                "lag_ms": list(self.wrist_lag_ms),
                "rms_err_deg": list(self.wrist_rms_deg),
            },
        }


def run_interpolator(
    name: str,
    limits: JointLimits,
    period_s: float,
    ticks: TickTargets,
    *,
    feedforward: str = "none",
) -> FloatArray:
    """The commanded positions, one row per tick, as the client's loop makes them: a new target
    at its tick, then one step."""
    interp = with_feedforward(
        feedforward, make_interpolator(name, limits, period_s), limits, period_s
    )
    interp.reset(ticks.target[0].copy())
    target, new = ticks.target, ticks.new
    cmd = np.empty_like(target)
    for k in range(target.shape[0]):
        if new[k]:
            interp.set_target(target[k])
        interp.step()
        cmd[k] = interp.position
    return cmd


def _ratio(peaks: FloatArray, bounds: FloatArray) -> float:
    return float(np.max(peaks / bounds))


def _count_over(series: FloatArray, bounds: FloatArray) -> int:
    return int(np.count_nonzero(np.abs(series) > bounds * (1.0 + DEFAULT_RELATIVE_TOLERANCE)))


def _settle_s(cmd: FloatArray, ticks: TickTargets, period_s: float) -> float | None:
    off = np.max(np.abs(cmd - ticks.target[-1]), axis=1) > math.radians(SETTLE_TOLERANCE_DEG)
    off[: ticks.last_arrival_tick] = True
    unsettled = np.flatnonzero(off)
    if unsettled[-1] < off.shape[0] - 1:
        return (int(unsettled[-1]) + 1 - ticks.last_arrival_tick) * period_s
    return None


def evaluate(
    *,
    source: str,
    filter: str,
    interpolator: str,
    feedforward: str,
    cmd: FloatArray,
    ticks: TickTargets,
    profile: RobotProfile,
    period_s: float,
    arm_sent: ArmFigures | None = None,
    mirror: bool = False,
) -> InterpolatorResult:
    """The table row of one command against the ticks' targets and the operator (`arm_sent`:
    the arm figures of the targets sent; `mirror`: the targets are the operator's mirror
    image)."""
    end = ticks.last_arrival_tick + 1
    max_lag = min(round(MAX_LAG_S / period_s), end // 2)
    start = min(round(LAG_START_S / period_s), end // 2)
    operator = operator_lag(
        cmd[start:end], ticks.operator[start:end], period_s, min(max_lag, (end - start) // 2)
    )
    error = tracking_error(cmd[:end], ticks.target[:end])
    lag = best_lag_ticks(cmd[:end], ticks.target[:end], max_lag)
    aligned = tracking_error(cmd[lag:end], ticks.target[: end - lag])
    follows = lag < max_lag and aligned.worst_rms_deg <= FOLLOW_RATIO * error.worst_rms_deg
    velocity = np.diff(cmd, axis=0) / period_s
    still = np.max(np.abs(velocity[: end - 1]), axis=1) < STANDSTILL_RAD_S
    away = np.max(np.abs(cmd[1:end] - ticks.target[1:end]), axis=1) > math.radians(
        SETTLE_TOLERANCE_DEG
    )
    stops = int(np.count_nonzero(still[1:] & ~still[:-1] & away[1:]))
    acceleration = np.diff(velocity, axis=0) / period_s
    jerk = np.diff(acceleration, axis=0) / period_s
    moving = list(operator.lag_joints) or list(range(cmd.shape[1]))
    rms_jerk = math.degrees(math.sqrt(float(np.mean(jerk[: end - 3, moving] ** 2))))
    jerk_bound = profile.max_jerk_rad_s3
    finite_jerk = bool(np.all(np.isfinite(jerk_bound)))
    lower, upper = profile.position_min_rad, profile.position_max_rad
    violations = {
        "position": int(np.count_nonzero((cmd < lower - 1e-9) | (cmd > upper + 1e-9))),
        "velocity": _count_over(velocity, profile.max_velocity_rad_s),
        "acceleration": _count_over(acceleration, profile.max_acceleration_rad_s2),
        "jerk": _count_over(jerk, jerk_bound) if finite_jerk else 0,
    }
    return InterpolatorResult(
        source=source,
        filter=filter,
        interpolator=interpolator,
        feedforward=feedforward,
        operator=operator,
        rms_jerk_deg_s3=rms_jerk,
        rms_error_deg=error.worst_rms_deg,
        max_error_deg=error.worst_max_deg,
        lag_s=lag * period_s if follows else None,
        aligned_rms_deg=aligned.worst_rms_deg,
        settle_s=_settle_s(cmd, ticks, period_s),
        peak_velocity_ratio=_ratio(np.abs(velocity).max(axis=0), profile.max_velocity_rad_s),
        peak_acceleration_ratio=_ratio(
            np.abs(acceleration).max(axis=0), profile.max_acceleration_rad_s2
        ),
        peak_jerk_ratio=_ratio(np.abs(jerk).max(axis=0), jerk_bound) if finite_jerk else None,
        violations=violations,
        stops=stops,
        arm_sent=arm_sent,
        arm_cmd=_arm_cmd(cmd[start:end], ticks, start, end, period_s, mirror),
    )


def _arm_cmd(
    cmd: FloatArray, ticks: TickTargets, start: int, end: int, period_s: float, mirror: bool
) -> RobotFollowing | None:
    reach, hand = ticks.reach[start:end], ticks.hand[start:end]
    if cmd.shape[0] < 3 or not np.any(np.isfinite(reach)):
        return None
    return robot_following(
        cmd, reach, hand, period_s=period_s, max_delay_s=MAX_LAG_S, mirror=mirror
    )
