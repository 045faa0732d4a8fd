"""The peer's model of the client's packet accounting (SPEC section 7), from what it wrote.

`as_dict()` names each count by where the client's report keeps it (``packets.stale``); the
packets the client took as valid end as ``applied``, ``superseded`` or ``ignored`` depending on
the ticks they fell in, which the peer cannot know, so their count is the sum
``ACCEPTED_KEY``."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

# The client report's keys whose sum is the packets the peer's model accepts (SPEC section 7).
ACCEPTED_KEY = "packets.applied + packets.superseded + packets.ignored"


@dataclass(slots=True)
class ExpectedAccounting:
    """What the client must count for the packets the peer delivered (SPEC section 7)."""

    received: int = 0
    accepted: int = 0
    stale: int = 0
    rejected: int = 0
    rejected_non_finite: int = 0
    rejected_bad_mode: int = 0
    seq_gaps: int = 0
    last_accepted_seq: int | None = None
    last_accepted_values: tuple[float, ...] | None = None
    _connection_seq: int | None = None

    def new_connection(self) -> None:
        self._connection_seq = None

    def delivered(self, seq: int, values: tuple[float, ...], mode: bytes) -> None:
        self.received += 1
        if mode not in (b"j", b"i"):
            self.rejected += 1
            self.rejected_bad_mode += 1
            return
        if not all(math.isfinite(v) for v in values):
            self.rejected += 1
            self.rejected_non_finite += 1
            return
        last = self._connection_seq
        if last is not None and seq <= last:
            self.stale += 1
            return
        if last is not None and seq - last > 1:
            self.seq_gaps += 1
        self._connection_seq = seq
        self.accepted += 1
        self.last_accepted_seq = seq
        self.last_accepted_values = values

    def as_dict(self) -> dict[str, Any]:
        """The counts under the client report's names (a dotted path, or a sum of them)."""
        return {
            "packets.received": self.received,
            ACCEPTED_KEY: self.accepted,
            "packets.stale": self.stale,
            "packets.rejected": self.rejected,
            "packets.rejected_non_finite": self.rejected_non_finite,
            "packets.rejected_bad_mode": self.rejected_bad_mode,
            "packets.seq_gaps": self.seq_gaps,
        }
