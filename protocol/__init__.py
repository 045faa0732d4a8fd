"""The 57-byte teleoperation packet, sans-IO (SPEC section 2).

Bytes in, packets out; packets in, bytes out. This package imports no socket, asyncio or clock,
so both processes share it and it is tested byte by byte without a network.

Error tree::

    ProtocolError                  root: nothing else escapes decode()
    ├── PacketSizeError            decode() given other than exactly 57 bytes
    ├── InvalidPacketError         a well-framed packet with a bad field (framing intact)
    │   ├── NonFiniteValueError    a value is NaN or ±inf (says which)
    │   ├── ValueCountError        not exactly 6 values (construction only)
    │   ├── ValueTypeError         a value that is not a real number (construction only)
    │   └── SequenceRangeError     seq outside 0 … 2**64-1 (construction only)
    └── FramingError               the stream can no longer be trusted to be aligned
        └── InvalidModeError       the mode byte is neither 'j' nor 'i'
"""

from protocol.bulk import PACKET_DTYPE, decode_many, valid_mask
from protocol.errors import (
    FramingError,
    InvalidModeError,
    InvalidPacketError,
    NonFiniteValueError,
    PacketSizeError,
    ProtocolError,
    SequenceRangeError,
    ValueCountError,
    ValueTypeError,
)
from protocol.packet import (
    PACKET_FORMAT,
    PACKET_SIZE,
    PACKET_STRUCT,
    SEQ_MAX,
    VALUE_COUNT,
    Mode,
    Packet,
    decode,
    encode,
)
from protocol.reader import PacketReader

__all__ = [
    "PACKET_DTYPE",
    "PACKET_FORMAT",
    "PACKET_SIZE",
    "PACKET_STRUCT",
    "SEQ_MAX",
    "VALUE_COUNT",
    "FramingError",
    "InvalidModeError",
    "InvalidPacketError",
    "Mode",
    "NonFiniteValueError",
    "Packet",
    "PacketReader",
    "PacketSizeError",
    "ProtocolError",
    "SequenceRangeError",
    "ValueCountError",
    "ValueTypeError",
    "decode",
    "decode_many",
    "encode",
    "valid_mask",
]
