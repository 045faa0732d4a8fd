"""Coverage-guided fuzzing of the packet codec and the stream reader (atheris / libFuzzer).

The input is split into a stream of chunks fed to one ``PacketReader``. The contract checked on
every input, beyond "nothing but a ``ProtocolError`` escapes":

- every packet that comes out re-encodes to exactly the 57 bytes that went in, in stream order;
- a ``NonFiniteValueError`` consumes exactly its packet and names a value that is not finite;
- a bad mode byte sets ``broken``, after which every call raises ``FramingError`` until ``reset()``;
- the bytes buffered always equal the bytes fed minus the bytes consumed;
- ``decode`` of any 57 bytes agrees with the reader, and ``valid_mask`` agrees with both;
- a decoded packet passes ``Packet`` construction (its own validation) unchanged.

Run it through ``fuzz/run_all.py`` or directly with libFuzzer flags, e.g.
``python fuzz/fuzz_packet_reader.py -max_total_time=60 fuzz/corpus/packet_reader``;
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
        PACKET_SIZE,
        FramingError,
        InvalidModeError,
        NonFiniteValueError,
        Packet,
        PacketReader,
        ProtocolError,
        decode,
        decode_many,
        encode,
        valid_mask,
    )

# Largest chunk the splitter makes: a few packets, so that chunks straddle packet boundaries.
MAX_CHUNK_BYTES = 4 * PACKET_SIZE
# Raw layout for the oracle, independent of the codec under test.
_RAW = struct.Struct("<Q6dc")


class HarnessFailure(Exception):
    """The reader broke its contract on this input (a finding, not a ProtocolError)."""


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise HarnessFailure(message)


def _drain(reader: PacketReader, stream: bytes, fed: int, consumed: int) -> int:
    """Take every available packet, checking each against the bytes at its place in `stream`.

    `fed` bytes of `stream` have been fed, `consumed` of them taken; returns the new `consumed`.
    """
    while True:
        block = stream[consumed : min(consumed + PACKET_SIZE, fed)]
        try:
            packet = reader.next_packet()
        except NonFiniteValueError as exc:
            _check(len(block) == PACKET_SIZE, "error raised on a partial packet")
            values = _RAW.unpack(block)[1:7]
            _check(0 <= exc.index < 6 and not math.isfinite(values[exc.index]), "wrong index")
            _check(all(math.isfinite(v) for v in values[: exc.index]), "not the first bad value")
            consumed += PACKET_SIZE
            continue
        except InvalidModeError as exc:
            _check(len(block) == PACKET_SIZE, "mode error raised on a partial packet")
            _check(exc.mode_byte == block[56] and block[56:] not in (b"j", b"i"), "wrong mode")
            _check(reader.broken, "a bad mode byte did not break the reader")
            return consumed + PACKET_SIZE
        if packet is None:
            _check(len(block) < PACKET_SIZE, "None returned with a whole packet buffered")
            return consumed
        _check(encode(packet) == block, "packet does not re-encode to its bytes")
        rebuilt = Packet(seq=packet.seq, values=packet.values, mode=packet.mode)
        _check(rebuilt == packet, "a decoded packet does not pass construction unchanged")
        consumed += PACKET_SIZE


def _check_single_packet_decoders(block: bytes) -> None:
    """decode() and the bulk decoder agree on one 57-byte block."""
    try:
        packet: Packet | None = decode(block)
    except ProtocolError:
        packet = None
    if packet is not None:
        _check(encode(packet) == block, "decode() result does not re-encode")
    mask = valid_mask(decode_many(block))
    _check(bool(mask[0]) == (packet is not None), "valid_mask disagrees with decode()")


def one_input(data: bytes) -> None:
    provider = atheris.FuzzedDataProvider(data)
    split_seed = provider.ConsumeBytes(8)
    stream = provider.ConsumeBytes(provider.remaining_bytes())
    reader = PacketReader()
    fed = consumed = 0
    sizes = split_seed or b"\x39"
    index = 0
    while fed < len(stream):
        size = 1 + sizes[index % len(sizes)] % MAX_CHUNK_BYTES
        index += 1
        reader.feed(stream[fed : fed + size])
        fed = min(fed + size, len(stream))
        if reader.broken:
            try:
                reader.next_packet()
            except FramingError:
                pass
            else:
                raise HarnessFailure("a broken reader returned instead of raising")
            break
        consumed = _drain(reader, stream, fed, consumed)
        if not reader.broken:
            _check(reader.buffered_bytes == fed - consumed, "buffered bytes lost or duplicated")
    if reader.broken:
        reader.reset()
        _check(not reader.broken and reader.buffered_bytes == 0, "reset() did not clear")
        _check(reader.next_packet() is None, "a reset reader returned a packet")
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
