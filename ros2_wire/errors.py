"""The ROS 2 wire layer's errors.

Error tree::

    Ros2WireError              root of this package's errors
    ├── MessageTypeError       a message definition that cannot be read, bytes that are no message
    └── ZenohSessionError      the zenoh session cannot open, or an endpoint cannot be reached
"""

from __future__ import annotations


class Ros2WireError(Exception):
    """Root of the ROS 2 wire layer's errors."""


class MessageTypeError(Ros2WireError):
    """A message definition that cannot be read, or bytes that are not the message."""


class ZenohSessionError(Ros2WireError):
    """The zenoh session cannot open with this configuration, or its endpoint is unreachable."""
