"""From a skeleton frame to the mode and six values of one packet: retarget, then filter.

The server assigns `seq`. An invalid frame (SPEC section 3) yields None and does not enter the
filter.
"""

from __future__ import annotations

from protocol import Mode
from teleop_server.filter import DEFAULT_WINDOW, MovingAverage
from teleop_server.retarget import RetargetConfig, Retargeter
from teleop_server.skeleton import SkeletonFrame


class TargetPipeline:
    """`Retargeter` followed by the `MovingAverage` of eq. 4.13 (window `filter_window`)."""

    __slots__ = ("_filter", "_mode", "_retargeter")

    def __init__(self, config: RetargetConfig, filter_window: int = DEFAULT_WINDOW) -> None:
        self._retargeter = Retargeter(config)
        self._filter = MovingAverage(filter_window)
        self._mode = Mode.JOINTS if config.mode == "joints" else Mode.CARTESIAN

    @property
    def mode(self) -> Mode:
        """`Mode.JOINTS` for "joints" (radians), `Mode.CARTESIAN` for "ik" (mm, ZYZ degrees)."""
        return self._mode

    @property
    def config(self) -> RetargetConfig:
        return self._retargeter.config

    def reset(self) -> None:
        """A new run: forget the calibration neck, the held values and the filter's history."""
        self._retargeter.reset()
        self._filter.reset()

    def process(self, frame: SkeletonFrame) -> tuple[Mode, tuple[float, ...]] | None:
        """The packet mode and filtered values for one frame; None for an invalid frame."""
        raw = self._retargeter.step(frame)
        if raw is None:
            return None
        return self._mode, self._filter.push(raw)
