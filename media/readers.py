"""Images with their times, from a camera, a video file or a folder of images (OpenCV).

Every reader gives `CapturedImage`s (RGB, the frame's time and the monotonic time it was captured
or decoded) until it ends; a camera that stops delivering images ends like a file. `open_reader`
opens the reader of a medium (`media.spec.MediaSpec`).

Times: a video frame's ``t_s`` is its time in the file (the container's timestamp, or
index / frame rate where the container has none); a folder's images are ``index / rate_hz``
apart; a camera's ``t_s`` is its capture time, seconds on the monotonic clock since the first
image. ``capture_ns`` is ``time.monotonic_ns()`` when the image was grabbed from the camera or
decoded from the file.

Every error a user can cause (no such device, missing file, not a video, a folder without
images, an image that cannot be decoded) is a `MediaError` naming the source and the reason.
OpenCV's and FFmpeg's own console messages are silenced; the error says what went wrong.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from media.errors import MediaError
from media.spec import CAMERA, IMAGE_SUFFIXES, MediaSpec

__all__ = [
    "CameraReader",
    "CapturedImage",
    "FolderReader",
    "ImageReader",
    "VideoReader",
    "open_reader",
]

CAMERA_READ_TIMEOUT_S = 2.0
"""A camera that delivers no image for this long has gone (unplugged, or never started): at
start an error, during a run the end of the source. Any camera delivers several images a second."""

RgbImage = npt.NDArray[np.uint8]
"""An image, height x width x 3, RGB, uint8."""


@dataclass(frozen=True, slots=True, kw_only=True)
class CapturedImage:
    """One image of a medium: its index, its time ``t_s`` and when it was captured (ns)."""

    index: int
    t_s: float
    capture_ns: int
    rgb: RgbImage


class ImageReader(Protocol):
    """Images in order; `read()` returns None once the medium has ended."""

    @property
    def name(self) -> str: ...

    def read(self) -> CapturedImage | None: ...

    def close(self) -> None: ...


def _cv2() -> Any:
    """OpenCV, imported on first use with its console logging silenced (errors are ours)."""
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")  # FFmpeg's AV_LOG_QUIET
    os.environ.setdefault("OPENCV_LOG_LEVEL", "SILENT")
    try:
        import cv2
    except ImportError as exc:
        raise MediaError(
            "OpenCV is missing: pip install 'comau-teleop[camera]' (make .venv installs it)"
        ) from exc

    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    return cv2


def _to_rgb(cv2: Any, bgr: npt.NDArray[np.uint8]) -> RgbImage:
    if bgr.ndim == 2:
        return np.asarray(cv2.cvtColor(bgr, cv2.COLOR_GRAY2RGB), dtype=np.uint8)
    if bgr.shape[2] == 4:
        return np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGRA2RGB), dtype=np.uint8)
    return np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8)


class VideoReader:
    """A video file's frames in order, with their times in the file."""

    def __init__(self, path: Path) -> None:
        self.name = str(path)
        if not path.exists():
            raise MediaError(f"{path}: no such file")
        if not path.is_file():
            raise MediaError(f"{path}: not a file")
        if not os.access(path, os.R_OK):
            raise MediaError(f"{path}: cannot read the file (permission denied)")
        self._cv2 = cv2 = _cv2()
        self._capture: Any = cv2.VideoCapture(str(path), cv2.CAP_FFMPEG)
        if not self._capture.isOpened():
            raise MediaError(f"{path}: not a video that can be decoded")
        fps = float(self._capture.get(cv2.CAP_PROP_FPS))
        self.fps = fps if math.isfinite(fps) and fps > 0 else 30.0
        self._index = 0
        self._last_t_s = -math.inf

    def read(self) -> CapturedImage | None:
        ok, bgr = self._capture.read()
        if not ok or bgr is None:
            return None
        capture_ns = time.monotonic_ns()
        t_s = float(self._capture.get(self._cv2.CAP_PROP_POS_MSEC)) / 1000.0
        if not (math.isfinite(t_s) and t_s > self._last_t_s):
            t_s = self._index / self.fps  # a container without usable timestamps
        self._last_t_s = t_s
        image = CapturedImage(
            index=self._index, t_s=t_s, capture_ns=capture_ns, rgb=_to_rgb(self._cv2, bgr)
        )
        self._index += 1
        return image

    def close(self) -> None:
        self._capture.release()


class FolderReader:
    """A folder's images in name order, ``1 / rate_hz`` apart."""

    def __init__(self, path: Path, rate_hz: float) -> None:
        self.name = str(path)
        try:
            entries = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        except OSError as exc:
            raise MediaError(f"{path}: cannot list the folder: {exc.strerror}") from exc
        if not entries:
            suffixes = " ".join(IMAGE_SUFFIXES)
            raise MediaError(f"{path}: no images in the folder (expected {suffixes})")
        self._paths = entries
        self._period_s = 1.0 / rate_hz
        self._cv2 = _cv2()
        self._index = 0

    def read(self) -> CapturedImage | None:
        if self._index >= len(self._paths):
            return None
        path = self._paths[self._index]
        bgr = self._cv2.imread(str(path), self._cv2.IMREAD_COLOR)
        if bgr is None:
            raise MediaError(f"{path}: not an image that can be decoded")
        image = CapturedImage(
            index=self._index,
            t_s=self._index * self._period_s,
            capture_ns=time.monotonic_ns(),
            rgb=_to_rgb(self._cv2, bgr),
        )
        self._index += 1
        return image

    def close(self) -> None:
        self._index = len(self._paths)


class CameraReader:
    """A camera's images as it delivers them, at its own rate, with their capture times."""

    def __init__(self, device: int) -> None:
        self.name = f"{CAMERA}:{device}"
        node = Path(f"/dev/video{device}")
        if sys.platform.startswith("linux") and not node.exists():
            raise MediaError(f"{self.name}: cannot open the camera: no such device {node}")
        self._cv2 = cv2 = _cv2()
        backend = cv2.CAP_V4L2 if sys.platform.startswith("linux") else cv2.CAP_ANY
        self._capture: Any = cv2.VideoCapture(device, backend)
        if not self._capture.isOpened():
            raise MediaError(f"{self.name}: cannot open the camera (busy, or not a camera)")
        self._capture.set(cv2.CAP_PROP_BUFFERSIZE, 1)  # the newest image, not a backlog
        timeout = getattr(cv2, "CAP_PROP_READ_TIMEOUT_MSEC", None)
        if timeout is not None:
            self._capture.set(timeout, CAMERA_READ_TIMEOUT_S * 1000.0)
        self._index = 0
        self._first_ns: int | None = None

    def read(self) -> CapturedImage | None:
        ok, bgr = self._capture.read()
        if not ok or bgr is None:
            return None
        capture_ns = time.monotonic_ns()
        if self._first_ns is None:
            self._first_ns = capture_ns
        image = CapturedImage(
            index=self._index,
            t_s=(capture_ns - self._first_ns) / 1e9,
            capture_ns=capture_ns,
            rgb=_to_rgb(self._cv2, bgr),
        )
        self._index += 1
        return image

    def close(self) -> None:
        self._capture.release()


def open_reader(media: MediaSpec, *, rate_hz: float = 30.0) -> ImageReader:
    """The reader of a medium; `MediaError` (one line, naming it) when it cannot be opened."""
    if media.kind == "camera":
        return CameraReader(media.device)
    if media.path is None:
        raise MediaError(f"{media.kind}: no path given")
    if media.kind == "video":
        return VideoReader(media.path)
    return FolderReader(media.path, rate_hz)
