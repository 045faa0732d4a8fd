"""Skeleton sources: recordings (JSON Lines), motion capture (BVH) and a synthetic operator
(`recordings/`), a camera, a video file or a folder of images through a pose estimator
(`vision/`), and ROS 2 topics (`ros2/`). What the server needs of a source is in
`teleop_server.contracts`; this module opens the one a spec names.

Every source yields `SkeletonFrame`s in order of `t_s`; `frames()` starts again from the first
frame each time it is called (a camera excepted), so a server can loop a recording.
`open_source(spec)` opens the source a `SourceSpec` names (`teleop_server.sources.spec`, the
``--source`` grammar, parsed once): `synthetic`, a `*.jsonl` path, a `*.bvh` path, `camera` or
`camera:N`, a video file (`*.mp4`, `*.avi`, `*.mkv`, `*.mov`, `*.webm`) or a folder of images
(`teleop_server.sources.vision.pose_source`).
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterator
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from teleop_server.contracts import RECORDED, Source, SourceTraits
from teleop_server.errors import MediaError, SourceError
from teleop_server.skeleton import SkeletonFrame
from teleop_server.sources.recordings.bvh import BvhSource
from teleop_server.sources.recordings.jsonl import JsonlSource, read_jsonl, write_jsonl
from teleop_server.sources.recordings.synthetic import SyntheticConfig, SyntheticSource
from teleop_server.sources.recordings.virtual_camera import CameraPlacement
from teleop_server.sources.spec import SYNTHETIC, SourceSpec, parse_source
from teleop_server.sources.vision.stillness import StillnessGate
from teleop_server.sources.wrapped import WrappedSource

if TYPE_CHECKING:
    from teleop_server.sources.vision.pose_source import PoseSettings

__all__ = [
    "DEFAULT_BVH_PATH",
    "RECORDED",
    "SYNTHETIC_SPEC",
    "BvhSource",
    "CameraPlacement",
    "JsonlSource",
    "MediaError",
    "Source",
    "SourceError",
    "SourceSpec",
    "SourceTraits",
    "SyntheticConfig",
    "SyntheticSource",
    "open_source",
    "parse_source",
    "read_jsonl",
    "write_jsonl",
]

SYNTHETIC_SPEC = SYNTHETIC

DEFAULT_BVH_PATH: Path = Path(
    str(resources.files("teleop_server") / "data" / "mocapbank_sample.bvh")
)
"""The bundled MocapBank sample (455 frames at 30 Hz, centimetres); see data/README.md."""


class _Truncated(WrappedSource):
    """The frames of a file source whose `t_s` is within `duration_s` of its first frame."""

    def __init__(self, inner: Source, duration_s: float) -> None:
        super().__init__(inner)
        self._duration_s = duration_s

    def frames(self) -> Iterator[SkeletonFrame]:
        frames = self._inner.frames()
        first = next(frames, None)
        if first is None:
            return
        end_s = first.t_s + self._duration_s
        yield from itertools.takewhile(
            lambda frame: frame.t_s < end_s, itertools.chain((first,), frames)
        )


def open_source(
    spec: str | SourceSpec,
    *,
    rate_hz: float = 30.0,
    duration_s: float | None = None,
    seed: int = 0,
    noise_mm: float = 0.0,
    bvh_mapping: str | None = None,
    bvh_scale_m_per_unit: float | None = None,
    camera: CameraPlacement | None = None,
    pose: PoseSettings | None = None,
    calibrate_s: float = 0.0,
) -> Source:
    """The frame source a spec names (a `SourceSpec`, or its text, parsed here); `SourceError`
    with a one-line message if it cannot be opened (`MediaError` for a camera, video or image
    folder). A ROS 2 topic is no frame source (`teleop_server.assembly.open_source` opens it).

    `rate_hz`, `seed` and `noise_mm` (sensor noise, mm) apply to `synthetic`, `rate_hz` also to
    a folder of images; file sources keep their recorded times. `duration_s`
    limits any source (synthetic: exactly round(duration_s * rate_hz) frames; files: the frames
    within duration_s of the first). `bvh_mapping` forces a joint-name mapping (`mocapbank`,
    `cmu`, `mixamo`), `bvh_scale_m_per_unit` the length unit, `camera` the virtual camera of a
    BVH; `pose` the settings of a camera or video source. `calibrate_s` > 0 holds the frames back
    until the operator has stood still that long (`StillnessGate`).
    """
    if duration_s is not None and not duration_s >= 0.0:
        raise SourceError(f"duration must be >= 0 s, got {duration_s}")
    if not calibrate_s >= 0.0:
        raise SourceError(f"calibration wait must be >= 0 s, got {calibrate_s}")
    parsed = parse_source(spec) if isinstance(spec, str) else spec
    source = _open(parsed, rate_hz=rate_hz, duration_s=duration_s, seed=seed, noise_mm=noise_mm,
                   bvh_mapping=bvh_mapping, bvh_scale_m_per_unit=bvh_scale_m_per_unit,
                   camera=camera, pose=pose)  # fmt: skip
    if duration_s is not None and parsed.kind != "synthetic":  # synthetic: its exact frame count
        source = _Truncated(source, duration_s)
    return StillnessGate(source, calibrate_s) if calibrate_s > 0.0 else source


def _open(
    spec: SourceSpec,
    *,
    rate_hz: float,
    duration_s: float | None,
    seed: int,
    noise_mm: float,
    bvh_mapping: str | None,
    bvh_scale_m_per_unit: float | None,
    camera: CameraPlacement | None,
    pose: PoseSettings | None,
) -> Source:
    if spec.kind == "synthetic":
        try:
            config = SyntheticConfig(
                rate_hz=rate_hz, duration_s=duration_s, seed=seed, noise_mm=noise_mm
            )
        except SourceError as exc:
            raise SourceError(f"synthetic source: {exc}") from exc
        return SyntheticSource(config)
    media = spec.media
    if media is not None:
        from teleop_server.sources.vision.pose_source import PoseSettings, PoseSource

        settings = pose if pose is not None else PoseSettings()
        if media.kind == "images":
            settings = dataclasses.replace(settings, rate_hz=rate_hz)
        return PoseSource(media, settings)
    if spec.kind == "jsonl" and spec.path is not None:
        return JsonlSource(spec.path)
    if spec.kind == "bvh" and spec.path is not None:
        return BvhSource(
            spec.path, mapping=bvh_mapping, scale_m_per_unit=bvh_scale_m_per_unit, camera=camera
        )
    raise SourceError(f"{spec}: a live ROS 2 topic, not a source of frames")
