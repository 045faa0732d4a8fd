"""What a medium is named by: a camera, a video file or a folder of images, parsed once.

A spec names the medium: ``camera`` (the first camera), ``camera:N`` (device N), a video file
(``.mp4``, ``.avi``, ``.mkv``, ``.mov``, ``.webm``) or a folder of images (``.png``, ``.jpg``,
``.jpeg``, ``.bmp``, ``.tif``, ``.tiff``, ``.webp``, in name order). `parse_media` gives its
`MediaSpec` (None for a text that names no medium); `media.readers.open_reader` opens it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from media.errors import MediaError

__all__ = ["CAMERA", "IMAGE_SUFFIXES", "VIDEO_SUFFIXES", "MediaSpec", "parse_media"]

VIDEO_SUFFIXES = (".mp4", ".avi", ".mkv", ".mov", ".webm")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
CAMERA = "camera"


@dataclass(frozen=True, slots=True, kw_only=True)
class MediaSpec:
    """What a spec names (the server's ``--source``, the render's ``--video``): a camera device,
    a video file or a folder of images."""

    kind: Literal["camera", "video", "images"]
    device: int = 0
    path: Path | None = None

    @property
    def name(self) -> str:
        """How messages name the source: ``camera:N`` or the path."""
        return f"{CAMERA}:{self.device}" if self.kind == "camera" else str(self.path)

    @property
    def live(self) -> bool:
        """True for a camera: images come in real time and are not paced."""
        return self.kind == "camera"


def parse_media(spec: str) -> MediaSpec | None:
    """The medium a spec names, or None when it names none (a recording, `synthetic`);
    `MediaError` for ``camera:`` with a bad device number."""
    if spec == CAMERA:
        return MediaSpec(kind="camera", device=0)
    if spec.startswith(f"{CAMERA}:"):
        number = spec.partition(":")[2]
        if not number.isdigit():
            raise MediaError(f"{spec}: the camera must be camera or camera:N, N a device number")
        return MediaSpec(kind="camera", device=int(number))
    path = Path(spec)
    if path.suffix.lower() in VIDEO_SUFFIXES:
        return MediaSpec(kind="video", path=path)
    if path.is_dir():
        return MediaSpec(kind="images", path=path)
    return None
