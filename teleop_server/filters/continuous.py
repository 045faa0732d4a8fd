"""Continuous angles: each value unwrapped along time, as `numpy.unwrap` does (SPEC section 4).

`atan2` jumps from +pi to -pi when the hand passes behind the neck; a filter that averages across
that jump sweeps the robot through the opposite side of its workspace. So in joints mode each of
the values is unwrapped before the filter: the first value of a run is kept, each later one gets
the multiple of 2 pi that brings it within pi of the previous (unwrapped) value. The client's
limits clamp an unwrapped value that leaves a joint's range.

The arithmetic is `numpy.unwrap`'s (period 2 pi, discontinuity pi), one sample at a time: the
difference to the previous *raw* value, brought into [-pi, pi) (a difference of exactly +pi stays
+pi), and the corrections summed in order, so the output equals `numpy.unwrap` of the whole
series bit for bit. Generic over the number of values (the Comau's 6 joints, or any other arm's
angles); plain Python floats, no allocation beyond the returned tuple.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from protocol import VALUE_COUNT
from teleop_server.errors import RetargetError

TWO_PI = 2.0 * math.pi


class ContinuousAngles:
    """Unwraps each of `width` values along time (`numpy.unwrap` semantics, one sample a call)."""

    __slots__ = ("_correction", "_previous", "_started", "_width")

    def __init__(self, width: int = VALUE_COUNT) -> None:
        if isinstance(width, bool) or not isinstance(width, int) or width < 1:
            raise RetargetError(f"width must be an integer >= 1, got {width!r}")
        self._width = width
        self._previous = [0.0] * width
        self._correction = [0.0] * width
        self._started = False

    @property
    def width(self) -> int:
        return self._width

    def reset(self) -> None:
        """A new run: the next value is kept as it is."""
        self._previous = [0.0] * self._width
        self._correction = [0.0] * self._width
        self._started = False

    def push(self, values: Sequence[float]) -> tuple[float, ...]:
        """The unwrapped values of one sample (RetargetError for a wrong count or a non-finite
        value; the state is unchanged then)."""
        raw = [float(v) for v in values]
        if len(raw) != self._width:
            raise RetargetError(f"expected {self._width} values, got {len(raw)}")
        if not all(map(math.isfinite, raw)):
            raise RetargetError(f"angles must be finite, got {raw}")
        previous, correction = self._previous, self._correction
        if self._started:
            pi = math.pi
            for k in range(self._width):
                step = raw[k] - previous[k]
                if abs(step) >= pi:
                    wrapped = (step + pi) % TWO_PI - pi
                    if wrapped == -pi and step > 0.0:
                        wrapped = pi
                    correction[k] += wrapped - step
        self._started = True
        self._previous = raw
        return tuple([raw[k] + correction[k] for k in range(self._width)])
