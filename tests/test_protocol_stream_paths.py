"""PacketStream: its outcome does not depend on which path ran or on how the bytes were cut.

The same bytes, cut into any fragments, go through a stream that checks every batch one by one,
one that checks every batch vectorised, and one with the default switch between them; all three
must give the same counts, the same newest packets, the same per-packet outcomes and the same
framing state. What does not depend on the fragmentation at all (received, stale, rejected, gaps,
the last newest packet) is checked against a stream fed everything at once.
"""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from protocol import (
    COMAU_MODES,
    NAO_MODES,
    Mode,
    Outcome,
    Packet,
    PacketStream,
    StreamCounters,
    pack,
)
from tests.test_protocol_properties import cut

relaxed = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow], max_examples=300)

KINDS = st.sampled_from(["valid", "valid", "valid", "valid", "nan", "inf", "bad_mode", "other"])
# Seqs from a small range so that stale packets and gaps are common; some near the uint64 top.
SEQS = st.one_of(st.integers(0, 40), st.integers(2**64 - 40, 2**64 - 1))
PACKETS = st.lists(st.tuples(SEQS, KINDS), min_size=1, max_size=60)
CUTS = st.lists(st.integers(1, 600), min_size=0, max_size=20)
FATES = st.lists(st.sampled_from(["applied", "ignored", "rejected"]), min_size=1, max_size=5)


def wire(packets: list[tuple[int, str]], modes: frozenset[Mode]) -> bytes:
    good, other = sorted(modes)[0], sorted(set(Mode) - modes)[0]
    data = bytearray()
    for seq, kind in packets:
        values = [0.001 * seq, -1e308, 1e308, 0.0, -0.0, 5e-324]
        if kind == "nan":
            values[seq % 6] = math.nan
        elif kind == "inf":
            values[seq % 6] = -math.inf if seq % 2 else math.inf
        mode: Mode | bytes = good
        if kind == "bad_mode":
            mode = b"?"
        elif kind == "other":
            mode = other  # another robot's mode: as bad as any other byte
        data += pack(seq, values, mode)
    return bytes(data)


def run(
    stream: PacketStream, chunks: list[bytes], fates: list[str]
) -> tuple[list[Packet], list[Outcome]]:
    """Feed each chunk and take, marking the newest packets with `fates` in turn."""
    newest: list[Packet] = []
    outcomes: list[Outcome] = []
    for chunk in chunks:
        stream.feed(chunk)
        packet = stream.take(outcomes)
        if packet is None:
            continue
        fate = fates[len(newest) % len(fates)]
        newest.append(packet)
        if fate == "applied":
            stream.mark_applied()
        elif fate == "ignored":
            stream.mark_ignored()
        else:
            stream.mark_rejected()
    return newest, outcomes


def streams(modes: frozenset[Mode]) -> list[PacketStream]:
    return [
        PacketStream(modes, vectorise_above=10**9),  # always one by one
        PacketStream(modes, vectorise_above=0),  # always vectorised
        PacketStream(modes),  # the default switch
    ]


@relaxed
@given(packets=PACKETS, sizes=CUTS, fates=FATES, nao=st.booleans())
def test_scalar_and_vectorised_paths_agree_for_any_fragmentation(
    packets: list[tuple[int, str]], sizes: list[int], fates: list[str], nao: bool
) -> None:
    modes = NAO_MODES if nao else COMAU_MODES
    data = wire(packets, modes)
    chunks = cut(data, sizes)
    results = []
    for stream in streams(modes):
        newest, outcomes = run(stream, chunks, fates)
        results.append(
            (stream.counters, newest, outcomes, stream.framing_lost, stream.buffered_bytes)
        )
    assert results[0] == results[1] == results[2]
    counters, newest, outcomes, framing_lost, _ = results[0]
    assert counters.outstanding == 0
    assert len(outcomes) == counters.received
    assert outcomes.count(Outcome.NEWEST) == len(newest)
    assert outcomes.count(Outcome.SUPERSEDED) == counters.superseded
    assert outcomes.count(Outcome.STALE) == counters.stale
    assert outcomes.count(Outcome.NON_FINITE) == counters.rejected_non_finite
    assert outcomes.count(Outcome.BAD_MODE) == counters.rejected_bad_mode == int(framing_lost)
    assert counters.bytes_received == len(data)
    assert all(packet.mode in modes for packet in newest)


@relaxed
@given(packets=PACKETS, sizes=CUTS)
def test_what_does_not_depend_on_batching_matches_one_batch(
    packets: list[tuple[int, str]], sizes: list[int]
) -> None:
    data = wire(packets, COMAU_MODES)
    whole = PacketStream(COMAU_MODES)
    whole_newest, _ = run(whole, [data], ["applied"])
    pieces = PacketStream(COMAU_MODES)
    pieces_newest, _ = run(pieces, cut(data, sizes), ["applied"])

    def invariant(c: StreamCounters) -> tuple[int, ...]:
        return (
            c.received,
            c.stale,
            c.rejected,
            c.rejected_non_finite,
            c.rejected_bad_mode,
            c.seq_gaps,
            c.applied + c.superseded,
            c.partial_bytes_dropped,
        )

    assert invariant(whole.counters) == invariant(pieces.counters)
    assert whole_newest[-1:] == pieces_newest[-1:]
    assert whole.framing_lost == pieces.framing_lost
