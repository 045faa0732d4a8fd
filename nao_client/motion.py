"""The arms' motion: each joint moves towards its target at a constant speed (the paper's
"joint angles with speed", NAOqi's ``setAngles`` with a fixed ``fractionMaxSpeed``).

The interpolator interface of the LPC's loop (`c5g_client.interpolators.Interpolator`): a new
target is taken at once from the current position, with no stop in between; ``hold()`` stops where
the arm is (a constant-speed servo has no braking distance); targets are clamped into the joint
limits. Each period a joint moves by at most ``speed · period`` and lands exactly on its target when
it is closer than that. Nothing in ``step`` allocates.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from nao_client.errors import NaoConfigError

FloatArray = npt.NDArray[np.float64]


class ConstantSpeedInterpolator:
    """Per-joint constant-speed moves towards the target, within `lower`..`upper`."""

    __slots__ = (
        "_acceleration",
        "_delta",
        "_full_step",
        "_lower",
        "_max_step",
        "_period_s",
        "_position",
        "_target",
        "_upper",
        "_velocity",
    )

    def __init__(
        self,
        *,
        speed_rad_s: npt.ArrayLike,
        lower_rad: npt.ArrayLike,
        upper_rad: npt.ArrayLike,
        period_s: float,
    ) -> None:
        speed = np.array(speed_rad_s, dtype=np.float64)
        self._lower = np.array(lower_rad, dtype=np.float64)
        self._upper = np.array(upper_rad, dtype=np.float64)
        shape = speed.shape
        if speed.ndim != 1 or self._lower.shape != shape or self._upper.shape != shape:
            raise NaoConfigError("speeds and limits must be vectors of the same length")
        if not (np.all(np.isfinite(speed)) and np.all(speed > 0.0)):
            raise NaoConfigError(f"joint speeds must be positive and finite, got {speed}")
        if not np.all(self._lower <= self._upper):
            raise NaoConfigError("every lower limit must be at most its upper limit")
        if not period_s > 0.0:
            raise NaoConfigError(f"period must be positive, got {period_s}")
        self._period_s = period_s
        self._full_step = speed * period_s
        self._max_step = self._full_step.copy()
        self._position = np.clip(np.zeros(shape), self._lower, self._upper)
        self._target = self._position.copy()
        self._velocity = np.zeros(shape)
        self._acceleration = np.zeros(shape)
        self._delta = np.zeros(shape)

    @property
    def period_s(self) -> float:
        """The period one `step` advances."""
        return self._period_s

    @property
    def position(self) -> FloatArray:
        return self._position

    @property
    def velocity(self) -> FloatArray:
        return self._velocity

    @property
    def acceleration(self) -> FloatArray:
        return self._acceleration

    @property
    def target(self) -> FloatArray:
        return self._target

    def reset(
        self,
        position: FloatArray,
        velocity: FloatArray | None = None,
        acceleration: FloatArray | None = None,
    ) -> None:
        """Start at `position` (clamped into the limits), still; velocity and acceleration are
        not part of a constant-speed servo's state and are ignored."""
        np.clip(position, self._lower, self._upper, out=self._position)
        self._target[:] = self._position
        self._velocity[:] = 0.0

    def set_target(self, position: FloatArray) -> None:
        np.clip(position, self._lower, self._upper, out=self._target)

    def set_override(self, fraction: float) -> None:
        """The speed override (0..1): the constant speeds scaled by it; 0 stops where the arm is
        and keeps the target."""
        np.multiply(self._full_step, min(max(fraction, 0.0), 1.0), out=self._max_step)

    def hold(self) -> None:
        """Stop where the arm is."""
        self._target[:] = self._position

    def step(self) -> None:
        """One period: every joint `speed · period` closer to its target, or on it."""
        delta = self._delta
        np.subtract(self._target, self._position, out=delta)
        np.clip(delta, -self._max_step, self._max_step, out=delta)
        self._position += delta
        np.divide(delta, self._period_s, out=self._velocity)
