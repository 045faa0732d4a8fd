"""The ROS 2 wire layer's errors.

Error tree::

    Ros2WireError              root of this package's errors
    ├── MessageTypeError       a message definition that cannot be read, bytes that are no message
    ├── ZenohSessionError      the zenoh session cannot open, or an endpoint cannot be reached
    └── RclpyError             rclpy cannot load or start here (not installed, an unknown
        │                      RMW_IMPLEMENTATION, rcl refusing the node)
        └── MessageUnavailable a message type whose Python package is not importable
                               (``ros2_wire.rclpy_node``)
"""

from __future__ import annotations


class Ros2WireError(Exception):
    """Root of the ROS 2 wire layer's errors."""


class MessageTypeError(Ros2WireError):
    """A message definition that cannot be read, or bytes that are not the message."""


class ZenohSessionError(Ros2WireError):
    """The zenoh session cannot open with this configuration, or its endpoint is unreachable."""


class RclpyError(Ros2WireError):
    """rclpy cannot load or start here: not installed, an unknown middleware, rcl refusing."""


class MessageUnavailable(RclpyError):
    """A message type whose Python package does not import here (no wheel, not sourced)."""
