"""Reassembling packets from a TCP byte stream (SPEC section 2), sans-IO.

`feed()` any fragments (one byte at a time, a packet split across reads, thousands of packets
in one read); `next_packet()` returns the next whole packet or None when more data is needed.
A short buffer is never an error.

Error policy (the receiver decides what to do; this is what the reader guarantees):

- ``NonFiniteValueError`` (an ``InvalidPacketError``): the packet was well framed but a value is NaN
  or ±inf. Its 57 bytes have been consumed, the stream is still aligned, and the caller may count it
  as rejected and call ``next_packet()`` again.
- ``InvalidModeError`` (a ``FramingError``): the mode byte is not one of ``modes`` (default the
  Comau modes 'j' and 'i'). The stream
  has no resync marker, so alignment can no longer be trusted. The packet's 57 bytes have been
  consumed, but the caller should drop the connection (the LPC client does) rather than guess;
  `broken` is then True and every further `next_packet()` raises ``FramingError`` again.
"""

from __future__ import annotations

from collections.abc import Iterable

from protocol.errors import FramingError, InvalidModeError
from protocol.packet import (
    COMAU_MODES,
    MODE_OFFSET,
    PACKET_SIZE,
    Mode,
    Packet,
    _decode_unchecked,
    mode_names,
)

# Compact the buffer once this many consumed bytes sit at its front: amortised O(1) per byte
# without copying the tail on every packet.
_COMPACT_THRESHOLD_BYTES = 64 * 1024


class PacketReader:
    """Incremental packet decoder over a byte stream."""

    __slots__ = ("_broken", "_buffer", "_good_bytes", "_modes", "_start")

    def __init__(self, modes: Iterable[Mode] = COMAU_MODES) -> None:
        self._modes = frozenset(modes)
        self._good_bytes = frozenset(m.byte[0] for m in self._modes)
        self._buffer = bytearray()
        self._start = 0
        self._broken = False

    @property
    def broken(self) -> bool:
        """True once a framing error was seen: the stream can no longer be trusted."""
        return self._broken

    @property
    def buffered_bytes(self) -> int:
        """Bytes received but not yet returned as packets."""
        return len(self._buffer) - self._start

    def feed(self, data: bytes | bytearray | memoryview) -> None:
        """Append bytes read off the stream."""
        if self._start >= _COMPACT_THRESHOLD_BYTES:
            del self._buffer[: self._start]
            self._start = 0
        self._buffer += data

    def next_packet(self) -> Packet | None:
        """The next complete packet, or None when more data is needed.

        Raises ``NonFiniteValueError`` for a well-framed packet with a NaN/inf value (skippable) and
        ``InvalidModeError``/``FramingError`` once the framing is lost (drop the link).
        """
        if self._broken:
            raise FramingError("the stream lost its framing earlier; drop the connection")
        start = self._start
        if len(self._buffer) - start < PACKET_SIZE:
            return None
        self._start = start + PACKET_SIZE
        mode_byte = self._buffer[start + MODE_OFFSET]
        if mode_byte not in self._good_bytes:
            self._broken = True
            raise InvalidModeError(
                f"mode byte 0x{mode_byte:02x} is not {mode_names(self._modes)}: framing lost",
                mode_byte=mode_byte,
            )
        return _decode_unchecked(self._buffer, start)

    def reset(self) -> None:
        """Forget all buffered bytes and any framing error: for a new connection."""
        self._buffer.clear()
        self._start = 0
        self._broken = False
