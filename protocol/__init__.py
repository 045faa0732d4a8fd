"""The 57-byte teleoperation packet, sans-IO (SPEC section 2): the one place that knows the wire.

Bytes in, packets out; packets in, bytes out. This package imports no socket, asyncio or clock,
so both processes share it and it is tested byte by byte without a network.

- ``packet``: the layout (``PACKET_STRUCT``, ``PACKET_SIZE``, ``VALUE_COUNT``), the ``Mode`` enum
  (every robot's mode bytes; ``COMAU_MODES``, ``NAO_MODES``), the ``Packet`` value, ``encode``,
  ``decode``, the unvalidated ``pack`` and ``write_seq`` (a packed packet's seq rewritten).
- ``layouts``: what each mode's six values mean (``j`` joints, ``i`` pose, ``a`` NAO's arms, ``w``
  NAO's walk: ``WalkCommand``), for the sender and the receiver alike.
- ``stream``: ``PacketStream``, the receiving end: reassembly in a bounded buffer, validation
  against the accepted modes, the seq rules and the accounting of SPEC section 7.
- ``counters``: ``StreamCounters`` and ``Outcome``, what a stream counts and makes of a packet.
- ``bulk``: numpy decoding of many packets, and the stream's vectorised path.
- ``state``: the client's state stream (versions 1 and 2) and its override messages (their own
  layouts); ``message_reader``: their stream reader, the length from the version byte.
- ``errors``: every exception of the package, one tree.

Error tree::

    ProtocolError                  root: nothing else escapes decode(), a stream or a reader
    ├── PacketSizeError            decode() given other than exactly 57 bytes
    ├── InvalidPacketError         a well-framed packet with a bad field (framing intact)
    │   ├── NonFiniteValueError    a value is NaN or ±inf (says which)
    │   ├── ValueCountError        not exactly 6 values (construction only)
    │   ├── ValueTypeError         a value that is not a real number (construction only)
    │   ├── SequenceRangeError     seq outside 0 … 2**64-1 (construction only)
    │   └── InvalidValuesError     finite values that break their mode's layout (a w posture 0.5)
    ├── StreamUsageError           a PacketStream used outside its contract (a caller's bug)
    ├── FramingError               the stream can no longer be trusted to be aligned
    │   ├── InvalidModeError       decode(): the mode byte is no Mode; Packet(): mode is no Mode
    │   └── UnknownVersionError    a state or override message of an unknown version (also a
    │                              StateStreamError): its length, so the framing, is unknown
    └── StateStreamError           the state stream and its override messages (protocol.state)
        ├── MessageSizeError       decode given other than exactly one message's bytes
        ├── InvalidMessageError    well framed, a bad field: skippable, the stream is aligned
        └── UnknownVersionError    (above)
"""

from protocol.bulk import PACKET_DTYPE, decode_many, valid_mask
from protocol.counters import Outcome, StreamCounters
from protocol.errors import (
    FramingError,
    InvalidMessageError,
    InvalidModeError,
    InvalidPacketError,
    InvalidValuesError,
    MessageSizeError,
    NonFiniteValueError,
    PacketSizeError,
    ProtocolError,
    SequenceRangeError,
    StateStreamError,
    StreamUsageError,
    UnknownVersionError,
    ValueCountError,
    ValueTypeError,
)
from protocol.layouts import VALUE_LAYOUTS, ValueLayout, WalkCommand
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
    write_seq,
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
    "VALUE_LAYOUTS",
    "FramingError",
    "InvalidMessageError",
    "InvalidModeError",
    "InvalidPacketError",
    "InvalidValuesError",
    "MessageSizeError",
    "Mode",
    "NonFiniteValueError",
    "Outcome",
    "Packet",
    "PacketSizeError",
    "PacketStream",
    "ProtocolError",
    "SequenceRangeError",
    "StateStreamError",
    "StreamCounters",
    "StreamUsageError",
    "UnknownVersionError",
    "ValueCountError",
    "ValueLayout",
    "ValueTypeError",
    "WalkCommand",
    "decode",
    "decode_many",
    "encode",
    "mode_names",
    "pack",
    "valid_mask",
    "write_seq",
]
