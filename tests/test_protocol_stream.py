"""PacketStream: reassembly from any fragments, the accounting of SPEC 7 and its error policy.

Every stream case runs three ways (whole, one byte at a time, random fragments), taking after
every fragment as a receiver would, and again with the first bytes of a further packet left over.
"""

from __future__ import annotations

import math
import socket
from collections.abc import Callable

import pytest

from protocol import (
    COMAU_MODES,
    NAO_MODES,
    PACKET_SIZE,
    Mode,
    Outcome,
    Packet,
    PacketStream,
    StreamUsageError,
    encode,
    pack,
)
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


def packet(seq: int, mode: Mode = Mode.JOINTS) -> Packet:
    return Packet(seq=seq, values=tuple(float(seq * 10 + k) for k in range(6)), mode=mode)


def read_all(
    data: bytes, cut: Cut, stream: PacketStream | None = None
) -> tuple[PacketStream, list[Packet], list[Outcome]]:
    """Feed `data` cut by `cut`, taking after every feed and applying each packet returned."""
    stream = stream if stream is not None else PacketStream(frozenset(Mode))
    newest: list[Packet] = []
    outcomes: list[Outcome] = []
    for chunk in cut(data):
        stream.feed(chunk)
        got = stream.take(outcomes)
        if got is not None:
            newest.append(got)
            stream.mark_applied()
    return stream, newest, outcomes


def accounted(stream: PacketStream) -> bool:
    c = stream.counters
    return c.outstanding == 0 and c.received == (
        c.applied + c.superseded + c.stale + c.ignored + c.rejected
    )


# --- reassembly ----------------------------------------------------------------------------------


@ways
@trailing
@pytest.mark.parametrize("case", GOLDEN, ids=lambda case: case.name)
def test_golden_packet_is_read_from_any_fragments(case: Golden, cut: Cut, tail: bytes) -> None:
    stream, newest, outcomes = read_all(case.wire + tail, cut)
    assert newest == [case.packet]
    assert outcomes == [Outcome.NEWEST]
    assert stream.buffered_bytes == len(tail)
    assert stream.take() is None
    assert accounted(stream)


@ways
@trailing
def test_golden_packets_back_to_back_keep_the_seq_rules(cut: Cut, tail: bytes) -> None:
    """Seqs 1, 0x0102…, 2**64-1 are fresh; seq 0 after them and every repeat are stale."""
    stream, newest, outcomes = read_all(b"".join(case.wire for case in GOLDEN) * 3 + tail, cut)
    c = stream.counters
    assert c.received == 3 * len(GOLDEN)
    assert (c.applied + c.superseded, c.stale, c.rejected) == (3, 9, 0)
    assert c.seq_gaps == 2  # 1 -> 0x0102…, 0x0102… -> 2**64-1
    assert newest[-1] == GOLDEN[2].packet
    assert outcomes.count(Outcome.STALE) == 9
    assert stream.buffered_bytes == len(tail)
    assert accounted(stream)


@ways
def test_trailing_bytes_complete_into_the_next_packet(cut: Cut) -> None:
    full = encode(Packet(seq=99, values=(9.0,) * 6, mode=Mode.JOINTS))
    stream, newest, _ = read_all(GOLDEN[0].wire + TRAILING, cut)
    assert newest == [GOLDEN[0].packet]
    stream.feed(full[len(TRAILING) :])
    assert stream.take() == Packet(seq=99, values=(9.0,) * 6, mode=Mode.JOINTS)
    assert stream.buffered_bytes == 0


def test_an_empty_stream_needs_more_data() -> None:
    stream = PacketStream()
    assert stream.take() is None
    stream.feed(b"")
    assert stream.take() is None
    assert (stream.buffered_bytes, stream.framing_lost, stream.counters.received) == (0, False, 0)


def test_56_bytes_is_not_a_packet_and_not_an_error() -> None:
    stream = PacketStream()
    stream.feed(GOLDEN[0].wire[:56])
    assert stream.take() is None
    assert stream.buffered_bytes == 56
    stream.feed(GOLDEN[0].wire[56:])
    assert stream.take() == GOLDEN[0].packet


def test_feed_accepts_bytearray_and_memoryview() -> None:
    stream = PacketStream()
    stream.feed(bytearray(GOLDEN[0].wire[:20]))
    stream.feed(memoryview(GOLDEN[0].wire)[20:])
    assert stream.take() == GOLDEN[0].packet


def test_the_stream_does_not_alias_a_buffer_the_caller_reuses() -> None:
    """A receive buffer refilled in place after feed() must not change what was fed."""
    buffer = bytearray(GOLDEN[0].wire)
    stream = PacketStream()
    stream.feed(memoryview(buffer))
    buffer[:] = bytes(PACKET_SIZE)
    assert stream.take() == GOLDEN[0].packet


def test_receiving_into_the_streams_own_buffer() -> None:
    """get_buffer/buffer_updated, as the link uses them with recv_into: no copy."""
    left, right = socket.socketpair()
    with left, right:
        stream = PacketStream()
        left.sendall(encode(packet(1)) + encode(packet(2))[:10])
        view = stream.get_buffer(4096)
        n = right.recv_into(view, 4096)
        del view
        stream.buffer_updated(n)
        assert stream.take() == packet(1)
        stream.mark_applied()
        assert stream.buffered_bytes == 10
        left.sendall(encode(packet(2))[10:])
        view = stream.get_buffer(4096)
        stream.buffer_updated(right.recv_into(view, 4096))
        del view
        assert stream.take() == packet(2)
        assert stream.counters.bytes_received == 2 * PACKET_SIZE


def test_the_buffer_grows_for_a_feed_larger_than_its_capacity() -> None:
    stream = PacketStream(capacity_bytes=PACKET_SIZE)
    data = b"".join(encode(packet(seq)) for seq in range(1, 1001))
    stream.feed(data[:100])
    stream.feed(data[100:])
    assert stream.take() == packet(1000)
    assert (stream.counters.received, stream.counters.superseded) == (1000, 999)


def test_thousands_of_packets_in_one_feed_keep_only_the_newest() -> None:
    count = 10_000
    stream = PacketStream()
    stream.feed(b"".join(encode(packet(seq, Mode.CARTESIAN)) for seq in range(count)))
    assert stream.take() == packet(count - 1, Mode.CARTESIAN)
    stream.mark_ignored()
    c = stream.counters
    assert (c.received, c.superseded, c.ignored, c.seq_gaps) == (count, count - 1, 1, 0)
    assert accounted(stream)


# --- the seq rules ---------------------------------------------------------------------------


def test_stale_packets_are_not_returned_and_gaps_are_counted() -> None:
    stream = PacketStream()
    stream.feed(encode(packet(5)) + encode(packet(5)) + encode(packet(3)) + encode(packet(9)))
    outcomes: list[Outcome] = []
    assert stream.take(outcomes) == packet(9)
    assert outcomes == [Outcome.SUPERSEDED, Outcome.STALE, Outcome.STALE, Outcome.NEWEST]
    stream.mark_applied()
    stream.feed(encode(packet(9)))
    assert stream.take() is None  # stale across batches too
    assert (stream.counters.stale, stream.counters.seq_gaps, stream.last_seq) == (3, 1, 9)
    assert accounted(stream)


def test_a_reset_starts_a_new_sequence_and_drops_the_partial_packet() -> None:
    stream = PacketStream()
    stream.feed(encode(packet(40)) + encode(packet(41))[:20])
    assert stream.take() == packet(40)
    stream.mark_applied()
    stream.reset()
    assert (stream.buffered_bytes, stream.counters.partial_bytes_dropped) == (0, 20)
    assert stream.last_seq is None
    stream.feed(encode(packet(1)))
    assert stream.take() == packet(1)  # not stale, and no gap: a new sequence
    stream.mark_applied()
    assert (stream.counters.stale, stream.counters.seq_gaps) == (0, 0)


# --- error policy: a non-finite value is skipped ---------------------------------------------


@ways
@trailing
@pytest.mark.parametrize("index", range(6))
def test_a_nan_packet_is_rejected_and_the_stream_stays_aligned(
    cut: Cut, tail: bytes, index: int
) -> None:
    bad = with_value_bytes(encode(packet(2)), index, NON_FINITE_WIRE["quiet_nan"])
    stream, newest, outcomes = read_all(encode(packet(1)) + bad + encode(packet(3)) + tail, cut)
    assert newest[-1] == packet(3)
    assert outcomes[1] is Outcome.NON_FINITE
    c = stream.counters
    assert (c.received, c.rejected, c.rejected_non_finite) == (3, 1, 1)
    assert c.seq_gaps == 1  # 1 -> 3: the rejected seq 2 was never accepted
    assert not stream.framing_lost
    assert stream.buffered_bytes == len(tail)
    assert accounted(stream)


@pytest.mark.parametrize("pattern", sorted(NON_FINITE_WIRE))
def test_each_non_finite_pattern_is_rejected(pattern: str) -> None:
    stream = PacketStream()
    stream.feed(with_value_bytes(encode(packet(5)), 4, NON_FINITE_WIRE[pattern]))
    assert stream.take() is None
    assert stream.counters.rejected_non_finite == 1
    assert stream.buffered_bytes == 0


def test_finite_values_whose_sum_overflows_are_not_rejected() -> None:
    stream = PacketStream()
    stream.feed(pack(1, (1e308, 1e308, 1e308, -0.0, 5e-324, 0.0), Mode.JOINTS))
    got = stream.take()
    assert got is not None and got.values[0] == 1e308


# --- error policy: a bad mode byte loses the framing -------------------------------------------


@ways
@pytest.mark.parametrize("bad", [b"x", b"\x00", Mode.ARM_ANGLES.byte, Mode.WALKING.byte])
def test_a_bad_mode_byte_loses_the_framing_until_reset(cut: Cut, bad: bytes) -> None:
    """A NAO mode byte is as bad to a Comau stream as any other byte."""
    after = encode(packet(3)) + encode(packet(4))[:7]
    data = encode(packet(1)) + encode(packet(2))[:56] + bad + after
    stream, newest, outcomes = read_all(data, cut, PacketStream(COMAU_MODES))
    assert newest == [packet(1)]
    assert outcomes == [Outcome.NEWEST, Outcome.BAD_MODE]
    assert stream.framing_lost and stream.bad_mode_byte == bad[0]
    c = stream.counters
    assert (c.received, c.rejected, c.rejected_bad_mode) == (2, 1, 1)
    assert c.partial_bytes_dropped == len(after)  # not packets: the framing is lost there
    # Feeding does not heal it: everything is dropped bytes until reset().
    stream.feed(encode(packet(5)))
    assert stream.take() is None
    assert c.partial_bytes_dropped == len(after) + PACKET_SIZE
    stream.reset()
    assert not stream.framing_lost
    stream.feed(encode(packet(1)))
    assert stream.take() == packet(1)
    stream.mark_applied()
    assert accounted(stream)


def test_a_misaligned_stream_is_caught_by_the_mode_byte() -> None:
    """One byte lost: the 57th byte read is the last byte of a value, not a mode byte."""
    stream = PacketStream()
    stream.feed((encode(packet(1)) + encode(packet(2)))[1:])
    assert stream.take() is None
    assert stream.framing_lost


def test_a_nao_stream_accepts_nao_modes_and_refuses_comau_ones() -> None:
    stream = PacketStream(NAO_MODES)
    stream.feed(encode(packet(1, Mode.ARM_ANGLES)) + encode(packet(2, Mode.WALKING)))
    assert stream.take() == packet(2, Mode.WALKING)
    stream.mark_applied()
    stream.feed(encode(packet(3, Mode.JOINTS)))
    assert stream.take() is None
    assert stream.framing_lost and stream.bad_mode_byte == Mode.JOINTS.byte[0]


# --- the caller's part of the accounting -------------------------------------------------------


@pytest.mark.parametrize("mark", ["mark_applied", "mark_ignored", "mark_rejected"])
def test_each_mark_ends_the_newest_packets_accounting(mark: str) -> None:
    stream = PacketStream()
    stream.feed(encode(packet(1)))
    assert stream.take() is not None
    assert stream.counters.outstanding == 1
    getattr(stream, mark)()
    assert accounted(stream)
    assert getattr(stream.counters, mark.removeprefix("mark_")) == 1


def test_a_mark_without_a_packet_is_a_usage_error() -> None:
    stream = PacketStream()
    with pytest.raises(StreamUsageError, match="no packet"):
        stream.mark_applied()
    stream.feed(encode(packet(1)))
    assert stream.take() is not None
    stream.mark_applied()
    with pytest.raises(StreamUsageError):
        stream.mark_ignored()


def test_taking_again_before_marking_is_a_usage_error() -> None:
    stream = PacketStream()
    stream.feed(encode(packet(1)))
    assert stream.take() is not None
    stream.feed(encode(packet(2)))
    with pytest.raises(StreamUsageError, match="not marked"):
        stream.take()
    stream.mark_applied()
    assert stream.take() == packet(2)


def test_a_stream_needs_a_mode_to_accept() -> None:
    with pytest.raises(StreamUsageError, match="at least one"):
        PacketStream(frozenset())
    with pytest.raises(StreamUsageError):
        PacketStream(["j"])  # type: ignore[list-item]


def test_the_counters_are_the_callers_when_given() -> None:
    """The link passes its own counters (with its connection counts) to its stream."""
    from lpc.link_state import LinkCounters

    counters = LinkCounters()
    stream = PacketStream(counters=counters)
    stream.feed(pack(1, (math.inf,) * 6, Mode.JOINTS))
    stream.take()
    assert counters.rejected_non_finite == 1
    assert counters.as_dict()["connects"] == 0
