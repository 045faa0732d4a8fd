"""The 57-byte teleoperation packet, sans-IO (SPEC section 2): the one place that knows the wire.

Bytes in, packets out; packets in, bytes out. This package imports no socket, asyncio or clock,
so both processes share it and it is tested byte by byte without a network.

- ``packet``: the layout (``PACKET_STRUCT``, ``PACKET_SIZE``, ``VALUE_COUNT``), the ``Mode`` enum
  (every robot's mode bytes; ``COMAU_MODES``, ``NAO_MODES``), the ``Packet`` value, ``encode``,
  ``decode`` and the unvalidated ``pack``.
- ``stream``: ``PacketStream``, the receiving end: reassembly, validation against the accepted
  modes, the seq rules and the accounting of SPEC section 7.
- ``counters``: ``StreamCounters`` and ``Outcome``, what a stream counts and makes of a packet.
- ``bulk``: numpy decoding of many packets, and the stream's vectorised path.
- ``state``: the client's state stream and its override messages (their own layouts).

Error tree::

    ProtocolError                  root: nothing else escapes decode() or a PacketStream
    ├── PacketSizeError            decode() given other than exactly 57 bytes
    ├── InvalidPacketError         a well-framed packet with a bad field (framing intact)
    │   ├── NonFiniteValueError    a value is NaN or ±inf (says which)
    │   ├── ValueCountError        not exactly 6 values (construction only)
    │   ├── ValueTypeError         a value that is not a real number (construction only)
    │   └── SequenceRangeError     seq outside 0 … 2**64-1 (construction only)
    ├── StreamUsageError           a PacketStream used outside its contract (a caller's bug)
    └── FramingError               the stream can no longer be trusted to be aligned
        └── InvalidModeError       decode(): the mode byte is no Mode; Packet(): mode is no Mode
"""

from protocol.bulk import PACKET_DTYPE, decode_many, valid_mask
from protocol.counters import Outcome, StreamCounters
from protocol.errors import (
    FramingError,
    InvalidModeError,
    InvalidPacketError,
    NonFiniteValueError,
    PacketSizeError,
    ProtocolError,
    SequenceRangeError,
    StreamUsageError,
    ValueCountError,
    ValueTypeError,
)
from protocol.packet import (
    COMAU_MODES,
    MODE_OFFSET,
    NAO_MODES,
    PACKET_FORMAT,
    PACKET_SIZE,
    PACKET_STRUCT,
    SEQ_MAX,
    VALUE_COUNT,
    Mode,
    Packet,
    decode,
    encode,
    mode_names,
    pack,
)
from protocol.stream import SCALAR_BATCH_MAX, PacketStream

__all__ = [
    "COMAU_MODES",
    "MODE_OFFSET",
    "NAO_MODES",
    "PACKET_DTYPE",
    "PACKET_FORMAT",
    "PACKET_SIZE",
    "PACKET_STRUCT",
    "SCALAR_BATCH_MAX",
    "SEQ_MAX",
    "VALUE_COUNT",
    "FramingError",
    "InvalidModeError",
    "InvalidPacketError",
    "Mode",
    "NonFiniteValueError",
    "Outcome",
    "Packet",
    "PacketSizeError",
    "PacketStream",
    "ProtocolError",
    "SequenceRangeError",
    "StreamCounters",
    "StreamUsageError",
    "ValueCountError",
    "ValueTypeError",
    "decode",
    "decode_many",
    "encode",
    "mode_names",
    "pack",
    "valid_mask",
]
