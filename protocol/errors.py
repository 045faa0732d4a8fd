"""Exceptions of the wire protocol; the tree is drawn in the package docstring."""


class ProtocolError(Exception):
    """Root of every error the protocol raises."""


class PacketSizeError(ProtocolError):
    """decode() was given other than exactly PACKET_SIZE bytes."""


class InvalidPacketError(ProtocolError):
    """A packet whose framing is intact but a field is not acceptable; it may be skipped."""


class NonFiniteValueError(InvalidPacketError):
    """A value is NaN or ±inf; `index` says which (0-based)."""

    def __init__(self, message: str, *, seq: int, index: int) -> None:
        super().__init__(message)
        self.seq = seq
        self.index = index


class ValueCountError(InvalidPacketError):
    """A packet was built with other than exactly 6 values."""


class ValueTypeError(InvalidPacketError):
    """A packet was built with values that are not real numbers (None, a string, bytes, a bool)."""


class SequenceRangeError(InvalidPacketError):
    """A packet was built with a seq that does not fit an unsigned 64-bit integer."""


class InvalidValuesError(InvalidPacketError):
    """Finite values that break their mode's layout (``protocol.layouts``): a ``w`` posture
    other than 0 or 1, a speed beyond NAO's limits."""


class StreamUsageError(ProtocolError):
    """A PacketStream used outside its contract: a mark with no packet waiting, a take() with the
    last packet not marked, no mode to accept."""


class FramingError(ProtocolError):
    """The byte stream has lost its alignment: the caller must drop the link."""


class InvalidModeError(FramingError):
    """The mode byte is no ``Mode``; `mode_byte` is what was found (-1: not a byte at all)."""

    def __init__(self, message: str, *, mode_byte: int) -> None:
        super().__init__(message)
        self.mode_byte = mode_byte


class StateStreamError(ProtocolError):
    """Root of the errors of the state stream and its override messages (``protocol.state``)."""


class MessageSizeError(StateStreamError):
    """decode was given other than exactly one message's bytes."""


class InvalidMessageError(StateStreamError):
    """A well-framed message with a bad field; it has been consumed and may be skipped."""


class UnknownVersionError(StateStreamError, FramingError):
    """The version byte is not one this reader knows: the message length, hence the framing, is
    unknown; `version` is the byte found."""

    def __init__(self, message: str, *, version: int) -> None:
        super().__init__(message)
        self.version = version
