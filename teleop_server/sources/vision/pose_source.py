"""A camera, a video file or a folder of images as a skeleton source, through a pose estimator.

Each image goes through the pose estimator (`teleop_server.sources.vision.estimator`) and its
landmarks become a `CapturedFrame` (`teleop_server.sources.vision.landmarks`): camera optical frame,
metres, SPEC 3's names, the image's time as ``t_s`` and its capture and estimate times for the frame
log. An image without a person, or without both shoulders visible, gives a frame without points: it
is invalid (SPEC 3), yields no packet, and is counted.

A video or a folder is read in order, every image estimated (a run is repeatable); the server
paces the frames by their times in the file. A camera is read by a grabber thread at its own
rate (`teleop_server.sources.vision.latest`): the estimator always takes the newest image and the
ones it had no time for are dropped and counted as stale, never queued. The source opens its medium
and its estimator when it is made, so that a camera that cannot be opened, a file that is not a
video or a missing estimator is a `MediaError` at start, naming the source and the reason.

At the end of the images the source logs what it saw: images, frames without a person (a
warning: "no person" in every image is what a wrong video looks like), stale images. A camera
that stops delivering images (unplugged) ends the source with one warning.
"""

from __future__ import annotations

import dataclasses
import logging
import time
import weakref
from collections.abc import Iterator
from dataclasses import dataclass

from media.pinhole import PinholeCamera
from media.readers import CapturedImage, ImageReader, open_reader
from media.spec import MediaSpec
from teleop_server.contracts import SourceTraits
from teleop_server.errors import MediaError, media_errors
from teleop_server.skeleton import CapturedFrame, SkeletonFrame
from teleop_server.sources.vision.estimator import PoseEstimator
from teleop_server.sources.vision.landmarks import skeleton_points
from teleop_server.sources.vision.latest import LatestImage
from teleop_server.sources.vision.preview import PreviewWriter
from teleop_server.sources.vision.settings import CameraSettings

__all__ = [
    "PoseSettings",
    "PoseSource",
    "PoseStats",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True, kw_only=True)
class PoseSettings:
    """How images become frames: the camera's settings (field of view, visibility threshold,
    preview image), the rate of a folder of images and whether a file plays in real time."""

    camera: CameraSettings = dataclasses.field(default_factory=CameraSettings)
    rate_hz: float = 30.0
    realtime: bool = False
    """A video or folder plays at its own rate, as a camera would: each image is taken at its
    time in the file (its capture time is then), estimated and handed over at once."""

    def __post_init__(self) -> None:
        if not self.rate_hz > 0.0:
            raise MediaError(f"image rate must be positive, got {self.rate_hz}")


@dataclass(slots=True)
class PoseStats:
    """What a run of the source saw so far."""

    images: int = 0
    """Images estimated."""
    without_person: int = 0
    """Images in which the estimator found no person, or not both shoulders."""
    stale: int = 0
    """Camera images dropped: a newer one came before the estimator was free."""


class PoseSource:
    """The frames of a camera, video or image folder (`MediaSpec`) through the estimator."""

    def __init__(self, media: MediaSpec, settings: PoseSettings | None = None) -> None:
        self.media = media
        self.settings = settings or PoseSettings()
        self.name = media.name
        self.traits = SourceTraits(
            # Each frame takes an image read and a pose estimate: the server runs it in a thread.
            blocking=True,
            # Frames come in real time (a camera, or a video played at its rate): not paced.
            live=media.live or self.settings.realtime,
            replayable=not media.live,
        )
        self.stats = PoseStats()
        with media_errors():
            self._reader: ImageReader | None = self._open()
        self._estimator = PoseEstimator()
        self._closer = weakref.finalize(self, self._estimator.close)
        preview = self.settings.camera.preview
        self._preview = PreviewWriter(preview) if preview is not None else None

    def _open(self) -> ImageReader:
        """The medium's reader, once its first image was read (a medium that opens but
        delivers nothing is an error at start, not a silent empty source)."""
        reader = open_reader(self.media, rate_hz=self.settings.rate_hz)
        try:
            first = reader.read()
        except BaseException:
            reader.close()
            raise
        if first is None:
            reader.close()
            what = "the camera delivers no images" if self.media.live else "no frames in the video"
            raise MediaError(f"{self.name}: {what}")
        return reader

    def close(self) -> None:
        """Release the medium and the estimator (also done when the source is collected)."""
        if self._reader is not None:
            self._reader.close()
            self._reader = None
        if self._preview is not None:
            self._preview.close()
        self._closer()

    def frames(self) -> Iterator[SkeletonFrame]:
        """The frames of the medium from its first image (a file starts again each call)."""
        with media_errors():
            yield from self._frames()

    def _frames(self) -> Iterator[SkeletonFrame]:
        if self.media.live:
            # The image read at start only showed that the camera delivers: it is old now.
            if self._reader is None:
                raise MediaError(f"{self.name}: a camera cannot be replayed")
            reader = self._reader
        else:
            # Read again from the start, so that every image's decoding time is its own.
            if self._reader is not None:
                self._reader.close()
            reader = open_reader(self.media, rate_hz=self.settings.rate_hz)
        self._reader = None
        self._estimator.reset()  # a run does not start from the previous run's person
        self.stats = stats = PoseStats()
        grabber = LatestImage(reader) if self.media.live else None
        ended = False
        played = self.settings.realtime and grabber is None
        start_ns = first_t_s = None
        try:
            image = grabber.take() if grabber is not None else reader.read()
            while image is not None:
                if played:  # as a camera would deliver it: at its time in the file
                    if start_ns is None or first_t_s is None:
                        start_ns, first_t_s = time.monotonic_ns(), image.t_s
                    image = _at_its_time(image, start_ns + round((image.t_s - first_t_s) * 1e9))
                yield self._frame(image, stats)
                image = grabber.take() if grabber is not None else reader.read()
                if grabber is not None:
                    stats.stale = grabber.stale
            ended = True
        finally:
            if grabber is not None:
                grabber.close()
                stats.stale = grabber.stale
            reader.close()
            self._log_end(stats, gone=ended and self.media.live)

    def _frame(self, image: CapturedImage, stats: PoseStats) -> CapturedFrame:
        landmarks = self._estimator.estimate(image.rgb)
        estimated_ns = time.monotonic_ns()
        stats.images += 1
        points = {}
        if landmarks is not None:
            height, width = image.rgb.shape[:2]
            camera = PinholeCamera(
                width_px=width, height_px=height, hfov_deg=self.settings.camera.hfov_deg
            )
            points = skeleton_points(landmarks, camera, self.settings.camera.min_visibility)
        if not points:
            stats.without_person += 1
        if self._preview is not None:
            self._preview.offer(image, landmarks, self.settings.camera.min_visibility)
        return CapturedFrame(
            t_s=image.t_s, joints=points, capture_ns=image.capture_ns, estimated_ns=estimated_ns
        )

    def _log_end(self, stats: PoseStats, *, gone: bool) -> None:
        if gone:
            logger.warning(
                "%s: the camera stopped delivering images (unplugged?): the source ends",
                self.name,
            )
        stale = f", {stats.stale} stale images dropped" if self.media.live else ""
        if stats.without_person == stats.images:
            logger.warning(
                "%s: no person in any of the %d images%s", self.name, stats.images, stale
            )
        elif stats.without_person:
            logger.warning(
                "%s: %d of %d images without a person (no frame for them)%s",
                self.name,
                stats.without_person,
                stats.images,
                stale,
            )
        else:
            logger.info("%s: a person in all %d images%s", self.name, stats.images, stale)


def _at_its_time(image: CapturedImage, deadline_ns: int) -> CapturedImage:
    """The image once its moment has come (sleeping until then), captured at that moment."""
    remaining_ns = deadline_ns - time.monotonic_ns()
    if remaining_ns > 0:
        time.sleep(remaining_ns / 1e9)
    return dataclasses.replace(image, capture_ns=time.monotonic_ns())
