"""What a packet stream counts (SPEC section 7) and what became of each packet."""

from __future__ import annotations

import enum
from dataclasses import asdict, dataclass


class Outcome(enum.Enum):
    """What became of one packet of a batch (``PacketStream.take(outcomes=...)``)."""

    NEWEST = "newest"
    """The newest fresh valid packet: returned, and its fate (applied, ignored, rejected) is the
    caller's to mark."""
    SUPERSEDED = "superseded"
    """Valid and fresh, but a newer one came in the same batch."""
    STALE = "stale"
    """Valid, but its seq did not increase over the last accepted one of the connection."""
    NON_FINITE = "non-finite"
    """Rejected: a NaN or ±inf value. The stream is still aligned."""
    BAD_MODE = "bad mode"
    """Rejected: a mode byte the stream does not accept. The framing is lost."""


@dataclass(slots=True, kw_only=True)
class StreamCounters:
    """Packet counters of SPEC section 7 and their detail; mutable, read at the end of a run.

    ``received = applied + superseded + stale + ignored + rejected`` once the caller has marked the
    newest packet of the last batch (``outstanding`` is then 0), and every byte is counted once:
    ``bytes_received = 57·received + partial_bytes_dropped + overflow_bytes_dropped`` plus the
    bytes still buffered.
    """

    received: int = 0
    applied: int = 0
    superseded: int = 0
    stale: int = 0
    ignored: int = 0
    rejected: int = 0
    rejected_non_finite: int = 0
    rejected_bad_mode: int = 0
    seq_gaps: int = 0
    bytes_received: int = 0
    partial_bytes_dropped: int = 0
    """Bytes that never became a packet: a partial packet at a reset, the bytes after a bad mode."""
    overflow_bytes_dropped: int = 0
    """Whole packets dropped unread because the buffer reached its bound (``PacketStream``'s
    ``max_buffer_bytes``): the oldest, never ``received``; a multiple of 57."""

    @property
    def outstanding(self) -> int:
        """Packets not yet accounted for: 0 once the caller marked the packet take() returned."""
        return self.received - (
            self.applied + self.superseded + self.stale + self.ignored + self.rejected
        )

    def as_dict(self) -> dict[str, int]:
        return asdict(self)
