"""The names of the Comau's interpolators (the ``--interpolator`` choice) and their interface,
the runtime's `lpc.components.Interpolator` (the thesis's ``RobotMovementInterface``, defined
there once for every robot).
"""

from __future__ import annotations

import enum

from lpc.components import Interpolator

__all__ = ["INTERPOLATOR_NAMES", "Interpolator", "InterpolatorName"]


class InterpolatorName(enum.StrEnum):
    """An interpolator's name: the ``--interpolator`` choice and ``make_interpolator``'s key."""

    RUCKIG = "ruckig"
    PID = "pid"
    STOP_AND_GO = "stop-and-go"


INTERPOLATOR_NAMES: tuple[str, ...] = tuple(name.value for name in InterpolatorName)
