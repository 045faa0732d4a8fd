"""The limits policy of the LPC client: targets are clamped into the joint limits, and counted.

Policy (SPEC section 6, step 2): a joint target outside ``[position_min_rad, position_max_rad]`` is
clamped to the nearest limit, per joint; the caller counts every clamped target. Velocity and
acceleration limits are not a property of a target but of the motion towards it: the interpolators
keep them (see ``c5g_client.interpolators``). ``check_limits`` verifies a recorded sequence of
commands against all three by finite differences, for tests and post-run checks.
"""

from __future__ import annotations

import operator
import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from c5g_client.errors import LimitsError

FloatArray = npt.NDArray[np.float64]

# Finite differences of float positions carry rounding; a bound is exceeded only beyond this
# relative margin (0.1 %: far below any physically meaningful violation, far above round-off).
DEFAULT_RELATIVE_TOLERANCE = 1e-3
# Absolute slack on positions (rad): round-off of a position sitting exactly on its limit.
DEFAULT_POSITION_TOLERANCE_RAD = 1e-9


class JointLimits(Protocol):
    """What the control side needs of a robot profile (``c5g_client.profile.RobotProfile``)."""

    @property
    def position_min_rad(self) -> FloatArray: ...
    @property
    def position_max_rad(self) -> FloatArray: ...
    @property
    def max_velocity_rad_s(self) -> FloatArray: ...
    @property
    def max_acceleration_rad_s2(self) -> FloatArray: ...
    @property
    def max_jerk_rad_s3(self) -> FloatArray: ...


_LE = operator.le


class JointClamp:
    """The clamp for one set of limits, its bounds held as Python floats (cheapest per call)."""

    __slots__ = ("_lower", "_pack", "_upper", "limits")

    def __init__(self, limits: JointLimits) -> None:
        self.limits = limits
        self._lower = [float(x) for x in limits.position_min_rad]
        self._upper = [float(x) for x in limits.position_max_rad]
        self._pack: Callable[..., None] = struct.Struct(f"{len(self._lower)}d").pack_into

    def __call__(self, target: FloatArray, out: FloatArray) -> bool:
        """Write ``target`` clamped to ``out`` (which may be ``target``); True if clamped."""
        values = target.tolist()
        lower, upper = self._lower, self._upper
        # The usual target is inside: told by two passes in C, not a Python loop.
        if all(map(_LE, lower, values)) and all(map(_LE, values, upper)):
            if out is not target:
                self._pack(out, 0, *values)
            return False
        clamped = False
        for joint in range(len(lower)):
            value = values[joint]
            if value < lower[joint]:
                values[joint] = lower[joint]
                clamped = True
            elif value > upper[joint]:
                values[joint] = upper[joint]
                clamped = True
        out[:] = values
        return clamped


# One clamp per limits object, built on first use (a run has one or two profiles).
_CLAMPS: dict[int, JointClamp] = {}


def clamp_to_limits(target: FloatArray, limits: JointLimits, out: FloatArray) -> bool:
    """Write ``target`` clamped into the joint position limits to ``out``; True if it was clamped.

    No array allocation: ``out`` is a preallocated (6,) float64 array (it may be ``target`` itself).
    """
    clamp = _CLAMPS.get(id(limits))
    if clamp is None or clamp.limits is not limits:
        clamp = _CLAMPS[id(limits)] = JointClamp(limits)
    return clamp(target, out)


@dataclass(frozen=True, slots=True, kw_only=True)
class LimitViolation:
    """The worst excess of one quantity over its bound (``ratio`` > 1 means exceeded)."""

    quantity: str
    tick: int
    joint: int
    value: float
    bound: float

    @property
    def ratio(self) -> float:
        return abs(self.value) / self.bound if self.bound > 0 else float("inf")


@dataclass(frozen=True, slots=True, kw_only=True)
class LimitsCheck:
    """Result of ``check_limits``: the peaks seen and every quantity that left its bound."""

    peak_velocity_rad_s: FloatArray
    peak_acceleration_rad_s2: FloatArray
    violations: tuple[LimitViolation, ...]

    @property
    def ok(self) -> bool:
        return not self.violations


def check_limits(
    commands: Sequence[Sequence[float]] | FloatArray,
    limits: JointLimits,
    period_s: float,
    *,
    relative_tolerance: float = DEFAULT_RELATIVE_TOLERANCE,
    position_tolerance_rad: float = DEFAULT_POSITION_TOLERANCE_RAD,
) -> LimitsCheck:
    """Check a (ticks, 6) sequence of commanded positions, one per period, against the limits.

    Position: every sample inside the joint limits. Velocity: first differences / period.
    Acceleration: second differences / period². Returns the worst violation per quantity and joint.
    """
    q = np.asarray(commands, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != limits.position_min_rad.shape[0]:
        raise LimitsError(
            f"commands must be (ticks, {limits.position_min_rad.shape[0]}), got {q.shape}"
        )
    violations: list[LimitViolation] = []
    lower = limits.position_min_rad - position_tolerance_rad
    upper = limits.position_max_rad + position_tolerance_rad
    for joint in range(q.shape[1]):
        below = np.flatnonzero(q[:, joint] < lower[joint])
        above = np.flatnonzero(q[:, joint] > upper[joint])
        for ticks, bound in ((below, limits.position_min_rad), (above, limits.position_max_rad)):
            if ticks.size:
                worst = int(ticks[np.argmax(np.abs(q[ticks, joint] - bound[joint]))])
                violations.append(
                    LimitViolation(
                        quantity="position",
                        tick=worst,
                        joint=joint,
                        value=float(q[worst, joint]),
                        bound=float(bound[joint]),
                    )
                )
    velocity = np.diff(q, axis=0) / period_s
    acceleration = np.diff(velocity, axis=0) / period_s
    peaks: dict[str, FloatArray] = {}
    for name, series, bound in (
        ("velocity", velocity, limits.max_velocity_rad_s),
        ("acceleration", acceleration, limits.max_acceleration_rad_s2),
    ):
        magnitude = np.abs(series)
        peaks[name] = magnitude.max(axis=0) if series.shape[0] else np.zeros(q.shape[1])
        for joint in range(q.shape[1]):
            if series.shape[0] == 0:
                continue
            worst = int(np.argmax(magnitude[:, joint]))
            if magnitude[worst, joint] > bound[joint] * (1.0 + relative_tolerance):
                violations.append(
                    LimitViolation(
                        quantity=name,
                        tick=worst,
                        joint=joint,
                        value=float(series[worst, joint]),
                        bound=float(bound[joint]),
                    )
                )
    return LimitsCheck(
        peak_velocity_rad_s=peaks["velocity"],
        peak_acceleration_rad_s2=peaks["acceleration"],
        violations=tuple(violations),
    )
