"""The One Euro filter: a low-lag adaptive low-pass for noisy human tracking.

G. Casiez, N. Roussel, D. Vogel, "1€ Filter: A Simple Speed-based Low-pass Filter for Noisy Input
in Interactive Systems", CHI 2012, pp. 2527-2530 (doi:10.1145/2207676.2208639).

Per value, at each sample `x_i` taken `T_e` seconds after the previous one:

    alpha(f_c)  = 1 / (1 + tau / T_e),  tau = 1 / (2 pi f_c)     (exponential smoothing factor)
    dx_i        = (x_i - x_hat_{i-1}) / T_e                       (the raw speed)
    dx_hat_i    = dx_hat_{i-1} + alpha(d_cutoff) (dx_i - dx_hat_{i-1})
    f_c         = min_cutoff + beta |dx_hat_i|                    (the adaptive cutoff)
    x_hat_i     = x_hat_{i-1} + alpha(f_c) (x_i - x_hat_{i-1})

The first sample passes through (`x_hat_0 = x_0`, `dx_hat_0 = 0`). Slow motion gets the low
`min_cutoff` (jitter removed), fast motion a cutoff raised by `beta` times its speed (lag
removed). Units: cutoffs in Hz, `beta` in 1/(unit of the value) (for joint angles, 1/rad), times
in seconds: the parameters are independent of the frame rate. A sample whose time does not
advance (T_e <= 0, a duplicated frame time) is taken with the nominal period `1 / rate_hz`.

Generic over the number of values; plain Python floats (six values cost less than numpy's call
overhead).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from protocol import VALUE_COUNT
from teleop_cli.flags import Flag
from teleop_server.errors import RetargetError

DEFAULT_MIN_CUTOFF_HZ = 1.0
"""Cutoff of a still value (Hz): Casiez et al.'s starting point, kept by the interpolator study
(README) on 10 mm of sensor noise."""
DEFAULT_BETA = 3.0
"""Speed coefficient (Hz of cutoff per rad/s of a joint; per m/s of the hand in ik mode, see
`teleop_server.comau.pipeline`): chosen from the interpolator study (README): a joint moving at
1 rad/s gets a 4 Hz cutoff (40 ms of lag)."""
DEFAULT_D_CUTOFF_HZ = 1.0
"""Cutoff of the speed estimate; the paper keeps it at 1 Hz."""
DEFAULT_RATE_HZ = 30.0
"""Nominal sample rate, used only when two samples carry the same time."""


class OneEuroParameters(BaseModel):
    """The filter's three parameters (Casiez et al. 2012): the `--one-euro-*` flags of
    `teleop-server` and its `[filter.one_euro]` table. The bounds refuse what no tracker needs
    (a typo), not what the filter could take."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    min_cutoff_hz: Annotated[float, Flag(name="--one-euro-min-cutoff", metavar="HZ")] = Field(
        default=DEFAULT_MIN_CUTOFF_HZ,
        gt=0.0,
        le=1e6,
        description="One Euro: cutoff of a still value",
    )
    beta: Annotated[float, Flag(name="--one-euro-beta", metavar="PER_RAD")] = Field(
        default=DEFAULT_BETA,
        ge=0.0,
        le=1e6,
        description="One Euro: cutoff increase per unit of speed",
    )
    d_cutoff_hz: Annotated[float, Flag(name="--one-euro-d-cutoff", metavar="HZ")] = Field(
        default=DEFAULT_D_CUTOFF_HZ,
        gt=0.0,
        le=1e6,
        description="One Euro: cutoff of the speed estimate",
    )


WRIST_MIN_CUTOFF_HZ = 3.0
"""Cutoff of a still wrist joint (joints 4 and 5 of the continuous wrist). The wrist error of
SPEC 4 (the values sent against the operator's hand, p99 at most 3°) is mostly the filter's
lag on a joint 4 that turns fast at small bends: at the arm's 1 Hz it is 4.1° (synthetic
operator) and 4.8° (bundled mocap); at 3 Hz with `WRIST_BETA` 1.7° and 2.2°
(docs/wrist.md: the sweep)."""
WRIST_BETA = 10.0
"""Speed coefficient of joints 4 and 5 (Hz per rad/s): a wrist turning at 1 rad/s gets a 13 Hz
cutoff (12 ms of lag)."""


class WristOneEuroParameters(OneEuroParameters):
    """The One Euro parameters of joints 4 and 5 with the continuous wrist (SPEC 4): the
    `--one-euro-wrist-*` flags and the `[filter.one_euro_wrist]` table. Joints 1-3 and 6 keep
    `OneEuroParameters`; the wrist has its own because its error is measured against the hand
    (SPEC 4's wrist error) and its joints move several times faster than the arm's."""

    min_cutoff_hz: Annotated[float, Flag(name="--one-euro-wrist-min-cutoff", metavar="HZ")] = Field(
        default=WRIST_MIN_CUTOFF_HZ,
        gt=0.0,
        le=1e6,
        description="One Euro, joints 4-5 of the continuous wrist: cutoff of a still value",
    )
    beta: Annotated[float, Flag(name="--one-euro-wrist-beta", metavar="PER_RAD")] = Field(
        default=WRIST_BETA,
        ge=0.0,
        le=1e6,
        description="One Euro, joints 4-5 of the continuous wrist: cutoff increase per rad/s",
    )
    d_cutoff_hz: Annotated[float, Flag(name="--one-euro-wrist-d-cutoff", metavar="HZ")] = Field(
        default=DEFAULT_D_CUTOFF_HZ,
        gt=0.0,
        le=1e6,
        description="One Euro, joints 4-5 of the continuous wrist: cutoff of the speed estimate",
    )


def smoothing_factor(cutoff_hz: float, period_s: float) -> float:
    """alpha = 1 / (1 + tau / T_e), tau = 1 / (2 pi f_c) (Casiez et al., eq. 2 and 3)."""
    return 1.0 / (1.0 + 1.0 / (2.0 * math.pi * cutoff_hz * period_s))


class OneEuroFilter:
    """The One Euro filter on `width` values; `push(values, t_s)` gives the filtered ones.

    Every value takes `parameters`, unless `per_value` gives each its own (a joint group with
    parameters of its own: the wrist's)."""

    __slots__ = ("_beta", "_d_cutoff", "_dx", "_min_cutoff", "_nominal_s", "_t_s", "_width",
                 "_x", "parameters", "per_value")  # fmt: skip

    def __init__(
        self,
        parameters: OneEuroParameters | None = None,
        *,
        width: int = VALUE_COUNT,
        rate_hz: float = DEFAULT_RATE_HZ,
        per_value: Sequence[OneEuroParameters] | None = None,
    ) -> None:
        if isinstance(width, bool) or not isinstance(width, int) or width < 1:
            raise RetargetError(f"filter width must be an integer >= 1, got {width!r}")
        if not (math.isfinite(rate_hz) and rate_hz > 0.0):
            raise RetargetError(f"rate must be positive, got {rate_hz!r}")
        self.parameters = parameters or OneEuroParameters()
        """The parameters of every value that `per_value` does not set otherwise."""
        values = tuple(per_value) if per_value is not None else (self.parameters,) * width
        if len(values) != width:
            raise RetargetError(f"per_value needs {width} parameter sets, got {len(values)}")
        self.per_value = values
        """Each value's parameters."""
        self._min_cutoff = [p.min_cutoff_hz for p in values]
        self._beta = [p.beta for p in values]
        self._d_cutoff = [p.d_cutoff_hz for p in values]
        self._width = width
        self._nominal_s = 1.0 / rate_hz
        self._x: list[float] = []
        self._dx = [0.0] * width
        self._t_s = 0.0

    def reset(self) -> None:
        """Forget the state: the next sample passes through."""
        self._x = []
        self._dx = [0.0] * self._width

    def push(self, values: Sequence[float], t_s: float) -> tuple[float, ...]:
        """Filter one sample taken at `t_s` (seconds, any origin); RetargetError for a wrong count
        or a non-finite value (the state is unchanged then)."""
        new = [float(v) for v in values]
        if len(new) != self._width:
            raise RetargetError(f"filter expects {self._width} values, got {len(new)}")
        if not (all(map(math.isfinite, new)) and math.isfinite(t_s)):
            raise RetargetError(f"filter input must be finite, got {new} at {t_s}")
        x = self._x
        if not x:
            self._x = new
            self._t_s = t_s
            return tuple(new)
        period_s = t_s - self._t_s
        if not period_s > 0.0:
            period_s = self._nominal_s
        self._t_s = t_s
        two_pi_t = 2.0 * math.pi * period_s
        dx = self._dx
        min_cutoff, beta, d_cutoff = self._min_cutoff, self._beta, self._d_cutoff
        for k in range(self._width):
            speed = (new[k] - x[k]) / period_s
            alpha_d = 1.0 / (1.0 + 1.0 / (d_cutoff[k] * two_pi_t))
            dx[k] += alpha_d * (speed - dx[k])
            cutoff = min_cutoff[k] + beta[k] * abs(dx[k])
            x[k] += (new[k] - x[k]) / (1.0 + 1.0 / (cutoff * two_pi_t))
        return tuple(x)
