"""How well one joint signal follows another: tracking error and lag, on (samples, joints) arrays.

Used by the demo (command vs target, measured vs command) and the interpolator study (command vs
target). Errors are reported in degrees; signals are in radians, one row per tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from measurement.errors import InputError

__all__ = ["TrackingError", "best_lag_ticks", "tracking_error"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class TrackingError:
    """Per-joint RMS and maximum absolute error, degrees."""

    rms_deg: tuple[float, ...]
    max_deg: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.rms_deg) != len(self.max_deg):
            raise InputError("rms_deg and max_deg need one value per joint each")

    @property
    def worst_rms_deg(self) -> float:
        return max(self.rms_deg, default=0.0)

    @property
    def worst_max_deg(self) -> float:
        return max(self.max_deg, default=0.0)

    def as_dict(self) -> dict[str, Any]:
        return {"rms_deg": list(self.rms_deg), "max_deg": list(self.max_deg)}


def _two_d(signal: npt.ArrayLike) -> FloatArray:
    values = np.asarray(signal, dtype=np.float64)
    return values.reshape(-1, 1) if values.ndim == 1 else values


def tracking_error(actual: npt.ArrayLike, reference: npt.ArrayLike) -> TrackingError:
    """RMS and max of ``actual - reference`` per joint (radians in, degrees out)."""
    a = _two_d(actual)
    r = _two_d(reference)
    if a.shape != r.shape:
        raise InputError(f"signals differ in shape: {a.shape} vs {r.shape}")
    if a.shape[0] == 0:
        zeros = (0.0,) * a.shape[1]
        return TrackingError(rms_deg=zeros, max_deg=zeros)
    error_deg = np.degrees(a - r)
    rms = np.sqrt(np.mean(error_deg**2, axis=0))
    peak = np.max(np.abs(error_deg), axis=0)
    return TrackingError(
        rms_deg=tuple(float(x) for x in rms), max_deg=tuple(float(x) for x in peak)
    )


def best_lag_ticks(follower: npt.ArrayLike, reference: npt.ArrayLike, max_lag_ticks: int) -> int:
    """The delay (ticks, 0..max_lag_ticks) that best aligns `follower` with `reference`.

    Shifts are searched up to half the signal at most, so that every candidate is judged on at
    least half of the samples (a tiny overlap at the end of a run would fit anything).

    For each shift s, the mean square of ``follower[k + s] - reference[k]`` over the overlapping
    samples and all joints; the shift with the smallest one. A search over shifts rather than a
    cross-correlation peak: it needs no detrending and is exact for a delayed copy. All shifts at
    once: the squares by cumulative sums, the cross term by an FFT correlation.
    """
    f = _two_d(follower)
    r = _two_d(reference)
    if f.shape != r.shape:
        raise InputError(f"signals differ in shape: {f.shape} vs {r.shape}")
    n = f.shape[0]
    limit = min(max_lag_ticks, n // 2)
    if limit <= 0:
        return 0
    shifts = np.arange(limit + 1)
    overlap = n - shifts
    f2 = np.concatenate(([0.0], np.cumsum(np.sum(f * f, axis=1))))
    r2 = np.concatenate(([0.0], np.cumsum(np.sum(r * r, axis=1))))
    # sum over k of f[k + s] * r[k], every joint, for s = 0..limit.
    size = 1 << math.ceil(math.log2(2 * n))
    spectrum = np.fft.rfft(f, size, axis=0) * np.conj(np.fft.rfft(r, size, axis=0))
    cross = np.fft.irfft(spectrum, size, axis=0)[: limit + 1].sum(axis=1)
    follower_sq = f2[n] - f2[shifts]
    reference_sq = r2[overlap]
    cost = (follower_sq + reference_sq - 2.0 * cross) / overlap
    return int(np.argmin(cost))
