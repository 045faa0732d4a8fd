"""What the TCP server needs of the configuration, and nothing else: where it listens, whom it
admits, how it paces and repeats the source, when it starts and stops, its clients' buffers.

The composition root (`teleop_server.assembly.serving_settings`) takes them from the
`ServerConfig`; the retargeting and the source are the server's parts, not its settings, and say
what they are themselves (`FramePipeline.describe_retargeting`, `Source.name`).
"""

from __future__ import annotations

import ipaddress
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

__all__ = ["IpNetwork", "ServingSettings", "admits"]

IpNetwork = ipaddress.IPv4Network | ipaddress.IPv6Network


def admits(allow: tuple[IpNetwork, ...], address: str) -> bool:
    """True when a peer at `address` may connect: `allow` is empty or holds it (``--allow``; an
    IPv4-mapped IPv6 peer is its IPv4 address); an unparsable address may not."""
    if not allow:
        return True
    try:
        peer = ipaddress.ip_address(address.split("%", 1)[0])
    except ValueError:
        return False
    if isinstance(peer, ipaddress.IPv6Address) and peer.ipv4_mapped is not None:
        peer = peer.ipv4_mapped
    return any(peer in network for network in allow)


@dataclass(frozen=True, slots=True, kw_only=True)
class ServingSettings:
    """The server's settings, each the `ServerConfig` field of the same name (its defaults and
    checks are the configuration's: none is restated here)."""

    host: str
    port: int
    allow: tuple[IpNetwork, ...]
    max_clients: int | None
    wait_clients: int
    once: bool
    pace: Literal["realtime", "none"]
    rate_hz: float
    loop_source: bool
    client_queue: int
    sndbuf_bytes: int
    tls_cert: Path | None
    tls_key: Path | None

    def admits(self, address: str) -> bool:
        """True when a peer at `address` may connect (`admits`)."""
        return admits(self.allow, address)
