"""The link's state, why it last dropped, and its counters (`lpc.link.Link` reports them; the
report, the outcome and the tests read them)."""

from __future__ import annotations

import enum
import errno
from dataclasses import dataclass

from protocol import StreamCounters

__all__ = ["DropReason", "LinkCounters", "LinkState", "reason_of"]


class LinkState(enum.StrEnum):
    DISCONNECTED = "disconnected"
    CONNECTING = "connecting"
    HANDSHAKING = "handshaking"
    CONNECTED = "connected"


class DropReason(enum.StrEnum):
    """Why the last connection ended or the last connect attempt failed."""

    NONE = "none"
    PEER_CLOSED = "peer closed"
    RESET = "connection reset"
    FRAMING_LOST = "bad mode byte: framing lost"
    REFUSED = "connection refused"
    CONNECT_TIMEOUT = "connect timed out"
    TLS_FAILED = "TLS handshake failed"
    ERROR = "socket error"


@dataclass(slots=True, kw_only=True)
class LinkCounters(StreamCounters):
    """The stream's packet counters and the connection's (mutable: the report reads them)."""

    connects: int = 0
    disconnects: int = 0
    connect_failures: int = 0


def reason_of(err: int) -> DropReason:
    """The drop reason of a socket error number."""
    if err == errno.ECONNREFUSED:
        return DropReason.REFUSED
    if err == errno.ETIMEDOUT:
        return DropReason.CONNECT_TIMEOUT
    if err == errno.ECONNRESET:
        return DropReason.RESET
    return DropReason.ERROR
