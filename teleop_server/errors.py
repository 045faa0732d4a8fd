"""Exceptions of the ROS-PC side.

Error tree::

    TeleopServerError         root
    ├── SourceError           a skeleton source cannot be read (names the file and line)
    │   └── MediaError        a camera, video or image folder cannot be opened or decoded
    ├── RetargetError         a retargeting configuration that cannot work
    └── ServerError           the TCP server cannot start or run (port in use, bad host)
"""


class TeleopServerError(Exception):
    """Root of every error of teleop_server."""


class SourceError(TeleopServerError):
    """A skeleton source cannot be opened or read; the message names the file (and line)."""


class MediaError(SourceError):
    """A camera that cannot be opened, a video or an image that cannot be decoded: the message
    names the source and the reason. At start it is a usage error (the flag names a bad input)."""


class RetargetError(TeleopServerError):
    """A retargeting configuration that cannot work."""


class ServerError(TeleopServerError):
    """The TCP server cannot start or keep running."""
