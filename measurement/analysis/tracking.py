"""How well one joint signal follows another: tracking error and lag, on (samples, joints) arrays.

Used by the demo (command vs target, measured vs command, measured vs operator) and the
interpolator study (command vs target, command vs operator). `operator_lag` is the
operator-to-robot lag: the delay that best aligns the robot with the operator's unfiltered
joints, per joint and over the joints that move. Errors are reported in degrees; signals are in
radians, one row per tick.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from measurement.errors import InputError

__all__ = ["OperatorLag", "TrackingError", "best_lag_ticks", "lag_costs",
           "operator_lag", "tracking_error"]  # fmt: skip

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class TrackingError:
    """Per-joint RMS and maximum absolute error, degrees."""

    rms_deg: tuple[float, ...]
    max_deg: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.rms_deg) != len(self.max_deg):
            raise InputError("rms_deg and max_deg need one value per joint each")

    @property
    def worst_rms_deg(self) -> float:
        return max(self.rms_deg, default=0.0)

    @property
    def worst_max_deg(self) -> float:
        return max(self.max_deg, default=0.0)

    def as_dict(self) -> dict[str, Any]:
        return {"rms_deg": list(self.rms_deg), "max_deg": list(self.max_deg)}


def _two_d(signal: npt.ArrayLike) -> FloatArray:
    values = np.asarray(signal, dtype=np.float64)
    return values.reshape(-1, 1) if values.ndim == 1 else values


def tracking_error(actual: npt.ArrayLike, reference: npt.ArrayLike) -> TrackingError:
    """RMS and max of ``actual - reference`` per joint (radians in, degrees out)."""
    a = _two_d(actual)
    r = _two_d(reference)
    if a.shape != r.shape:
        raise InputError(f"signals differ in shape: {a.shape} vs {r.shape}")
    if a.shape[0] == 0:
        zeros = (0.0,) * a.shape[1]
        return TrackingError(rms_deg=zeros, max_deg=zeros)
    error_deg = np.degrees(a - r)
    rms = np.sqrt(np.mean(error_deg**2, axis=0))
    peak = np.max(np.abs(error_deg), axis=0)
    return TrackingError(
        rms_deg=tuple(float(x) for x in rms), max_deg=tuple(float(x) for x in peak)
    )


def lag_costs(follower: npt.ArrayLike, reference: npt.ArrayLike, max_lag_ticks: int) -> FloatArray:
    """Per shift s (rows, 0..limit) and joint (columns): the mean square of
    ``follower[k + s] - reference[k]`` over the overlapping samples.

    Shifts are searched up to half the signal at most, so that every candidate is judged on at
    least half of the samples (a tiny overlap at the end of a run would fit anything). All shifts
    at once: the squares by cumulative sums, the cross term by an FFT cross-correlation.
    """
    f = _two_d(follower)
    r = _two_d(reference)
    if f.shape != r.shape:
        raise InputError(f"signals differ in shape: {f.shape} vs {r.shape}")
    n = f.shape[0]
    limit = max(0, min(max_lag_ticks, n // 2))
    if n == 0:
        return np.zeros((1, f.shape[1]))
    shifts = np.arange(limit + 1)
    overlap = (n - shifts)[:, np.newaxis]
    f2 = np.concatenate((np.zeros((1, f.shape[1])), np.cumsum(f * f, axis=0)))
    r2 = np.concatenate((np.zeros((1, r.shape[1])), np.cumsum(r * r, axis=0)))
    # sum over k of f[k + s] * r[k], per joint, for s = 0..limit.
    size = 1 << math.ceil(math.log2(2 * n))
    spectrum = np.fft.rfft(f, size, axis=0) * np.conj(np.fft.rfft(r, size, axis=0))
    cross = np.fft.irfft(spectrum, size, axis=0)[: limit + 1]
    follower_sq = f2[n] - f2[shifts]
    reference_sq = r2[n - shifts]
    costs: FloatArray = np.maximum((follower_sq + reference_sq - 2.0 * cross) / overlap, 0.0)
    return costs


def best_lag_ticks(follower: npt.ArrayLike, reference: npt.ArrayLike, max_lag_ticks: int) -> int:
    """The delay (ticks, 0..max_lag_ticks) that best aligns `follower` with `reference`: the
    shift with the smallest mean square difference summed over the joints (`lag_costs`).

    A search over shifts rather than a cross-correlation peak: it needs no detrending and is
    exact for a delayed copy.
    """
    return int(np.argmin(lag_costs(follower, reference, max_lag_ticks).sum(axis=1)))


LAG_START_S = 3.0
"""The operator-to-robot lag is measured from this long after the first target on (the study and
the demo alike): the robot's approach from its start pose is no delay of the chain, and an
operator who starts at rest with the hand hanging below the neck (the synthetic operator's first
2 s) has a joint 1 that is the bearing of a nearly vertical vector, which sensor noise swings by
tens of degrees faster than any robot follows."""
MAX_LAG_S = 3.0
"""The longest lag searched (a stop-and-go robot at 30 Hz targets can trail by seconds)."""
MAX_LEAD_S = 0.5
"""The longest lead searched: a robot that predicts its target (feed-forward) may run ahead of
the operator; that is a negative lag."""
MOVING_RANGE_DEG = 2.0
"""A joint moves when its reference spans more than this (peak to peak): joint 6 (always 0) and a
joint held still give no lag and no weight."""


ARM_JOINTS = (0, 1, 2)
"""Joints 1-3 (0-based): the ones that follow the hand's position (its bearing, the operator's
step, its elevation) and make the one lag figure. Joints 4 and 5 follow the hand's orientation
(the continuous wrist, or the thesis's eqs. 4.10 and 4.12 whose sign switches are jumps no delay
describes); they have their own figures (per joint, and `measurement.analysis.arm_error`)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class OperatorLag:
    """How far behind a reference (the operator) a signal (the robot) is, by cross-correlation.

    `lag_ms` is the one delay that best aligns the joints of `lag_joints` at once (the sum of
    their mean square differences: a joint weighs by how much it moves) that move;
    `joint_lag_ms` the best delay of each moving
    joint alone (None for a joint that does not move). RMS errors in degrees over `lag_joints`
    pooled, at zero delay and at `lag_ms`; per joint at zero delay and at its own lag. A negative
    lag is a lead: the follower runs ahead of the reference (a prediction overshooting it). `lag_ms`
    is None when no joint counts, or the best delay is at either end of the search (no delay
    describes the signal).
    """

    moving_joints: tuple[int, ...]
    lag_joints: tuple[int, ...]
    lag_ms: float | None
    rms_err_deg: float
    rms_err_at_lag_deg: float
    joint_lag_ms: tuple[float | None, ...]
    joint_rms_err_deg: tuple[float, ...]
    joint_rms_err_at_lag_deg: tuple[float | None, ...]

    def as_dict(self) -> dict[str, Any]:
        return {
            "moving_joints": [j + 1 for j in self.moving_joints],
            "lag_joints": [j + 1 for j in self.lag_joints],
            "operator_lag_ms": self.lag_ms,
            "rms_err_deg": self.rms_err_deg,
            "rms_err_at_lag_deg": self.rms_err_at_lag_deg,
            "joint_lag_ms": list(self.joint_lag_ms),
            "joint_rms_err_deg": list(self.joint_rms_err_deg),
            "joint_rms_err_at_lag_deg": list(self.joint_rms_err_at_lag_deg),
        }


def operator_lag(
    follower: npt.ArrayLike,
    reference: npt.ArrayLike,
    period_s: float,
    max_lag_ticks: int,
    *,
    moving_range_deg: float = MOVING_RANGE_DEG,
    lag_joints: Sequence[int] | None = ARM_JOINTS,
) -> OperatorLag:
    """The lag of `follower` behind `reference` (radians, one row per period), `OperatorLag`;
    `lag_joints` are the joints of the one figure (None: every moving joint)."""
    f = _two_d(follower)
    r = _two_d(reference)
    behind = lag_costs(f, r, max_lag_ticks)
    # A follower ahead of the reference (a prediction) gives a negative lag: the same search
    # with the roles swapped, over a shorter range.
    ahead = lag_costs(r, f, min(max_lag_ticks, round(MAX_LEAD_S / period_s)))
    costs = np.vstack((ahead[:0:-1], behind))
    zero = ahead.shape[0] - 1
    last = costs.shape[0] - 1
    span = np.ptp(r, axis=0) if r.shape[0] else np.zeros(r.shape[1])
    moving = tuple(int(j) for j in np.flatnonzero(span > math.radians(moving_range_deg)))
    to_deg = math.degrees

    def delay_ms(index: int) -> float | None:
        inside = 0 < index < last or (index == 0 and zero == 0)
        return (index - zero) * period_s * 1e3 if inside else None

    joint_rms = tuple(to_deg(math.sqrt(c)) for c in costs[zero])
    joint_lag: list[float | None] = [None] * r.shape[1]
    joint_at_lag: list[float | None] = [None] * r.shape[1]
    for j in moving:
        best = int(np.argmin(costs[:, j]))
        joint_lag[j] = delay_ms(best)
        joint_at_lag[j] = to_deg(math.sqrt(costs[best, j]))
    lag_joints = moving if lag_joints is None else tuple(j for j in moving if j in lag_joints)
    if not lag_joints:
        return OperatorLag(moving_joints=moving, lag_joints=(), lag_ms=None, rms_err_deg=0.0,
                           rms_err_at_lag_deg=0.0, joint_lag_ms=tuple(joint_lag),
                           joint_rms_err_deg=joint_rms,
                           joint_rms_err_at_lag_deg=tuple(joint_at_lag))  # fmt: skip
    pooled = costs[:, list(lag_joints)].mean(axis=1)
    best = int(np.argmin(pooled))
    return OperatorLag(
        moving_joints=moving,
        lag_joints=lag_joints,
        lag_ms=delay_ms(best),
        rms_err_deg=to_deg(math.sqrt(pooled[zero])),
        rms_err_at_lag_deg=to_deg(math.sqrt(pooled[best])),
        joint_lag_ms=tuple(joint_lag),
        joint_rms_err_deg=joint_rms,
        joint_rms_err_at_lag_deg=tuple(joint_at_lag),
    )
