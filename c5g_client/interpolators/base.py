"""What every interpolator shares: the preallocated command arrays and their read-only views, and
the target's validation (finite, clamped into the joint limits)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from c5g_client.errors import ConfigError
from c5g_client.limits import JointLimits

FloatArray = npt.NDArray[np.float64]
JOINT_COUNT = 6


class CommandState:
    """Preallocated command arrays and their read-only views (no allocation per period)."""

    __slots__ = ("acc", "acc_view", "pos", "pos_view", "target", "target_view", "vel", "vel_view")

    def __init__(self) -> None:
        self.pos = np.zeros(JOINT_COUNT)
        self.vel = np.zeros(JOINT_COUNT)
        self.acc = np.zeros(JOINT_COUNT)
        self.target = np.zeros(JOINT_COUNT)
        self.pos_view = _read_only(self.pos)
        self.vel_view = _read_only(self.vel)
        self.acc_view = _read_only(self.acc)
        self.target_view = _read_only(self.target)


def _read_only(array: FloatArray) -> FloatArray:
    view = array.view()
    view.flags.writeable = False
    return view


def _finite6(values: FloatArray) -> bool:
    return all(math.isfinite(values[j]) for j in range(JOINT_COUNT))


class InterpolatorBase:
    """Shared state handling; subclasses implement the motion."""

    def __init__(self, limits: JointLimits, period_s: float) -> None:
        if not period_s > 0.0:
            raise ConfigError(f"period_s must be positive, got {period_s}")
        self._limits = limits
        self._period_s = period_s
        self._lower = [float(x) for x in limits.position_min_rad]
        self._upper = [float(x) for x in limits.position_max_rad]
        self._s = CommandState()
        self._target_list: list[float] = [0.0] * JOINT_COUNT

    @property
    def period_s(self) -> float:
        """The period one `step` advances."""
        return self._period_s

    @property
    def position(self) -> FloatArray:
        return self._s.pos_view

    @property
    def velocity(self) -> FloatArray:
        return self._s.vel_view

    @property
    def acceleration(self) -> FloatArray:
        return self._s.acc_view

    @property
    def target(self) -> FloatArray:
        """The target in force, clamped into the joint limits."""
        return self._s.target_view

    def _take_target(self, position: FloatArray) -> list[float] | None:
        """``position`` clamped into the joint limits, as floats; None when not finite (never
        used: the link rejects such packets first)."""
        raw = position.tolist() if isinstance(position, np.ndarray) else position
        values: list[float] = [float(x) for x in raw]
        isfinite = math.isfinite
        if not all(isfinite(v) for v in values):
            return None
        lower, upper = self._lower, self._upper
        for j in range(JOINT_COUNT):
            v = values[j]
            if v < lower[j]:
                values[j] = lower[j]
            elif v > upper[j]:
                values[j] = upper[j]
        return values

    def _set_target_values(self, values: list[float]) -> None:
        self._target_list = values
        self._s.target[:] = values

    def _seed(
        self, position: FloatArray, velocity: FloatArray | None, acceleration: FloatArray | None
    ) -> None:
        s = self._s
        s.pos[:] = position
        s.vel[:] = 0.0 if velocity is None else velocity
        s.acc[:] = 0.0 if acceleration is None else acceleration
        if not (_finite6(s.pos) and _finite6(s.vel) and _finite6(s.acc)):
            raise ConfigError("reset() needs finite position, velocity and acceleration")
        np.clip(s.pos, self._limits.position_min_rad, self._limits.position_max_rad, out=s.target)
        self._target_list = [float(x) for x in s.target.tolist()]
