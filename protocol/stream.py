"""The receiving end of a packet stream, sans-IO: bytes in; the newest packet and its counts out.

A receiver feeds what it read (``feed(data)``, or ``get_buffer(n)`` to ``recv_into`` and
``buffer_updated(n)``: no copy) and calls ``take()`` once per batch (the LPC: once per tick).
``take()`` looks at every whole packet buffered and returns the newest fresh valid one, or None;
a partial packet stays buffered for the next batch (a short buffer is never an error).

Accounting (SPEC section 7), in ``counters``. Every whole packet is ``received`` and ends as one of:

- ``rejected``: a NaN/inf value (``rejected_non_finite``; its 57 bytes are skipped and the stream
  is still aligned), or a mode byte outside the stream's ``modes`` (``rejected_bad_mode``). There is
  no resync marker, so a bad mode loses the framing: ``framing_lost`` becomes True, the bytes after
  the packet are not packets and go to ``partial_bytes_dropped``, and so does every byte fed until
  ``reset()``. The receiver must drop the connection (the LPC's link does);
- ``stale``: its seq did not increase over the last accepted one since the last ``reset()``;
- ``superseded``: valid and fresh, but a newer one came in the same batch;
- the newest: returned by ``take()``. The caller ends its accounting with ``mark_applied()``,
  ``mark_ignored()`` or ``mark_rejected()`` before the next ``take()`` (a mark without a packet
  waiting, or a take with one unmarked, is a ``StreamUsageError``); then
  ``received = applied + superseded + stale + ignored + rejected`` holds exactly.

A fresh seq more than one above the last accepted is a ``seq_gaps``; the first packet after a
``reset()`` starts a new sequence (no gap, never stale). ``reset()`` is for a new connection: the
partial packet buffered is dropped (counted), the framing and the sequence start again.

The buffer is bounded: it holds at most ``max_buffer_bytes`` (``DEFAULT_MAX_BUFFER_BYTES``, 1 MiB)
between two ``take()`` calls, as h11 bounds its receive buffer (``max_buffer_size``). A feed that
would pass the bound first drops the **oldest whole packets**, unread, as many as the new bytes
need: a receiver applies only the newest packet, so the oldest are the ones worth least, and
whole packets from a packet boundary keep the framing. Their bytes never become packets: they are
counted in ``overflow_bytes_dropped`` (not ``received``, like ``partial_bytes_dropped``, so the
identity above stays exact), and the seqs they carried show as a gap (``seq_gaps``) at the next
fresh packet. So ``bytes_received = 57·received + partial_bytes_dropped + overflow_bytes_dropped
+ buffered_bytes`` at all times. ``get_buffer(n)`` makes room the same way, and refuses
(``StreamUsageError``) an `n` that even an empty buffer could not take. The LPC's link reads at
most its per-tick budget and takes every tick, so its stream never overflows; should it, the link
carries on with the newest packets and the report says how many bytes went
(``packets.overflow_bytes_dropped``).

Up to ``vectorise_above`` packets a batch are checked one by one with ``struct``; larger batches
(a backlog after a stall) over a numpy view of the buffer (``protocol.bulk.scan_vectorised``). The
outcome does not depend on the path: the same counts, the same newest packet, the same outcomes.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from protocol.bulk import mode_table, scan_vectorised
from protocol.counters import Outcome, StreamCounters
from protocol.errors import StreamUsageError
from protocol.packet import (
    COMAU_MODES,
    MODE_OFFSET,
    PACKET_SIZE,
    PACKET_STRUCT,
    Mode,
    Packet,
    decode,
    packet_of_fields,
)

# Up to this many packets a batch, one by one is cheaper than numpy's fixed overhead (~10 µs):
# benchmarks/bench_control.py, p50 of feed + take + mark, 8 packets 4.5 µs one by one against
# 10.6 µs vectorised, 24 packets 11.1 against 11.0, 32 packets 14.3 against 11.0.
SCALAR_BATCH_MAX = 24
# Initial buffer: 16 KiB and a partial packet, what the LPC's link reads a tick at most. The
# buffer grows when a caller feeds more before taking, up to its bound.
DEFAULT_CAPACITY_BYTES = 16 * 1024 + PACKET_SIZE
# The bound of the buffer between two take() calls: 1 MiB is 18,396 packets, 18 s of a 1 kHz
# stream and 10 min of a 30 Hz one. A receiver that falls further behind has no use for the oldest
# targets (it applies the newest), and no peer may make a receiver's memory grow without bound.
DEFAULT_MAX_BUFFER_BYTES = 1 << 20


class PacketStream:
    """Reassembles, validates and accounts for the packets of one byte stream."""

    __slots__ = (
        "_bad_mode_byte",
        "_buffer",
        "_fill",
        "_good_bytes",
        "_good_table",
        "_last_seq",
        "_max_buffer_bytes",
        "_pending",
        "_vectorise_above",
        "_view",
        "counters",
        "modes",
    )

    def __init__(
        self,
        modes: Iterable[Mode] = COMAU_MODES,
        *,
        counters: StreamCounters | None = None,
        capacity_bytes: int = DEFAULT_CAPACITY_BYTES,
        max_buffer_bytes: int = DEFAULT_MAX_BUFFER_BYTES,
        vectorise_above: int = SCALAR_BATCH_MAX,
    ) -> None:
        self.modes = frozenset(modes)
        if not self.modes or not all(isinstance(m, Mode) for m in self.modes):
            raise StreamUsageError("a stream needs at least one protocol.Mode to accept")
        if max_buffer_bytes < 2 * PACKET_SIZE:
            raise StreamUsageError(
                f"max_buffer_bytes {max_buffer_bytes} is less than two packets ({2 * PACKET_SIZE})"
            )
        self._max_buffer_bytes = max_buffer_bytes
        self.counters = counters if counters is not None else StreamCounters()
        self._good_bytes = frozenset(m.byte[0] for m in self.modes)
        self._good_table = mode_table(self.modes)
        self._vectorise_above = vectorise_above
        self._buffer = bytearray(min(max(capacity_bytes, PACKET_SIZE), max_buffer_bytes))
        self._view = memoryview(self._buffer)
        self._fill = 0
        self._last_seq: int | None = None
        self._pending = False
        self._bad_mode_byte: int | None = None

    # -- state -------------------------------------------------------------------------------
    @property
    def framing_lost(self) -> bool:
        """True after a bad mode byte, until ``reset()``: drop the connection."""
        return self._bad_mode_byte is not None

    @property
    def bad_mode_byte(self) -> int | None:
        """The mode byte that lost the framing (None: the framing is intact)."""
        return self._bad_mode_byte

    @property
    def buffered_bytes(self) -> int:
        """Bytes fed and not yet taken: less than one packet after a ``take()``."""
        return self._fill

    @property
    def max_buffer_bytes(self) -> int:
        """The most the stream buffers between two ``take()`` calls (see the module docstring)."""
        return self._max_buffer_bytes

    @property
    def last_seq(self) -> int | None:
        """The last accepted seq since the last ``reset()`` (None: none yet)."""
        return self._last_seq

    # -- bytes in ----------------------------------------------------------------------------
    def feed(self, data: bytes | bytearray | memoryview) -> None:
        """Append bytes read off the stream (copied: the caller may reuse its buffer)."""
        size = len(data)
        if self._bad_mode_byte is not None:
            self.counters.bytes_received += size
            self.counters.partial_bytes_dropped += size
            return
        self.counters.bytes_received += size
        if self._fill + size > len(self._buffer):
            skip = self._make_room(size)
            if skip:  # the oldest packets were in `data` itself
                data = memoryview(data)[skip:]
                size -= skip
        fill = self._fill
        self._view[fill : fill + size] = data
        self._fill = fill + size

    def get_buffer(self, size: int) -> memoryview:
        """A writable view of `size` free bytes to receive into; then ``buffer_updated(n)``.

        Past the bound, the oldest whole packets buffered make room (counted); a `size` that no
        room can be made for (more than ``max_buffer_bytes`` less the partial packet) is a
        ``StreamUsageError``."""
        if self._fill + size > len(self._buffer):
            partial = self._fill % PACKET_SIZE
            if partial + size > self._max_buffer_bytes:
                raise StreamUsageError(
                    f"get_buffer({size}): the stream holds at most {self._max_buffer_bytes} bytes"
                    f" and {partial} are a partial packet"
                )
            self._make_room(size)
        return self._view[self._fill : self._fill + size]

    def buffer_updated(self, nbytes: int) -> None:
        """`nbytes` were written at the start of the last ``get_buffer()`` view."""
        self.counters.bytes_received += nbytes
        if self._bad_mode_byte is not None:
            self.counters.partial_bytes_dropped += nbytes
            return
        self._fill += nbytes

    def _make_room(self, size: int) -> int:
        """Room for `size` more bytes: grow up to the bound, then drop the oldest whole packets
        (counted). Returns how many bytes of the incoming ones are dropped too (the buffer held
        fewer whole packets than had to go); the caller skips them."""
        fill = self._fill
        excess = fill + size - self._max_buffer_bytes
        skip = 0
        if excess > 0:
            dropped = -(-excess // PACKET_SIZE) * PACKET_SIZE  # whole packets, from a boundary
            self.counters.overflow_bytes_dropped += dropped
            if dropped <= fill:
                self._buffer[: fill - dropped] = self._view[dropped:fill]
                self._fill = fill - dropped
            else:
                skip = dropped - fill
                self._fill = 0
        needed = self._fill + size - skip
        if needed > len(self._buffer):
            grown = min(max(needed, 2 * len(self._buffer)), self._max_buffer_bytes)
            self._view.release()
            self._buffer.extend(bytes(grown - len(self._buffer)))
            self._view = memoryview(self._buffer)
        return skip

    # -- packets out -------------------------------------------------------------------------
    def take(self, outcomes: list[Outcome] | None = None) -> Packet | None:
        """Account for every whole packet buffered; the newest fresh valid one, or None.

        `outcomes`, when given, gets one ``Outcome`` per packet of the batch, in stream order.
        Raises ``StreamUsageError`` if the newest packet of the last batch was not marked.
        """
        if self._pending:
            raise StreamUsageError("the last packet take() returned was not marked")
        fill = self._fill
        count = fill // PACKET_SIZE
        if count == 0:
            return None
        counters = self.counters
        packet: Packet | None = None
        if count > self._vectorise_above:
            newest, self._last_seq, bad_mode = scan_vectorised(
                self._buffer, count, self._last_seq, counters, self._good_table, outcomes
            )
            if newest >= 0:
                start = newest * PACKET_SIZE
                packet = decode(self._view[start : start + PACKET_SIZE])
        else:
            fields, bad_mode = self._scan(count, outcomes)
            if fields is not None:
                packet = packet_of_fields(fields)
        if packet is not None:
            self._pending = True
        if bad_mode >= 0:
            self._bad_mode_byte = self._buffer[bad_mode * PACKET_SIZE + MODE_OFFSET]
            counters.partial_bytes_dropped += fill - (bad_mode + 1) * PACKET_SIZE
            self._fill = 0
            return packet
        taken = count * PACKET_SIZE
        rest = fill - taken
        if rest:
            self._buffer[:rest] = self._view[taken:fill]
        self._fill = rest
        return packet

    def _scan(
        self, count: int, outcomes: list[Outcome] | None
    ) -> tuple[tuple[Any, ...] | None, int]:
        """One by one: ``(the newest packet's fields or None, bad-mode index or -1)``.

        The fields are ``PACKET_STRUCT``'s, already unpacked and checked: the newest packet is
        built from them, not decoded a second time.
        """
        data = self._buffer
        counters = self.counters
        good_bytes = self._good_bytes
        last_seq = self._last_seq
        newest = -1
        newest_fields: tuple[Any, ...] | None = None
        base = len(outcomes) if outcomes is not None else 0
        unpack_from = PACKET_STRUCT.unpack_from
        isfinite = math.isfinite
        for index in range(count):
            offset = index * PACKET_SIZE
            counters.received += 1
            if data[offset + MODE_OFFSET] not in good_bytes:
                counters.rejected += 1
                counters.rejected_bad_mode += 1
                if outcomes is not None:
                    outcomes.append(Outcome.BAD_MODE)
                self._last_seq = last_seq
                return newest_fields, index
            fields = unpack_from(data, offset)
            seq, v0, v1, v2, v3, v4, v5, _ = fields
            # x - x is 0.0 for finite x only; a finite sum can still overflow: confirm each.
            total = v0 + v1 + v2 + v3 + v4 + v5
            if total - total != 0.0 and not (
                isfinite(v0)
                and isfinite(v1)
                and isfinite(v2)
                and isfinite(v3)
                and isfinite(v4)
                and isfinite(v5)
            ):
                counters.rejected += 1
                counters.rejected_non_finite += 1
                outcome = Outcome.NON_FINITE
            elif last_seq is not None and seq <= last_seq:
                counters.stale += 1
                outcome = Outcome.STALE
            else:
                if last_seq is not None and seq - last_seq > 1:
                    counters.seq_gaps += 1
                if newest >= 0:
                    counters.superseded += 1
                    if outcomes is not None:
                        outcomes[base + newest] = Outcome.SUPERSEDED
                newest = index
                newest_fields = fields
                last_seq = seq
                outcome = Outcome.NEWEST
            if outcomes is not None:
                outcomes.append(outcome)
        self._last_seq = last_seq
        return newest_fields, -1

    # -- the caller's part of the accounting -------------------------------------------------
    def mark_applied(self) -> None:
        """The packet take() returned became the target."""
        self._settle()
        self.counters.applied += 1

    def mark_ignored(self) -> None:
        """The packet take() returned arrived while the receiver was not applying targets."""
        self._settle()
        self.counters.ignored += 1

    def mark_rejected(self) -> None:
        """The packet take() returned was valid on the wire but unusable (e.g. unreachable)."""
        self._settle()
        self.counters.rejected += 1

    def _settle(self) -> None:
        if not self._pending:
            raise StreamUsageError("no packet from take() is waiting to be marked")
        self._pending = False

    def reset(self) -> None:
        """A new connection: drop the partial packet (counted), restart framing and sequence."""
        self.counters.partial_bytes_dropped += self._fill
        self._fill = 0
        self._last_seq = None
        self._bad_mode_byte = None
