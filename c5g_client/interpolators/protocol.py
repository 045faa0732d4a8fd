"""The interpolator interface, the thesis's ``RobotMovementInterface`` (thesis 4.2.3.6), and the
names of the implementations (the ``--interpolator`` choice).

``reset()`` seeds the state, ``set_target()`` sets the move, ``hold()`` stops smoothly, ``step()``
advances one period, ``set_override()`` scales the limits by the speed override (0..1; 0 is a
smooth stop that keeps the target), and ``position``/``velocity``/``acceleration`` are this
period's command (read-only (6,) views, reused every period); ``target`` is the target in force,
clamped into the joint limits.
"""

from __future__ import annotations

import enum
from typing import Protocol

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


class InterpolatorName(enum.StrEnum):
    """An interpolator's name: the ``--interpolator`` choice and ``make_interpolator``'s key."""

    RUCKIG = "ruckig"
    PID = "pid"
    STOP_AND_GO = "stop-and-go"


INTERPOLATOR_NAMES: tuple[str, ...] = tuple(name.value for name in InterpolatorName)


class Interpolator(Protocol):
    """The thesis's RobotMovementInterface: what the control loop drives."""

    def reset(
        self,
        position: FloatArray,
        velocity: FloatArray | None = None,
        acceleration: FloatArray | None = None,
    ) -> None: ...
    def set_target(self, position: FloatArray) -> None: ...
    def hold(self) -> None: ...
    def step(self) -> None: ...
    def set_override(self, fraction: float) -> None: ...
    @property
    def position(self) -> FloatArray: ...
    @property
    def velocity(self) -> FloatArray: ...
    @property
    def acceleration(self) -> FloatArray: ...
    @property
    def target(self) -> FloatArray: ...
