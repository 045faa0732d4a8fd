"""A stream's input, read by its own thread, keeping only the newest value.

- `StreamFeed`: a TCP client of a fixed-size message stream (the client's state stream, or the
  server's packet stream as an ordinary client), decoding with a sans-IO reader from `protocol`;
  it reconnects with a backoff when the peer goes away and counts messages and bytes.

The observers' other input, the server's frame log followed as it grows, is
`run_files.frame_tail.FrameLogTail`.

Nothing here blocks the caller: `latest` is a snapshot of the newest message.
"""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

from protocol.errors import ProtocolError

__all__ = ["FeedStats", "StreamFeed"]

M = TypeVar("M")
CONNECT_TIMEOUT_S = 1.0
RECV_TIMEOUT_S = 0.5
BACKOFF_S = (0.1, 0.2, 0.5, 1.0)
RECV_BYTES = 1 << 16


class _Reader(Protocol):
    def feed(self, data: bytes | bytearray | memoryview) -> None: ...


R = TypeVar("R", bound=_Reader)


@dataclass(frozen=True, slots=True, kw_only=True)
class FeedStats:
    """What a feed has read so far."""

    connected: bool
    connects: int
    messages: int
    bytes: int
    errors: int
    last_error: str


class StreamFeed(Generic[R, M]):
    """Reads one stream in a daemon thread; `latest` is the newest decoded message.

    `next_message(reader)` returns the next message or None (more bytes needed), raising a
    `ProtocolError` for a bad one; `broken(reader)` says the framing is lost (drop, reconnect).
    `on_message`, when given, is called with every message in the feed's thread, in order (for a
    consumer that needs each one, not only the newest).
    """

    def __init__(
        self,
        address: tuple[str, int],
        make_reader: Callable[[], R],
        next_message: Callable[[R], M | None],
        broken: Callable[[R], bool],
        *,
        name: str,
        on_message: Callable[[M], None] | None = None,
    ) -> None:
        self.address = address
        self._on_message = on_message
        self._make_reader = make_reader
        self._next = next_message
        self._broken = broken
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._latest: M | None = None
        self._connected = False
        self._connects = self._messages = self._bytes = self._errors = 0
        self._last_error = ""
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> StreamFeed[R, M]:
        self._thread.start()
        return self

    @property
    def latest(self) -> M | None:
        return self._latest

    def stats(self) -> FeedStats:
        with self._lock:
            return FeedStats(
                connected=self._connected,
                connects=self._connects,
                messages=self._messages,
                bytes=self._bytes,
                errors=self._errors,
                last_error=self._last_error,
            )

    def _run(self) -> None:
        attempt = 0
        while not self._stop.is_set():
            try:
                with socket.create_connection(self.address, timeout=CONNECT_TIMEOUT_S) as sock:
                    sock.settimeout(RECV_TIMEOUT_S)
                    with self._lock:
                        self._connected = True
                        self._connects += 1
                    attempt = 0
                    self._read(sock)
            except OSError as exc:
                with self._lock:
                    self._last_error = exc.strerror or str(exc)
            finally:
                with self._lock:
                    self._connected = False
            self._stop.wait(BACKOFF_S[min(attempt, len(BACKOFF_S) - 1)])
            attempt += 1

    def _read(self, sock: socket.socket) -> None:
        reader = self._make_reader()
        while not self._stop.is_set():
            try:
                data = sock.recv(RECV_BYTES)
            except TimeoutError:
                continue
            if not data:
                with self._lock:
                    self._last_error = "the peer closed the stream"
                return
            reader.feed(data)
            count = 0
            while True:
                try:
                    message = self._next(reader)
                except ProtocolError as exc:
                    with self._lock:
                        self._errors += 1
                        self._last_error = str(exc)
                    if self._broken(reader):
                        return
                    continue
                if message is None:
                    break
                self._latest = message
                if self._on_message is not None:
                    self._on_message(message)
                count += 1
            with self._lock:
                self._messages += count
                self._bytes += len(data)

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2 * RECV_TIMEOUT_S + CONNECT_TIMEOUT_S)
