"""A stream's peer as a flag names it: ``HOST:PORT`` (``[v6]:PORT`` for IPv6)."""

from __future__ import annotations

from teleop_cli.values import host_and_port

__all__ = ["parse_address"]


def parse_address(text: str, flag: str) -> tuple[str, int]:
    """``HOST:PORT`` (``[v6]:PORT`` for IPv6) as `teleop_cli.values.host_and_port` reads it; a
    ValueError naming `flag` otherwise (``--client must be HOST:PORT, got 'x'``)."""
    try:
        return host_and_port(text)
    except ValueError as exc:
        raise ValueError(f"{flag} {exc}") from None
