"""The target stream of the interpolator study: what the server would send, and what the
client's loop would apply at each tick.

`build_target_stream` runs every frame of a source through the server's `TargetPipeline`
(joints mode, the filter chosen) at its recorded time, and through a second pipeline without a
filter (window 1, continuous angles): the operator's own joints, the reference of the
operator-to-robot lag. `tick_targets` applies, at each tick of the client's period, the newest
target that has arrived by then (older ones in the same tick are superseded), clamped by the
client's limits policy (`c5g_client.limits.clamp_to_limits`), and holds the operator's joints of
the same frame (clamped alike: the robot cannot follow beyond its limits).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from c5g_client.limits import JointLimits, clamp_to_limits
from measurement.errors import InputError, StudyError
from teleop_server.filters.value_filter import FilterSettings

__all__ = ["SYNTHETIC_DEFAULT_S", "StudyError", "TargetStream", "TickTargets",
           "build_target_stream", "tick_targets"]  # fmt: skip

FloatArray = npt.NDArray[np.float64]
SYNTHETIC_DEFAULT_S = 30.0
"""One cycle of the synthetic operator's motions (it would run forever otherwise)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class TargetStream:
    """The targets the server would send: arrival time (s, from the first) and joint values."""

    name: str
    arrival_s: FloatArray
    values: FloatArray
    operator: FloatArray | None = None
    """The unfiltered, continuous joints of the same frames (None: the values themselves)."""
    reach: FloatArray | None = None
    """The operator's reach `v` per frame (robot-aligned; NaN rows: none)."""
    hand: FloatArray | None = None
    """The operator's hand `h` per frame (robot-aligned; NaN rows: none)."""
    mirror: bool = False
    """The values are the operator's mirror image (the arm error reflects `v` and `h`)."""

    def __post_init__(self) -> None:
        n = self.arrival_s.shape[0]
        if self.values.shape != (n, 6):
            raise InputError(f"values must be ({n}, 6), got {self.values.shape}")
        if self.operator is not None and self.operator.shape != (n, 6):
            raise InputError(f"operator must be ({n}, 6), got {self.operator.shape}")
        for name, rows in (("reach", self.reach), ("hand", self.hand)):
            if rows is not None and rows.shape != (n, 3):
                raise InputError(f"{name} must be ({n}, 3), got {rows.shape}")
        if n and np.any(np.diff(self.arrival_s) < 0):
            raise InputError("arrival times must not decrease")


@dataclass(frozen=True, slots=True, kw_only=True)
class TickTargets:
    """The target in force at each tick and the ticks at which a new one is applied."""

    target: FloatArray
    operator: FloatArray
    """The operator's joints of the newest frame by each tick, clamped to the joint limits."""
    reach: FloatArray
    """The operator's `v` of the newest frame by each tick (NaN rows: none)."""
    hand: FloatArray
    """The operator's `h` of the newest frame by each tick (NaN rows: none)."""
    new: npt.NDArray[np.bool_]
    last_arrival_tick: int
    superseded: int
    clamped: int


def build_target_stream(
    spec: str,
    *,
    duration_s: float | None,
    filter: FilterSettings | None = None,
    noise_mm: float = 0.0,
    wrist: str = "continuous",
    wrist_singular_deg: float = 10.0,
    mirror: bool = False,
) -> TargetStream:
    """The source's frames through the server's pipeline (joints mode, left arm, `filter`: the
    thesis's moving average by default, `wrist` the server's) and without a filter (the
    operator's joints and hand). `noise_mm` is the synthetic operator's sensor noise."""
    from teleop_server.assembly import comau_pipeline, open_frames, synthetic_noise_mm
    from teleop_server.comau.retarget import OperatorArm
    from teleop_server.comau.wrist import WristSettings
    from teleop_server.config import ServerConfig
    from teleop_server.errors import TeleopServerError
    from teleop_server.sources import SYNTHETIC_SPEC

    if spec == SYNTHETIC_SPEC and duration_s is None:
        duration_s = SYNTHETIC_DEFAULT_S
    try:
        config = ServerConfig(
            source=spec,
            mode="joints",
            mirror=mirror,
            wrist=WristSettings(kind=wrist, singular_deg=wrist_singular_deg),  # type: ignore[arg-type]
            duration_s=duration_s,
            noise_mm=synthetic_noise_mm(spec, noise_mm),
        )
        source = open_frames(config)
        arm = OperatorArm(config.arm, config.hand_length_m)
        pipeline = comau_pipeline(config, filter=filter or FilterSettings())
        raw = comau_pipeline(config, filter=FilterSettings(kind="none"))
        times: list[float] = []
        values: list[tuple[float, ...]] = []
        operator: list[tuple[float, ...]] = []
        reaches: list[tuple[float, float, float]] = []
        hands: list[tuple[float, float, float]] = []
        nan = (math.nan, math.nan, math.nan)
        for frame in source.frames():
            result = pipeline.process(frame)
            unfiltered = raw.process(frame)
            if result is not None and unfiltered is not None:
                times.append(frame.t_s)
                values.append(result[1])
                operator.append(unfiltered[1])
                reaches.append(arm.reach(frame) or nan)
                hands.append(arm.hand(frame) or nan)
    except TeleopServerError as exc:
        raise StudyError(str(exc)) from exc
    if not times:
        raise StudyError(f"{spec}: no targets (no valid frames)")
    arrival = np.asarray(times, dtype=np.float64) - times[0]
    return TargetStream(
        name=source.name,
        arrival_s=arrival,
        values=np.asarray(values),
        operator=np.asarray(operator),
        reach=np.asarray(reaches).reshape(-1, 3),
        hand=np.asarray(hands).reshape(-1, 3),
        mirror=mirror,
    )


def tick_targets(
    stream: TargetStream, limits: JointLimits, period_s: float, *, extra_ticks: int
) -> TickTargets:
    """Per tick: the newest arrived target (arrival at or before the tick), clamped to the joint
    limits as the client does; runs `extra_ticks` past the last arrival."""
    # The first tick at or after the arrival (a nanosecond of slack against t/period round-off).
    arrival_tick = np.ceil(stream.arrival_s / period_s - 1e-6).astype(np.int64)
    last = int(arrival_tick[-1])
    ticks = np.arange(last + extra_ticks + 1)
    newest = np.searchsorted(arrival_tick, ticks, side="right") - 1
    applied = np.unique(newest[newest >= 0])
    clamped_values = stream.values.copy()
    clamped = 0
    for i in applied:
        clamped += clamp_to_limits(clamped_values[i], limits, clamped_values[i])
    target = clamped_values[np.maximum(newest, 0)]
    raw = stream.values if stream.operator is None else stream.operator
    operator = np.clip(raw, limits.position_min_rad, limits.position_max_rad)
    operator = operator[np.maximum(newest, 0)]
    none = np.full((len(raw), 3), np.nan)
    reach = none if stream.reach is None else stream.reach
    hand = none if stream.hand is None else stream.hand
    new = np.zeros(ticks.shape, dtype=np.bool_)
    new[1:] = newest[1:] != newest[:-1]
    new[0] = newest[0] >= 0
    return TickTargets(
        target=target,
        operator=operator,
        reach=reach[np.maximum(newest, 0)],
        hand=hand[np.maximum(newest, 0)],
        new=new,
        last_arrival_tick=last,
        superseded=len(stream.arrival_s) - int(applied.shape[0]),
        clamped=int(clamped),
    )
