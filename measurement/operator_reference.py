"""The operator's own joints during a live run, for the operator-to-robot lag of `teleop-demo`.

The server's send log says when each packet's frame entered the pipeline (``frame_ns``, by
``seq``); the operator's unfiltered joints of that frame are recomputed here from the same source:
its valid frames in order (looped as the server loops it), through the server's pipeline without
a filter (window 1, continuous angles; the server's unwrapping runs on across a loop too, and so
does this one), so that packet ``seq`` is the ``seq``-th valid frame. At each client tick the
reference is the operator's joints of the newest frame that had entered the server by then,
clamped to the joint limits (the robot cannot follow beyond them). Joints mode only: an ik run
has no operator joints.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from c5g_client.limits import JointLimits
from measurement.errors import LogError
from measurement.latency import SendRecords

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def operator_joints(
    spec: str, count: int, *, noise_mm: float = 0.0, arm: str = "left"
) -> FloatArray:
    """The unfiltered joints of the first `count` valid frames of the source, looped."""
    return operator_joints_and_hands(spec, count, noise_mm=noise_mm, arm=arm)[0]


def operator_joints_and_hands(
    spec: str, count: int, *, noise_mm: float = 0.0, arm: str = "left", wrist: str = "continuous"
) -> tuple[FloatArray, FloatArray]:
    """The unfiltered joints of the first `count` valid frames of the source, looped, and the
    operator's hand in the forearm frame of each (SPEC 4's `u`, NaN rows where it had none)."""
    from teleop_server.errors import TeleopServerError
    from teleop_server.filter import FilterSettings
    from teleop_server.pipeline import TargetPipeline
    from teleop_server.retarget import RetargetConfig
    from teleop_server.sources import open_source

    rows: list[tuple[float, ...]] = []
    hands: list[tuple[float, float, float]] = []
    nan = (math.nan, math.nan, math.nan)
    try:
        source = open_source(spec, noise_mm=noise_mm)
        pipeline = TargetPipeline(
            RetargetConfig(mode="joints", arm=arm, wrist=wrist),  # type: ignore[arg-type]
            filter=FilterSettings(kind="none"),
        )
        while len(rows) < count:
            before = len(rows)
            for frame in source.frames():
                result = pipeline.process(frame)
                if result is not None:
                    rows.append(result[1])
                    hands.append(pipeline.retargeter.forearm_u or nan)
                    if len(rows) == count:
                        break
            if len(rows) == before:
                raise LogError(f"{spec}: no valid frames")
    except TeleopServerError as exc:
        raise LogError(f"cannot read the source {spec}: {exc}") from exc
    joints = np.asarray(rows, dtype=np.float64).reshape(-1, 6)
    return joints, np.asarray(hands, dtype=np.float64).reshape(-1, 3)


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
