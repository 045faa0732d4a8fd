"""The ik mode's figures of a live run (`teleop-demo --mode ik`): how the robot's flange follows the
operator, and whether it ever stops following.

- **The operator -> robot lag on the flange**: the operator's *unfiltered* ik targets (x, y, z mm
  of each packet's frame, recomputed from the same source through the server's pipeline without a
  filter, as `operator_reference` does for the joints) against the flange position of the
  measured joints (forward kinematics), with the same cross-correlation as the joints' lag
  (`tracking.operator_lag`, over x, y and z; it works in radians and reports degrees, so the
  millimetres go through `np.radians` and come out as millimetres). A pose the robot cannot
  reach is followed along the workspace's edge: the error there is the distance it was brought
  back, and shows in the RMS at the lag.
- **Stretches without a new target**: the longest time between two ticks that applied a new
  target while the operator moved (the reference changed by more than `MOVING_MM` over it): an
  unreachable stream that was rejected froze the robot for seconds.
- **The largest step of the target**: the distance between the flanges of consecutive applied
  targets (mm): the jump of a robot coming back into reach after a freeze.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from comau_description.kinematics.fk import flange_position_m
from comau_description.kinematics.geometry import OpwGeometry, opw_constants
from measurement.analysis.latency import SendRecords
from measurement.analysis.tracking import operator_lag
from measurement.demo.operator_reference import newest_rows, unfiltered_values
from measurement.errors import LogError

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

MOVING_MM = 1.0
"""The operator moves over a stretch when the target asked changes by more than this."""


def operator_targets_mm(
    spec: str, count: int, *, noise_mm: float, ik_offset_mm: tuple[float, float, float]
) -> FloatArray:
    """The unfiltered ik targets' x, y, z (mm) of the first `count` valid frames, looped."""
    from teleop_server.assembly import synthetic_noise_mm
    from teleop_server.config import ServerConfig

    config = ServerConfig(
        source=spec,
        mode="ik",
        ik_offset_mm=ik_offset_mm,
        noise_mm=synthetic_noise_mm(spec, noise_mm),
    )
    rows = [values[:3] for _, values in unfiltered_values(config, count)]
    return np.asarray(rows, dtype=np.float64).reshape(-1, 3)


def flange_mm(joints_rad: FloatArray, geometry: OpwGeometry) -> FloatArray:
    """The flange position (mm) of each row of joint values."""
    k = opw_constants(geometry)
    rows = [flange_position_m(q, k) for q in joints_rad.tolist()]
    return np.asarray(rows, dtype=np.float64).reshape(-1, 3) * 1e3


@dataclass(frozen=True, slots=True, kw_only=True)
class FlangeFollowing:
    """The ik figures of a run (module docstring); lags in ms, distances in mm, times in s."""

    lag_ms: float | None
    axis_lag_ms: tuple[float | None, ...]
    rms_mm: float
    rms_at_lag_mm: float
    longest_stretch_s: float
    largest_target_step_mm: float
    from_s: float

    def as_dict(self) -> dict[str, Any]:
        return {
            "flange_lag_ms": self.lag_ms,
            "axis_lag_ms": list(self.axis_lag_ms),
            "rms_mm": self.rms_mm,
            "rms_at_lag_mm": self.rms_at_lag_mm,
            "longest_stretch_without_new_target_s": self.longest_stretch_s,
            "largest_target_step_mm": self.largest_target_step_mm,
            "from_s": self.from_s,
        }


def _reference_at_ticks(send: SendRecords, targets: FloatArray, tick_ns: IntArray) -> FloatArray:
    """Per tick: the operator's target of the newest frame that had entered the server."""
    rows = newest_rows(send, tick_ns)
    if np.any(rows >= targets.shape[0]):
        raise LogError("the send log has more packets than the source's frames given")
    reference: FloatArray = targets[rows]
    return reference


def flange_following(
    *,
    t_s: FloatArray,
    seq: IntArray,
    target_rad: FloatArray,
    meas_rad: FloatArray,
    tick_ns: IntArray,
    send: SendRecords,
    targets_mm: FloatArray,
    geometry: OpwGeometry,
    period_s: float,
    from_tick: int,
    max_lag_ticks: int,
) -> FlangeFollowing:
    """The figures of a run: the trajectory's columns (seconds, applied seq, target and measured
    joints), the tick start times on the server's clock, the send log and the operator's targets
    by seq; the lag from `from_tick` on, searched up to `max_lag_ticks`."""
    reference = _reference_at_ticks(send, targets_mm, tick_ns)
    flange = flange_mm(meas_rad, geometry)
    ticks = flange.shape[0] - from_tick
    lag = operator_lag(
        np.radians(flange[from_tick:]), np.radians(reference[from_tick:]), period_s,
        max(0, min(max_lag_ticks, ticks // 2)), lag_joints=(0, 1, 2),
    )  # fmt: skip
    applied = np.flatnonzero(np.diff(seq) != 0) + 1
    applied = applied[seq[applied] != 0]
    starts, ends = applied[:-1], applied[1:]
    moved = np.abs(reference[ends] - reference[starts]).max(axis=1, initial=0.0) > MOVING_MM
    stretches = (t_s[ends] - t_s[starts])[moved]
    longest = float(stretches.max()) if stretches.size else 0.0
    step = 0.0
    if applied.size > 1:
        targets = flange_mm(target_rad[applied], geometry)
        step = float(np.linalg.norm(np.diff(targets, axis=0), axis=1).max())
    return FlangeFollowing(
        lag_ms=lag.lag_ms,
        axis_lag_ms=lag.joint_lag_ms,
        rms_mm=lag.rms_err_deg,
        rms_at_lag_mm=lag.rms_err_at_lag_deg,
        longest_stretch_s=longest,
        largest_target_step_mm=step,
        from_s=from_tick * period_s,
    )


def format_flange(figures: dict[str, Any] | None) -> list[str]:
    """The ik block of the demo's table."""
    if figures is None:
        return ["  operator -> flange   n/a (no send log to join)"]
    lag = figures["flange_lag_ms"]
    axes = " ".join(f"{'n/a' if v is None else f'{v:.0f}':>7}" for v in figures["axis_lag_ms"])
    return [
        f"  operator -> flange   lag {'n/a' if lag is None else f'{lag:.0f}'} ms: the delay that "
        "best aligns the flange of the measured joints",
        "    with the operator's unfiltered ik targets (cross-correlation over x, y, z; filter, "
        "link, tick, IK and interpolator together),",
        f"    from {figures['from_s']:.2f} s on; RMS err mm {figures['rms_mm']:.1f} at zero "
        f"delay, {figures['rms_at_lag_mm']:.1f} at the lag (out of reach: brought back)",
        f"    per axis lag ms    {axes}",
        "    longest stretch without a new target while the operator moves "
        f"{figures['longest_stretch_without_new_target_s']:.3f} s; largest step of the target "
        f"{figures['largest_target_step_mm']:.0f} mm",
    ]
