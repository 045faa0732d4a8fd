"""The live view's camera panel: the server's preview image (the operator as the camera sees
them, with the pose estimator's landmarks) in the page's side panel, next to the 3-D robot.

How the image gets here: ``teleop-server --preview FILE.jpg`` (a camera or video source) keeps
FILE the newest estimated image with its landmarks drawn, replaced atomically up to 15 times a
second (`teleop_server.sources.vision.preview`); ``teleop-view --preview FILE.jpg`` polls the file's
modification time and shows each new image. A file, like the frame log the view already
follows, needs no second connection to the server and costs the server nothing when no view
looks; the view and the server share a machine (or a folder). Until the file exists the panel
says it is waiting.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["POLL_S", "CameraPanel"]

POLL_S = 1.0 / 15.0
"""The server writes at most 15 images a second: polling faster finds nothing new."""
_WAITING = np.full((48, 64, 3), 200, dtype=np.uint8)


def read_preview(path: Path) -> npt.NDArray[np.uint8] | None:
    """The image in `path` (RGB), or None when it is missing or not a whole image yet."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            return np.asarray(image.convert("RGB"), dtype=np.uint8)
    except (OSError, UnidentifiedImageError, ValueError):
        return None


class CameraPanel:
    """Shows `path` in the page's panel, updated by a thread of its own when the file changes."""

    def __init__(self, server: Any, path: Path) -> None:
        self._path = path
        self._handle = server.gui.add_image(_WAITING, label="camera", format="jpeg")
        self._text = server.gui.add_markdown(f"camera: waiting for `{path}`")
        self._stamp: int | None = None
        self.shown = 0
        """Images shown so far."""
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="camera-panel", daemon=True)

    def start(self) -> CameraPanel:
        self._thread.start()
        return self

    def poll(self) -> bool:
        """Show the file's image if it changed; True when a new one was shown."""
        try:
            stamp = self._path.stat().st_mtime_ns
        except OSError:
            return False
        if stamp == self._stamp:
            return False
        image = read_preview(self._path)
        if image is None:
            return False
        self._stamp = stamp
        self._handle.image = image
        if self.shown == 0:
            height, width = image.shape[:2]
            self._text.content = f"camera: `{self._path.name}`, {width}x{height}"
        self.shown += 1
        return True

    def _run(self) -> None:
        while not self._stop.wait(POLL_S):
            self.poll()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()
