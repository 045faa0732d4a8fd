"""PacketStream's bounded buffer: past `max_buffer_bytes` the oldest whole packets go, counted in
`overflow_bytes_dropped`, the framing and the SPEC 7 identity intact, on either path."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from protocol import (
    COMAU_MODES,
    PACKET_SIZE,
    Mode,
    Outcome,
    PacketStream,
    StreamCounters,
    StreamUsageError,
    pack,
)
from protocol.stream import DEFAULT_MAX_BUFFER_BYTES
from tests.test_protocol_stream_paths import KINDS, SEQS, wire

BOUND_PACKETS = 5
BOUND = BOUND_PACKETS * PACKET_SIZE


def joints(*seqs: int) -> bytes:
    return b"".join(pack(seq, (0.1 * seq,) * 6, Mode.JOINTS) for seq in seqs)


def bytes_accounted(stream: PacketStream) -> int:
    c = stream.counters
    return (
        c.received * PACKET_SIZE
        + c.partial_bytes_dropped
        + c.overflow_bytes_dropped
        + stream.buffered_bytes
    )


def test_the_default_bound_is_documented_and_holds_many_ticks_of_reads() -> None:
    stream = PacketStream()
    assert stream.max_buffer_bytes == DEFAULT_MAX_BUFFER_BYTES == 1 << 20
    stream.feed(joints(*range(1, 1001)))  # 57 kB: far below the bound, nothing dropped
    assert stream.take() is not None
    assert stream.counters.overflow_bytes_dropped == 0


def test_one_feed_past_the_bound_keeps_the_newest_whole_packets() -> None:
    stream = PacketStream(max_buffer_bytes=BOUND)
    stream.feed(joints(*range(1, 9)))  # 8 packets into room for 5
    assert stream.buffered_bytes == BOUND
    packet = stream.take()
    assert packet is not None and packet.seq == 8
    stream.mark_applied()
    c = stream.counters
    assert (c.received, c.superseded, c.applied) == (5, 4, 1)
    assert c.overflow_bytes_dropped == 3 * PACKET_SIZE
    assert c.outstanding == 0 and bytes_accounted(stream) == c.bytes_received


def test_feeds_without_a_take_drop_the_oldest_and_the_gap_is_counted() -> None:
    stream = PacketStream(max_buffer_bytes=BOUND)
    stream.feed(joints(1))
    assert stream.take() is not None
    stream.mark_applied()
    stream.feed(joints(2, 3, 4))
    stream.feed(joints(5, 6, 7))  # 6 buffered: packet 2 goes
    outcomes: list[Outcome] = []
    packet = stream.take(outcomes)
    assert packet is not None and packet.seq == 7
    stream.mark_applied()
    c = stream.counters
    assert c.overflow_bytes_dropped == PACKET_SIZE
    assert c.seq_gaps == 1  # 1 then 3: the dropped seq shows as a gap
    assert outcomes == [Outcome.SUPERSEDED] * 4 + [Outcome.NEWEST]
    assert c.received == c.applied + c.superseded + c.stale + c.ignored + c.rejected == 6


def test_a_partial_packet_stays_aligned_across_an_overflow() -> None:
    stream = PacketStream(max_buffer_bytes=BOUND)
    data = joints(*range(1, 8))
    stream.feed(data[: 2 * PACKET_SIZE + 20])  # 2 packets and 20 bytes of the third
    stream.feed(data[2 * PACKET_SIZE + 20 :])  # the rest: 7 packets in all, 2 must go
    assert not stream.framing_lost
    packet = stream.take()
    assert packet is not None and packet.seq == 7
    stream.mark_applied()
    c = stream.counters
    assert (c.received, c.rejected, c.overflow_bytes_dropped) == (5, 0, 2 * PACKET_SIZE)


def test_get_buffer_makes_room_and_refuses_a_read_no_room_can_be_made_for() -> None:
    stream = PacketStream(max_buffer_bytes=BOUND)
    stream.feed(joints(1, 2, 3, 4) + joints(5)[:10])
    view = stream.get_buffer(3 * PACKET_SIZE)  # 3 whole packets go to make room
    rest = joints(5)[10:] + joints(6, 7)
    view[: len(rest)] = rest
    stream.buffer_updated(len(rest))
    assert stream.counters.overflow_bytes_dropped == 3 * PACKET_SIZE
    packet = stream.take()
    assert packet is not None and packet.seq == 7
    stream.mark_applied()
    assert bytes_accounted(stream) == stream.counters.bytes_received
    stream.feed(joints(8)[:10])
    with pytest.raises(StreamUsageError, match="at most 285 bytes"):
        stream.get_buffer(BOUND - 9)


def test_a_bound_below_two_packets_is_refused() -> None:
    with pytest.raises(StreamUsageError, match="less than two packets"):
        PacketStream(max_buffer_bytes=PACKET_SIZE + 1)


relaxed = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow], max_examples=200)
# Each step feeds some bytes, and takes (marking the newest packet applied) or not.
STEPS = st.lists(st.tuples(st.integers(1, 700), st.booleans()), min_size=1, max_size=25)


def run_steps(stream: PacketStream, data: bytes, steps: list[tuple[int, bool]]) -> list[object]:
    newest: list[object] = []
    outcomes: list[Outcome] = []
    fed = 0
    for size, take in steps:
        stream.feed(data[fed : fed + size])
        fed += size
        assert stream.buffered_bytes <= stream.max_buffer_bytes
        assert bytes_accounted(stream) == stream.counters.bytes_received
        if take:
            packet = stream.take(outcomes)
            if packet is not None:
                stream.mark_applied()
                newest.append(packet)
            assert stream.counters.outstanding == 0
    return [stream.counters, newest, outcomes, stream.framing_lost, stream.buffered_bytes]


@relaxed
@given(
    packets=st.lists(st.tuples(SEQS, KINDS), min_size=1, max_size=60),
    steps=STEPS,
    bound_packets=st.integers(2, 12),
)
def test_scalar_and_vectorised_paths_agree_past_the_bound(
    packets: list[tuple[int, str]], steps: list[tuple[int, bool]], bound_packets: int
) -> None:
    """Overflow happens before any path looks at a packet: both paths, and the default switch,
    see the same packets, count the same and keep every byte accounted for."""
    data = wire(packets, COMAU_MODES)
    bound = bound_packets * PACKET_SIZE
    results = [
        run_steps(PacketStream(max_buffer_bytes=bound, vectorise_above=above), data, steps)
        for above in (10**9, 0, 3)
    ]
    assert results[0] == results[1] == results[2]
    counters = results[0][0]
    assert isinstance(counters, StreamCounters)
    assert counters.overflow_bytes_dropped % PACKET_SIZE == 0
