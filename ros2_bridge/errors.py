"""The bridge's errors (the wire layer's are `ros2_wire.errors`').

Error tree::

    BridgeError                root of this package's errors
    └── FoxgloveServerError    the Foxglove WebSocket server cannot listen
"""

from __future__ import annotations


class BridgeError(Exception):
    """Root of the bridge's errors."""


class FoxgloveServerError(BridgeError):
    """The Foxglove WebSocket server cannot listen where it was asked to."""
