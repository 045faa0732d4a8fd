"""The bridge's errors.

Error tree::

    BridgeError                root of this package's errors
    ├── MessageTypeError       a message definition that cannot be read or a message not encodable
    ├── ZenohSessionError      the zenoh session cannot open, or an endpoint cannot be reached
    └── FoxgloveServerError    the Foxglove WebSocket server cannot listen
"""

from __future__ import annotations


class BridgeError(Exception):
    """Root of the bridge's errors."""


class MessageTypeError(BridgeError):
    """A message definition that cannot be read, or a message that cannot be encoded."""


class ZenohSessionError(BridgeError):
    """The zenoh session cannot open with this configuration, or its endpoint is unreachable."""


class FoxgloveServerError(BridgeError):
    """The Foxglove WebSocket server cannot listen where it was asked to."""
