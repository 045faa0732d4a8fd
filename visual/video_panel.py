"""The render's video panel: a run from a video shows the video frame beside the robot.

When the run's skeleton came from a video file or a folder of images (``teleop-server --source
VIDEO``), the right-hand panel of `teleop-render` shows, instead of the stick figure, the image
each packet's frame was estimated from: the frame log's ``t`` is the frame's time in the file,
so the tick in force at a video frame's time gives its packet, its ``t``, and the image at that
time. The frame's skeleton is drawn on it, projected back through the same pinhole camera the
source placed it with (``--camera-hfov-deg``, the server's default unless told), the driving arm
in red: what the estimator saw against what the robot did.

The file is read forwards with the sources' own reader (`media.readers`),
started again when the times go back (a video the server looped).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from media.errors import MediaError
from media.pinhole import PinholeCamera
from media.readers import CapturedImage, ImageReader, open_reader
from media.spec import MediaSpec
from run_files.frame_log import read_frame_log
from skeleton.bones import bone_segments
from visual.errors import VisualError
from visual.run_files import Points

__all__ = ["VideoPanel"]

BONE_RGB = (235, 235, 235)
DRIVING_RGB = (230, 40, 40)
TEXT_RGB = (250, 250, 250)
PANEL_RGB = (20, 20, 24)
TIME_SLACK_S = 1e-4
"""Frame times are logged to the microsecond: an image counts from its own time on."""


class VideoPanel:
    """Draws, in a box of the render's frame, the video image of the tick's packet."""

    def __init__(
        self, media: MediaSpec, frame_log: Path, *, hfov_deg: float, arm: str = "left"
    ) -> None:
        self._media = media
        self._hfov_deg = hfov_deg
        self._arm = arm
        try:
            records = read_frame_log(frame_log)
        except (OSError, ValueError) as exc:
            raise VisualError(f"cannot read the frame log {frame_log}: {exc}") from exc
        self._t_by_seq: dict[int, float] = {int(r["seq"]): float(r["t"]) for r in records}
        self._points: dict[int, Mapping[str, list[float]]] = {
            int(r["seq"]): r["joints"] for r in records
        }
        self._reader: ImageReader | None = None
        self._current: CapturedImage | None = None
        self._next: CapturedImage | None = None
        self._open()

    def _open(self) -> None:
        if self._reader is not None:
            self._reader.close()
        try:
            self._reader = open_reader(self._media)
            self._next = self._reader.read()
        except MediaError as exc:
            raise VisualError(f"cannot read the run's video: {exc}") from exc
        self._current = None

    def image_at(self, t_s: float) -> CapturedImage | None:
        """The image shown at `t_s` of the file (the last one at or before it)."""
        if self._current is not None and t_s < self._current.t_s - TIME_SLACK_S:
            self._open()  # the run looped the video: from the start again
        while self._next is not None and self._next.t_s <= t_s + TIME_SLACK_S:
            self._current = self._next
            try:
                self._next = self._reader.read() if self._reader is not None else None
            except MediaError as exc:
                raise VisualError(f"cannot read the run's video: {exc}") from exc
        return self._current

    def __call__(self, canvas: Image.Image, box: tuple[int, int, int, int], seq: int) -> None:
        left, top, right, bottom = box
        draw = ImageDraw.Draw(canvas)
        draw.rectangle(box, fill=PANEL_RGB)
        title = f"operator: {self._media.name} ({self._arm} arm drives)"
        t_s = self._t_by_seq.get(seq)
        image = None if t_s is None else self.image_at(t_s)
        if image is None or t_s is None:
            draw.text((left + 8, top + 6), title, fill=TEXT_RGB)
            draw.text((left + 8, top + 26), "no video frame for this tick", fill=TEXT_RGB)
            return
        height, width = image.rgb.shape[:2]
        scale = min((right - left) / width, (bottom - top - 24) / height)
        shown = (max(1, round(width * scale)), max(1, round(height * scale)))
        x0 = left + ((right - left) - shown[0]) // 2
        y0 = top + 24 + ((bottom - top - 24) - shown[1]) // 2
        canvas.paste(Image.fromarray(image.rgb).resize(shown, Image.Resampling.BILINEAR), (x0, y0))
        camera = PinholeCamera(width_px=width, height_px=height, hfov_deg=self._hfov_deg)
        points: Points = {
            name: (float(p[0]), float(p[1]), float(p[2]))
            for name, p in self._points.get(seq, {}).items()
            if float(p[2]) > 0.0
        }

        def on_screen(p: Sequence[float]) -> tuple[float, float]:
            u, v = camera.project(np.asarray(p, dtype=np.float64))
            return (x0 + u * scale, y0 + v * scale)

        for a, b, driving in bone_segments(points, self._arm):
            draw.line(
                [on_screen(a), on_screen(b)],
                fill=DRIVING_RGB if driving else BONE_RGB,
                width=4 if driving else 2,
            )
        draw.text((left + 8, top + 6), f"{title}, t {t_s:.2f} s in the file", fill=TEXT_RGB)
