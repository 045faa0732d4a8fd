"""The override law of thesis eq. 5.1, with the trend of the distance and the look-ahead.

Eq. 5.1, with ``v`` the override (percent) and ``d`` the minimum distance::

    v_k = v_{k-1}                                    d > d_max
    v_k = v_{k-1} · (d - d_min) / (d_max - d_min)    d_min < d < d_max
    v_k = 0                                          d < d_min

and, as the thesis says, "in case the robot is moving away from an obstacle, the override is
linearly incremented to reach 100". Applied here as:

- ``d`` in the formula is the **look-ahead distance**: the least of the distances at the current
  configuration, at the configuration where braking now would stop the robot, and half-way to
  it (`collision.lookahead`). So the robot is stopped before ``d_min``, not after.
- The trend is that of the **current** distance along the robot's motion: the distance one
  small step along its velocity, against the distance now (``approaching`` when smaller by more
  than ``TREND_EPSILON_M``, ``receding`` when larger by more). A robot that is slow or stopped
  (the override itself slowed it) is probed along the way to its target instead, where it would
  go: a stopped robot whose target leads away starts again.
- Receding: ``v`` rises by ``rise_pct_per_s`` (linearly) up to 100, whatever the distance: a
  robot moving away from an obstacle is never slowed (MoveIt Servo's issue #409).
- Approaching: eq. 5.1's middle case (a decrease each cycle while ``d < d_max``); at or inside
  ``d_min``: 0.
- Neither (moving along an obstacle at a constant distance, or standing): ``v`` is kept
  (eq. 5.1's first case), except that beyond ``d_max`` an override left below 100 by an earlier
  approach rises back.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

FULL_PCT = 100.0
# A distance change smaller than this (m) between two cycles is no trend (numerical noise).
TREND_EPSILON_M = 1e-4
DEFAULT_RISE_PCT_PER_S = 100.0


class Trend(enum.Enum):
    APPROACHING = "approaching"
    RECEDING = "receding"
    STEADY = "steady"


@dataclass(frozen=True, slots=True, kw_only=True)
class LawSettings:
    d_min_m: float
    d_max_m: float
    rise_pct_per_s: float = DEFAULT_RISE_PCT_PER_S

    def __post_init__(self) -> None:
        if not 0.0 <= self.d_min_m < self.d_max_m:
            raise ValueError(f"need 0 <= d_min ({self.d_min_m}) < d_max ({self.d_max_m})")
        if not self.rise_pct_per_s > 0.0:
            raise ValueError("the rise rate must be positive")


def trend_of(previous_m: float, current_m: float) -> Trend:
    """The trend between two distances (``inf``: nothing within d_max)."""
    if current_m < previous_m - TREND_EPSILON_M:
        return Trend.APPROACHING
    if current_m > previous_m + TREND_EPSILON_M:
        return Trend.RECEDING
    return Trend.STEADY


def next_override(
    settings: LawSettings, previous_pct: float, lookahead_m: float, trend: Trend, dt_s: float
) -> float:
    """Eq. 5.1 for one cycle of `dt_s`: the override (percent) after `previous_pct`."""
    d_min, d_max = settings.d_min_m, settings.d_max_m
    if trend is Trend.RECEDING or (trend is Trend.STEADY and lookahead_m >= d_max):
        return min(FULL_PCT, previous_pct + settings.rise_pct_per_s * dt_s)
    if lookahead_m <= d_min:
        return 0.0
    if trend is Trend.APPROACHING and lookahead_m < d_max:
        return previous_pct * (lookahead_m - d_min) / (d_max - d_min)
    return previous_pct
