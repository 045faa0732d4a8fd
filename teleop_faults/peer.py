"""The scripted ROS-PC: a TCP listener that runs a `Scenario` against the client that connects.

Plain blocking sockets, one thread: the peer is a test instrument, and exactness matters more than
throughput. Every packet is counted when ``sendall`` returned, and what the client must have
counted comes from feeding the bytes delivered on each connection to the client's own
`protocol.PacketStream` (``teleop_faults.accounting``), so the accounting rules exist once. That
holds provided the client read everything: the peer ends every scenario with the link open and
silent until the client closes it.

Seqs increase by one per packet sent over the whole run (not reset by a reconnect) except where a
step says otherwise (``seq_backwards``, ``seq_jump``).
"""

from __future__ import annotations

import logging
import math
import socket
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from protocol import PACKET_SIZE, Mode, pack
from teleop_faults.accounting import ExpectedAccounting
from teleop_faults.errors import PeerError
from teleop_faults.motion import motion_values
from teleop_faults.scenario import (
    DEFAULT_AMPLITUDE_RAD,
    DEFAULT_MOTION_PERIOD_S,
    BadModeStep,
    BurstStep,
    ByteByByteStep,
    CloseStep,
    InfStep,
    ListenerDownStep,
    NanStep,
    PartialThenSilenceStep,
    Scenario,
    SeqBackwardsStep,
    SeqJumpStep,
    SilenceStep,
    Step,
    ValidStep,
)

logger = logging.getLogger(__name__)

# How long the peer waits for the first client by default.
DEFAULT_ACCEPT_TIMEOUT_S = 60.0
# After the last step the link stays open and silent until the client closes it, at most this long.
DEFAULT_HOLD_S = 60.0
_LISTEN_BACKLOG = 8
# One packet as the peer delivers it: seq, values, mode (a raw byte for a bad mode).
_Delivery = tuple[int, tuple[float, ...], Mode | bytes]


@dataclass(frozen=True, slots=True, kw_only=True)
class StepRecord:
    index: int
    kind: str
    t_s: float
    connection: int
    packets: int
    seq_first: int | None
    seq_last: int | None


@dataclass(slots=True)
class _State:
    sent: Counter[str] = field(default_factory=Counter)
    packets_sent: int = 0
    partial_bytes_sent: int = 0
    connections: int = 0
    client_drops: int = 0
    bursts: list[dict[str, Any]] = field(default_factory=list)
    step_seq_first: int | None = None
    step_seq_last: int | None = None
    steps: list[StepRecord] = field(default_factory=list)
    expected: ExpectedAccounting = field(default_factory=ExpectedAccounting)


class _ClientGone(Exception):
    """The client closed or reset the link while the peer was writing."""


class FaultPeer:
    """Listens on `host:port` and runs `scenario` against the first client, then its reconnects."""

    def __init__(
        self,
        scenario: Scenario,
        host: str,
        port: int,
        *,
        name: str = "scenario",
        accept_timeout_s: float = DEFAULT_ACCEPT_TIMEOUT_S,
        hold_s: float = DEFAULT_HOLD_S,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.scenario = scenario
        self.name = name
        self.host = host
        self._accept_timeout_s = accept_timeout_s
        self._hold_s = hold_s
        self._clock = clock
        self._sleep = sleep
        self._listener: socket.socket | None = self._listen(host, port)
        self.port = int(self._listener.getsockname()[1])
        self._conn: socket.socket | None = None
        self._state = _State()
        self._t0: float | None = None
        self._next_seq = 1
        self._amplitude_rad = DEFAULT_AMPLITUDE_RAD
        self._motion_period_s = DEFAULT_MOTION_PERIOD_S
        self.completed = False

    # -- sockets ---------------------------------------------------------------------------
    @staticmethod
    def _listen(host: str, port: int) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, port))
            sock.listen(_LISTEN_BACKLOG)
        except OSError as exc:
            sock.close()
            raise PeerError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from exc
        return sock

    def _accept(self, timeout_s: float) -> None:
        listener = self._listener
        if listener is None:  # pragma: no cover - state invariant
            raise PeerError("not listening")
        listener.settimeout(timeout_s)
        try:
            conn, address = listener.accept()
        except TimeoutError as exc:
            raise PeerError(f"no client connected within {timeout_s:g} s") from exc
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn.settimeout(None)
        self._conn = conn
        self._state.connections += 1
        self._state.expected.new_connection()
        if self._t0 is None:
            self._t0 = self._clock()
        logger.info("connection %d from %s:%d", self._state.connections, *address[:2])

    def _close_conn(self) -> None:
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def close(self) -> None:
        self._close_conn()
        if self._listener is not None:
            self._listener.close()
            self._listener = None

    def _write(self, data: bytes) -> None:
        conn = self._conn
        if conn is None:  # pragma: no cover - state invariant
            raise _ClientGone
        try:
            conn.sendall(data)
        except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError) as exc:
            raise _ClientGone from exc

    def _wait_for_client_close(self, timeout_s: float) -> bool:
        """Block until the client closes the link (True) or `timeout_s` passes (False)."""
        conn = self._conn
        if conn is None:
            return True
        deadline = self._clock() + timeout_s
        while True:
            remaining = deadline - self._clock()
            if remaining <= 0:
                return False
            conn.settimeout(remaining)
            try:
                data = conn.recv(4096)
            except TimeoutError:
                return False
            except OSError:
                return True
            if not data:
                return True
            # The link is one-way: bytes from the client are read and discarded.

    # -- packets ---------------------------------------------------------------------------
    def _now_s(self) -> float:
        return self._clock() - (self._t0 if self._t0 is not None else self._clock())

    def _send_packets(self, kind: str, packets: Sequence[_Delivery]) -> None:
        self._write(b"".join(pack(seq, values, mode) for seq, values, mode in packets))
        for seq, values, mode in packets:
            self._delivered(kind, seq, values, mode)

    def _delivered(
        self, kind: str, seq: int, values: tuple[float, ...], mode: Mode | bytes
    ) -> None:
        state = self._state
        state.expected.delivered(seq, values, mode)
        state.sent[kind] += 1
        state.packets_sent += 1
        if state.step_seq_first is None:
            state.step_seq_first = seq
        state.step_seq_last = seq

    def _take_seq(self) -> int:
        seq = self._next_seq
        self._next_seq += 1
        return seq

    def _values(self) -> tuple[float, ...]:
        """The motion's target now, with the parameters of the last `valid` step."""
        return motion_values(self._now_s(), self._amplitude_rad, self._motion_period_s)

    def _sleep_until(self, t: float) -> None:
        delay = t - self._clock()
        if delay > 0:
            self._sleep(delay)

    # -- steps -----------------------------------------------------------------------------
    def _run_step(self, step: Step) -> None:
        if isinstance(step, ValidStep):
            # The packets of later fault steps follow the same motion.
            self._amplitude_rad = step.amplitude_rad
            self._motion_period_s = step.motion_period_s
            start = self._clock()
            count = round(step.duration_s * step.rate_hz)
            for i in range(count):
                self._sleep_until(start + i / step.rate_hz)
                values = self._values()
                self._send_packets("valid", [(self._take_seq(), values, Mode.JOINTS)])
            self._sleep_until(start + step.duration_s)
        elif isinstance(step, NanStep | InfStep):
            bad = math.nan if isinstance(step, NanStep) else math.inf
            if isinstance(step, InfStep) and step.negative:
                bad = -math.inf
            packets = []
            for _ in range(step.count):
                good = self._values()
                values = (*good[: step.index], bad, *good[step.index + 1 :])
                packets.append((self._take_seq(), values, Mode.JOINTS))
            self._send_packets(step.kind, packets)
        elif isinstance(step, BadModeStep):
            mode = bytes([step.mode_byte])
            self._send_packets("bad_mode", [(self._take_seq(), self._values(), mode)])
            # The client drops the link at once (framing lost): wait for it, then its reconnect.
            if not self._wait_for_client_close(step.reconnect_timeout_s):
                raise PeerError(
                    f"the client kept the link {step.reconnect_timeout_s:g} s after a bad mode byte"
                )
            self._close_conn()
            self._accept(step.reconnect_timeout_s)
        elif isinstance(step, SeqBackwardsStep):
            seq = max(0, self._next_seq - 1 - step.by)
            self._send_packets(
                "seq_backwards", [(seq, self._values(), Mode.JOINTS) for _ in range(step.count)]
            )
        elif isinstance(step, SeqJumpStep):
            self._next_seq += step.by - 1
            self._state.sent["seq_jump"] += 1
        elif isinstance(step, ByteByByteStep):
            seq, values = self._take_seq(), self._values()
            data = pack(seq, values, Mode.JOINTS)
            for i in range(PACKET_SIZE):
                self._write(data[i : i + 1])
                if step.gap_s and i < PACKET_SIZE - 1:
                    self._sleep(step.gap_s)
            self._delivered("byte_by_byte", seq, values, Mode.JOINTS)
        elif isinstance(step, PartialThenSilenceStep):
            seq, values = self._take_seq(), self._values()
            data = pack(seq, values, Mode.JOINTS)
            self._write(data[: step.bytes])
            self._sleep(step.duration_s)
            if step.then == "complete":
                self._write(data[step.bytes :])
                self._delivered("partial_then_silence", seq, values, Mode.JOINTS)
            else:
                self._state.partial_bytes_sent += step.bytes
                self._state.sent["partial_then_close"] += 1
                self._close_conn()
                self._accept(step.reconnect_timeout_s)
        elif isinstance(step, BurstStep):
            base = self._values()
            packets = []
            for i in range(step.count):
                # Joint 1 ramps over the burst: its last packet is the only one with its values.
                values = (base[0] + step.ramp_rad * (i + 1) / step.count, *base[1:])
                packets.append((self._take_seq(), values, Mode.JOINTS))
            self._send_packets("burst", packets)
            self._state.bursts.append(
                {"count": step.count, "seq_first": packets[0][0], "seq_last": packets[-1][0]}
            )
        elif isinstance(step, SilenceStep):
            self._sleep(step.duration_s)
        elif isinstance(step, CloseStep):
            self._close_conn()
            self._state.sent["close"] += 1
            self._accept(step.reconnect_timeout_s)
        elif isinstance(step, ListenerDownStep):
            self._close_conn()
            if self._listener is not None:
                self._listener.close()
                self._listener = None
            self._state.sent["listener_down"] += 1
            self._sleep(step.duration_s)
            self._listener = self._listen(self.host, self.port)
            self._accept(step.reconnect_timeout_s)
        else:  # pragma: no cover - the union is closed
            raise PeerError(f"unknown step {step!r}")

    # -- the run ---------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Wait for the client, run every step, hold the link until the client closes it.

        Returns the summary (also when interrupted by KeyboardInterrupt, which is re-raised only
        through `completed` = False). Raises `PeerError` if no client connects in time.
        """
        try:
            self._accept(self._accept_timeout_s)
            for index, step in enumerate(self.scenario.steps):
                self._run_recorded(index, step)
            logger.info("scenario done; holding the link until the client closes it")
            self.completed = self._wait_for_client_close(self._hold_s)
        except KeyboardInterrupt:
            logger.info("interrupted")
        finally:
            self.close()
        return self.summary()

    def _run_recorded(self, index: int, step: Step) -> None:
        state = self._state
        packets_before = state.packets_sent
        state.step_seq_first = state.step_seq_last = None
        t_s = self._now_s()
        connection = state.connections
        try:
            self._run_step(step)
        except _ClientGone:
            state.client_drops += 1
            logger.warning("step %d (%s): the client dropped the link", index, step.kind)
            self._close_conn()
            self._accept(self._accept_timeout_s)
        packets = state.packets_sent - packets_before
        record = StepRecord(
            index=index,
            kind=step.kind,
            t_s=round(t_s, 6),
            connection=connection,
            packets=packets,
            seq_first=state.step_seq_first,
            seq_last=state.step_seq_last,
        )
        state.steps.append(record)
        logger.info("step %d %s at %.3f s: %d packets", index, step.kind, t_s, packets)

    def summary(self) -> dict[str, Any]:
        """What was sent and what the client must have counted (JSON-ready)."""
        state = self._state
        expected = state.expected
        return {
            "scenario": self.name,
            "completed": self.completed,
            "packets_sent": state.packets_sent,
            "partial_bytes_sent": state.partial_bytes_sent,
            "sent": dict(sorted(state.sent.items())),
            "connections": state.connections,
            "client_drops": state.client_drops,
            "expected": {
                **expected.as_dict(),
                "packets.partial_bytes_dropped": state.partial_bytes_sent,
                "link.connects": state.connections,
            },
            "last_accepted": {
                "seq": expected.last_accepted_seq,
                "values": list(expected.last_accepted_values)
                if expected.last_accepted_values is not None
                else None,
            },
            "bursts": state.bursts,
            "steps": [
                {
                    "index": r.index,
                    "kind": r.kind,
                    "t_s": r.t_s,
                    "connection": r.connection,
                    "packets": r.packets,
                    "seq_first": r.seq_first,
                    "seq_last": r.seq_last,
                }
                for r in state.steps
            ],
        }
