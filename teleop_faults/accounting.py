"""What the client must count for the packets the peer delivered (SPEC section 7).

No model of its own: the peer feeds what it delivered, packet by packet, to the same
``protocol.PacketStream`` (the Comau modes) that the client's link reads with, so the rules exist
once. `as_dict()` names each count by where the client's report keeps it (``packets.stale``); the
packets the client took as valid end as ``applied``, ``superseded`` or ``ignored`` depending on
the ticks they fell in, which the peer cannot know, so their count is the sum ``ACCEPTED_KEY``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from protocol import COMAU_MODES, Mode, PacketStream, pack

# The client report's keys whose sum is the packets the peer's model accepts (SPEC section 7).
ACCEPTED_KEY = "packets.applied + packets.superseded + packets.ignored"


class ExpectedAccounting:
    """The client's counts for what was delivered, connection by connection."""

    def __init__(self) -> None:
        self._stream = PacketStream(COMAU_MODES)
        self.last_accepted_seq: int | None = None
        self.last_accepted_values: tuple[float, ...] | None = None

    def new_connection(self) -> None:
        """The client reconnected: a new sequence and framing (as the link resets its stream)."""
        self._stream.reset()

    def delivered(self, seq: int, values: Sequence[float], mode: Mode | bytes) -> None:
        """One packet the client was sent and must have read (``mode``: any byte, bad ones too)."""
        self._stream.feed(pack(seq, values, mode))
        packet = self._stream.take()
        if packet is not None:
            self._stream.mark_applied()  # accepted: one packet a batch is never superseded
            self.last_accepted_seq = packet.seq
            self.last_accepted_values = packet.values

    def as_dict(self) -> dict[str, Any]:
        """The counts under the client report's names (a dotted path, or a sum of them)."""
        c = self._stream.counters
        return {
            "packets.received": c.received,
            ACCEPTED_KEY: c.applied,
            "packets.stale": c.stale,
            "packets.rejected": c.rejected,
            "packets.rejected_non_finite": c.rejected_non_finite,
            "packets.rejected_bad_mode": c.rejected_bad_mode,
            "packets.seq_gaps": c.seq_gaps,
        }
