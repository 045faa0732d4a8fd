"""How true the wrist is: jumps and the wrist error (SPEC section 4), on a stream of wrist values.

- **Wrist jump**: a frame where joint 4 or 5 changes by more than `JUMP_DEG` (45°) from the
  previous frame while the operator's bend `ψ'` is more than twice the singular band (a change
  near the straight wrist is a branch change where it costs least, not a jump).
- **Wrist error**: the angle between `w(q4, q5)` of the values and the operator's hand `u` in the
  forearm frame, on the frames where `ψ'` is outside the singular band.

Both take joint values (radians, one row per frame or tick) and the operator's `u` of the same
rows (NaN where the frame had none: those rows count for neither). `wrist_figures` runs a source
through the server's pipeline and gives both for the values it would send.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from measurement.errors import InputError, MeasurementError

__all__ = [
    "JUMP_DEG",
    "WristFigures",
    "bend_deg",
    "wrist_error_deg",
    "wrist_figures",
    "wrist_jumps",
]

FloatArray = npt.NDArray[np.float64]

JUMP_DEG = 45.0
"""A change of joint 4 or 5 beyond this in one frame (33 ms at 30 Hz: 1350°/s, three times joint
4's top speed) is a jump no robot follows."""


def _rows(values: npt.ArrayLike, u: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    q = np.asarray(values, dtype=np.float64)
    hand = np.asarray(u, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] < 5 or hand.shape != (q.shape[0], 3):
        raise InputError(f"values (n, >=5) and u (n, 3) expected, got {q.shape} and {hand.shape}")
    return q, hand


def bend_deg(u: npt.ArrayLike) -> FloatArray:
    """`ψ'` per row, degrees (NaN where `u` is NaN)."""
    hand = np.asarray(u, dtype=np.float64).reshape(-1, 3)
    bend: FloatArray = np.degrees(np.arctan2(np.hypot(hand[:, 0], hand[:, 1]), hand[:, 2]))
    return bend


def wrist_error_deg(values: npt.ArrayLike, u: npt.ArrayLike, band_deg: float) -> FloatArray:
    """The wrist error of every row outside the band (rows with a `u` and `ψ' >= band`), deg."""
    q, hand = _rows(values, u)
    q4, q5 = q[:, 3], q[:, 4]
    w = np.stack((np.sin(q5) * np.cos(q4), np.sin(q5) * np.sin(q4), np.cos(q5)), axis=1)
    cross = np.linalg.norm(np.cross(w, hand), axis=1)
    angle = np.degrees(np.arctan2(cross, np.sum(w * hand, axis=1)))
    outside = bend_deg(hand) >= band_deg  # NaN compares false: no u, not counted
    result: FloatArray = angle[outside]
    return result


def wrist_jumps(values: npt.ArrayLike, u: npt.ArrayLike, band_deg: float) -> int:
    """Rows (after the first) where joint 4 or 5 changed by more than `JUMP_DEG` from the row
    before while `ψ'` of the row is more than twice the band."""
    q, hand = _rows(values, u)
    if q.shape[0] < 2:
        return 0
    step = np.degrees(np.abs(np.diff(q[:, 3:5], axis=0))).max(axis=1)
    far = bend_deg(hand[1:]) > 2.0 * band_deg
    return int(np.count_nonzero((step > JUMP_DEG) & far))


def _p(values: FloatArray, q: float) -> float | None:
    return float(np.percentile(values, q)) if values.size else None


@dataclass(frozen=True, slots=True, kw_only=True)
class WristFigures:
    """A stream's wrist figures: jumps (count and per minute of the stream) and the wrist error
    outside the band (degrees; None when no frame is outside it)."""

    frames: int
    duration_s: float
    band_deg: float
    jumps: int
    error_frames: int
    error_p50_deg: float | None
    error_p99_deg: float | None
    error_max_deg: float | None

    @property
    def jumps_per_min(self) -> float:
        return 60.0 * self.jumps / self.duration_s if self.duration_s > 0.0 else 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "frames": self.frames,
            "duration_s": self.duration_s,
            "band_deg": self.band_deg,
            "jumps": self.jumps,
            "jumps_per_min": self.jumps_per_min,
            "error_frames": self.error_frames,
            "error_deg": {
                "p50": self.error_p50_deg,
                "p99": self.error_p99_deg,
                "max": self.error_max_deg,
            },
        }


def figures_of(
    values: npt.ArrayLike, u: npt.ArrayLike, *, duration_s: float, band_deg: float
) -> WristFigures:
    """`WristFigures` of values and the operator's `u`, row by row."""
    q, hand = _rows(values, u)
    error = wrist_error_deg(q, hand, band_deg)
    return WristFigures(
        frames=int(q.shape[0]),
        duration_s=duration_s,
        band_deg=band_deg,
        jumps=wrist_jumps(q, hand, band_deg),
        error_frames=int(error.size),
        error_p50_deg=_p(error, 50.0),
        error_p99_deg=_p(error, 99.0),
        error_max_deg=float(error.max()) if error.size else None,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class WristStream:
    """A source through the server's pipeline: the values it would send, the operator's `u` per
    frame (NaN rows without one), the frame times, and the wrist's forced branch changes."""

    name: str
    t_s: FloatArray
    values: FloatArray
    u: FloatArray
    forced: int
    """The continuous wrist's branch changes forced by joint 4's limit (0 with the thesis's)."""


def wrist_stream(
    spec: str,
    *,
    wrist: str = "continuous",
    band_deg: float = 10.0,
    filter_kind: str = "none",
    duration_s: float | None = None,
    noise_mm: float = 0.0,
    seed: int = 0,
) -> WristStream:
    """Every frame of a source through `TargetPipeline` (joints mode, the left arm, the wrist and
    filter named, the synthetic operator's `seed`), with the retargeter's `u` of each frame."""
    from teleop_server.errors import TeleopServerError
    from teleop_server.filter import FilterSettings
    from teleop_server.pipeline import TargetPipeline
    from teleop_server.retarget import RetargetConfig
    from teleop_server.sources import open_source

    try:
        source = open_source(spec, duration_s=duration_s, noise_mm=noise_mm, seed=seed)
        pipeline = TargetPipeline(
            RetargetConfig(mode="joints", wrist=wrist, wrist_singular_deg=band_deg),  # type: ignore[arg-type]
            filter=FilterSettings(kind=filter_kind),  # type: ignore[arg-type]
        )
        times: list[float] = []
        rows: list[tuple[float, ...]] = []
        hands: list[tuple[float, float, float]] = []
        nan = (math.nan, math.nan, math.nan)
        for frame in source.frames():
            result = pipeline.process(frame)
            if result is None:
                continue
            times.append(frame.t_s)
            rows.append(result[1])
            hands.append(pipeline.retargeter.forearm_u or nan)
    except TeleopServerError as exc:
        raise MeasurementError(f"cannot read the source {spec}: {exc}") from exc
    if not rows:
        raise MeasurementError(f"{spec}: no valid frames")
    model = pipeline.retargeter.continuous_wrist
    return WristStream(
        name=source.name,
        t_s=np.asarray(times),
        values=np.asarray(rows).reshape(-1, 6),
        u=np.asarray(hands).reshape(-1, 3),
        forced=0 if model is None else model.forced,
    )


def wrist_figures(stream: WristStream, band_deg: float = 10.0) -> WristFigures:
    """The figures of a `wrist_stream`, its duration from its frame times (one frame period
    beyond the last)."""
    t = stream.t_s
    period = float(np.median(np.diff(t))) if t.shape[0] > 1 else 0.0
    duration = float(t[-1] - t[0]) + period
    return figures_of(stream.values, stream.u, duration_s=duration, band_deg=band_deg)
