"""The LPC's TCP link to the ROS-PC: polled inside the tick, never blocking (SPEC sections 2, 6, 7).

``Link.poll(now_ns)`` is called once per tick. It never waits: the connect is non-blocking
(``connect_ex`` → EINPROGRESS, completion seen on a later poll through ``select.poll`` with a zero
timeout and ``SO_ERROR``), reconnects follow an exponential backoff on the caller's clock (reset
by a successful connect), and reads are non-blocking ``recv_into`` a buffer preallocated once.

Bounded work per tick: at most ``max_bytes_per_tick`` bytes are read (default 16 KiB = 287 whole
packets); the rest stays in the kernel buffer for the next tick, so a burst of thousands of packets
is drained over a few ticks and no tick pays for all of it.

Reading ahead (``prefetch()``): the loop's pass just before each release (`lpc.loop`) moves what the
kernel holds into the stream's buffer, decoding and counting nothing. A receive costs the kernel's
TCP path on the loop's own CPU: the copy, the ACK the read sends back (the peer sent a small
segment) and the softirq that handles that ACK, 35-60 µs on the 2-core VM this was measured on,
where the rest of a tick without a packet costs about 20 (``docs/tick.md``). Read ahead, a packet
that arrived during the sleep costs the tick only its decoding; the tick's ``poll`` still asks the
socket and reads what came after, within what is left of the tick's ``max_bytes_per_tick``. The
packets a tick applies, their order and their counts are the same: bytes are decoded and counted
only by ``poll``, and a connection that ended during the read ahead is dropped by the next
``poll`` (after the whole packets that came before the end).

The link is I/O only: the bytes are received straight into the buffer of a
``protocol.PacketStream`` (``get_buffer``/``buffer_updated``), which reassembles, validates and
accounts for them (SPEC section 7, the rules in ``protocol.stream``). ``poll()`` returns the
stream's newest fresh valid packet of the tick, and the loop ends its accounting with
``mark_applied()``, ``mark_ignored()`` (LISTEN) or ``mark_rejected()`` (e.g. an unreachable pose).
A bad mode byte loses the framing: the link is dropped and reconnects; a partial packet at a
disconnect is counted in ``partial_bytes_dropped``. Each new connection starts a new sequence.

The host is resolved once, in the constructor (a name lookup can block; a tick never does one).

Optional TLS (``tls_ca``: the CA file that signs the server's certificate; off by default, as the
real LPC speaks plain TCP): once the TCP connect completes, the socket is wrapped and the handshake
runs non-blocking across polls (state HANDSHAKING, same timeout as the connect); the server's name
(``tls_server_hostname``, default ``host``) is checked against its certificate. A failed handshake
is a failed connect attempt (counted, retried with backoff).
"""

from __future__ import annotations

import errno
import select
import socket
import ssl
from collections.abc import Iterable
from pathlib import Path

from lpc.errors import ConfigError
from lpc.link_state import DropReason, LinkCounters, LinkState, reason_of
from protocol import (
    PACKET_SIZE,
    Mode,
    Packet,
    PacketStream,
    StreamUsageError,
)

# 16 KiB a tick: 287 whole packets, 287x what a server at one packet per tick sends, so a
# backlog drains ~286 packets a tick (a 5000-packet burst in 18 ticks). The cost of a tick at the
# bound grows with it (bench_control, a loaded 2-core VM: p50 117 µs at 16 KiB, 186 µs at 64 KiB),
# so the smaller bound keeps the worst tick far inside the period.
DEFAULT_MAX_BYTES_PER_TICK = 16 * 1024
DEFAULT_BACKOFF_INITIAL_S = 0.05
DEFAULT_BACKOFF_MAX_S = 1.0
# A connect that neither succeeds nor fails within this time (a SYN lost, a full backlog) is
# abandoned and retried with backoff, rather than waiting for the kernel's minutes-long timeout.
DEFAULT_CONNECT_TIMEOUT_S = 1.0
_IN_PROGRESS = frozenset({errno.EINPROGRESS, errno.EALREADY, errno.EWOULDBLOCK, errno.EAGAIN})
_NS_PER_S = 1_000_000_000


# The members looked up once: an enum member's lookup through its class costs about 1,000
# instructions in CPython 3.11, and the poll of every tick asks the state.
_CONNECTED = LinkState.CONNECTED
_CONNECTING = LinkState.CONNECTING
_HANDSHAKING = LinkState.HANDSHAKING
_DISCONNECTED = LinkState.DISCONNECTED


class Link:
    """Non-blocking TCP client of the ROS-PC, polled once per tick.

    `modes` are the packet modes this robot accepts (its kit's `lpc.kit.LinkPolicy`); any other
    mode byte, another robot's included, is a bad mode that drops the link.
    """

    def __init__(
        self,
        host: str,
        port: int,
        *,
        modes: Iterable[Mode],
        backoff_initial_s: float = DEFAULT_BACKOFF_INITIAL_S,
        backoff_max_s: float = DEFAULT_BACKOFF_MAX_S,
        max_bytes_per_tick: int = DEFAULT_MAX_BYTES_PER_TICK,
        connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S,
        tls_ca: str | Path | None = None,
        tls_server_hostname: str | None = None,
    ) -> None:
        if not 0 < backoff_initial_s <= backoff_max_s:
            raise ConfigError("backoff needs 0 < backoff_initial_s <= backoff_max_s")
        if max_bytes_per_tick < PACKET_SIZE:
            raise ConfigError(f"max_bytes_per_tick must be at least one packet ({PACKET_SIZE})")
        if not connect_timeout_s > 0:
            raise ConfigError("connect_timeout_s must be positive")
        try:
            infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
        except (OSError, UnicodeError) as exc:
            raise ConfigError(f"cannot resolve {host}:{port}: {exc}") from exc
        family, _, _, _, address = infos[0]
        self._tls: ssl.SSLContext | None = None
        if tls_ca is not None:
            try:
                self._tls = ssl.create_default_context(cafile=str(tls_ca))
            except (OSError, ssl.SSLError) as exc:
                raise ConfigError(f"cannot load the TLS CA file {tls_ca}: {exc}") from exc
        self._tls_hostname = tls_server_hostname or host
        self._family = family
        self._address = address
        self._backoff_initial_ns = int(backoff_initial_s * _NS_PER_S)
        self._backoff_max_ns = int(backoff_max_s * _NS_PER_S)
        self._backoff_ns = self._backoff_initial_ns
        self._connect_timeout_ns = int(connect_timeout_s * _NS_PER_S)
        self._max_bytes_per_tick = max_bytes_per_tick
        self._sock: socket.socket | None = None
        self._poller: select.poll | None = None
        self._budget_bytes = max_bytes_per_tick
        """What this tick may still read (the read ahead and the poll share one budget)."""
        self._ended: tuple[DropReason, int] | None = None
        """How the connection ended during a read, for `poll` to drop it."""
        self._state = LinkState.DISCONNECTED
        self._next_attempt_ns: int | None = None
        self._connect_deadline_ns = 0
        self.counters = LinkCounters()
        # Room for one tick's bytes plus the partial packet left over from the last tick.
        try:
            self._stream = PacketStream(
                modes, counters=self.counters, capacity_bytes=max_bytes_per_tick + PACKET_SIZE
            )
        except StreamUsageError as exc:
            raise ConfigError(f"modes: {exc}") from exc
        self.last_drop = DropReason.NONE
        self.last_errno = 0

    # -- state -----------------------------------------------------------------------------
    @property
    def state(self) -> LinkState:
        return self._state

    @property
    def connected(self) -> bool:
        return self._state is _CONNECTED

    @property
    def modes(self) -> frozenset[Mode]:
        """The packet modes this link accepts."""
        return self._stream.modes

    @property
    def max_bytes_per_tick(self) -> int:
        return self._max_bytes_per_tick

    def mark_applied(self) -> None:
        """The packet poll() returned became the target."""
        self._stream.mark_applied()

    def mark_ignored(self) -> None:
        """The packet poll() returned arrived in LISTEN (or while faulted)."""
        self._stream.mark_ignored()

    def mark_rejected(self) -> None:
        """The packet poll() returned was unusable (e.g. an unreachable pose)."""
        self._stream.mark_rejected()

    # -- the tick --------------------------------------------------------------------------
    def poll(self, now_ns: int) -> Packet | None:
        """Advance the connection and read this tick's bytes; the newest valid packet or None."""
        state = self._state
        if state is _CONNECTED:
            return self._read(now_ns)
        if state is _DISCONNECTED:
            if self._next_attempt_ns is not None and now_ns < self._next_attempt_ns:
                return None
            self._start_connect(now_ns)
            return None
        if state is _CONNECTING:
            self._check_connect(now_ns)
            return None
        if state is _HANDSHAKING:
            self._handshake(now_ns)
        return None

    def prefetch(self) -> None:
        """Move what the connected socket holds into the packet stream's buffer, within this
        tick's budget, decoding and counting nothing (the module docstring's reading ahead): the
        next `poll` decodes it. Never blocks; a connection that ended is dropped by that poll."""
        if self._state is _CONNECTED and self._ended is None:
            self._receive()

    def close(self) -> None:
        """Close the socket (not counted as a disconnect); the next poll connects again."""
        self._close_socket()
        self._state = LinkState.DISCONNECTED
        self._next_attempt_ns = None

    def __enter__(self) -> Link:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    # -- connecting ------------------------------------------------------------------------
    def _start_connect(self, now_ns: int) -> None:
        try:
            sock = socket.socket(self._family, socket.SOCK_STREAM)
        except OSError as exc:
            self._connect_failed(now_ns, DropReason.ERROR, exc.errno or 0)
            return
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._sock = sock
        err = sock.connect_ex(self._address)
        if err == 0:
            self._on_tcp_connected(now_ns, sock)
        elif err in _IN_PROGRESS:
            poller = select.poll()
            poller.register(sock, select.POLLOUT)
            self._poller = poller
            self._state = LinkState.CONNECTING
            self._connect_deadline_ns = now_ns + self._connect_timeout_ns
        else:
            self._connect_failed(now_ns, reason_of(err), err)

    def _check_connect(self, now_ns: int) -> None:
        sock, poller = self._sock, self._poller
        if sock is None or poller is None:  # pragma: no cover - state invariant
            self._connect_failed(now_ns, DropReason.ERROR, 0)
            return
        if not poller.poll(0):
            if now_ns >= self._connect_deadline_ns:
                self._connect_failed(now_ns, DropReason.CONNECT_TIMEOUT, errno.ETIMEDOUT)
            return
        err = sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR)
        if err == 0:
            self._on_tcp_connected(now_ns, sock)
        else:
            self._connect_failed(now_ns, reason_of(err), err)

    def _on_tcp_connected(self, now_ns: int, sock: socket.socket) -> None:
        if self._tls is None:
            self._on_connected(sock)
            return
        try:
            wrapped = self._tls.wrap_socket(
                sock, server_hostname=self._tls_hostname, do_handshake_on_connect=False
            )
        except (OSError, ssl.SSLError) as exc:
            self._connect_failed(now_ns, DropReason.TLS_FAILED, exc.errno or 0)
            return
        self._sock = wrapped
        if self._poller is None:
            self._poller = select.poll()
            self._poller.register(wrapped, select.POLLIN | select.POLLOUT)
        self._state = LinkState.HANDSHAKING
        self._connect_deadline_ns = now_ns + self._connect_timeout_ns
        self._handshake(now_ns)

    def _handshake(self, now_ns: int) -> None:
        sock = self._sock
        if not isinstance(sock, ssl.SSLSocket):  # pragma: no cover - state invariant
            self._connect_failed(now_ns, DropReason.ERROR, 0)
            return
        try:
            sock.do_handshake()
        except (ssl.SSLWantReadError, ssl.SSLWantWriteError):
            if now_ns >= self._connect_deadline_ns:
                self._connect_failed(now_ns, DropReason.CONNECT_TIMEOUT, errno.ETIMEDOUT)
            return
        except (OSError, ssl.SSLError) as exc:
            self._connect_failed(now_ns, DropReason.TLS_FAILED, exc.errno or 0)
            return
        self._on_connected(sock)

    def _on_connected(self, sock: socket.socket) -> None:
        self._budget_bytes = self._max_bytes_per_tick
        self._ended = None
        # The same poll object now tells whether there is anything to read.
        if self._poller is None:
            self._poller = select.poll()
            self._poller.register(sock, select.POLLIN)
        else:
            self._poller.modify(sock, select.POLLIN)
        self._state = LinkState.CONNECTED
        self._backoff_ns = self._backoff_initial_ns
        self._stream.reset()
        self.counters.connects += 1

    def _connect_failed(self, now_ns: int, reason: DropReason, err: int) -> None:
        self._close_socket()
        self.counters.connect_failures += 1
        self._schedule_retry(now_ns, reason, err)

    def _schedule_retry(self, now_ns: int, reason: DropReason, err: int) -> None:
        self._state = LinkState.DISCONNECTED
        self.last_drop = reason
        self.last_errno = err
        self._next_attempt_ns = now_ns + self._backoff_ns
        self._backoff_ns = min(2 * self._backoff_ns, self._backoff_max_ns)

    def _close_socket(self) -> None:
        self._poller = None
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    # -- reading ---------------------------------------------------------------------------
    def _receive(self) -> None:
        """Read what the socket holds into the stream, up to what is left of this tick's budget;
        a connection that ended is kept in `_ended` for `_read` to drop."""
        sock = self._sock
        if sock is None:  # pragma: no cover - state invariant
            self._ended = (DropReason.ERROR, 0)
            return
        poller = self._poller
        # Nothing to read (the usual tick, learnt without an exception), unless TLS holds
        # decrypted bytes already taken off the kernel.
        if (
            poller is not None
            and not poller.poll(0)
            and not (isinstance(sock, ssl.SSLSocket) and sock.pending())
        ):
            return
        stream = self._stream
        budget = self._budget_bytes
        tls = self._tls is not None
        # One read normally takes all there is, up to the bound; read again only after a read
        # that filled its request, so an empty kernel buffer is never asked (EAGAIN costs).
        while budget > 0:
            try:
                n = sock.recv_into(stream.get_buffer(budget), budget)
            except (BlockingIOError, InterruptedError, ssl.SSLWantReadError, ssl.SSLWantWriteError):
                break
            except ssl.SSLZeroReturnError:
                self._ended = (DropReason.PEER_CLOSED, 0)
                break
            except ConnectionResetError as exc:
                self._ended = (DropReason.RESET, exc.errno or errno.ECONNRESET)
                break
            except OSError as exc:
                self._ended = (DropReason.ERROR, exc.errno or 0)
                break
            if n == 0:
                self._ended = (DropReason.PEER_CLOSED, 0)
                break
            stream.buffer_updated(n)
            budget -= n
            if budget > 0 and not tls:  # a short read took all there was (TLS: one record)
                break
        self._budget_bytes = budget

    def _read(self, now_ns: int) -> Packet | None:
        if self._ended is None:
            self._receive()
        self._budget_bytes = self._max_bytes_per_tick  # the next tick's budget
        stream = self._stream
        ended = self._ended
        if ended is None and stream.buffered_bytes < PACKET_SIZE:
            return None
        packet = stream.take()
        if stream.framing_lost:
            self._drop(now_ns, DropReason.FRAMING_LOST, 0)
        elif ended is not None:
            self._drop(now_ns, *ended)
        return packet

    def _drop(self, now_ns: int, reason: DropReason, err: int) -> None:
        self._ended = None
        self._close_socket()
        self._stream.reset()  # a partial packet left is counted as dropped bytes
        self.counters.disconnects += 1
        self._schedule_retry(now_ns, reason, err)
