"""Properties of generated inputs: round trips, the C layout, no stray exception from any bytes."""

from __future__ import annotations

import contextlib
import ctypes
import math
import struct

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from protocol import (
    COMAU_MODES,
    PACKET_SIZE,
    SEQ_MAX,
    InvalidModeError,
    Mode,
    NonFiniteValueError,
    Outcome,
    Packet,
    PacketStream,
    ProtocolError,
    decode,
    encode,
    write_seq,
)
from tests.test_protocol_codec import CPacket, needs_little_endian

# The mode bytes of SPEC section 2, spelled here so that the oracles do not lean on protocol.
COMAU_MODE_BYTES = (b"j", b"i")
ALL_MODE_BYTES = (b"j", b"i", b"a", b"w")
# Shared machines are noisy: no per-example deadline, which would only measure the machine.
relaxed = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])

finite = st.floats(allow_nan=False, allow_infinity=False)  # includes -0.0 and subnormals
seqs = st.integers(min_value=0, max_value=SEQ_MAX)
modes = st.sampled_from(list(Mode))
packets = st.builds(
    Packet,
    seq=seqs,
    values=st.tuples(finite, finite, finite, finite, finite, finite),
    mode=modes,
)


def bits(value: float) -> int:
    """The 64 bits of a double: tells -0.0 from 0.0 and compares NaNs."""
    return int.from_bytes(struct.pack("<d", value), "little")


def cut(data: bytes, sizes: list[int]) -> list[bytes]:
    """`data` cut into pieces of the given sizes (cycled), the last piece whatever is left."""
    chunks, position, index = [], 0, 0
    while position < len(data):
        size = sizes[index % len(sizes)] if sizes else len(data)
        chunks.append(data[position : position + size])
        position += size
        index += 1
    return chunks


chunk_sizes = st.lists(st.integers(min_value=1, max_value=200), min_size=0, max_size=30)


@relaxed
@given(packets)
@example(Packet(seq=0, values=(-0.0,) * 6, mode=Mode.JOINTS))
@example(
    Packet(seq=SEQ_MAX, values=(5e-324, -5e-324, 1e-310, -0.0, 0.0, 2.2e-308), mode=Mode.CARTESIAN)
)
@example(
    Packet(seq=1, values=(1.7976931348623157e308, -1.7976931348623157e308) * 3, mode=Mode.JOINTS)
)
def test_every_valid_packet_round_trips_bit_for_bit(packet: Packet) -> None:
    wire = encode(packet)
    assert len(wire) == PACKET_SIZE
    decoded = decode(wire)
    assert decoded == packet
    assert [bits(v) for v in decoded.values] == [bits(v) for v in packet.values]
    assert encode(decoded) == wire


@relaxed
@given(packets, st.integers(min_value=0, max_value=SEQ_MAX))
def test_write_seq_rewrites_only_the_seq_of_packed_bytes(packet: Packet, seq: int) -> None:
    wire = bytearray(encode(packet))
    write_seq(wire, seq)
    rewritten = decode(bytes(wire))
    assert rewritten.seq == seq
    assert [bits(v) for v in rewritten.values] == [bits(v) for v in packet.values]
    assert rewritten.mode == packet.mode
    assert bytes(wire[8:]) == encode(packet)[8:]


@relaxed
@given(
    st.lists(packets, max_size=20, unique_by=lambda p: p.seq).map(
        lambda ps: sorted(ps, key=lambda p: p.seq)
    ),
    chunk_sizes,
    st.binary(max_size=PACKET_SIZE - 1),
)
def test_valid_packets_in_any_chunks_give_the_newest_whole_packet_each_take(
    sent: list[Packet], sizes: list[int], tail: bytes
) -> None:
    """Increasing seqs: each take returns the last whole packet fed, if a new one came."""
    stream = PacketStream(frozenset(Mode))  # every robot's modes: all the packets generated
    fed = 0
    whole_before = 0
    for chunk in cut(b"".join(map(encode, sent)) + tail, sizes):
        stream.feed(chunk)
        fed += len(chunk)
        whole = min(fed // PACKET_SIZE, len(sent))
        got = stream.take()
        if whole > whole_before:
            assert got == sent[whole - 1]
            stream.mark_applied()
        else:
            assert got is None
        whole_before = whole
    c = stream.counters
    assert (c.received, c.applied + c.superseded, c.stale, c.rejected) == (
        len(sent),
        len(sent),
        0,
        0,
    )
    assert stream.buffered_bytes == len(tail)


@needs_little_endian
@relaxed
@given(packets)
def test_c_struct_and_encode_agree_on_every_packet(packet: Packet) -> None:
    c_packet = CPacket(
        seq=packet.seq,
        v=(ctypes.c_double * 6)(*packet.values),
        mode=packet.mode.value.encode("ascii"),
    )
    assert bytes(c_packet) == encode(packet)


@relaxed
@given(
    seqs, st.integers(min_value=0, max_value=5), st.sampled_from([math.nan, math.inf, -math.inf])
)
def test_non_finite_value_on_the_wire_is_reported_at_its_index(
    seq: int, index: int, bad: float
) -> None:
    values = [1.0] * 6
    values[index] = bad
    wire = struct.pack("<Q6dc", seq, *values, b"j")
    try:
        decode(wire)
    except NonFiniteValueError as exc:
        assert (exc.seq, exc.index) == (seq, index)
    else:
        raise AssertionError("a non-finite value was decoded")


@relaxed
@given(st.binary(min_size=PACKET_SIZE, max_size=PACKET_SIZE))
def test_decode_of_any_57_bytes_is_a_packet_or_a_protocol_error(data: bytes) -> None:
    _seq, *values, mode_byte = struct.unpack("<Q6dc", data)
    try:
        packet = decode(data)
    except InvalidModeError:
        assert mode_byte not in ALL_MODE_BYTES
    except NonFiniteValueError as exc:
        assert mode_byte in ALL_MODE_BYTES
        assert not math.isfinite(values[exc.index])
        assert all(math.isfinite(v) for v in values[: exc.index])
    else:
        assert encode(packet) == data
        assert all(math.isfinite(v) for v in values)


@relaxed
@given(st.binary(max_size=600))
def test_decode_of_any_bytes_raises_only_protocol_errors(data: bytes) -> None:
    with contextlib.suppress(ProtocolError):
        decode(data)


@relaxed
@given(st.lists(st.binary(max_size=150), max_size=25))
def test_arbitrary_bytes_in_arbitrary_chunks_are_all_accounted_for(chunks: list[bytes]) -> None:
    """The stream's whole contract on hostile input: no exception, every byte accounted for."""
    stream = PacketStream()
    fed = 0
    for chunk in chunks:
        stream.feed(chunk)
        fed += len(chunk)
        if stream.take() is not None:
            stream.mark_applied()
        assert stream.buffered_bytes < PACKET_SIZE
        c = stream.counters
        assert c.outstanding == 0
        dropped = c.partial_bytes_dropped + c.overflow_bytes_dropped
        assert c.received * PACKET_SIZE + stream.buffered_bytes + dropped == fed
        assert c.bytes_received == fed


def model(blocks: list[bytes]) -> list[str | int]:
    """What a Comau stream must make of each 57-byte block, worked out from struct, not from
    protocol: "accepted" (with its seq), "stale", a non-finite value's index, "framing"."""
    outcomes: list[str | int] = []
    last: int | None = None
    for block in blocks:
        seq, *values, mode_byte = struct.unpack("<Q6dc", block)
        if mode_byte not in COMAU_MODE_BYTES:
            outcomes.append("framing")
            break
        bad = [i for i, v in enumerate(values) if not math.isfinite(v)]
        if bad:
            outcomes.append(bad[0])
        elif last is not None and seq <= last:
            outcomes.append("stale")
        else:
            outcomes.append("accepted")
            last = seq
    return outcomes


def with_mode(mode: bytes) -> st.SearchStrategy[bytes]:
    """57 random bytes whose mode byte is `mode`: random values, often NaN or inf."""
    return st.binary(min_size=PACKET_SIZE - 1, max_size=PACKET_SIZE - 1).map(lambda b: b + mode)


blocks = st.one_of(
    packets.map(encode),
    with_mode(b"j"),
    with_mode(b"i"),
    st.binary(min_size=PACKET_SIZE, max_size=PACKET_SIZE),
)


@relaxed
@given(st.lists(blocks, max_size=30), chunk_sizes)
def test_mixed_stream_matches_a_model_of_the_stream_policy(
    stream: list[bytes], sizes: list[int]
) -> None:
    """Fresh packets are accepted, stale and non-finite ones skipped, a bad mode ends the stream."""
    expected = model(stream)
    receiver = PacketStream(COMAU_MODES)
    outcomes: list[Outcome] = []
    newest: list[int] = []
    for chunk in cut(b"".join(stream), sizes):
        receiver.feed(chunk)
        packet = receiver.take(outcomes)
        if packet is not None:
            newest.append(packet.seq)
            receiver.mark_applied()
    kinds = {
        Outcome.NEWEST: "accepted",
        Outcome.SUPERSEDED: "accepted",
        Outcome.STALE: "stale",
        Outcome.BAD_MODE: "framing",
    }
    got = [kinds.get(o, "non-finite") for o in outcomes]
    assert got == ["non-finite" if isinstance(e, int) else e for e in expected]
    assert receiver.framing_lost == ("framing" in expected)
    accepted_seqs = [
        struct.unpack("<Q", block[:8])[0]
        for block, e in zip(stream, expected, strict=False)
        if e == "accepted"
    ]
    assert newest[-1:] == accepted_seqs[-1:]
    assert set(newest) <= set(accepted_seqs)
