"""How the measured robot follows the operator: its arm error at the delay that best aligns it.

The robot trails the operator by the chain's delay (filter, link, tick, interpolator, the arm's
own speed), so its arm error at zero delay mixes the delay with the shape it follows. Here the
measured joints at tick `k` are compared with the operator's reach and hand of tick `k - d`
(`reference`: per tick, the operator's `v` and `h` of the newest frame that had entered the
server by then), for every delay `d` from 0 to `max_delay_s` in steps of `STEP_S`. Each error
has its own best delay, the one with its least RMS (the forearm, driven by joints 1-3, and the
flange, by joints 4-5 too, trail by different times), and its figures are those at it. Every
`STEP_S`-th tick is used (the measured joints are smooth at that scale).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from comau_description.profile import RobotProfile
from measurement.analysis.arm_error import MIRROR, ErrorFigures, angle_deg, arm_axes
from measurement.errors import InputError

__all__ = ["STEP_S", "RobotFollowing", "robot_following"]

FloatArray = npt.NDArray[np.float64]

STEP_S = 0.01
"""The delay's resolution and the ticks' subsampling (10 ms: 5 ticks of 2 ms)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotFollowing:
    """The measured robot against the operator: each error's best delay and its figures there
    (and the RMS at zero delay, to show what the delay costs)."""

    reach_delay_ms: float
    hand_delay_ms: float
    reach: ErrorFigures | None
    hand: ErrorFigures | None
    reach_rms_at_zero_deg: float | None
    hand_rms_at_zero_deg: float | None

    def as_dict(self) -> dict[str, Any]:
        return {
            "reach_delay_ms": self.reach_delay_ms,
            "hand_delay_ms": self.hand_delay_ms,
            "reach_error_deg": None if self.reach is None else self.reach.as_dict(),
            "hand_error_deg": None if self.hand is None else self.hand.as_dict(),
            "reach_rms_at_zero_delay_deg": self.reach_rms_at_zero_deg,
            "hand_rms_at_zero_delay_deg": self.hand_rms_at_zero_deg,
        }


def _rms(errors: FloatArray) -> float:
    finite = errors[np.isfinite(errors)]
    return float(np.sqrt(np.mean(finite**2))) if finite.size else float("nan")


def robot_following(
    measured_rad: npt.ArrayLike,
    reach: npt.ArrayLike,
    hand: npt.ArrayLike,
    *,
    period_s: float,
    max_delay_s: float,
    mirror: bool = False,
    profile: RobotProfile | None = None,
) -> RobotFollowing:
    """`RobotFollowing` of the measured joints (one row per tick, radians) against the
    operator's `v` and `h` at each tick (module docstring)."""
    q = np.asarray(measured_rad, dtype=np.float64)
    v = np.asarray(reach, dtype=np.float64).reshape(-1, 3)
    h = np.asarray(hand, dtype=np.float64).reshape(-1, 3)
    if q.ndim != 2 or q.shape[1] < 6 or v.shape[0] != q.shape[0] or h.shape[0] != q.shape[0]:
        raise InputError(f"one reach and hand per tick expected: {q.shape}, {v.shape}, {h.shape}")
    if not period_s > 0.0:
        raise InputError(f"the period must be positive, got {period_s}")
    if mirror:
        v, h = v * MIRROR, h * MIRROR
    step = max(1, round(STEP_S / period_s))
    delays = range(0, min(round(max_delay_s / period_s), q.shape[0] // 2) + 1, step)
    forearm, flange = arm_axes(q, profile)
    ticks = np.arange(q.shape[0] - 1, -1, -step)[::-1]  # the last tick always in

    def best(axis: FloatArray, operator: FloatArray) -> tuple[int, FloatArray, float]:
        """(delay in ticks, the errors there, the RMS at zero delay)."""
        found: tuple[float, int, FloatArray] | None = None
        at_zero = float("nan")
        for d in delays:
            at = ticks[ticks >= d]
            errors = angle_deg(axis[at], operator[at - d])
            rms = _rms(errors)
            if d == 0:
                at_zero = rms
            if np.isfinite(rms) and (found is None or rms < found[0]):
                found = (rms, d, errors)
        if found is None:
            return 0, np.full(0, np.nan), at_zero
        return found[1], found[2], at_zero

    reach_d, reach_err, reach_zero = best(forearm, v)
    hand_d, hand_err, hand_zero = best(flange, h)

    def finite(x: float) -> float | None:
        return x if np.isfinite(x) else None

    return RobotFollowing(
        reach_delay_ms=1e3 * reach_d * period_s,
        hand_delay_ms=1e3 * hand_d * period_s,
        reach=ErrorFigures.of(reach_err),
        hand=ErrorFigures.of(hand_err),
        reach_rms_at_zero_deg=finite(reach_zero),
        hand_rms_at_zero_deg=finite(hand_zero),
    )
