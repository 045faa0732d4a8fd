"""A reader of a stream of versioned fixed-layout messages (the state stream's and the overrides'),
sans-IO: `feed()` fragments, `next_message()` the next whole message. The first byte of a message
is its version, which gives its length; the layouts are in `protocol.state`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Generic, TypeVar

from protocol.errors import FramingError, UnknownVersionError

__all__ = ["MessageReader"]

M = TypeVar("M")
# Compact the buffer once this many consumed bytes sit at its front.
_COMPACT_THRESHOLD_BYTES = 16 * 1024


class MessageReader(Generic[M]):
    """Reassembles messages from a byte stream: `feed()` fragments, `next_message()` returns the
    next whole message or None when more bytes are needed. A message's length is known from its
    first byte, the version (`sizes`).

    Error policy: an ``InvalidMessageError`` consumed its message and the stream stays aligned
    (call again); an ``UnknownVersionError`` (a first byte not in `sizes`) breaks the reader
    (`broken`): every further call raises ``FramingError``, the caller drops the connection.
    """

    __slots__ = ("_broken", "_buffer", "_decode_at", "_sizes", "_start", "_what")

    def __init__(
        self,
        sizes: Mapping[int, int],
        decode_at: Callable[[bytearray, int], M],
        *,
        what: str = "message",
    ) -> None:
        self._sizes = dict(sizes)
        self._decode_at = decode_at
        self._what = what
        self._buffer = bytearray()
        self._start = 0
        self._broken = False

    @property
    def broken(self) -> bool:
        return self._broken

    @property
    def buffered_bytes(self) -> int:
        return len(self._buffer) - self._start

    def feed(self, data: bytes | bytearray | memoryview) -> None:
        if self._start >= _COMPACT_THRESHOLD_BYTES:
            del self._buffer[: self._start]
            self._start = 0
        self._buffer += data

    def next_message(self) -> M | None:
        if self._broken:
            raise FramingError("the stream lost its framing earlier; drop the connection")
        start = self._start
        buffer = self._buffer
        if len(buffer) <= start:
            return None
        version = buffer[start]
        size = self._sizes.get(version)
        if size is None:
            self._broken = True
            known = " or ".join(str(v) for v in self._sizes)
            raise UnknownVersionError(
                f"{self._what} version {version} is not {known}: framing lost", version=version
            )
        end = start + size
        if len(buffer) < end:
            return None
        self._start = end
        try:
            return self._decode_at(buffer, start)
        except UnknownVersionError:
            self._broken = True
            raise
