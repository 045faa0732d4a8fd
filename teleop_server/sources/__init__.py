"""Skeleton sources: recordings (JSON Lines), motion capture (BVH) and a synthetic operator.

Every source yields `SkeletonFrame`s in order of `t_s`; `frames()` starts again from the first
frame each time it is called, so a server can loop a recording. `open_source(spec)` picks the
source from the spec: `synthetic`, a `*.jsonl` path or a `*.bvh` path.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from importlib import resources
from pathlib import Path
from typing import Protocol, runtime_checkable

from teleop_server.errors import SourceError
from teleop_server.skeleton import SkeletonFrame
from teleop_server.sources.bvh import BvhSource
from teleop_server.sources.camera import CameraPlacement
from teleop_server.sources.jsonl import JsonlSource, read_jsonl, write_jsonl
from teleop_server.sources.synthetic import SyntheticConfig, SyntheticSource

__all__ = [
    "DEFAULT_BVH_PATH",
    "SYNTHETIC_SPEC",
    "BvhSource",
    "CameraPlacement",
    "JsonlSource",
    "Source",
    "SourceError",
    "SyntheticConfig",
    "SyntheticSource",
    "open_source",
    "read_jsonl",
    "write_jsonl",
]

SYNTHETIC_SPEC = "synthetic"

DEFAULT_BVH_PATH: Path = Path(
    str(resources.files("teleop_server") / "data" / "mocapbank_sample.bvh")
)
"""The bundled MocapBank sample (455 frames at 30 Hz, centimetres); see data/README.md."""


@runtime_checkable
class Source(Protocol):
    """A stream of skeleton frames in order of `t_s`."""

    @property
    def name(self) -> str: ...

    def frames(self) -> Iterator[SkeletonFrame]:
        """The frames from the first one; every call starts again (for looping)."""
        ...


class _Truncated:
    """The frames of a file source whose `t_s` is within `duration_s` of its first frame."""

    def __init__(self, inner: Source, duration_s: float) -> None:
        self._inner = inner
        self._duration_s = duration_s
        self.name = inner.name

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
    spec: str,
    *,
    rate_hz: float = 30.0,
    duration_s: float | None = None,
    seed: int = 0,
    noise_mm: float = 0.0,
    bvh_mapping: str | None = None,
    bvh_scale_m_per_unit: float | None = None,
    camera: CameraPlacement | None = None,
) -> Source:
    """The source a spec names; `SourceError` with a one-line message if it cannot be opened.

    `rate_hz`, `seed` and `noise_mm` (sensor noise, mm) apply to `synthetic`; file sources keep
    their recorded times. `duration_s`
    limits any source (synthetic: exactly round(duration_s * rate_hz) frames; files: the frames
    within duration_s of the first). `bvh_mapping` forces a joint-name mapping (`mocapbank`,
    `cmu`, `mixamo`), `bvh_scale_m_per_unit` the length unit, `camera` the virtual camera.
    """
    if duration_s is not None and not duration_s >= 0.0:
        raise SourceError(f"duration must be >= 0 s, got {duration_s}")
    if spec == SYNTHETIC_SPEC:
        try:
            config = SyntheticConfig(
                rate_hz=rate_hz, duration_s=duration_s, seed=seed, noise_mm=noise_mm
            )
        except SourceError as exc:
            raise SourceError(f"synthetic source: {exc}") from exc
        return SyntheticSource(config)
    path = Path(spec)
    suffix = path.suffix.lower()
    source: Source
    if suffix == ".jsonl":
        source = JsonlSource(path)
    elif suffix == ".bvh":
        source = BvhSource(
            path, mapping=bvh_mapping, scale_m_per_unit=bvh_scale_m_per_unit, camera=camera
        )
    elif not path.exists():
        raise SourceError(f"unknown source {spec!r}: expected 'synthetic', FILE.jsonl or FILE.bvh")
    else:
        raise SourceError(f"{spec}: unknown source file type (expected .jsonl or .bvh)")
    return source if duration_s is None else _Truncated(source, duration_s)
