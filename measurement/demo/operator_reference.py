"""The operator's own joints during a live run, for the operator-to-robot lag of `teleop-demo`.

The server's send log says when each packet's frame entered the pipeline (``frame_ns``, by
``seq``); the operator's unfiltered joints of that frame are recomputed here from the same source:
its valid frames in order (looped as the server loops it), through the server's pipeline without
a filter (window 1, continuous angles; the server's unwrapping runs on across a loop too, and so
does this one), so that packet ``seq`` is the ``seq``-th valid frame. At each client tick the
reference is the operator's joints of the newest frame that had entered the server by then,
clamped to the joint limits (the robot cannot follow beyond them), and the operator's reach and
hand of that frame (the arm error's reference). Joints mode only: an ik run has no operator
joints.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import numpy.typing as npt

from c5g_client.limits import JointLimits
from measurement.analysis.latency import SendRecords
from measurement.errors import LogError

if TYPE_CHECKING:
    from teleop_server.config import ServerConfig
    from teleop_server.skeleton import SkeletonFrame

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def operator_joints(
    spec: str, count: int, *, noise_mm: float = 0.0, arm: Literal["left", "right"] = "left"
) -> FloatArray:
    """The unfiltered joints of the first `count` valid frames of the source, looped."""
    return operator_arm(spec, count, noise_mm=noise_mm, arm=arm).joints


@dataclass(frozen=True, slots=True)
class OperatorRows:
    """Per valid frame of a source (row ``seq - 1``): the unfiltered joints, and the operator's
    reach `v` and hand `h` (robot-aligned, NaN rows where the frame had none), what the arm
    error measures the robot against."""

    joints: FloatArray
    reach: FloatArray
    hand: FloatArray


def unfiltered_values(
    config: ServerConfig, count: int
) -> Iterator[tuple[SkeletonFrame, tuple[float, ...]]]:
    """The first `count` valid frames of `config`'s source (looped: a recording starts again)
    and the values of each through the server's pipeline without a filter; `LogError` when the
    source cannot be read or has no valid frame."""
    from teleop_server.assembly import comau_pipeline, open_frames
    from teleop_server.errors import TeleopServerError
    from teleop_server.filters.value_filter import FilterSettings

    given = 0
    try:
        source = open_frames(config)
        pipeline = comau_pipeline(config, filter=FilterSettings(kind="none"))
        while given < count:
            before = given
            for frame in source.frames():
                result = pipeline.process(frame)
                if result is not None:
                    yield frame, result[1]
                    given += 1
                    if given == count:
                        return
            if given == before:
                raise LogError(f"{config.source}: no valid frames")
    except TeleopServerError as exc:
        raise LogError(f"cannot read the source {config.source}: {exc}") from exc


def operator_arm(
    spec: str,
    count: int,
    *,
    noise_mm: float = 0.0,
    arm: Literal["left", "right"] = "left",
    wrist: str = "continuous",
    mirror: bool = False,
) -> OperatorRows:
    """The unfiltered joints, reach and hand of the first `count` valid frames of the source,
    looped (the joints with the run's `arm`, `wrist` and `mirror`)."""
    from teleop_server.assembly import synthetic_noise_mm
    from teleop_server.comau.retarget import OperatorArm
    from teleop_server.comau.wrist import WristSettings
    from teleop_server.config import ServerConfig

    rows: list[tuple[float, ...]] = []
    reaches: list[tuple[float, float, float]] = []
    hands: list[tuple[float, float, float]] = []
    nan = (math.nan, math.nan, math.nan)
    config = ServerConfig(
        source=spec,
        mode="joints",
        arm=arm,
        mirror=mirror,
        wrist=WristSettings(kind=wrist),  # type: ignore[arg-type]
        noise_mm=synthetic_noise_mm(spec, noise_mm),
    )
    operator = OperatorArm(arm, config.hand_length_m)
    for frame, values in unfiltered_values(config, count):
        rows.append(values)
        reaches.append(operator.reach(frame) or nan)
        hands.append(operator.hand(frame) or nan)
    return OperatorRows(
        joints=np.asarray(rows, dtype=np.float64).reshape(-1, 6),
        reach=np.asarray(reaches, dtype=np.float64).reshape(-1, 3),
        hand=np.asarray(hands, dtype=np.float64).reshape(-1, 3),
    )


def newest_rows(send: SendRecords, tick_ns: IntArray) -> IntArray:
    """Per tick (monotonic start times): the row (``seq - 1``) of the newest frame that had
    entered the server by then; the first frame's before any."""
    if send.seq.shape[0] == 0:
        raise LogError("the send log is empty")
    newest = np.searchsorted(send.frame_ns, tick_ns, side="right") - 1
    rows: IntArray = send.seq[np.maximum(newest, 0)] - 1
    return rows


def operator_at_ticks(
    send: SendRecords,
    joints: FloatArray,
    tick_ns: IntArray,
    limits: JointLimits,
) -> FloatArray:
    """Per tick (monotonic start times): the operator's joints of the newest frame that had
    entered the server by then (`joints` row ``seq - 1``), clamped; the first frame's before any."""
    rows = newest_rows(send, tick_ns)
    if np.any(rows >= joints.shape[0]):
        raise LogError("the send log has more packets than the source's frames given")
    clipped: FloatArray = np.clip(joints[rows], limits.position_min_rad, limits.position_max_rad)
    return clipped
