"""The LPC's state stream (`c5g-client --state-port N`): observers connect, get the tick's state
(`protocol.state`: 235 bytes, version 1; 260 bytes, version 2, for a robot whose stand-in has a
floating base, `bind_floor`) at ``--state-rate-hz``, and may send override messages back.

The modality byte is the target stage's C5G modality; a stage with another name (the NAO's,
which has none) sends ``NONE``.

Polled from the tick, never blocking, with bounded work:

- ``poll()`` is called every tick and does nothing except on the ticks of the state rate (every
  ``publish_every_ticks``-th). Its work is split over two ticks, so that no tick pays for all of
  it: on the publish tick the state is packed once (`StatePacker`, in place) and ``send`` to every
  observer; on the tick after, one zero-timeout ``poll`` of the listener and the observers, then
  for what is ready a non-blocking ``accept`` (at most ``ACCEPTS_PER_POLL``) or ``recv_into`` of
  the observer's override messages, then the override timeout.
- At most ``max_observers`` observers (8): more are accepted and closed at once, counted
  ``refused``.
- **An observer that does not read is dropped**: a send that would block or is partial (its
  socket buffer, ``SEND_BUFFER_BYTES``, is full: seconds of states unread) closes it, counted
  ``dropped_slow``; a partial message is never completed later: an observer's stream is whole
  messages up to its end, then at most the start of the one that did not fit. A closed or
  broken connection is counted ``disconnects``; a framing error in its override stream (an
  unknown version) drops it too (``dropped_bad``).
- A dropped observer that had sent overrides brings the fail-safe (`lpc.override`).

Opening the port (``open()``) happens before the run: a port in use or a bad host is a
`ConfigError` with one line.
"""

from __future__ import annotations

import select
import socket
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lpc.components import FLOOR_POSE_SIZE
from lpc.errors import ConfigError
from lpc.override import OverrideInForce
from protocol.errors import FramingError
from protocol.state import (
    InvalidMessageError,
    MessageReader,
    OverrideMessage,
    StateModality,
    StatePacker,
    override_reader,
)

FloatArray = npt.NDArray[np.float64]
DEFAULT_STATE_RATE_HZ = 100.0
DEFAULT_MAX_OBSERVERS = 8
# Connections taken per poll: a burst of connects is spread over polls, never one long tick.
ACCEPTS_PER_POLL = 2
# The kernel buffer of an observer's socket: 64 KiB hold ~280 states (2.8 s at 100 Hz); an
# observer that lets it fill has stopped reading and is dropped.
SEND_BUFFER_BYTES = 64 * 1024
# Override bytes read per observer per poll (240 messages): the rest waits for the next poll.
RECV_BYTES_PER_POLL = 4096
# Reads of an observer's unread overrides when its stream ends: 64 KiB at most, then the close.
CLOSE_DRAIN_READS = 16
_MODALITY_CODE = {m.name: int(m) for m in StateModality}
_NO_MODALITY = int(StateModality.NONE)


@dataclass(frozen=True, slots=True, kw_only=True)
class StateStreamSummary:
    """The report's ``state_stream`` section."""

    port: int
    rate_hz: float
    accepted: int
    refused: int
    dropped_slow: int
    dropped_bad: int
    disconnects: int
    messages_sent: int

    def as_dict(self) -> dict[str, float | int]:
        return {
            "port": self.port,
            "rate_hz": self.rate_hz,
            "accepted": self.accepted,
            "refused": self.refused,
            "dropped_slow": self.dropped_slow,
            "dropped_bad": self.dropped_bad,
            "disconnects": self.disconnects,
            "messages_sent": self.messages_sent,
        }


class _Observer:
    __slots__ = ("key", "reader", "sock")

    def __init__(self, key: int, sock: socket.socket) -> None:
        self.key = key
        self.sock = sock
        self.reader: MessageReader[OverrideMessage] = override_reader()


class StateServer:
    """The listening socket and the observers; `poll()` once per tick."""

    def __init__(
        self,
        *,
        host: str,
        port: int,
        rate_hz: float,
        period_ns: int,
        override: OverrideInForce,
        max_observers: int = DEFAULT_MAX_OBSERVERS,
    ) -> None:
        if not rate_hz > 0.0:
            raise ConfigError(f"state rate {rate_hz:g} Hz must be positive")
        if max_observers < 1:
            raise ConfigError("at least one observer must be allowed")
        self.host = host
        self.port = port
        self.rate_hz = rate_hz
        self.publish_every_ticks = max(1, round(1e9 / (rate_hz * period_ns)))
        self.override = override
        self.max_observers = max_observers
        self._listener: socket.socket | None = None
        self._observers: list[_Observer] = []
        self._by_fd: dict[int, _Observer] = {}
        # One zero-timeout poll of the listener and every observer per intake: nothing pending
        # costs one system call and no exception.
        self._poller = select.poll()
        self._listener_fd = -1
        self._packer = StatePacker()
        self._floor: FloatArray | None = None
        self._recv_buffer = bytearray(RECV_BYTES_PER_POLL)
        self._recv_view = memoryview(self._recv_buffer)
        self._next_key = 1
        self._intake_phase = 1 % self.publish_every_ticks
        zeros = np.zeros(6)
        self._arrays: tuple[FloatArray, FloatArray, FloatArray, FloatArray] = (
            zeros, zeros, zeros, zeros
        )  # fmt: skip
        self.accepted = 0
        self.refused = 0
        self.dropped_slow = 0
        self.dropped_bad = 0
        self.disconnects = 0
        self.messages_sent = 0

    @property
    def observers(self) -> int:
        return len(self._observers)

    def open(self) -> None:
        """Bind and listen (before the run); the port actually bound is in `port` (0: any)."""
        try:
            infos = socket.getaddrinfo(self.host, self.port, type=socket.SOCK_STREAM)
        except socket.gaierror as exc:
            raise ConfigError(f"state host {self.host!r} does not resolve: {exc}") from exc
        family, _, _, _, address = infos[0]
        listener = socket.socket(family, socket.SOCK_STREAM)
        try:
            listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            listener.bind(address)
            listener.listen(self.max_observers)
        except OSError as exc:
            listener.close()
            raise ConfigError(
                f"cannot listen for observers on {self.host}:{self.port}: {exc.strerror or exc}"
            ) from exc
        listener.setblocking(False)
        self._listener = listener
        self._listener_fd = listener.fileno()
        self._poller.register(self._listener_fd, select.POLLIN)
        self.port = listener.getsockname()[1]

    def close(self) -> None:
        """End every observer's stream, then stop listening (after the run, never in a tick).

        An observer's stream ends with a FIN after its last whole message: the overrides it sent
        and nobody read are read away first, because a socket closed with unread input sends a
        reset, and a reset can discard the states still in the observer's receive buffer."""
        for observer in self._observers:
            self._poller.unregister(observer.sock.fileno())
            _end_stream(observer.sock)
        self._observers.clear()
        self._by_fd.clear()
        if self._listener is not None:
            self._poller.unregister(self._listener_fd)
            self._listener.close()
            self._listener = None

    def __enter__(self) -> StateServer:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def bind(
        self,
        *,
        measured_rad: FloatArray,
        commanded_rad: FloatArray,
        velocity_rad_s: FloatArray,
        target_rad: FloatArray,
    ) -> None:
        """The loop's live arrays, read on every publish (bound once: no argument passing per
        tick)."""
        self._arrays = (measured_rad, commanded_rad, velocity_rad_s, target_rad)

    def bind_floor(self, floor_pose: FloatArray) -> None:
        """The robot stand-in's live floor pose (`lpc.components.FloorPoseSource`: x, y, yaw,
        posture), read on every publish: from now on the messages are version 2 (before the run:
        an observer's stream is one version)."""
        if floor_pose.shape != (FLOOR_POSE_SIZE,):
            raise ConfigError(f"a floor pose has {FLOOR_POSE_SIZE} values, not {floor_pose.shape}")
        self._floor = floor_pose
        self._packer = StatePacker(floor=True)

    @property
    def version(self) -> int:
        """The version of the messages sent (`protocol.state`)."""
        return self._packer.version

    def poll(
        self,
        tick: int,
        release_ns: int,
        now_ns: int,
        seq: int,
        modality: str,
        flags: int,
        deadline_misses: int,
    ) -> None:
        """The tick's part of the stream: publish on the rate's ticks, take connections and
        overrides on the tick after. `flags`: ``protocol.state.FLAG_*``."""
        phase = tick % self.publish_every_ticks
        if phase == 0 and self._observers:
            measured, commanded, velocity, target = self._arrays
            self._publish(
                self._packer.pack(
                    tick=tick,
                    release_ns=release_ns,
                    seq=seq,
                    modality=_MODALITY_CODE.get(modality, _NO_MODALITY),
                    flags=flags,
                    override_pct=self.override.pct,
                    deadline_misses=deadline_misses,
                    measured_rad=measured,
                    commanded_rad=commanded,
                    velocity_rad_s=velocity,
                    target_rad=target,
                    floor_pose=self._floor,
                ),
                now_ns,
            )
        if phase == self._intake_phase:
            for fd, _ in self._poller.poll(0):
                if fd == self._listener_fd:
                    self._accept()
                else:
                    observer = self._by_fd.get(fd)
                    if observer is not None:
                        self._receive(observer, now_ns)
            self.override.check(now_ns)

    def _publish(self, message: memoryview, now_ns: int) -> None:
        size = len(message)
        observers = self._observers
        for index in range(len(observers) - 1, -1, -1):  # backwards: a drop removes one
            observer = observers[index]
            try:
                sent = observer.sock.send(message)
            except BlockingIOError:
                sent = 0
            except OSError:
                self._drop(observer, now_ns, slow=False)
                continue
            if sent != size:
                self._drop(observer, now_ns, slow=True)
            else:
                self.messages_sent += 1

    def _accept(self) -> None:
        listener = self._listener
        if listener is None:
            return
        for _ in range(ACCEPTS_PER_POLL):
            try:
                sock, _ = listener.accept()
            except BlockingIOError:
                return
            except OSError:
                return  # ECONNABORTED and the like: that peer is gone already
            if len(self._observers) >= self.max_observers:
                sock.close()
                self.refused += 1
                continue
            sock.setblocking(False)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, SEND_BUFFER_BYTES)
            observer = _Observer(self._next_key, sock)
            self._observers.append(observer)
            self._by_fd[sock.fileno()] = observer
            self._poller.register(sock.fileno(), select.POLLIN)
            self._next_key += 1
            self.accepted += 1

    def _receive(self, observer: _Observer, now_ns: int) -> None:
        """Read what `observer` sent (it is readable: data, its end, or an error)."""
        view = self._recv_view
        try:
            n = observer.sock.recv_into(view)
        except BlockingIOError:
            return
        except OSError:
            self._drop(observer, now_ns, slow=False)
            return
        if n == 0:
            self._drop(observer, now_ns, slow=False)
            return
        override = self.override
        reader = observer.reader
        reader.feed(view[:n])
        while True:
            try:
                message = reader.next_message()
            except InvalidMessageError:
                override.reject()
                continue
            except FramingError:
                self.dropped_bad += 1
                self._drop(observer, now_ns, slow=None)
                return
            if message is None:
                return
            override.receive(observer.key, message.seq, message.override_pct, now_ns)

    def _drop(self, observer: _Observer, now_ns: int, *, slow: bool | None) -> None:
        """Close `observer` (counted by why: slow, gone, or None: already counted)."""
        if observer not in self._observers:
            return
        self._observers.remove(observer)
        fd = observer.sock.fileno()
        self._by_fd.pop(fd, None)
        self._poller.unregister(fd)
        observer.sock.close()
        if slow is True:
            self.dropped_slow += 1
        elif slow is False:
            self.disconnects += 1
        self.override.gone(observer.key, now_ns)

    def summary(self) -> StateStreamSummary:
        return StateStreamSummary(
            port=self.port,
            rate_hz=self.rate_hz,
            accepted=self.accepted,
            refused=self.refused,
            dropped_slow=self.dropped_slow,
            dropped_bad=self.dropped_bad,
            disconnects=self.disconnects,
            messages_sent=self.messages_sent,
        )


def _end_stream(sock: socket.socket) -> None:
    """Half-close, read away the unread input (bounded), close."""
    try:
        sock.shutdown(socket.SHUT_WR)
        sock.setblocking(False)
        for _ in range(CLOSE_DRAIN_READS):
            if not sock.recv(RECV_BYTES_PER_POLL):
                break
    except OSError:  # BlockingIOError: nothing more to read now; or the peer is gone already
        pass
    finally:
        sock.close()
