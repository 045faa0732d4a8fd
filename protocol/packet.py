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
from numbers import Real
from typing import Any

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
    """Comau, 0x6A: direct joint remapping, joint angles 1..6 in radians (thesis 4.2.3;
    ``protocol.layouts.JOINT_VALUE_NAMES``)."""
    CARTESIAN = "i"
    """Comau, 0x69: inverse kinematics: flange x, y, z in mm, then ZYZ phi, theta, psi in deg
    (``protocol.layouts.X_MM`` … ``PSI_DEG``)."""
    ARM_ANGLES = "a"
    """NAO, 0x61: both arms' angles in radians, left arm first
    (``protocol.layouts.ARM_VALUE_NAMES``)."""
    WALKING = "w"
    """NAO, 0x77: walking velocity and posture, ``[vx, vy, omega, posture, 0, 0]``
    (``protocol.layouts.WalkCommand``)."""

    @property
    def byte(self) -> bytes:
        """The mode byte on the wire (one byte)."""
        return _BYTE_BY_MODE[self]


_MODE_BY_BYTE: dict[bytes, Mode] = {m.value.encode("ascii"): m for m in Mode}
# Keyed by Mode | bytes so that pack() can pass a raw byte through the same lookup.
_BYTE_BY_MODE: dict[Mode | bytes, bytes] = {m: m.value.encode("ascii") for m in Mode}

COMAU_MODES = frozenset({Mode.JOINTS, Mode.CARTESIAN})
"""The modes a Comau client accepts (SPEC section 2)."""
NAO_MODES = frozenset({Mode.ARM_ANGLES, Mode.WALKING})
"""The modes a NAO client accepts."""


def mode_names(modes: frozenset[Mode]) -> str:
    """``'i' or 'j'``: the accepted modes, for messages."""
    names = [repr(m.value) for m in sorted(modes)]
    return " or ".join(names) if len(names) < 3 else ", ".join(names[:-1]) + " or " + names[-1]


class Packet:
    """One target: validated on construction, so a Packet in hand is always sendable.

    An immutable value, compared and hashed by its fields, built keyword-only
    (``Packet(seq=..., values=..., mode=...)``). Not a dataclass, for speed: ``decode`` makes one
    per packet, and a frozen dataclass costs more to build than unpacking the 57 bytes does
    (``benchmarks/bench_protocol.py``). The packet keeps its wire fields as ``PACKET_STRUCT``
    unpacks them (seq, six values, the mode byte) and its ``Mode``, in private slots that
    ``decode`` fills directly with what it has just validated; the fields are read-only properties.
    """

    __slots__ = ("_fields", "_mode")
    __match_args__ = ("seq", "values", "mode")

    _fields: tuple[Any, ...]
    _mode: Mode

    def __init__(self, *, seq: int, values: Iterable[float], mode: Mode | str) -> None:
        if isinstance(seq, bool) or not isinstance(seq, int):
            raise SequenceRangeError(f"seq must be an int, got {type(seq).__name__}")
        if not 0 <= seq <= SEQ_MAX:
            raise SequenceRangeError(f"seq {seq} is outside 0 … 2**64-1")
        floats = _real_values(values, seq)
        for index, value in enumerate(floats):
            if not math.isfinite(value):
                raise NonFiniteValueError(
                    f"value {index} of packet seq={seq} is {value!r}", seq=seq, index=index
                )
        try:
            checked = mode if type(mode) is Mode else Mode(mode)
        except ValueError as exc:
            raise InvalidModeError(
                f"mode must be one of {mode_names(frozenset(Mode))}, got {mode!r}",
                mode_byte=ord(mode[0]) if isinstance(mode, str) and mode else -1,
            ) from exc
        self._fields = (seq, *floats, _BYTE_BY_MODE[checked])
        self._mode = checked

    @property
    def seq(self) -> int:
        """Sequence number, 0 … 2**64-1."""
        seq: int = self._fields[0]
        return seq

    @property
    def values(self) -> tuple[float, ...]:
        """The six finite values; what they mean depends on ``mode``."""
        values: tuple[float, ...] = self._fields[1:7]
        return values

    @property
    def mode(self) -> Mode:
        """What the values mean."""
        return self._mode

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Packet):
            return NotImplemented
        return self._fields == other._fields

    def __hash__(self) -> int:
        return hash(self._fields)

    def __repr__(self) -> str:
        return f"Packet(seq={self.seq!r}, values={self.values!r}, mode={self._mode!r})"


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
_mode_byte_of = _BYTE_BY_MODE.get


def encode(packet: Packet) -> bytes:
    """The 57 bytes of `packet`."""
    return _pack(*packet._fields)


def pack(seq: int, values: Sequence[float], mode: Mode | bytes) -> bytes:
    """The 57 bytes of these fields, unvalidated: for a sender's hot path and for test peers.

    ``mode`` is a ``Mode`` or a raw mode byte (a test peer sends bad ones on purpose); values are
    packed as given, NaN and ±inf included. Build a ``Packet`` and ``encode`` it to validate.
    """
    # A raw byte is no key of the table (bytes never equal str), so it passes through as it is.
    return _pack(seq, *values, _mode_byte_of(mode, mode))


_SEQ_INTO = struct.Struct("<Q").pack_into  # the seq field: the first 8 bytes of a packet


def write_seq(packet: bytearray | memoryview, seq: int) -> None:
    """Overwrite the seq field of packed packet bytes in place (unvalidated, like `pack`): a
    sender that packs its packets once and resends them with new sequence numbers."""
    _SEQ_INTO(packet, 0, seq)


class _WirePacket(Packet):
    """A Packet that ``decode`` fills with fields it has just validated: no second pass."""

    __slots__ = ()
    __init__ = object.__init__  # built empty, filled by decode


# Hot-path bindings, looked up once (decode runs per packet, thousands of times a second).
_unpack = PACKET_STRUCT.unpack
_struct_error = struct.error


def decode(data: bytes | bytearray | memoryview) -> Packet:
    """Exactly one packet from exactly 57 bytes; anything wrong raises a ProtocolError.

    Every ``Mode`` is accepted (the wire knows every robot's); a ``PacketStream`` accepts only
    its robot's modes.
    """
    try:
        fields = _unpack(data)
        mode = _MODE_BY_BYTE[fields[7]]
    except _struct_error as exc:
        raise PacketSizeError(f"a packet is {PACKET_SIZE} bytes, got {len(data)}") from exc
    except KeyError:
        raise _bad_mode(fields) from None
    # One test for all six: x - x is 0.0 for a finite x and NaN for NaN or ±inf, and a NaN or an
    # infinity makes the sum non-finite. The converse does not hold (finite values near 1e308
    # can overflow the sum), so a non-finite sum is confirmed value by value.
    total = fields[1] + fields[2] + fields[3] + fields[4] + fields[5] + fields[6]
    if total - total != 0.0:
        _check_finite(fields)
    packet: Packet = _WirePacket()
    packet._fields = fields
    packet._mode = mode
    return packet


def packet_of_fields(fields: tuple[Any, ...]) -> Packet:
    """The Packet of ``PACKET_STRUCT`` fields its caller has validated (finite, a known mode)."""
    packet: Packet = _WirePacket()
    packet._fields = fields
    packet._mode = _MODE_BY_BYTE[fields[7]]
    return packet


def _bad_mode(fields: tuple[Any, ...]) -> InvalidModeError:
    seq, mode_byte = fields[0], fields[7]
    return InvalidModeError(
        f"mode byte 0x{mode_byte[0]:02x} of packet seq={seq} is no known mode: framing lost",
        mode_byte=mode_byte[0],
    )


def _check_finite(fields: tuple[Any, ...]) -> None:
    """Raise NonFiniteValueError naming the first value that is NaN or ±inf, if one is."""
    seq = fields[0]
    for index, value in enumerate(fields[1:7]):
        if not math.isfinite(value):
            raise NonFiniteValueError(
                f"value {index} of packet seq={seq} is {value!r}", seq=seq, index=index
            )
