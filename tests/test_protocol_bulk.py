"""Bulk decoding to a numpy structured array, and the mask of packets decode() would accept."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocol import (
    PACKET_DTYPE,
    PACKET_SIZE,
    Mode,
    Packet,
    PacketSizeError,
    ProtocolError,
    decode,
    decode_many,
    encode,
    valid_mask,
)
from tests.test_protocol_cases import GOLDEN, NON_FINITE_WIRE, with_value_bytes


def test_dtype_is_the_57_byte_layout() -> None:
    assert PACKET_DTYPE.itemsize == PACKET_SIZE
    assert PACKET_DTYPE.fields is not None
    assert [PACKET_DTYPE.fields[name][1] for name in ("seq", "values", "mode")] == [0, 8, 56]


def test_decode_many_of_the_golden_vectors_gives_their_fields() -> None:
    array = decode_many(b"".join(case.wire for case in GOLDEN))
    assert len(array) == len(GOLDEN)
    for row, case in zip(array, GOLDEN, strict=True):
        assert int(row["seq"]) == case.packet.seq
        assert tuple(float(v) for v in row["values"]) == case.packet.values
        assert row["mode"] == case.packet.mode.value.encode("ascii")
    # -0.0 keeps its sign in bulk too.
    assert math.copysign(1.0, float(array[1]["values"][5])) == -1.0


def test_decode_many_agrees_with_decode_on_many_packets() -> None:
    sent = [
        Packet(seq=seq, values=tuple(seq * 0.25 + k for k in range(6)), mode=mode)
        for seq, mode in zip(range(1, 2001), [Mode.JOINTS, Mode.CARTESIAN] * 1000, strict=True)
    ]
    data = b"".join(map(encode, sent))
    array = decode_many(data)
    assert array["seq"].tolist() == [p.seq for p in sent]
    np.testing.assert_array_equal(array["values"], np.array([p.values for p in sent]))
    assert valid_mask(array).all()


def test_decode_many_of_nothing_is_an_empty_array() -> None:
    array = decode_many(b"")
    assert array.shape == (0,)
    assert valid_mask(array).shape == (0,)


@pytest.mark.parametrize("size", [1, 56, 58, 113])
def test_decode_many_of_a_partial_packet_is_a_size_error(size: int) -> None:
    with pytest.raises(PacketSizeError):
        decode_many(bytes(size))


def test_decode_many_copies_so_the_source_buffer_may_be_reused() -> None:
    buffer = bytearray(GOLDEN[0].wire)
    array = decode_many(buffer)
    buffer[:] = bytes(PACKET_SIZE)
    assert int(array[0]["seq"]) == 1
    assert array.flags.writeable


def test_valid_mask_marks_exactly_what_decode_rejects() -> None:
    good = GOLDEN[0].wire
    blocks = [
        good,
        with_value_bytes(good, 0, NON_FINITE_WIRE["quiet_nan"]),
        with_value_bytes(good, 5, NON_FINITE_WIRE["minus_inf"]),
        good[:56] + b"x",
        good[:56] + b"\x00",
        GOLDEN[1].wire,
        with_value_bytes(good, 3, NON_FINITE_WIRE["signalling_nan"]),
    ]
    mask = valid_mask(decode_many(b"".join(blocks)))
    expected = []
    for block in blocks:
        try:
            decode(block)
        except ProtocolError:
            expected.append(False)
        else:
            expected.append(True)
    assert mask.tolist() == expected == [True, False, False, False, False, True, False]
    assert mask.dtype == np.bool_
