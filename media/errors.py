"""The errors of the media readers and the camera model (tree in `media`)."""

from __future__ import annotations


class MediaError(Exception):
    """A camera that cannot be opened, a video or an image that cannot be decoded, a spec that
    names a camera badly: the message (one line) names the source and the reason."""


class CameraModelError(MediaError, ValueError):
    """A pinhole camera that cannot be: an image size or a field of view out of range."""
