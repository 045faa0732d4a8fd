"""One client connection of the fan-out server: non-blocking writes into a bounded backlog.

Only the newest target matters to the robot, and a slow or stuck client must never hold up the
others or grow memory. So nothing here is ever awaited: `offer()` hands the packet's bytes to the
transport while the transport's buffer is below a small limit (``WRITE_BUFFER_HIGH_BYTES``, above
a small kernel send buffer); past it, packets go into the connection's own bounded backlog, and
when that is full the oldest unsent packet is dropped for the newest, counted. Memory per client is
bounded by kernel buffer + transport limit + backlog, whatever the client does.

The link is one way: bytes a client sends are read and discarded (counted); a client that sends more
than ``INBOUND_BYTES_PER_S`` has its reading paused for a second, so it cannot steal the loop.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import logging
import socket
from dataclasses import dataclass
from typing import Protocol, cast

from protocol import PACKET_SIZE

logger = logging.getLogger("teleop_server.serving.server")

WRITE_BUFFER_HIGH_BYTES = 8 * PACKET_SIZE
"""Transport buffer above which a client is 'behind' and its packets go to its own backlog,
where old ones can still be dropped (bytes handed to the transport cannot be taken back)."""
WRITE_BUFFER_LOW_BYTES = 2 * PACKET_SIZE
INBOUND_BYTES_PER_S = 64 * 1024
"""Bytes a client may send per second (all discarded) before its reading is paused for a second."""


class Hub(Protocol):
    """The server side of a connection: admission and release."""

    def admit(self, client: ClientConnection, host: str) -> bool:
        """True to keep a new connection, False to have it closed at once."""
        ...

    def release(self, client: ClientConnection, exc: Exception | None) -> None:
        """An admitted connection is gone."""
        ...


@dataclass(frozen=True, slots=True, kw_only=True)
class ClientStats:
    """One client's packets: handed to its transport, dropped from its backlog, left unsent."""

    peer: str
    sent: int
    dropped: int
    unsent: int
    discarded_bytes: int


class ClientConnection(asyncio.Protocol):
    """One connected LPC: non-blocking writes, bounded backlog, inbound bytes discarded."""

    def __init__(self, hub: Hub, *, queue_packets: int, sndbuf_bytes: int) -> None:
        self._hub = hub
        self._sndbuf_bytes = sndbuf_bytes
        self._transport: asyncio.Transport | None = None
        self._backlog: collections.deque[bytes] = collections.deque(maxlen=queue_packets)
        self._paused = False
        self._read_paused = False
        self._window_bytes = 0
        self._window_start_s = 0.0
        self.admitted = False
        self.peer = "?"
        self.sent = 0
        self.dropped = 0
        self.discarded_bytes = 0
        self.lost = asyncio.get_running_loop().create_future()

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        transport = cast(asyncio.Transport, transport)  # create_server() gives stream transports
        self._transport = transport
        peer = transport.get_extra_info("peername")
        if isinstance(peer, tuple):
            host = str(peer[0])
            self.peer = f"[{host}]:{peer[1]}" if ":" in host else f"{host}:{peer[1]}"
        else:
            host = str(peer)
            self.peer = host
        sock = transport.get_extra_info("socket")
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                if self._sndbuf_bytes:
                    sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, self._sndbuf_bytes)
        transport.set_write_buffer_limits(high=WRITE_BUFFER_HIGH_BYTES, low=WRITE_BUFFER_LOW_BYTES)
        self.admitted = self._hub.admit(self, host)
        if not self.admitted:
            transport.close()  # a FIN, not a reset: the peer reads a clean end of stream

    def offer(self, data: bytes) -> None:
        """Hand `data` to the transport, or keep it in the backlog (dropping the oldest)."""
        if self._paused or self._backlog:
            if len(self._backlog) == self._backlog.maxlen:
                self.dropped += 1
            self._backlog.append(data)
            return
        transport = self._transport
        if transport is not None and not transport.is_closing():
            transport.write(data)
            self.sent += 1

    @property
    def pending(self) -> bool:
        """True while packets are still waiting in the backlog or the transport buffer."""
        transport = self._transport
        if transport is None or transport.is_closing():
            return False
        return bool(self._backlog) or transport.get_write_buffer_size() > 0

    def pause_writing(self) -> None:
        self._paused = True

    def resume_writing(self) -> None:
        self._paused = False
        transport = self._transport
        backlog = self._backlog
        while backlog and not self._paused and transport is not None:
            if transport.is_closing():
                return
            transport.write(backlog.popleft())
            self.sent += 1

    def data_received(self, data: bytes) -> None:
        if self.discarded_bytes == 0:
            logger.warning("client %s sends data on a one-way link: discarding it", self.peer)
        self.discarded_bytes += len(data)
        now_s = asyncio.get_running_loop().time()
        if now_s - self._window_start_s >= 1.0:
            self._window_start_s = now_s
            self._window_bytes = 0
        self._window_bytes += len(data)
        if self._window_bytes > INBOUND_BYTES_PER_S and not self._read_paused:
            transport = self._transport
            if transport is not None and not transport.is_closing():
                self._read_paused = True
                transport.pause_reading()
                asyncio.get_running_loop().call_later(1.0, self._resume_reading)

    def _resume_reading(self) -> None:
        self._read_paused = False
        self._window_bytes = 0
        self._window_start_s = asyncio.get_running_loop().time()
        transport = self._transport
        if transport is not None and not transport.is_closing():
            transport.resume_reading()

    def eof_received(self) -> bool:
        return True  # the client closed its sending side: it may still read

    def connection_lost(self, exc: Exception | None) -> None:
        if self.admitted:
            self._hub.release(self, exc)
        if not self.lost.done():
            self.lost.set_result(None)

    def close(self, *, abort: bool = False) -> None:
        transport = self._transport
        if transport is None:
            return
        if abort:
            transport.abort()  # also after close(): drops what could not be flushed
        elif not transport.is_closing():
            transport.close()

    def stats(self) -> ClientStats:
        return ClientStats(
            peer=self.peer,
            sent=self.sent,
            dropped=self.dropped,
            unsent=len(self._backlog),
            discarded_bytes=self.discarded_bytes,
        )
