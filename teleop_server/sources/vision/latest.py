"""The newest image of a live medium: a grabber thread reads it at its own rate, keeps one.

A camera delivers images at its own rate whatever the estimator manages. Were the images queued,
every one would be estimated later than the one before and the robot would fall further and
further behind the operator. Instead a grabber thread reads every image as it comes and keeps
only the newest; `take()` returns that one (waiting for the next when it was already taken). An
image that was replaced before anyone took it is stale: it is dropped and counted (`stale`).
When the medium ends (a camera that stopped delivering images) `take()` returns what is left,
then None. An error of the reader is raised by `take()`.
"""

from __future__ import annotations

import threading

from media.readers import CapturedImage, ImageReader

__all__ = ["LatestImage"]


class LatestImage:
    """Reads `reader` in a thread of its own; `take()` the newest unread image."""

    def __init__(self, reader: ImageReader) -> None:
        self._reader = reader
        self._ready = threading.Condition()
        self._newest: CapturedImage | None = None
        self._ended = False
        self._error: Exception | None = None
        self._stop = threading.Event()
        self.read = 0
        """Images read from the medium."""
        self.stale = 0
        """Images replaced by a newer one before they were taken."""
        self._thread = threading.Thread(target=self._grab, name=f"grab {reader.name}", daemon=True)
        self._thread.start()

    def _grab(self) -> None:
        try:
            while not self._stop.is_set():
                image = self._reader.read()
                with self._ready:
                    if image is None:
                        break
                    self.read += 1
                    if self._newest is not None:
                        self.stale += 1
                    self._newest = image
                    self._ready.notify_all()
        except Exception as exc:
            self._error = exc
        finally:
            with self._ready:
                self._ended = True
                self._ready.notify_all()

    def take(self) -> CapturedImage | None:
        """The newest image not taken yet (waiting for one); None once the medium has ended."""
        with self._ready:
            while self._newest is None and not self._ended:
                self._ready.wait()
            image, self._newest = self._newest, None
            if image is None and self._error is not None:
                raise self._error
            return image

    def close(self) -> None:
        """Stop the grabber (after its current read) and wait for it."""
        self._stop.set()
        self._thread.join()
