"""Exceptions of the ROS-PC side.

Error tree::

    TeleopServerError         root
    ├── SkeletonError         a skeleton frame that cannot be built (also a ValueError)
    ├── SourceError           a skeleton source cannot be read (names the file and line)
    │   ├── MediaError        a camera, video or image folder cannot be opened or decoded
    │   │                     (also the media readers' `media.errors.MediaError`)
    │   └── Ros2Error         a ROS 2 topic that is none, a node or session that cannot be opened
    ├── RetargetError         a retargeting configuration that cannot work
    └── ServerError           the TCP server cannot start or run (port in use, bad host)

The send log and the frame log are `run_files`' (their errors in its tree). The media readers
and the pinhole camera are `media`'s: the sources map their errors to `MediaError` here
(`media_errors`), with the same message.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import media.errors


class TeleopServerError(Exception):
    """Root of every error of teleop_server."""


class SkeletonError(TeleopServerError, ValueError):
    """A skeleton frame that cannot be built: unknown name, wrong shape, non-finite number."""


class SourceError(TeleopServerError):
    """A skeleton source cannot be opened or read; the message names the file (and line)."""


class MediaError(SourceError, media.errors.MediaError):
    """A camera that cannot be opened, a video or an image that cannot be decoded: the message
    names the source and the reason. At start it is a usage error (the flag names a bad input)."""


@contextmanager
def media_errors() -> Iterator[None]:
    """A `media` error raised inside the block becomes the server's `MediaError`, the same
    message, chained: the boundary between the media readers and the sources."""
    try:
        yield
    except MediaError:
        raise
    except media.errors.MediaError as exc:
        raise MediaError(str(exc)) from exc


class Ros2Error(SourceError):
    """A ``ros2:`` source that cannot be used: a topic that is no absolute topic name, a zenoh
    endpoint that does not answer, a node rcl refuses. At start it is a usage error (the flags
    name a source that cannot be reached)."""


class RetargetError(TeleopServerError):
    """A retargeting configuration that cannot work."""


class ServerError(TeleopServerError):
    """The TCP server cannot start or keep running."""
