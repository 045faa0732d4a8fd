"""What every interpolator shares: the preallocated command arrays and their read-only views, and
the target's validation (finite, clamped into the joint limits).

The tick writes the command arrays with ``struct.pack_into`` from the Python floats it has, not by
numpy slice assignment from a list: numpy first discovers the list's dtype and shape, about 3,400
instructions a write against about 500 (``docs/tick.md``).
"""

from __future__ import annotations

import math
import operator
import struct
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from c5g_client.errors import ConfigError
from c5g_client.limits import JointLimits

FloatArray = npt.NDArray[np.float64]
JOINT_COUNT = 6


PACK_JOINTS: Callable[..., None] = struct.Struct(f"{JOINT_COUNT}d").pack_into
"""``PACK_JOINTS(array, 0, *six_floats)``: one joint vector into a float64 array."""
PACK_STATE: Callable[..., None] = struct.Struct(f"{3 * JOINT_COUNT}d").pack_into
"""``PACK_STATE(CommandState.state, 0, *pos, *vel, *acc)``: the command's state in one write."""


_LE = operator.le


def clamped(values: list[float], lower: list[float], upper: list[float]) -> list[float]:
    """`values` clamped into ``[lower, upper]`` joint by joint; the same list when every value is
    inside (the usual case, told by two passes in C rather than a Python loop)."""
    if all(map(_LE, lower, values)) and all(map(_LE, values, upper)):
        return values
    return [
        lo if v < lo else hi if v > hi else v
        for v, lo, hi in zip(values, lower, upper, strict=True)
    ]


class CommandState:
    """Preallocated command arrays and their read-only views (no allocation per period).

    ``pos``, ``vel`` and ``acc`` are the rows of one (3, 6) array, ``state``, so that a step
    writes all three at once (`PACK_STATE`)."""

    __slots__ = (
        "acc",
        "acc_view",
        "pos",
        "pos_view",
        "state",
        "target",
        "target_view",
        "vel",
        "vel_view",
    )

    def __init__(self) -> None:
        self.state = np.zeros((3, JOINT_COUNT))
        self.pos = self.state[0]
        self.vel = self.state[1]
        self.acc = self.state[2]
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

    def _take_target(self, position: FloatArray | Sequence[float]) -> list[float] | None:
        """``position`` clamped into the joint limits, as floats; None when not finite (never
        used: the link rejects such packets first)."""
        values: list[float] = (
            position.tolist() if isinstance(position, np.ndarray) else list(map(float, position))
        )
        if not all(map(math.isfinite, values)):
            return None
        return clamped(values, self._lower, self._upper)

    def _set_target_values(self, values: list[float]) -> None:
        self._target_list = values
        PACK_JOINTS(self._s.target, 0, *values)

    def reset(
        self,
        position: FloatArray,
        velocity: FloatArray | None = None,
        acceleration: FloatArray | None = None,
    ) -> None:
        """Seed the command from a (measured) state, at rest when velocity and acceleration are
        not given, the target where it stands (clamped); then the subclass's `_on_reset`."""
        self._seed(position, velocity, acceleration)
        self._on_reset()

    def _on_reset(self) -> None:
        """What the motion resets once the state is seeded (nothing here)."""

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
