"""The operator's view of the estimator: the newest image with its landmarks drawn, as a JPEG.

``teleop-server --preview FILE.jpg`` (with a camera or video source) keeps FILE the newest
estimated image with the pose drawn on it: the person's left side orange, right side blue, a
landmark below the visibility threshold not drawn. A writer thread of its own draws and encodes
at most `PREVIEW_RATE_HZ` images a second (the estimator only hands over a reference), and
replaces the file atomically (written beside it, then renamed), so a reader never sees half an
image. `teleop-view --preview FILE.jpg` shows it next to the robot.
"""

from __future__ import annotations

import contextlib
import logging
import os
import threading
import time
from pathlib import Path

import numpy as np
import numpy.typing as npt

from media.readers import CapturedImage
from teleop_server.errors import MediaError
from teleop_server.sources.vision.landmarks import Landmarks

__all__ = ["BONES", "PREVIEW_RATE_HZ", "PreviewWriter", "draw_landmarks"]

logger = logging.getLogger(__name__)

PREVIEW_RATE_HZ = 15.0
"""Enough to follow a person's motion; each image costs a few milliseconds to draw and encode."""
JPEG_QUALITY = 80
LEFT_BGR = (0, 140, 255)
RIGHT_BGR = (255, 160, 0)
MIDDLE_BGR = (230, 230, 230)
BONES: tuple[tuple[int, int, str], ...] = (
    (11, 12, "middle"), (23, 24, "middle"), (11, 23, "left"), (12, 24, "right"),
    (11, 13, "left"), (13, 15, "left"), (15, 17, "left"), (15, 19, "left"), (17, 19, "left"),
    (12, 14, "right"), (14, 16, "right"), (16, 18, "right"), (16, 20, "right"),
    (18, 20, "right"), (23, 25, "left"), (25, 27, "left"), (24, 26, "right"), (26, 28, "right"),
    (0, 7, "left"), (0, 8, "right"),
)  # fmt: skip
"""BlazePose landmarks joined by a line (a body's bones; the face by nose and ears only)."""


def draw_landmarks(
    rgb: npt.NDArray[np.uint8], landmarks: Landmarks | None, min_visibility: float
) -> npt.NDArray[np.uint8]:
    """A BGR copy of the image with the landmarks' bones and joints drawn."""
    import cv2

    canvas = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    if landmarks is None:
        cv2.putText(canvas, "no person", (10, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (0, 0, 255), 2)
        return np.asarray(canvas, dtype=np.uint8)
    height, width = rgb.shape[:2]
    thickness = max(2, round(width / 200))
    xy = np.rint(landmarks.image_xy * (width, height)).astype(int)
    seen = landmarks.visibility >= min_visibility
    colour = {"left": LEFT_BGR, "right": RIGHT_BGR, "middle": MIDDLE_BGR}
    for a, b, side in BONES:
        if seen[a] and seen[b]:
            cv2.line(canvas, tuple(xy[a]), tuple(xy[b]), colour[side], thickness, cv2.LINE_AA)
    for index in np.flatnonzero(seen):
        cv2.circle(canvas, tuple(xy[index]), thickness + 1, (255, 255, 255), -1, cv2.LINE_AA)
    return np.asarray(canvas, dtype=np.uint8)


class PreviewWriter:
    """Keeps `path` the newest offered image with its landmarks; a thread does the work."""

    def __init__(self, path: Path) -> None:
        self.path = path
        if not path.parent.is_dir():
            raise MediaError(f"cannot write the preview {path}: no such folder {path.parent}")
        self._partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
        self._ready = threading.Condition()
        self._newest: tuple[CapturedImage, Landmarks | None, float] | None = None
        self._closed = False
        self.written = 0
        self._thread = threading.Thread(target=self._write, name="preview", daemon=True)
        self._thread.start()

    def offer(
        self, image: CapturedImage, landmarks: Landmarks | None, min_visibility: float
    ) -> None:
        """Hand over an estimated image (a reference; never blocks on the drawing)."""
        with self._ready:
            self._newest = (image, landmarks, min_visibility)
            self._ready.notify()

    def _write(self) -> None:
        import cv2

        period_s = 1.0 / PREVIEW_RATE_HZ
        while True:
            with self._ready:
                while self._newest is None and not self._closed:
                    self._ready.wait()
                if self._newest is None:
                    return
                (image, landmarks, min_visibility), self._newest = self._newest, None
            started = time.monotonic()
            canvas = draw_landmarks(image.rgb, landmarks, min_visibility)
            ok, encoded = cv2.imencode(".jpg", canvas, (cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY))
            try:
                if ok:
                    self._partial.write_bytes(encoded.tobytes())
                    os.replace(self._partial, self.path)
                    self.written += 1
            except OSError as exc:
                logger.warning("cannot write the preview %s: %s: stopped", self.path, exc.strerror)
                return
            time.sleep(max(0.0, period_s - (time.monotonic() - started)))

    def close(self) -> None:
        """Write the newest image still offered, then stop the thread."""
        with self._ready:
            self._closed = True
            self._ready.notify()
        self._thread.join()
        with contextlib.suppress(OSError):
            self._partial.unlink(missing_ok=True)
