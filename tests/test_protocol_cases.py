"""Shared inputs of the protocol tests: hand-written golden packets and the ways to cut a stream.

The golden bytes are written out by hand from the IEEE-754 binary64 encodings (sign, 11-bit
exponent biased by 1023, 52-bit fraction), least significant byte first, so that they check the
codec against the specification rather than against ``struct`` itself.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import dataclass

from protocol import Mode, Packet


def hex_bytes(text: str) -> bytes:
    """Bytes from hex written with any spacing and line breaks."""
    return bytes.fromhex("".join(text.split()))


@dataclass(frozen=True, slots=True, kw_only=True)
class Golden:
    name: str
    packet: Packet
    wire: bytes


GOLDEN = [
    Golden(
        name="seq1_joints_0_to_5",
        packet=Packet(seq=1, values=(0.0, 1.0, 2.0, 3.0, 4.0, 5.0), mode=Mode.JOINTS),
        wire=hex_bytes(
            """
            01 00 00 00 00 00 00 00
            00 00 00 00 00 00 00 00
            00 00 00 00 00 00 f0 3f
            00 00 00 00 00 00 00 40
            00 00 00 00 00 00 08 40
            00 00 00 00 00 00 10 40
            00 00 00 00 00 00 14 40
            6a
            """
        ),
    ),
    Golden(
        # The default IK target of SPEC 4 (x, y, z mm; phi, theta, psi deg), with -0.0 last.
        name="byte_order_cartesian_negative_zero",
        packet=Packet(
            seq=0x0102030405060708,
            values=(1500.0, -250.5, 1200.0, 0.0, 135.0, -0.0),
            mode=Mode.CARTESIAN,
        ),
        wire=hex_bytes(
            """
            08 07 06 05 04 03 02 01
            00 00 00 00 00 70 97 40
            00 00 00 00 00 50 6f c0
            00 00 00 00 00 c0 92 40
            00 00 00 00 00 00 00 00
            00 00 00 00 00 e0 60 40
            00 00 00 00 00 00 00 80
            69
            """
        ),
    ),
    Golden(
        name="seq_max_extreme_doubles",
        packet=Packet(
            seq=2**64 - 1,
            values=(
                5e-324,  # smallest subnormal: fraction 1, exponent 0
                1.7976931348623157e308,  # largest finite: 0x7fefffffffffffff
                -math.pi,  # 0xc00921fb54442d18
                0.1,  # 0x3fb999999999999a
                2.2250738585072014e-308,  # smallest normal: 0x0010000000000000
                -2.225073858507201e-308,  # largest negative subnormal: 0x800fffffffffffff
            ),
            mode=Mode.JOINTS,
        ),
        wire=hex_bytes(
            """
            ff ff ff ff ff ff ff ff
            01 00 00 00 00 00 00 00
            ff ff ff ff ff ff ef 7f
            18 2d 44 54 fb 21 09 c0
            9a 99 99 99 99 99 b9 3f
            00 00 00 00 00 00 10 00
            ff ff ff ff ff ff 0f 80
            6a
            """
        ),
    ),
    Golden(
        name="seq0_all_zero_cartesian",
        packet=Packet(seq=0, values=(0.0,) * 6, mode=Mode.CARTESIAN),
        wire=bytes(56) + b"\x69",
    ),
]

# Non-finite doubles, little-endian, by hand: quiet NaN, signalling NaN, negative NaN, +inf, -inf.
NON_FINITE_WIRE = {
    "quiet_nan": hex_bytes("00 00 00 00 00 00 f8 7f"),
    "signalling_nan": hex_bytes("01 00 00 00 00 00 f0 7f"),
    "negative_nan": hex_bytes("00 00 00 00 00 00 f8 ff"),
    "plus_inf": hex_bytes("00 00 00 00 00 00 f0 7f"),
    "minus_inf": hex_bytes("00 00 00 00 00 00 f0 ff"),
}


def with_value_bytes(wire: bytes, index: int, value_wire: bytes) -> bytes:
    """`wire` with value `index` (0-based) replaced by the 8 bytes `value_wire`."""
    offset = 8 + 8 * index
    return wire[:offset] + value_wire + wire[offset + 8 :]


def whole(data: bytes) -> list[bytes]:
    return [data]


def byte_by_byte(data: bytes) -> list[bytes]:
    return [data[i : i + 1] for i in range(len(data))]


def random_fragments(data: bytes, seed: int = 57) -> list[bytes]:
    """`data` cut at random places into pieces of 1 to 130 bytes (seeded: reproducible)."""
    rng = random.Random(seed)
    chunks = []
    position = 0
    while position < len(data):
        size = rng.randint(1, 130)
        chunks.append(data[position : position + size])
        position += size
    return chunks


# Every reader case runs once per way of cutting its stream (STYLE 11).
CHUNKINGS: dict[str, Callable[[bytes], list[bytes]]] = {
    "whole": whole,
    "byte_by_byte": byte_by_byte,
    "random_fragments": random_fragments,
}


# The inputs themselves are checked, so a typo in a hand-written vector fails here first.


def test_every_golden_vector_is_57_bytes() -> None:
    for case in GOLDEN:
        assert len(case.wire) == 57, case.name


def test_every_non_finite_pattern_is_8_bytes_and_not_finite() -> None:
    for name, wire in NON_FINITE_WIRE.items():
        assert len(wire) == 8, name
        assert not math.isfinite(float.fromhex(_double_hex(wire))), name


def _double_hex(wire: bytes) -> str:
    """The float.fromhex text of 8 little-endian bytes, decoded by hand, not by struct."""
    bits = int.from_bytes(wire, "little")
    sign = "-" if bits >> 63 else ""
    exponent = (bits >> 52) & 0x7FF
    fraction = bits & ((1 << 52) - 1)
    if exponent == 0x7FF:
        return f"{sign}inf" if fraction == 0 else "nan"
    if exponent == 0:
        return f"{sign}0x0.{fraction:013x}p-1022"
    return f"{sign}0x1.{fraction:013x}p{exponent - 1023}"


def test_golden_values_match_their_bytes_decoded_by_hand() -> None:
    """The hand-written bytes mean the values written beside them, by the IEEE-754 rules alone."""
    for case in GOLDEN:
        assert int.from_bytes(case.wire[:8], "little") == case.packet.seq, case.name
        for index, value in enumerate(case.packet.values):
            raw = case.wire[8 + 8 * index : 16 + 8 * index]
            decoded = float.fromhex(_double_hex(raw))
            assert decoded == value, (case.name, index)
            assert math.copysign(1.0, decoded) == math.copysign(1.0, value), (case.name, index)
        assert case.wire[56:] == case.packet.mode.value.encode("ascii"), case.name


def test_every_chunking_reassembles_to_the_input() -> None:
    data = bytes(range(256)) * 3
    for name, cut in CHUNKINGS.items():
        chunks = cut(data)
        assert b"".join(chunks) == data, name
        assert all(chunks), name
