"""The server's filters on the six output values: the moving average of thesis eq. 4.13 (SPEC
section 4, the default), the One Euro filter (`teleop_server.filters.one_euro`, low lag) and none.

`make_filter(FilterSettings(...))` builds one by name; every filter has `push(values, t_s)` and
`reset()`. "none" is the moving average of window 1 (the identity, values still validated).
`FilterSettings` is a configuration model: the server's `--filter*` and `--one-euro-*` flags are
its fields (named in full, so that they read the same wherever it is nested), its `[filter]`
table their keys; the name is checked there, once (`FilterName`).

The moving average:

`xi_bar_k = 1/n sum_{i=0}^{n-1} xi_{i,k}`: each output value is the arithmetic mean of its last `n`
values; before `n` values have arrived, the mean of those there are (SPEC section 4). `n = 1` is the
identity. It applies to joint angles and to IK poses alike.

O(1) per value: a running sum over a ring of the last `n` value sets. Adding and removing floats
leaves rounding in the sum that would otherwise accumulate over a long run, so the sum is recomputed
exactly (`math.fsum`) from the ring each time the ring wraps (every `n` pushes: O(1) amortised).
Six values are plain Python floats: per-call numpy overhead would cost more than the arithmetic.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Sequence
from typing import Annotated, Literal, Protocol

from pydantic import BaseModel, ConfigDict, Field

from protocol import VALUE_COUNT
from teleop_cli.flags import Flag, Nested
from teleop_server.errors import RetargetError
from teleop_server.filters.one_euro import OneEuroFilter, OneEuroParameters, WristOneEuroParameters

FilterName = Literal["moving-average", "one-euro", "none"]
FILTER_NAMES: tuple[FilterName, ...] = typing.get_args(FilterName)

DEFAULT_WINDOW = 20
"""Thesis 4.2.3.2: n = 20, found experimentally as the compromise between smoothing and lag."""

DEFAULT_WIDTH = VALUE_COUNT
"""Six values per packet (SPEC section 2)."""


class MovingAverage:
    """Mean of the last `window` pushes, per value (eq. 4.13)."""

    __slots__ = ("_count", "_index", "_ring", "_sums", "_width", "_window")

    def __init__(self, window: int = DEFAULT_WINDOW, *, width: int = DEFAULT_WIDTH) -> None:
        if isinstance(window, bool) or not isinstance(window, int) or window < 1:
            raise RetargetError(f"filter window must be an integer >= 1, got {window!r}")
        if isinstance(width, bool) or not isinstance(width, int) or width < 1:
            raise RetargetError(f"filter width must be an integer >= 1, got {width!r}")
        self._window = window
        self._width = width
        zeros = (0.0,) * width
        self._ring: list[tuple[float, ...]] = [zeros] * window
        self._sums = [0.0] * width
        self._count = 0  # values in the ring, up to window
        self._index = 0  # next slot to write

    @property
    def window(self) -> int:
        return self._window

    @property
    def count(self) -> int:
        """How many values the current mean is over (min(pushes since reset, window))."""
        return self._count

    def reset(self) -> None:
        """Forget every value: the next push starts up again."""
        self._ring = [(0.0,) * self._width] * self._window
        self._sums = [0.0] * self._width
        self._count = 0
        self._index = 0

    def push(self, values: Sequence[float], t_s: float | None = None) -> tuple[float, ...]:
        """Add one set of values; return the mean of the last `window` sets (fewer at start-up).
        `t_s` (the sample's time) is not used: the mean is over samples, not time.

        Raises RetargetError for a wrong number of values or a non-finite one (it would poison the
        running sum); the filter state is unchanged then.
        """
        new = tuple(map(float, values))
        if len(new) != self._width:
            raise RetargetError(f"filter expects {self._width} values, got {len(new)}")
        if not all(map(math.isfinite, new)):
            raise RetargetError(f"filter input must be finite, got {new}")
        sums = self._sums
        index = self._index
        if self._count == self._window:
            old = self._ring[index]  # the oldest value leaves the window
            for k in range(self._width):
                sums[k] += new[k] - old[k]
        else:
            self._count += 1
            for k in range(self._width):
                sums[k] += new[k]
        self._ring[index] = new
        index += 1
        if index == self._window:
            index = 0
            # The ring holds exactly the window now: re-add it exactly, dropping the rounding.
            sums[:] = [math.fsum(column) for column in zip(*self._ring, strict=True)]
        self._index = index
        count = self._count
        return tuple([total / count for total in sums])


class ValueFilter(Protocol):
    """What the pipeline needs of a filter."""

    def reset(self) -> None: ...

    def push(self, values: Sequence[float], t_s: float) -> tuple[float, ...]: ...


class FilterSettings(BaseModel):
    """Which filter, and its parameters (the defaults are the thesis's moving average)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    kind: Annotated[FilterName, Flag(name="--filter")] = Field(
        default="moving-average",
        description="filter after retargeting: eq. 4.13's moving average (--filter-window), the "
        "One Euro filter of Casiez et al. 2012 (--one-euro-*), or none",
    )
    window: Annotated[int, Flag(name="--filter-window", metavar="N")] = Field(
        default=DEFAULT_WINDOW, ge=1, le=10_000, description="moving-average window, 1 = off"
    )
    """Moving-average length n (eq. 4.13); used by "moving-average" only."""
    one_euro: Annotated[OneEuroParameters, Nested(prefix="one-euro")] = Field(
        default_factory=OneEuroParameters
    )
    """Used by "one-euro" only."""
    one_euro_wrist: Annotated[WristOneEuroParameters, Nested(prefix="one-euro-wrist")] = Field(
        default_factory=WristOneEuroParameters
    )
    """Used by "one-euro" only, for joints 4 and 5 of the continuous wrist (`WRIST_VALUES`)."""

    def describe(self, value_unit: str | None = None, *, wrist: bool = False) -> str:
        """One line for logs and tables: the name and the parameters in use; `value_unit` (the
        unit of the filtered values: "rad", "mm") is shown with `beta`, which is per it; `wrist`:
        joints 4 and 5 take `one_euro_wrist` (shown after the others')."""
        if self.kind == "moving-average":
            return f"moving-average(n={self.window})"
        if self.kind == "one-euro":
            per = f"/{value_unit}" if value_unit else ""
            text = f"one-euro({_parameters(self.one_euro, per)}"
            if wrist:
                text += f"; joints 4-5: {_parameters(self.one_euro_wrist, per)}"
            return text + ")"
        return "none"


WRIST_VALUES = (3, 4)
"""Joints 4 and 5 of a joints-mode packet (0-based): the wrist's group of the One Euro filter."""


def _parameters(p: OneEuroParameters, per: str) -> str:
    return f"min_cutoff={p.min_cutoff_hz:g} Hz, beta={p.beta:g}{per}, d_cutoff={p.d_cutoff_hz:g} Hz"


def make_filter(
    settings: FilterSettings, *, width: int = DEFAULT_WIDTH, wrist_values: Sequence[int] = ()
) -> ValueFilter:
    """The filter `settings` names, on `width` values; with the One Euro filter the values at
    the indices `wrist_values` take `settings.one_euro_wrist` (the others `settings.one_euro`)."""
    if settings.kind == "one-euro":
        if not wrist_values:
            return OneEuroFilter(settings.one_euro, width=width)
        if not all(0 <= k < width for k in wrist_values):
            raise RetargetError(f"wrist values {tuple(wrist_values)} outside 0..{width - 1}")
        per_value = [
            settings.one_euro_wrist if k in wrist_values else settings.one_euro
            for k in range(width)
        ]
        return OneEuroFilter(settings.one_euro, width=width, per_value=per_value)
    window = settings.window if settings.kind == "moving-average" else 1
    return MovingAverage(window, width=width)
