"""The packet value, its layout and the single-packet codec (SPEC section 2).

Layout, little-endian, no padding, byte-identical to the LPC's C reader::

    #pragma pack(1)
    struct { uint64_t seq; double v[6]; char mode; };   /* 57 bytes */
"""

from __future__ import annotations

import enum
import math
import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from numbers import Real

from protocol.errors import (
    InvalidModeError,
    NonFiniteValueError,
    PacketSizeError,
    SequenceRangeError,
    ValueCountError,
    ValueTypeError,
)

PACKET_FORMAT = "<Q6dc"
PACKET_STRUCT = struct.Struct(PACKET_FORMAT)
PACKET_SIZE = 57
VALUE_COUNT = 6
SEQ_MAX = 2**64 - 1
# Offset of the mode byte: after the 8-byte seq and the 6 doubles.
MODE_OFFSET = 8 + 8 * VALUE_COUNT

if PACKET_STRUCT.size != PACKET_SIZE:  # pragma: no cover - a broken edit of the format
    raise ImportError(f"packet layout {PACKET_FORMAT!r} is {PACKET_STRUCT.size} bytes, not 57")


class Mode(enum.StrEnum):
    """What the six values mean: the mode byte is the member's ASCII value (SPEC section 2).

    Each robot has modes of its own and a stream accepts only its robot's (``COMAU_MODES``,
    ``NAO_MODES``): a packet for one robot is a bad mode to another, so it can never move it.
    """

    JOINTS = "j"
    """Comau, 0x6A: direct joint remapping, joint angles 1..6 in radians (thesis 4.2.3)."""
    CARTESIAN = "i"
    """Comau, 0x69: inverse kinematics: flange x, y, z in mm, then ZYZ phi, theta, psi in deg."""
    ARM_ANGLES = "a"
    """NAO, 0x61: arm angles (the NAO issue defines the six values)."""
    WALKING = "w"
    """NAO, 0x77: walking and posture (the NAO issue defines the six values)."""

    @property
    def byte(self) -> bytes:
        """The mode byte on the wire (one byte)."""
        return _BYTE_BY_MODE[self]


_MODE_BY_BYTE: dict[bytes, Mode] = {m.value.encode("ascii"): m for m in Mode}
_BYTE_BY_MODE: dict[Mode, bytes] = {m: m.value.encode("ascii") for m in Mode}

COMAU_MODES = frozenset({Mode.JOINTS, Mode.CARTESIAN})
"""The modes a Comau client accepts (SPEC section 2)."""
NAO_MODES = frozenset({Mode.ARM_ANGLES, Mode.WALKING})
"""The modes a NAO client accepts."""


def mode_names(modes: frozenset[Mode]) -> str:
    """``'i' or 'j'``: the accepted modes, for messages."""
    names = [repr(m.value) for m in sorted(modes)]
    return " or ".join(names) if len(names) < 3 else ", ".join(names[:-1]) + " or " + names[-1]


@dataclass(frozen=True, slots=True, kw_only=True)
class Packet:
    """One target: validated on construction, so a Packet in hand is always sendable."""

    seq: int
    values: tuple[float, ...]
    mode: Mode

    def __post_init__(self) -> None:
        if isinstance(self.seq, bool) or not isinstance(self.seq, int):
            raise SequenceRangeError(f"seq must be an int, got {type(self.seq).__name__}")
        if not 0 <= self.seq <= SEQ_MAX:
            raise SequenceRangeError(f"seq {self.seq} is outside 0 … 2**64-1")
        values = _real_values(self.values, self.seq)
        for index, value in enumerate(values):
            if not math.isfinite(value):
                raise NonFiniteValueError(
                    f"value {index} of packet seq={self.seq} is {value!r}",
                    seq=self.seq,
                    index=index,
                )
        object.__setattr__(self, "values", values)
        try:
            mode = self.mode if type(self.mode) is Mode else Mode(self.mode)
        except ValueError as exc:
            raise InvalidModeError(
                f"mode must be one of {mode_names(frozenset(Mode))}, got {self.mode!r}",
                mode_byte=ord(self.mode[0]) if isinstance(self.mode, str) and self.mode else -1,
            ) from exc
        object.__setattr__(self, "mode", mode)


def _real_values(raw: object, seq: int) -> tuple[float, ...]:
    """`raw` as 6 floats; a string, bytes, bool or non-number is a ValueTypeError, not a guess."""
    # str and bytes are iterable (of characters, of ints): "123456" must not become 6 values.
    if isinstance(raw, str | bytes | bytearray | memoryview) or not isinstance(raw, Iterable):
        raise ValueTypeError(f"values must be a sequence of 6 numbers, got {type(raw).__name__}")
    items: tuple[object, ...] = tuple(raw)
    if len(items) != VALUE_COUNT:
        raise ValueCountError(f"a packet carries exactly 6 values, got {len(items)}")
    floats: list[float] = []
    for index, item in enumerate(items):
        if type(item) is float:  # what callers pass: skip the costlier abstract-class check
            floats.append(item)
            continue
        # numbers.Real admits int, float, Fraction and numpy's numeric scalars; a bool is an int
        # to Python but never a meaningful joint angle or coordinate.
        if isinstance(item, bool) or not isinstance(item, Real):
            raise ValueTypeError(f"value {index} must be a real number, got {type(item).__name__}")
        try:
            floats.append(float(item))
        except OverflowError as exc:  # an int or Fraction beyond the float range
            raise NonFiniteValueError(
                f"value {index} of packet seq={seq} does not fit a double", seq=seq, index=index
            ) from exc
    return tuple(floats)


_pack = PACKET_STRUCT.pack


def encode(packet: Packet) -> bytes:
    """The 57 bytes of `packet`."""
    return _pack(packet.seq, *packet.values, _BYTE_BY_MODE[packet.mode])


def pack(seq: int, values: Sequence[float], mode: Mode | bytes) -> bytes:
    """The 57 bytes of these fields, unvalidated: for a sender's hot path and for test peers.

    ``mode`` is a ``Mode`` or a raw mode byte (a test peer sends bad ones on purpose); values are
    packed as given, NaN and ±inf included. Build a ``Packet`` and ``encode`` it to validate.
    """
    return _pack(seq, *values, _BYTE_BY_MODE[mode] if isinstance(mode, Mode) else mode)


def decode(data: bytes | bytearray | memoryview) -> Packet:
    """Exactly one packet from exactly 57 bytes; anything wrong raises a ProtocolError."""
    if len(data) != PACKET_SIZE:
        raise PacketSizeError(f"a packet is {PACKET_SIZE} bytes, got {len(data)}")
    return _decode_unchecked(data)


# Hot-path bindings, looked up once (decode runs per packet, thousands of times a second).
_unpack_from = PACKET_STRUCT.unpack_from
_isfinite = math.isfinite
_new_object = object.__new__
# The slot descriptors of the frozen Packet: writing through them is what object.__setattr__
# does, without its attribute lookup; used only on values validated just before.
_set_seq = Packet.__dict__["seq"].__set__
_set_values = Packet.__dict__["values"].__set__
_set_mode = Packet.__dict__["mode"].__set__


def _decode_unchecked(data: bytes | bytearray | memoryview, offset: int = 0) -> Packet:
    seq, v0, v1, v2, v3, v4, v5, mode_byte = _unpack_from(data, offset)
    mode = _MODE_BY_BYTE.get(mode_byte)
    if mode is None:
        raise InvalidModeError(
            f"mode byte 0x{mode_byte[0]:02x} of packet seq={seq} is no known mode: framing lost",
            mode_byte=mode_byte[0],
        )
    values = (v0, v1, v2, v3, v4, v5)
    # One test for all six: a NaN or an infinity makes the sum non-finite. The converse does not
    # hold (finite values near 1e308 can overflow the sum), so a non-finite sum is confirmed value
    # by value, which also finds the index to report.
    if not _isfinite(v0 + v1 + v2 + v3 + v4 + v5):
        for index, value in enumerate(values):
            if not _isfinite(value):
                raise NonFiniteValueError(
                    f"value {index} of packet seq={seq} is {value!r}", seq=seq, index=index
                )
    # Validated above: skip __post_init__'s second pass on the hot path.
    packet: Packet = _new_object(Packet)
    _set_seq(packet, seq)
    _set_values(packet, values)
    _set_mode(packet, mode)
    return packet
