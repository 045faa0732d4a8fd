"""The LPC's TCP link to the ROS-PC: polled inside the tick, never blocking (SPEC sections 2, 6, 7).

``Link.poll(now_ns)`` is called once per tick. It never waits: the connect is non-blocking
(``connect_ex`` → EINPROGRESS, completion seen on a later poll through ``select.poll`` with a zero
timeout and ``SO_ERROR``), reconnects follow an exponential backoff on the caller's clock (reset
by a successful connect), and reads are non-blocking ``recv_into`` a buffer preallocated once.

Bounded work per tick: at most ``max_bytes_per_tick`` bytes are read (default 16 KiB = 287 whole
packets); the rest stays in the kernel buffer for the next tick, so a burst of thousands of packets
is drained over a few ticks and no tick pays for all of it. Up to ``SCALAR_BATCH_MAX`` packets a
tick are checked one by one (``protocol.PACKET_STRUCT``); larger batches are checked vectorised
over a numpy view of the buffer (``protocol.PACKET_DTYPE``), which makes the bound cheap (see
``benchmarks/bench_control.py`` for the cost). Both paths keep the same counts, which is tested.

Accounting (SPEC section 7). Every packet read is ``received`` and ends as exactly one of:

- ``rejected``: a NaN/inf value (skipped, the stream is still aligned, the link stays up) or a bad
  mode byte (the framing is lost: the link is dropped and reconnects; the bytes after it are not
  packets and are counted in ``partial_bytes_dropped``, like a partial packet's at a disconnect);
- ``stale``: its ``seq`` did not increase over the last accepted one on this connection (a new
  connection starts a new sequence); a stale packet does not feed the watchdog either;
- ``superseded``: valid and fresh, but a newer one arrived in the same tick;
- the newest valid packet of the tick is returned, and the loop ends its accounting with
  ``mark_applied()`` or ``mark_ignored()`` (LISTEN), or ``mark_rejected()`` (e.g. an unreachable
  pose). ``counters.outstanding`` is then 0: ``received = applied + superseded + stale + ignored +
  rejected``. A ``seq`` jump of more than one over the last accepted is counted in ``seq_gaps``.

``last_valid_ns`` is the poll time of the last fresh valid packet: the loop's watchdog holds when
``now_ns - last_valid_ns`` exceeds its timeout or ``connected`` is False.

The host is resolved once, in the constructor (a name lookup can block; a tick never does one).

Optional TLS (``tls_ca``: the CA file that signs the server's certificate; off by default, as the
real LPC speaks plain TCP): once the TCP connect completes, the socket is wrapped and the handshake
runs non-blocking across polls (state HANDSHAKING, same timeout as the connect); the server's name
(``tls_server_hostname``, default ``host``) is checked against its certificate. A failed handshake
is a failed connect attempt (counted, retried with backoff).
"""

from __future__ import annotations

import enum
import errno
import math
import select
import socket
import ssl
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from c5g_client.errors import ConfigError
from protocol import PACKET_DTYPE, PACKET_SIZE, PACKET_STRUCT, Packet, decode

# 16 KiB a tick: 287 whole packets, 287x what a server at one packet per tick sends, so a
# backlog drains ~286 packets a tick (a 5000-packet burst in 18 ticks). The cost of a tick at the
# bound grows with it (bench_control, a loaded 2-core VM: p50 117 µs at 16 KiB, 186 µs at 64 KiB),
# so the smaller bound keeps the worst tick far inside the period.
DEFAULT_MAX_BYTES_PER_TICK = 16 * 1024
# Up to this many packets a tick, decoding one by one is cheaper than numpy's fixed overhead.
SCALAR_BATCH_MAX = 8
DEFAULT_BACKOFF_INITIAL_S = 0.05
DEFAULT_BACKOFF_MAX_S = 1.0
# A connect that neither succeeds nor fails within this time (a SYN lost, a full backlog) is
# abandoned and retried with backoff, rather than waiting for the kernel's minutes-long timeout.
DEFAULT_CONNECT_TIMEOUT_S = 1.0
_MODE_J = ord("j")
_MODE_I = ord("i")
_MODE_OFFSET = PACKET_SIZE - 1
_IN_PROGRESS = frozenset({errno.EINPROGRESS, errno.EALREADY, errno.EWOULDBLOCK, errno.EAGAIN})
_NS_PER_S = 1_000_000_000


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
class LinkCounters:
    """Packet and connection counters (mutable: the loop's report reads them at the end)."""

    received: int = 0
    applied: int = 0
    superseded: int = 0
    stale: int = 0
    ignored: int = 0
    rejected: int = 0
    rejected_non_finite: int = 0
    rejected_bad_mode: int = 0
    seq_gaps: int = 0
    connects: int = 0
    disconnects: int = 0
    connect_failures: int = 0
    bytes_received: int = 0
    partial_bytes_dropped: int = 0

    @property
    def outstanding(self) -> int:
        """Packets not yet accounted for: 0 once the loop marked the packet poll() returned."""
        return self.received - (
            self.applied + self.superseded + self.stale + self.ignored + self.rejected
        )

    def as_dict(self) -> dict[str, int]:
        return asdict(self)


def scan_packets(
    data: bytearray, count: int, last_seq: int | None, counters: LinkCounters, *, vectorised: bool
) -> tuple[int, int | None, int]:
    """Account for ``count`` whole packets at the start of ``data``.

    Returns ``(newest, last_seq, bad_mode)``: the index of the newest fresh valid packet (-1: none),
    the last accepted seq after them, and the index of a packet with a bad mode byte (-1: none;
    packets after it are not looked at: the framing is lost there).
    """
    if vectorised:
        return _scan_vectorised(data, count, last_seq, counters)
    newest = -1
    unpack_from = PACKET_STRUCT.unpack_from
    isfinite = math.isfinite
    for index in range(count):
        offset = index * PACKET_SIZE
        mode = data[offset + _MODE_OFFSET]
        counters.received += 1
        if mode != _MODE_J and mode != _MODE_I:
            counters.rejected += 1
            counters.rejected_bad_mode += 1
            return newest, last_seq, index
        seq, v0, v1, v2, v3, v4, v5, _ = unpack_from(data, offset)
        if not (
            isfinite(v0)
            and isfinite(v1)
            and isfinite(v2)
            and isfinite(v3)
            and isfinite(v4)
            and isfinite(v5)
        ):
            counters.rejected += 1
            counters.rejected_non_finite += 1
        elif last_seq is not None and seq <= last_seq:
            counters.stale += 1
        else:
            if last_seq is not None and seq - last_seq > 1:
                counters.seq_gaps += 1
            if newest >= 0:
                counters.superseded += 1
            newest = index
            last_seq = seq
    return newest, last_seq, -1


def _scan_vectorised(
    data: bytearray, count: int, last_seq: int | None, counters: LinkCounters
) -> tuple[int, int | None, int]:
    packets = np.frombuffer(data, dtype=PACKET_DTYPE, count=count)
    modes = np.frombuffer(data, dtype=np.uint8, count=count * PACKET_SIZE)[
        _MODE_OFFSET::PACKET_SIZE
    ]
    seqs_all = packets["seq"]
    # Fast path, the usual burst: every mode good, every value finite (x·0 is 0 for finite x and
    # NaN for NaN/inf, so one sum tells), seqs strictly increasing from the last accepted.
    if (
        np.count_nonzero(modes == _MODE_J) + np.count_nonzero(modes == _MODE_I) == count
        and not math.isnan(float(np.multiply(packets["values"], 0.0).sum()))
        and (last_seq is None or int(seqs_all[0]) > last_seq)
        and bool((seqs_all[1:] > seqs_all[:-1]).all())
    ):
        counters.received += count
        counters.superseded += count - 1
        steps = seqs_all[1:] - seqs_all[:-1]
        gaps = int(np.count_nonzero(steps > 1))
        if last_seq is not None and int(seqs_all[0]) - last_seq > 1:
            gaps += 1
        counters.seq_gaps += gaps
        return count - 1, int(seqs_all[count - 1]), -1
    bad = (modes != _MODE_J) & (modes != _MODE_I)
    bad_mode = int(np.argmax(bad)) if bad.any() else -1
    framed = bad_mode if bad_mode >= 0 else count
    counters.received += framed + (1 if bad_mode >= 0 else 0)
    if bad_mode >= 0:
        counters.rejected += 1
        counters.rejected_bad_mode += 1
    finite = np.isfinite(packets["values"][:framed]).all(axis=1)
    valid_index = np.flatnonzero(finite)
    non_finite = framed - int(valid_index.size)
    counters.rejected += non_finite
    counters.rejected_non_finite += non_finite
    if valid_index.size == 0:
        return -1, last_seq, bad_mode
    seqs = packets["seq"][valid_index]
    running = np.maximum.accumulate(seqs)
    # prior[i]: the last accepted seq before packet i (the running maximum of everything before).
    prior = np.empty_like(seqs)
    if last_seq is None:
        # The first valid packet of a connection starts its sequence: fresh, and no gap.
        prior[0] = 0
        prior[1:] = running[:-1]
        fresh = seqs > prior
        fresh[0] = True
        gap_candidates = fresh.copy()
        gap_candidates[0] = False
    else:
        base = np.uint64(last_seq)
        prior[0] = base
        prior[1:] = np.maximum(running[:-1], base)
        fresh = seqs > prior
        gap_candidates = fresh
    accepted = int(np.count_nonzero(fresh))
    counters.stale += int(seqs.size) - accepted
    # seqs > prior where fresh, so the difference cannot wrap around.
    counters.seq_gaps += int(np.count_nonzero((seqs - prior)[gap_candidates] > 1))
    if accepted == 0:
        return -1, last_seq, bad_mode
    counters.superseded += accepted - 1
    newest_valid = int(np.flatnonzero(fresh)[-1])
    newest_seq = int(seqs[newest_valid])
    return int(valid_index[newest_valid]), newest_seq, bad_mode


class Link:
    """Non-blocking TCP client of the ROS-PC, polled once per tick."""

    def __init__(
        self,
        host: str,
        port: int,
        *,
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
        self.host = host
        self.port = port
        self._backoff_initial_ns = int(backoff_initial_s * _NS_PER_S)
        self._backoff_max_ns = int(backoff_max_s * _NS_PER_S)
        self._backoff_ns = self._backoff_initial_ns
        self._connect_timeout_ns = int(connect_timeout_s * _NS_PER_S)
        self.max_bytes_per_tick = max_bytes_per_tick
        # Room for one tick's bytes plus the partial packet left over from the last tick.
        self._buffer = bytearray(max_bytes_per_tick + PACKET_SIZE)
        self._view = memoryview(self._buffer)
        self._fill = 0
        self._sock: socket.socket | None = None
        self._poller: select.poll | None = None
        self._state = LinkState.DISCONNECTED
        self._next_attempt_ns: int | None = None
        self._connect_deadline_ns = 0
        self._last_seq: int | None = None
        self.counters = LinkCounters()
        self.last_valid_ns: int | None = None
        """Poll time of the last fresh valid packet (None: none yet)."""
        self.last_drop = DropReason.NONE
        self.last_errno = 0

    # -- state -----------------------------------------------------------------------------
    @property
    def state(self) -> LinkState:
        return self._state

    @property
    def connected(self) -> bool:
        return self._state is LinkState.CONNECTED

    @property
    def last_seq(self) -> int | None:
        """The last accepted seq on this connection (None right after a connect)."""
        return self._last_seq

    # The counters the loop's report reads, also as attributes of the link.
    @property
    def received(self) -> int:
        return self.counters.received

    @property
    def superseded(self) -> int:
        return self.counters.superseded

    @property
    def stale(self) -> int:
        return self.counters.stale

    @property
    def rejected(self) -> int:
        return self.counters.rejected

    @property
    def seq_gaps(self) -> int:
        return self.counters.seq_gaps

    @property
    def connects(self) -> int:
        return self.counters.connects

    @property
    def disconnects(self) -> int:
        return self.counters.disconnects

    def mark_applied(self) -> None:
        self.counters.applied += 1

    def mark_ignored(self) -> None:
        self.counters.ignored += 1

    def mark_rejected(self) -> None:
        self.counters.rejected += 1

    # -- the tick --------------------------------------------------------------------------
    def poll(self, now_ns: int) -> Packet | None:
        """Advance the connection and read this tick's bytes; the newest valid packet or None."""
        state = self._state
        if state is LinkState.DISCONNECTED:
            if self._next_attempt_ns is not None and now_ns < self._next_attempt_ns:
                return None
            self._start_connect(now_ns)
            return None
        if state is LinkState.CONNECTING:
            self._check_connect(now_ns)
            return None
        if state is LinkState.HANDSHAKING:
            self._handshake(now_ns)
            return None
        return self._read(now_ns)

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
            self._connect_failed(now_ns, _reason_of(err), err)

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
            self._connect_failed(now_ns, _reason_of(err), err)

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
        # The same poll object now tells whether there is anything to read.
        if self._poller is None:
            self._poller = select.poll()
            self._poller.register(sock, select.POLLIN)
        else:
            self._poller.modify(sock, select.POLLIN)
        self._state = LinkState.CONNECTED
        self._backoff_ns = self._backoff_initial_ns
        self._last_seq = None
        self._fill = 0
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
    def _read(self, now_ns: int) -> Packet | None:
        sock = self._sock
        if sock is None:  # pragma: no cover - state invariant
            self._drop(now_ns, DropReason.ERROR, 0)
            return None
        poller = self._poller
        tls = self._tls is not None
        # Nothing to read (the usual tick, learnt without an exception), unless TLS holds
        # decrypted bytes already taken off the kernel.
        if (
            poller is not None
            and not poller.poll(0)
            and not (isinstance(sock, ssl.SSLSocket) and sock.pending())
        ):
            return None
        fill = self._fill
        budget = self.max_bytes_per_tick
        drop: DropReason | None = None
        err = 0
        # One read normally takes all there is, up to the bound; read again only after a read
        # that filled its request, so an empty kernel buffer is never asked (EAGAIN costs).
        while budget > 0:
            try:
                n = sock.recv_into(self._view[fill:], budget)
            except (BlockingIOError, InterruptedError, ssl.SSLWantReadError, ssl.SSLWantWriteError):
                break
            except ssl.SSLZeroReturnError:
                drop = DropReason.PEER_CLOSED
                break
            except ConnectionResetError as exc:
                drop, err = DropReason.RESET, exc.errno or errno.ECONNRESET
                break
            except OSError as exc:
                drop, err = DropReason.ERROR, exc.errno or 0
                break
            if n == 0:
                drop = DropReason.PEER_CLOSED
                break
            fill += n
            if n < budget and not tls:  # TLS hands out one record a read: read on
                break
            budget -= n
        self.counters.bytes_received += fill - self._fill
        count = fill // PACKET_SIZE
        packet: Packet | None = None
        if count:
            newest, self._last_seq, bad_mode = scan_packets(
                self._buffer,
                count,
                self._last_seq,
                self.counters,
                vectorised=count > SCALAR_BATCH_MAX,
            )
            if newest >= 0:
                start = newest * PACKET_SIZE
                packet = decode(self._view[start : start + PACKET_SIZE])
                self.last_valid_ns = now_ns
            if bad_mode >= 0:
                self.counters.partial_bytes_dropped += fill - (bad_mode + 1) * PACKET_SIZE
                self._fill = 0
                self._drop(now_ns, DropReason.FRAMING_LOST, 0)
                return packet
        rest = fill - count * PACKET_SIZE
        if rest and count:
            self._buffer[:rest] = self._view[count * PACKET_SIZE : fill]
        self._fill = rest
        if drop is not None:
            self.counters.partial_bytes_dropped += rest
            self._fill = 0
            self._drop(now_ns, drop, err)
        return packet

    def _drop(self, now_ns: int, reason: DropReason, err: int) -> None:
        self._close_socket()
        self.counters.disconnects += 1
        self._schedule_retry(now_ns, reason, err)


def _reason_of(err: int) -> DropReason:
    if err == errno.ECONNREFUSED:
        return DropReason.REFUSED
    if err == errno.ETIMEDOUT:
        return DropReason.CONNECT_TIMEOUT
    if err == errno.ECONNRESET:
        return DropReason.RESET
    return DropReason.ERROR
