"""The single-packet codec: golden bytes both ways, the C struct, construction and decode errors."""

from __future__ import annotations

import ctypes
import math
import pickle
import sys
from fractions import Fraction

import numpy as np
import pytest

from protocol import (
    PACKET_SIZE,
    SEQ_MAX,
    FramingError,
    InvalidModeError,
    InvalidPacketError,
    Mode,
    NonFiniteValueError,
    Packet,
    PacketSizeError,
    ProtocolError,
    SequenceRangeError,
    ValueCountError,
    ValueTypeError,
    decode,
    encode,
)
from tests.test_protocol_cases import GOLDEN, NON_FINITE_WIRE, Golden, with_value_bytes

GOOD_VALUES = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0)


class CPacket(ctypes.Structure):
    """``#pragma pack(1) struct { uint64_t seq; double v[6]; char mode; }`` as the LPC's C side."""

    _pack_ = 1
    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("v", ctypes.c_double * 6),
        ("mode", ctypes.c_char),
    ]


needs_little_endian = pytest.mark.skipif(
    sys.byteorder != "little", reason="the C struct is native; the wire is x86 little-endian"
)


# --- golden vectors, both directions ---------------------------------------------------------


@pytest.mark.parametrize("case", GOLDEN, ids=lambda case: case.name)
def test_encode_gives_the_golden_bytes(case: Golden) -> None:
    assert encode(case.packet) == case.wire


@pytest.mark.parametrize("case", GOLDEN, ids=lambda case: case.name)
def test_decode_of_the_golden_bytes_gives_the_packet(case: Golden) -> None:
    packet = decode(case.wire)
    assert packet == case.packet
    # == cannot tell 0.0 from -0.0: compare the signs too.
    signs = [math.copysign(1.0, v) for v in packet.values]
    assert signs == [math.copysign(1.0, v) for v in case.packet.values]
    assert type(packet.mode) is Mode


@pytest.mark.parametrize("case", GOLDEN, ids=lambda case: case.name)
def test_decode_accepts_bytearray_and_memoryview(case: Golden) -> None:
    assert decode(bytearray(case.wire)) == case.packet
    assert decode(memoryview(case.wire)) == case.packet


def test_encode_is_57_bytes() -> None:
    assert PACKET_SIZE == 57
    assert len(encode(Packet(seq=7, values=GOOD_VALUES, mode=Mode.JOINTS))) == 57


def test_negative_zero_keeps_its_sign_through_encode_and_decode() -> None:
    packet = decode(encode(Packet(seq=3, values=(-0.0,) * 6, mode=Mode.JOINTS)))
    assert all(math.copysign(1.0, v) == -1.0 for v in packet.values)


def test_subnormals_survive_bit_for_bit() -> None:
    subnormals = (5e-324, -5e-324, 1e-310, -1e-310, 2.225073858507201e-308, 4e-320)
    packet = decode(encode(Packet(seq=9, values=subnormals, mode=Mode.CARTESIAN)))
    assert packet.values == subnormals


# --- the C struct with #pragma pack(1) --------------------------------------------------------


def test_c_struct_is_57_bytes_with_fields_at_the_spec_offsets() -> None:
    assert ctypes.sizeof(CPacket) == PACKET_SIZE
    assert CPacket.seq.offset == 0
    assert CPacket.v.offset == 8
    assert CPacket.mode.offset == 56


@needs_little_endian
@pytest.mark.parametrize("case", GOLDEN, ids=lambda case: case.name)
def test_c_struct_gives_the_same_bytes_as_encode(case: Golden) -> None:
    c_packet = CPacket(
        seq=case.packet.seq,
        v=(ctypes.c_double * 6)(*case.packet.values),
        mode=case.packet.mode.value.encode("ascii"),
    )
    assert bytes(c_packet) == encode(case.packet) == case.wire


@needs_little_endian
@pytest.mark.parametrize("case", GOLDEN, ids=lambda case: case.name)
def test_c_struct_reads_the_fields_encode_wrote(case: Golden) -> None:
    c_packet = CPacket.from_buffer_copy(encode(case.packet))
    assert c_packet.seq == case.packet.seq
    assert tuple(c_packet.v) == case.packet.values
    assert c_packet.mode == case.packet.mode.value.encode("ascii")


# --- construction errors -----------------------------------------------------------------------


@pytest.mark.parametrize("seq", [-1, SEQ_MAX + 1, -(2**64), 2**100])
def test_seq_outside_uint64_is_rejected(seq: int) -> None:
    with pytest.raises(SequenceRangeError):
        Packet(seq=seq, values=GOOD_VALUES, mode=Mode.JOINTS)


@pytest.mark.parametrize("seq", [0, 1, SEQ_MAX])
def test_seq_at_the_uint64_bounds_is_accepted(seq: int) -> None:
    assert decode(encode(Packet(seq=seq, values=GOOD_VALUES, mode=Mode.JOINTS))).seq == seq


@pytest.mark.parametrize("seq", [True, False, 1.0, "1", None, np.uint64(1)])
def test_seq_that_is_not_a_plain_int_is_rejected(seq: object) -> None:
    with pytest.raises(SequenceRangeError):
        Packet(seq=seq, values=GOOD_VALUES, mode=Mode.JOINTS)  # type: ignore[arg-type]


@pytest.mark.parametrize("count", [0, 1, 5, 7, 12])
def test_other_than_six_values_is_rejected(count: int) -> None:
    with pytest.raises(ValueCountError, match=f"got {count}"):
        Packet(seq=1, values=(0.0,) * count, mode=Mode.JOINTS)


@pytest.mark.parametrize(
    "values",
    [
        (None, 0, 0, 0, 0, 0),
        ("1.5", 0, 0, 0, 0, 0),
        (0, 0, 0, 0, 0, b"x"),
        (0, 0, 0, 0, 0, object()),
        (0, 0, 1j, 0, 0, 0),
        (True, 0, 0, 0, 0, 0),
        (0, 0, 0, 0, 0, np.bool_(False)),
        "123456",
        b"123456",
        bytearray(6),
        5,
        None,
    ],
    ids=[
        "none",
        "numeric_string",
        "bytes_item",
        "object",
        "complex",
        "bool",
        "numpy_bool",
        "string_of_digits",
        "bytes_of_six",
        "bytearray",
        "int",
        "none_values",
    ],
)
def test_non_numeric_values_raise_a_protocol_error_not_type_error(values: object) -> None:
    with pytest.raises(ValueTypeError) as excinfo:
        Packet(seq=1, values=values, mode=Mode.JOINTS)  # type: ignore[arg-type]
    assert isinstance(excinfo.value, InvalidPacketError)
    assert isinstance(excinfo.value, ProtocolError)


def test_non_numeric_value_error_names_the_index() -> None:
    with pytest.raises(ValueTypeError, match="value 3"):
        Packet(seq=1, values=(0, 0, 0, "a", 0, 0), mode=Mode.JOINTS)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "values",
    [
        [0, 1, 2, 3, 4, 5],
        np.arange(6.0),
        np.arange(6, dtype=np.int32),
        (np.float32(0.5),) * 6,
        (Fraction(1, 3),) * 6,
        (x * 0.5 for x in range(6)),
    ],
    ids=["list_of_ints", "numpy_float_array", "numpy_int_array", "float32", "fraction", "gen"],
)
def test_real_number_values_are_accepted_and_stored_as_a_tuple_of_float(values: object) -> None:
    packet = Packet(seq=1, values=values, mode=Mode.JOINTS)  # type: ignore[arg-type]
    assert type(packet.values) is tuple
    assert all(type(v) is float for v in packet.values)
    assert len(packet.values) == 6


@pytest.mark.parametrize("index", range(6))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "minus_inf"])
def test_non_finite_value_is_rejected_at_construction_with_its_index(
    index: int, bad: float
) -> None:
    values = list(GOOD_VALUES)
    values[index] = bad
    with pytest.raises(NonFiniteValueError) as excinfo:
        Packet(seq=11, values=tuple(values), mode=Mode.JOINTS)
    assert excinfo.value.index == index
    assert excinfo.value.seq == 11


def test_an_int_beyond_the_double_range_is_rejected_as_non_finite() -> None:
    with pytest.raises(NonFiniteValueError) as excinfo:
        Packet(seq=1, values=(0, 0, 10**400, 0, 0, 0), mode=Mode.JOINTS)
    assert excinfo.value.index == 2


@pytest.mark.parametrize("mode", ["x", "J", "", "ji", b"j", 106, None])
def test_bad_mode_is_rejected_at_construction(mode: object) -> None:
    with pytest.raises(InvalidModeError):
        Packet(seq=1, values=GOOD_VALUES, mode=mode)  # type: ignore[arg-type]


@pytest.mark.parametrize("mode", ["j", "i"])
def test_mode_given_as_its_letter_becomes_the_enum(mode: str) -> None:
    packet = Packet(seq=1, values=GOOD_VALUES, mode=mode)  # type: ignore[arg-type]
    assert type(packet.mode) is Mode
    assert packet.mode.value == mode


def test_packet_is_frozen() -> None:
    packet = Packet(seq=1, values=GOOD_VALUES, mode=Mode.JOINTS)
    with pytest.raises(AttributeError):
        packet.seq = 2  # type: ignore[misc]


@pytest.mark.parametrize("case", GOLDEN, ids=lambda case: case.name)
def test_a_decoded_packet_is_the_same_immutable_value_as_the_one_built(case: Golden) -> None:
    """decode skips Packet's validation pass; what it returns must not differ in any way a user
    can see: equality, hash, repr, immutability, pickling."""
    decoded = decode(case.wire)
    assert isinstance(decoded, Packet)
    assert decoded == case.packet and hash(decoded) == hash(case.packet)
    assert repr(decoded) == repr(case.packet)
    assert (decoded.seq, decoded.values, decoded.mode) == (
        case.packet.seq,
        case.packet.values,
        case.packet.mode,
    )
    with pytest.raises(AttributeError):
        decoded.values = (0.0,) * 6  # type: ignore[misc]
    with pytest.raises(AttributeError):
        decoded.extra = 1  # type: ignore[attr-defined]
    assert pickle.loads(pickle.dumps(decoded)) == case.packet


def test_packets_differing_in_one_field_are_not_equal() -> None:
    base = Packet(seq=1, values=GOOD_VALUES, mode=Mode.JOINTS)
    assert base != Packet(seq=2, values=GOOD_VALUES, mode=Mode.JOINTS)
    assert base != Packet(seq=1, values=(9.0, *GOOD_VALUES[1:]), mode=Mode.JOINTS)
    assert base != Packet(seq=1, values=GOOD_VALUES, mode=Mode.CARTESIAN)
    assert base != (1, GOOD_VALUES, Mode.JOINTS)


def test_packet_fields_are_keyword_only() -> None:
    with pytest.raises(TypeError):
        Packet(1, GOOD_VALUES, Mode.JOINTS)  # type: ignore[call-arg]


# --- decode errors -----------------------------------------------------------------------------


@pytest.mark.parametrize("size", [0, 1, 56, 58, 114])
def test_decode_of_other_than_57_bytes_is_a_size_error(size: int) -> None:
    with pytest.raises(PacketSizeError, match=str(size)):
        decode(bytes(size))


@pytest.mark.parametrize("index", range(6))
@pytest.mark.parametrize("pattern", sorted(NON_FINITE_WIRE))
def test_decode_of_a_non_finite_value_names_its_index(index: int, pattern: str) -> None:
    wire = with_value_bytes(GOLDEN[0].wire, index, NON_FINITE_WIRE[pattern])
    with pytest.raises(NonFiniteValueError) as excinfo:
        decode(wire)
    assert excinfo.value.index == index
    assert excinfo.value.seq == 1
    assert f"value {index}" in str(excinfo.value)


@pytest.mark.parametrize("mode_byte", [0x00, 0x4A, 0x49, 0x6B, 0x68, 0xFF, 0x20])
def test_decode_of_a_bad_mode_byte_is_a_framing_error_naming_the_byte(mode_byte: int) -> None:
    wire = GOLDEN[0].wire[:56] + bytes([mode_byte])
    with pytest.raises(InvalidModeError) as excinfo:
        decode(wire)
    assert isinstance(excinfo.value, FramingError)
    assert excinfo.value.mode_byte == mode_byte
    assert f"0x{mode_byte:02x}" in str(excinfo.value)


def test_bad_mode_is_reported_before_a_non_finite_value() -> None:
    """A wrong mode byte means misaligned framing: that diagnosis wins over a NaN in the values."""
    wire = with_value_bytes(GOLDEN[0].wire, 2, NON_FINITE_WIRE["quiet_nan"])[:56] + b"?"
    with pytest.raises(InvalidModeError):
        decode(wire)


@pytest.mark.parametrize(
    "values",
    [
        (1.7e308,) * 6,
        (-1.7e308,) * 6,
        (1.7976931348623157e308, 1.7976931348623157e308, -1.0, 0.0, 0.0, 0.0),
        (1.7976931348623157e308, -1.7976931348623157e308) * 3,
    ],
    ids=["large_positive", "large_negative", "max_twice", "max_alternating"],
)
def test_finite_values_whose_sum_overflows_still_decode(values: tuple[float, ...]) -> None:
    """Large finite values are not mistaken for infinities (their sum may overflow)."""
    packet = Packet(seq=1, values=values, mode=Mode.JOINTS)
    assert decode(encode(packet)) == packet


def test_decode_reports_the_first_non_finite_value_when_there_are_several() -> None:
    wire = with_value_bytes(GOLDEN[0].wire, 4, NON_FINITE_WIRE["minus_inf"])
    wire = with_value_bytes(wire, 1, NON_FINITE_WIRE["plus_inf"])
    with pytest.raises(NonFiniteValueError) as excinfo:
        decode(wire)
    assert excinfo.value.index == 1
