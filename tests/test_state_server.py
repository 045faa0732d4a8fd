"""The state stream server on real loopback sockets, driven tick by tick."""

from __future__ import annotations

import socket
import struct
import time
from collections.abc import Iterator

import numpy as np
import pytest

from lpc.errors import ConfigError
from lpc.override import OverrideInForce
from lpc.state_server import StateServer
from protocol.state import (
    FLAG_HOLDING,
    FLAG_LINK_UP,
    STATE_SIZE,
    OverrideMessage,
    StateMessage,
    StateModality,
    encode_override,
    state_reader,
)

PERIOD_NS = 2_000_000
MS = 1_000_000


@pytest.fixture
def server() -> Iterator[StateServer]:
    override = OverrideInForce(200.0)
    with StateServer(
        host="127.0.0.1", port=0, rate_hz=100.0, period_ns=PERIOD_NS, override=override,
        max_observers=2,
    ) as srv:  # fmt: skip
        srv.bind(
            measured_rad=np.arange(6.0),
            commanded_rad=np.arange(6.0) + 10,
            velocity_rad_s=np.arange(6.0) + 20,
            target_rad=np.arange(6.0) + 30,
        )
        yield srv


def tick(srv: StateServer, k: int, now_ns: int | None = None) -> None:
    now = k * PERIOD_NS if now_ns is None else now_ns
    srv.poll(k, k * PERIOD_NS, now, 9, "CRCOPEN_POS_ABSOLUTE", FLAG_HOLDING | FLAG_LINK_UP, 2)


def connect(srv: StateServer) -> socket.socket:
    sock = socket.create_connection(("127.0.0.1", srv.port), timeout=5)
    return sock


def ticks_until(srv: StateServer, start: int, condition: object, limit: int = 500) -> int:
    """Tick (with a short real pause, for the loopback) until `condition()`; the next tick."""
    k = start
    while not condition() and k < start + limit:  # type: ignore[operator]
        tick(srv, k)
        k += 1
        time.sleep(0.001)
    assert condition(), "condition not reached"  # type: ignore[operator]
    return k


def read_states(sock: socket.socket, count: int) -> list[StateMessage]:
    reader = state_reader()
    out: list[StateMessage] = []
    while len(out) < count:
        data = sock.recv(4096)
        assert data, "the stream closed"
        reader.feed(data)
        while (message := reader.next_message()) is not None:
            out.append(message)
    return out


def test_an_observer_gets_the_state_at_the_rate(server: StateServer) -> None:
    assert server.publish_every_ticks == 5
    with connect(server) as sock:
        k = ticks_until(server, 0, lambda: server.observers == 1)
        start = k + (-k % 5)
        for n in range(start, start + 20):
            tick(server, n)
        states = read_states(sock, 4)
    assert [s.tick for s in states] == [start, start + 5, start + 10, start + 15]
    first = states[0]
    assert first.release_ns == start * PERIOD_NS
    assert first.seq == 9
    assert first.modality is StateModality.CRCOPEN_POS_ABSOLUTE
    assert (first.holding, first.faulted, first.link_up) == (True, False, True)
    assert first.deadline_misses == 2
    assert first.override_pct == 100.0
    assert first.measured_rad == tuple(np.arange(6.0))
    assert first.target_rad == tuple(np.arange(6.0) + 30)
    assert server.messages_sent == 4


def test_a_floating_base_sends_version_2_and_a_robot_without_modality_none(
    server: StateServer,
) -> None:
    """A stand-in's live floor pose bound (the NAO's): every message is version 2 with the
    pose as it was at the publish; a stage that is no C5G modality (the NAO's) sends NONE."""
    floor = np.array([0.0, 0.0, 0.0, 0.0])
    server.bind_floor(floor)
    assert server.version == 2
    with connect(server) as sock:
        k = ticks_until(server, 0, lambda: server.observers == 1)
        start = k + (-k % 5)
        for n in range(start, start + 10):
            floor[:] = (0.01 * n, -0.02 * n, 0.1, 1.0 if n >= start + 5 else 0.0)
            server.poll(n, n * PERIOD_NS, n * PERIOD_NS, 9, "NAO", FLAG_LINK_UP, 0)
        states = read_states(sock, 2)
    assert [s.modality for s in states] == [StateModality.NONE] * 2
    first, second = (s.floor for s in states)
    assert first is not None and second is not None
    assert (first.x_m, first.y_m, first.posture) == (0.01 * start, -0.02 * start, 0)
    assert (second.x_m, second.posture) == (0.01 * (start + 5), 1)
    with pytest.raises(ConfigError):
        server.bind_floor(np.zeros(3))


def test_observers_beyond_the_bound_are_refused(server: StateServer) -> None:
    socks = [connect(server) for _ in range(3)]
    try:
        ticks_until(server, 0, lambda: server.accepted + server.refused == 3)
        assert server.observers == 2
        assert server.refused == 1
        closed = [s for s in socks if _closed_by_peer(s)]
        assert len(closed) == 1
    finally:
        for s in socks:
            s.close()


def _closed_by_peer(sock: socket.socket) -> bool:
    sock.settimeout(0.2)
    try:
        return sock.recv(STATE_SIZE) == b""
    except TimeoutError:
        return False
    except ConnectionResetError:
        return True


def test_an_observer_that_does_not_read_is_dropped_and_gets_whole_messages_up_to_it() -> None:
    override = OverrideInForce(200.0)
    with StateServer(
        host="127.0.0.1", port=0, rate_hz=500.0, period_ns=PERIOD_NS, override=override
    ) as srv:
        sock = socket.socket()
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        sock.connect(("127.0.0.1", srv.port))
        with sock:
            ticks_until(srv, 0, lambda: srv.observers == 1)
            k = 0
            while srv.observers and k < 100_000:
                tick(srv, k)
                k += 1
            assert srv.dropped_slow == 1
            assert srv.observers == 0
            received = b""
            sock.settimeout(2)
            while chunk := sock.recv(65536):
                received += chunk
        reader = state_reader()
        reader.feed(received)
        ticks = []
        while (message := reader.next_message()) is not None:
            ticks.append(message.tick)
        assert len(ticks) == srv.messages_sent  # every message sent whole arrived, in order
        assert ticks == sorted(ticks)
        assert reader.buffered_bytes < STATE_SIZE  # at most the start of the one being sent


def test_overrides_flow_in_and_a_disconnect_is_the_fail_safe(server: StateServer) -> None:
    sock = connect(server)
    k = ticks_until(server, 0, lambda: server.observers == 1)
    sock.sendall(encode_override(OverrideMessage(seq=1, override_pct=40.0)))
    k = ticks_until(server, k, lambda: server.override.pct == 40.0)
    sock.close()
    ticks_until(server, k, lambda: server.disconnects == 1)
    assert server.override.pct == 0.0
    assert server.override.disconnects == 1


def test_a_silent_override_observer_times_out(server: StateServer) -> None:
    with connect(server) as sock:
        k = ticks_until(server, 0, lambda: server.observers == 1)
        sock.sendall(encode_override(OverrideMessage(seq=1, override_pct=55.0)))
        k = ticks_until(server, k, lambda: server.override.pct == 55.0)
        k += -k % 5
        tick(server, k + 1, now_ns=k * PERIOD_NS + 10_000 * MS)  # the intake tick, 10 s later
        assert server.override.pct == 0.0
        assert server.override.timeouts == 1
        assert server.observers == 1  # still connected and reading


def test_an_unknown_override_version_drops_the_observer(server: StateServer) -> None:
    with connect(server) as sock:
        k = ticks_until(server, 0, lambda: server.observers == 1)
        sock.sendall(encode_override(OverrideMessage(seq=1, override_pct=90.0)))
        k = ticks_until(server, k, lambda: server.override.pct == 90.0)
        sock.sendall(struct.pack("<BQd", 7, 2, 50.0))
        ticks_until(server, k, lambda: server.dropped_bad == 1)
        assert server.observers == 0
        assert server.override.pct == 0.0


def test_an_out_of_range_override_is_rejected_and_the_observer_stays(server: StateServer) -> None:
    with connect(server) as sock:
        k = ticks_until(server, 0, lambda: server.observers == 1)
        sock.sendall(struct.pack("<BQd", 1, 1, 150.0))
        ticks_until(server, k, lambda: server.override.rejected == 1)
        assert server.observers == 1
        assert server.override.pct == 100.0


def test_a_state_port_in_use_is_a_one_line_config_error(server: StateServer) -> None:
    other = StateServer(
        host="127.0.0.1", port=server.port, rate_hz=100.0, period_ns=PERIOD_NS,
        override=OverrideInForce(200.0),
    )  # fmt: skip
    with pytest.raises(ConfigError, match="cannot listen for observers") as info:
        other.open()
    assert "\n" not in str(info.value)


def test_a_bad_state_host_is_a_config_error() -> None:
    srv = StateServer(
        host="no-such-host.invalid", port=0, rate_hz=100.0, period_ns=PERIOD_NS,
        override=OverrideInForce(200.0),
    )  # fmt: skip
    with pytest.raises(ConfigError, match="does not resolve"):
        srv.open()


def test_the_client_with_a_state_port_in_use_exits_2_with_one_line(
    capsys: pytest.CaptureFixture[str], server: StateServer
) -> None:
    from c5g_client.cli import main

    assert main(["--state-port", str(server.port), "--duration", "1", "--no-realtime"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("c5g-client: error: cannot listen for observers on 127.0.0.1:")
