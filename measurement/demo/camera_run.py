"""A demo run from a camera or a video: capture-to-packet latency and the operator's own joints.

Both come from the server's frame log (``teleop-server --frame-log``), since a camera cannot be
read a second time and re-estimating a video would be slow:

- every packet's frame records ``capture_ns`` (the image grabbed from the camera, or decoded
  from the file), ``estimated_ns`` (its pose estimate done) and ``sent_ns`` (the packet handed
  to every client), all `time.monotonic_ns()`: `capture_latency` gives capture -> estimated,
  estimated -> sent and capture -> sent, p50 / p99 / max in milliseconds;
- the operator's unfiltered joints of each packet come from its frame: `operator_recording`
  writes the frames as a JSON Lines recording, which `measurement.demo.operator_reference` reads as
  it reads any recording, so the demo's operator -> robot lag is measured the same way.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from measurement.errors import LogError

__all__ = [
    "capture_latency",
    "format_capture",
    "is_camera",
    "is_media_source",
    "operator_recording",
]

FloatArray = npt.NDArray[np.float64]


def is_media_source(spec: str) -> bool:
    """True for `camera`, `camera:N`, a video file or a folder of images."""
    from media.errors import MediaError
    from media.spec import parse_media

    try:
        return parse_media(spec) is not None
    except MediaError:
        return True


def is_camera(spec: str) -> bool:
    """True for `camera` and `camera:N` (well formed or not: opening it says what is wrong)."""
    return spec == "camera" or spec.startswith("camera:")


def _records(frame_log: Path) -> list[dict[str, Any]]:
    from run_files.frame_log import read_frame_log

    try:
        return list(read_frame_log(frame_log))
    except (OSError, ValueError) as exc:
        raise LogError(f"cannot read the frame log {frame_log}: {exc}") from exc


def capture_latency(frame_log: Path) -> dict[str, Any] | None:
    """p50 / p99 / max (ms) of capture -> estimated -> sent over the frame log's packets; None
    when its frames carry no capture times (not a camera or video run)."""
    timed = [r for r in _records(frame_log) if "capture_ns" in r and "sent_ns" in r]
    if not timed:
        return None
    capture = np.array([r["capture_ns"] for r in timed], dtype=np.int64)
    estimated = np.array([r["estimated_ns"] for r in timed], dtype=np.int64)
    sent = np.array([r["sent_ns"] for r in timed], dtype=np.int64)

    def stats(delta_ns: npt.NDArray[np.int64]) -> dict[str, float]:
        ms = delta_ns / 1e6
        return {
            "p50": round(float(np.percentile(ms, 50)), 2),
            "p99": round(float(np.percentile(ms, 99)), 2),
            "max": round(float(ms.max()), 2),
        }

    return {
        "packets": len(timed),
        "capture_to_estimated_ms": stats(estimated - capture),
        "estimated_to_sent_ms": stats(sent - estimated),
        "capture_to_sent_ms": stats(sent - capture),
    }


def format_capture(capture: dict[str, Any] | None) -> list[str]:
    """The summary table's lines for a camera or video run (none for other sources)."""
    if capture is None:
        return []

    def row(values: dict[str, float]) -> str:
        return "  ".join(f"{k} {values[k]:7.1f}" for k in ("p50", "p99", "max"))

    return [
        f"  capture -> sent ms   {row(capture['capture_to_sent_ms'])}  "
        f"({capture['packets']} packets: image grabbed or decoded -> packet sent)",
        f"    capture -> pose    {row(capture['capture_to_estimated_ms'])}",
        f"    pose -> sent       {row(capture['estimated_to_sent_ms'])}",
    ]


def operator_recording(frame_log: Path, path: Path) -> Path:
    """The frame log's frames as a JSON Lines recording at `path` (one frame per packet, in seq
    order; a looped video's times run on), for the demo's operator reference
    (`measurement.demo.operator_reference`)."""
    from teleop_server.errors import SkeletonError
    from teleop_server.skeleton import SkeletonFrame
    from teleop_server.sources import write_jsonl

    frames: list[SkeletonFrame] = []
    offset_s = previous_s = 0.0
    step_s = 1.0 / 30.0  # until two frames give the source's own
    for record in _records(frame_log):
        if record["seq"] != len(frames) + 1:
            raise LogError(f"{frame_log}: seq {record['seq']} out of order")
        t_s = float(record["t"]) + offset_s
        if frames and t_s <= previous_s:  # the server looped the video: times run on
            offset_s += previous_s - t_s + step_s
            t_s = previous_s + step_s
        elif frames:
            step_s = t_s - previous_s
        previous_s = t_s
        try:
            frames.append(SkeletonFrame(t_s=t_s, joints=record["joints"]))
        except (SkeletonError, KeyError, TypeError, ValueError) as exc:
            raise LogError(f"{frame_log}: seq {record['seq']}: {exc}") from exc
    if not frames:
        raise LogError(f"{frame_log}: no frames")
    write_jsonl(frames, path)
    return path
