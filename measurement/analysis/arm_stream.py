"""A source through the server's pipeline, with the operator's reach and hand of every frame: the
values the server would send and what the arm error (`measurement.analysis.arm_error`) measures them
against.

`arm_stream` runs a source's frames through `TargetPipeline` (joints mode; the arm, mirror, wrist,
bands and filter named) and keeps, per frame that yields values, its time, the values and the
operator's `v` and `h` (`teleop_server.comau.retarget.OperatorArm`, robot-aligned; NaN rows
where the frame has no hand). `stream_figures` gives their `ArmFigures`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from measurement.analysis.arm_error import ArmFigures, arm_figures
from measurement.errors import MeasurementError

__all__ = ["ArmStream", "arm_stream", "stream_figures"]

FloatArray = npt.NDArray[np.float64]
NAN3 = (math.nan, math.nan, math.nan)


@dataclass(frozen=True, slots=True, kw_only=True)
class ArmStream:
    """The values a source yields through the pipeline, one row per frame that yields them, the
    operator's `v` and `h` of the same frames, the frame times, and the wrist's forced branch
    changes."""

    name: str
    t_s: FloatArray
    values: FloatArray
    reach: FloatArray
    hand: FloatArray
    mirror: bool
    forced: int
    """The continuous wrist's branch changes forced by joint 4's limit (0 with the thesis's)."""


def arm_stream(
    spec: str,
    *,
    wrist: str = "continuous",
    band_deg: float = 10.0,
    filter_kind: str = "none",
    duration_s: float | None = None,
    noise_mm: float = 0.0,
    seed: int = 0,
    arm: Literal["left", "right"] = "left",
    mirror: bool = False,
) -> ArmStream:
    """Every frame of a source through `TargetPipeline` (joints mode, the wrist and filter named,
    the synthetic operator's `seed`), with the operator's reach and hand of each."""
    from teleop_server.assembly import comau_pipeline, open_frames, synthetic_noise_mm
    from teleop_server.comau.retarget import OperatorArm
    from teleop_server.comau.wrist import WristSettings
    from teleop_server.config import ServerConfig
    from teleop_server.errors import TeleopServerError
    from teleop_server.filters.value_filter import FilterSettings

    config = ServerConfig(
        source=spec,
        mode="joints",
        arm=arm,
        mirror=mirror,
        wrist=WristSettings(kind=wrist, singular_deg=band_deg),  # type: ignore[arg-type]
        duration_s=duration_s,
        noise_mm=synthetic_noise_mm(spec, noise_mm),
        seed=seed,
    )
    operator = OperatorArm(arm, config.hand_length_m)
    try:
        source = open_frames(config)
        pipeline = comau_pipeline(config, filter=FilterSettings(kind=filter_kind))  # type: ignore[arg-type]
        times: list[float] = []
        rows: list[tuple[float, ...]] = []
        reaches: list[tuple[float, float, float]] = []
        hands: list[tuple[float, float, float]] = []
        for frame in source.frames():
            result = pipeline.process(frame)
            if result is None:
                continue
            times.append(frame.t_s)
            rows.append(result[1])
            reaches.append(operator.reach(frame) or NAN3)
            hands.append(operator.hand(frame) or NAN3)
    except TeleopServerError as exc:
        raise MeasurementError(f"cannot read the source {spec}: {exc}") from exc
    if not rows:
        raise MeasurementError(f"{spec}: no valid frames")
    model = pipeline.retargeter.continuous_wrist
    return ArmStream(
        name=source.name,
        t_s=np.asarray(times),
        values=np.asarray(rows).reshape(-1, 6),
        reach=np.asarray(reaches).reshape(-1, 3),
        hand=np.asarray(hands).reshape(-1, 3),
        mirror=mirror,
        forced=0 if model is None else model.forced,
    )


def stream_figures(stream: ArmStream, band_deg: float = 10.0) -> ArmFigures:
    """The figures of an `arm_stream`, its duration from its frame times (one frame period
    beyond the last)."""
    t = stream.t_s
    period = float(np.median(np.diff(t))) if t.shape[0] > 1 else 0.0
    duration = float(t[-1] - t[0]) + period
    return arm_figures(
        stream.values,
        stream.reach,
        stream.hand,
        duration_s=duration,
        band_deg=band_deg,
        mirror=stream.mirror,
    )
