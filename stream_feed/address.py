"""A stream's peer as a flag names it: ``HOST:PORT`` (``[v6]:PORT`` for IPv6)."""

from __future__ import annotations

__all__ = ["parse_address"]


def parse_address(text: str, flag: str) -> tuple[str, int]:
    """``HOST:PORT`` (``[v6]:PORT`` for IPv6); ValueError naming `flag` otherwise."""
    host, sep, port = text.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"{flag} must be HOST:PORT, got {text!r}")
    return host, int(port)
