"""What the client must count for the packets the peer delivered (SPEC section 7).

No model of its own: the peer feeds what it delivered, packet by packet, to the same
``protocol.PacketStream`` (the Comau modes) that the client's link reads with, so the rules exist
once. A packet the stream returns is ``accepted``: the client counts it ``applied``,
``superseded`` or ``ignored``, depending on the ticks it falls in.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from protocol import COMAU_MODES, Mode, PacketStream, pack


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
        c = self._stream.counters
        return {
            "received": c.received,
            "accepted": c.applied,
            "stale": c.stale,
            "rejected": c.rejected,
            "rejected_non_finite": c.rejected_non_finite,
            "rejected_bad_mode": c.rejected_bad_mode,
            "seq_gaps": c.seq_gaps,
        }
