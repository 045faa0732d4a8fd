"""``--calibrate-s S``: hold a source's frames back until the operator has stood still S seconds.

The first valid frame of a run is its calibration pose (joint 2 reads the neck's displacement
from it, SPEC 4). Someone who starts the server and then steps in front of the camera would be
calibrated mid-step; with ``--calibrate-s S`` the frames are held back until the operator's neck
and hands (those seen) have stayed within `STILL_TOLERANCE_M` of where they were for S seconds
of the frames' own time. That frame is the first one the server gets (the calibration pose), and
every frame after it follows. Frames without a neck and both shoulders restart the wait.
"""

from __future__ import annotations

import collections
import logging
from collections.abc import Iterator

import numpy as np
import numpy.typing as npt

from teleop_server.contracts import Source
from teleop_server.skeleton import SkeletonFrame
from teleop_server.sources.wrapped import WrappedSource

__all__ = ["STILL_TOLERANCE_M", "StillnessGate"]

logger = logging.getLogger(__name__)

STILL_TOLERANCE_M = 0.05
"""Standing still: a camera pose estimate jitters by a centimetre or two at a few metres, a
deliberate motion moves the hands by tens of centimetres."""
_WATCHED = ("neck", "left_hand", "right_hand")
_REQUIRED = ("neck", "left_shoulder", "right_shoulder")


class StillnessGate(WrappedSource):
    """The frames of `inner` from the first one that ends `still_s` seconds of stillness."""

    def __init__(self, inner: Source, still_s: float) -> None:
        super().__init__(inner)
        self._still_s = still_s

    def frames(self) -> Iterator[SkeletonFrame]:
        frames = self._inner.frames()
        window: collections.deque[tuple[float, npt.NDArray[np.float64]]] = collections.deque()
        watched: tuple[str, ...] = ()
        for frame in frames:
            if not all(name in frame.joints for name in _REQUIRED):
                window.clear()
                continue
            names = tuple(name for name in _WATCHED if name in frame.joints)
            if names != watched:  # a hand came into or out of view: start again
                window.clear()
                watched = names
            points = np.array([frame.joints[name] for name in names])
            # Keep the frames since the last one that was not close to this one.
            for index in range(len(window) - 1, -1, -1):
                if np.max(np.linalg.norm(window[index][1] - points, axis=1)) > STILL_TOLERANCE_M:
                    for _ in range(index + 1):
                        window.popleft()
                    break
            window.append((frame.t_s, points))
            if frame.t_s - window[0][0] >= self._still_s:
                logger.info(
                    "%s: still for %g s at t = %.2f s: calibrating on this frame",
                    self.name,
                    self._still_s,
                    frame.t_s,
                )
                yield frame
                yield from frames
                return
        logger.warning(
            "%s: the operator never stood still for %g s: no frame was used",
            self.name,
            self._still_s,
        )
