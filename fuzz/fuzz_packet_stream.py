"""Coverage-guided fuzzing of the packet codec and the packet stream (atheris / libFuzzer).

The input is split into a stream of chunks fed to a ``PacketStream`` that checks every batch one
by one and to one that checks every batch vectorised, taking after each chunk. The contract checked
on every input, beyond "no exception":

- both paths give the same newest packets, outcomes and counters;
- the outcomes match a model of SPEC sections 2 and 7 worked out with ``struct`` alone (fresh,
  stale, non-finite, a bad mode that ends the stream), and each newest packet is the last fresh
  packet of its batch, re-encoding to exactly its 57 bytes;
- every byte is accounted for: received packets x 57 + buffered + dropped = fed, and
  ``received = applied + superseded + stale + ignored + rejected`` after the mark;
- after a bad mode byte nothing more comes out until ``reset()``;
- ``decode`` of any 57 bytes agrees with ``valid_mask``, and a decoded packet passes ``Packet``
  construction unchanged.

Run it through ``fuzz/run_all.py`` or directly with libFuzzer flags, e.g.
``python fuzz/fuzz_packet_stream.py -max_total_time=60 fuzz/corpus/packet_stream``;
give a crash file instead of a directory to replay it.
"""

from __future__ import annotations

import contextlib
import math
import struct
import sys

import atheris

with atheris.instrument_imports(include=["protocol"]):
    from protocol import (
        COMAU_MODES,
        PACKET_SIZE,
        Outcome,
        Packet,
        PacketStream,
        ProtocolError,
        decode,
        decode_many,
        encode,
        valid_mask,
    )

# Largest chunk the splitter makes: a few packets, so that chunks straddle packet boundaries and
# batches are large enough for the vectorised path.
MAX_CHUNK_BYTES = 12 * PACKET_SIZE
# Raw layout and mode bytes for the oracle, independent of the code under test (SPEC section 2).
_RAW = struct.Struct("<Q6dc")
_COMAU_MODE_BYTES = (b"j", b"i")


class HarnessFailure(Exception):
    """The stream broke its contract on this input (a finding)."""


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise HarnessFailure(message)


def _model(stream: bytes) -> list[Outcome | None]:
    """Each whole block's outcome, None for "fresh" (newest or superseded: batching decides)."""
    outcomes: list[Outcome | None] = []
    last: int | None = None
    for offset in range(0, len(stream) - PACKET_SIZE + 1, PACKET_SIZE):
        seq, *values, mode_byte = _RAW.unpack_from(stream, offset)
        if mode_byte not in _COMAU_MODE_BYTES:
            outcomes.append(Outcome.BAD_MODE)
            break
        if not all(math.isfinite(v) for v in values):
            outcomes.append(Outcome.NON_FINITE)
        elif last is not None and seq <= last:
            outcomes.append(Outcome.STALE)
        else:
            outcomes.append(None)
            last = seq
    return outcomes


def _run(stream: bytes, sizes: bytes, vectorise_above: int) -> tuple[object, ...]:
    receiver = PacketStream(COMAU_MODES, vectorise_above=vectorise_above)
    outcomes: list[Outcome] = []
    newest: list[Packet] = []
    fed = index = 0
    while fed < len(stream):
        size = 1 + sizes[index % len(sizes)] % MAX_CHUNK_BYTES
        index += 1
        chunk = stream[fed : fed + size]
        receiver.feed(chunk)
        fed += len(chunk)
        before = len(outcomes)
        packet = receiver.take(outcomes)
        batch = outcomes[before:]
        if packet is not None:
            _check(batch.count(Outcome.NEWEST) == 1, "a packet returned without one NEWEST")
            position = before + batch.index(Outcome.NEWEST)
            block = stream[position * PACKET_SIZE : (position + 1) * PACKET_SIZE]
            _check(encode(packet) == block, "the newest packet does not re-encode to its bytes")
            after = batch[batch.index(Outcome.NEWEST) + 1 :]
            _check(Outcome.SUPERSEDED not in after, "a packet superseded by an older one")
            newest.append(packet)
            receiver.mark_applied()
        else:
            _check(Outcome.NEWEST not in batch, "NEWEST without a packet returned")
        c = receiver.counters
        _check(c.outstanding == 0, "packets left unaccounted for")
        dropped = c.partial_bytes_dropped + c.overflow_bytes_dropped
        accounted = c.received * PACKET_SIZE + receiver.buffered_bytes + dropped
        _check(accounted == fed, "bytes lost or counted twice")
        _check(receiver.buffered_bytes < PACKET_SIZE, "a whole packet left in the buffer")
    if receiver.framing_lost:
        receiver.feed(stream[:PACKET_SIZE])
        _check(receiver.take() is None, "a packet came out after the framing was lost")
        receiver.reset()
        _check(not receiver.framing_lost and receiver.buffered_bytes == 0, "reset() did not clear")
    return receiver.counters.as_dict(), newest, outcomes


def _check_single_packet_decoders(block: bytes) -> None:
    """decode() and the bulk decoder agree on one 57-byte block."""
    try:
        packet: Packet | None = decode(block)
    except ProtocolError:
        packet = None
    if packet is not None:
        _check(encode(packet) == block, "decode() result does not re-encode")
        rebuilt = Packet(seq=packet.seq, values=packet.values, mode=packet.mode)
        _check(rebuilt == packet, "a decoded packet does not pass construction unchanged")
    mask = valid_mask(decode_many(block))
    _check(bool(mask[0]) == (packet is not None), "valid_mask disagrees with decode()")


def one_input(data: bytes) -> None:
    provider = atheris.FuzzedDataProvider(data)
    sizes = provider.ConsumeBytes(8) or b"\x39"
    stream = provider.ConsumeBytes(provider.remaining_bytes())
    scalar = _run(stream, sizes, vectorise_above=10**9)
    vectorised = _run(stream, sizes, vectorise_above=0)
    _check(scalar == vectorised, "the scalar and vectorised paths disagree")
    _, _, outcomes = scalar
    assert isinstance(outcomes, list)
    model = _model(stream)
    fresh = (Outcome.NEWEST, Outcome.SUPERSEDED)
    _check(len(outcomes) == len(model), "not one outcome per whole packet")
    for got, expected in zip(outcomes, model, strict=True):
        _check(got in fresh if expected is None else got is expected, "outcome differs")
    if len(stream) >= PACKET_SIZE:
        _check_single_packet_decoders(stream[:PACKET_SIZE])
    with contextlib.suppress(ProtocolError):
        decode(stream)


def main() -> int:
    atheris.Setup(sys.argv, one_input)
    atheris.Fuzz()
    return 0  # pragma: no cover - atheris.Fuzz() does not return


if __name__ == "__main__":
    sys.exit(main())
