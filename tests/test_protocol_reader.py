"""PacketReader: reassembly from any fragments, and the error policy of its module docstring.

Every stream case runs three ways (whole, one byte at a time, random fragments) and again with the
first bytes of a further packet left over in the reader.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest

from protocol import (
    PACKET_SIZE,
    FramingError,
    InvalidModeError,
    Mode,
    NonFiniteValueError,
    Packet,
    PacketReader,
    ProtocolError,
    encode,
)
from protocol.reader import _COMPACT_THRESHOLD_BYTES
from tests.test_protocol_cases import (
    CHUNKINGS,
    GOLDEN,
    NON_FINITE_WIRE,
    Golden,
    with_value_bytes,
)

Cut = Callable[[bytes], list[bytes]]
# A trailing partial packet: the first 30 bytes of one more, left buffered.
TRAILING = encode(Packet(seq=99, values=(9.0,) * 6, mode=Mode.JOINTS))[:30]

ways = pytest.mark.parametrize("cut", list(CHUNKINGS.values()), ids=list(CHUNKINGS))
trailing = pytest.mark.parametrize("tail", [b"", TRAILING], ids=["no_tail", "trailing_bytes"])


def drain(reader: PacketReader) -> list[Packet]:
    packets = []
    while (packet := reader.next_packet()) is not None:
        packets.append(packet)
    return packets


def read_all(data: bytes, cut: Cut) -> tuple[PacketReader, list[Packet]]:
    """Feed `data` cut by `cut`, taking packets after every feed as a receiver would."""
    reader = PacketReader()
    packets: list[Packet] = []
    for chunk in cut(data):
        reader.feed(chunk)
        packets.extend(drain(reader))
    return reader, packets


def packet(seq: int, mode: Mode = Mode.JOINTS) -> Packet:
    return Packet(seq=seq, values=tuple(float(seq * 10 + k) for k in range(6)), mode=mode)


# --- reassembly ----------------------------------------------------------------------------------


@ways
@trailing
@pytest.mark.parametrize("case", GOLDEN, ids=lambda case: case.name)
def test_golden_packet_is_read_from_any_fragments(case: Golden, cut: Cut, tail: bytes) -> None:
    reader, packets = read_all(case.wire + tail, cut)
    assert packets == [case.packet]
    assert reader.buffered_bytes == len(tail)
    assert reader.next_packet() is None


@ways
@trailing
def test_all_golden_packets_back_to_back_come_out_in_order(cut: Cut, tail: bytes) -> None:
    stream = b"".join(case.wire for case in GOLDEN) * 3
    reader, packets = read_all(stream + tail, cut)
    assert packets == [case.packet for case in GOLDEN] * 3
    assert reader.buffered_bytes == len(tail)


@ways
def test_trailing_bytes_complete_into_the_next_packet(cut: Cut) -> None:
    full = encode(Packet(seq=99, values=(9.0,) * 6, mode=Mode.JOINTS))
    reader, packets = read_all(GOLDEN[0].wire + TRAILING, cut)
    assert packets == [GOLDEN[0].packet]
    reader.feed(full[len(TRAILING) :])
    assert reader.next_packet() == Packet(seq=99, values=(9.0,) * 6, mode=Mode.JOINTS)
    assert reader.buffered_bytes == 0


def test_empty_reader_needs_more_data() -> None:
    reader = PacketReader()
    assert reader.next_packet() is None
    reader.feed(b"")
    assert reader.next_packet() is None
    assert reader.buffered_bytes == 0
    assert not reader.broken


def test_56_bytes_is_not_a_packet_and_not_an_error() -> None:
    reader = PacketReader()
    reader.feed(GOLDEN[0].wire[:56])
    assert reader.next_packet() is None
    assert reader.buffered_bytes == 56
    reader.feed(GOLDEN[0].wire[56:])
    assert reader.next_packet() == GOLDEN[0].packet


def test_feed_accepts_bytearray_and_memoryview() -> None:
    reader = PacketReader()
    reader.feed(bytearray(GOLDEN[0].wire[:20]))
    reader.feed(memoryview(GOLDEN[0].wire)[20:])
    assert reader.next_packet() == GOLDEN[0].packet


def test_reader_does_not_alias_a_buffer_the_caller_reuses() -> None:
    """A receive buffer refilled in place after feed() must not change what was fed."""
    buffer = bytearray(GOLDEN[0].wire)
    reader = PacketReader()
    reader.feed(memoryview(buffer))
    buffer[:] = bytes(PACKET_SIZE)
    assert reader.next_packet() == GOLDEN[0].packet


# --- error policy: a non-finite value is skippable -----------------------------------------------


@ways
@trailing
@pytest.mark.parametrize("index", range(6))
def test_nan_packet_is_skipped_and_the_next_packet_decodes(
    cut: Cut, tail: bytes, index: int
) -> None:
    bad = with_value_bytes(encode(packet(2)), index, NON_FINITE_WIRE["quiet_nan"])
    reader = PacketReader()
    outcomes: list[Packet | int] = []
    for chunk in cut(encode(packet(1)) + bad + encode(packet(3)) + tail):
        reader.feed(chunk)
        while True:
            try:
                got = reader.next_packet()
            except NonFiniteValueError as exc:
                outcomes.append(exc.index)
                continue
            if got is None:
                break
            outcomes.append(got)
    assert outcomes == [packet(1), index, packet(3)]
    assert not reader.broken
    assert reader.buffered_bytes == len(tail)


@pytest.mark.parametrize("pattern", sorted(NON_FINITE_WIRE))
def test_each_non_finite_pattern_is_reported_with_seq_and_index(pattern: str) -> None:
    reader = PacketReader()
    reader.feed(with_value_bytes(encode(packet(5)), 4, NON_FINITE_WIRE[pattern]))
    with pytest.raises(NonFiniteValueError) as excinfo:
        reader.next_packet()
    assert (excinfo.value.seq, excinfo.value.index) == (5, 4)
    assert reader.buffered_bytes == 0


def test_many_nan_packets_in_a_row_are_each_consumed() -> None:
    bad = with_value_bytes(encode(packet(2)), 0, NON_FINITE_WIRE["plus_inf"])
    reader = PacketReader()
    reader.feed(bad * 10 + encode(packet(3)))
    rejected = 0
    while True:
        try:
            got = reader.next_packet()
        except NonFiniteValueError:
            rejected += 1
            continue
        break
    assert rejected == 10
    assert got == packet(3)


# --- error policy: a bad mode byte breaks the stream ---------------------------------------------


@ways
def test_bad_mode_byte_breaks_the_reader_until_reset(cut: Cut) -> None:
    bad = encode(packet(2))[:56] + b"x"
    reader = PacketReader()
    good: list[Packet] = []
    errors: list[ProtocolError] = []
    for chunk in cut(encode(packet(1)) + bad + encode(packet(3))):
        reader.feed(chunk)
        try:
            while (got := reader.next_packet()) is not None:
                good.append(got)
        except FramingError as exc:
            errors.append(exc)
    assert good == [packet(1)]
    assert isinstance(errors[0], InvalidModeError)
    assert errors[0].mode_byte == ord("x")
    assert reader.broken
    # Every further call raises, even with a good packet buffered, and feeding does not heal it.
    for _ in range(3):
        with pytest.raises(FramingError):
            reader.next_packet()
    reader.feed(encode(packet(4)))
    with pytest.raises(FramingError):
        reader.next_packet()


def test_reset_forgets_the_framing_error_and_the_buffer() -> None:
    reader = PacketReader()
    reader.feed(encode(packet(1))[:56] + b"\x00" + encode(packet(2)) + b"\x01\x02")
    with pytest.raises(InvalidModeError):
        reader.next_packet()
    assert reader.broken
    reader.reset()
    assert not reader.broken
    assert reader.buffered_bytes == 0
    assert reader.next_packet() is None
    reader.feed(encode(packet(7)))
    assert reader.next_packet() == packet(7)


def test_misaligned_stream_is_caught_by_the_mode_byte() -> None:
    """One byte lost: the 57th byte read is the last byte of a value, not a mode byte."""
    stream = (encode(packet(1)) + encode(packet(2)))[1:]
    reader = PacketReader()
    reader.feed(stream)
    with pytest.raises(FramingError):
        reader.next_packet()
    assert reader.broken


# --- buffer compaction ------------------------------------------------------------------------


def test_buffer_stays_bounded_over_many_packets_read_one_by_one() -> None:
    """Compaction keeps memory bounded while a long stream passes one packet per feed."""
    reader = PacketReader()
    count = 3 * _COMPACT_THRESHOLD_BYTES // PACKET_SIZE
    peak = 0
    for seq in range(1, count + 1):
        reader.feed(encode(packet(seq)))
        assert reader.next_packet() == packet(seq)
        # The memory the reader holds is the behaviour under test; it has no public view.
        peak = max(peak, len(reader._buffer))
    assert peak <= _COMPACT_THRESHOLD_BYTES + PACKET_SIZE
    assert reader.buffered_bytes == 0


@pytest.mark.parametrize("chunk_packets", [1, 7, 1000, 3000])
def test_compaction_loses_no_byte_across_many_packets(chunk_packets: int) -> None:
    """Packets straddling the compaction point come out whole and in order."""
    count = 5000
    stream = b"".join(encode(packet(seq)) for seq in range(1, count + 1))
    chunk_size = chunk_packets * PACKET_SIZE + 13  # never aligned to a packet boundary
    reader = PacketReader()
    seqs: list[int] = []
    for position in range(0, len(stream), chunk_size):
        reader.feed(stream[position : position + chunk_size])
        seqs.extend(p.seq for p in drain(reader))
    assert seqs == list(range(1, count + 1))
    assert reader.buffered_bytes == 0


def test_thousands_of_packets_in_one_feed_come_out_in_order() -> None:
    count = 10_000
    reader = PacketReader()
    reader.feed(b"".join(encode(packet(seq, Mode.CARTESIAN)) for seq in range(count)))
    assert [p.seq for p in drain(reader)] == list(range(count))
