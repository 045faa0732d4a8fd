"""The LPC link against real loopback sockets: framing, accounting, faults, reconnects.

The link is driven by a synthetic tick clock (2 ms per poll, as the loop would pass it), so the
backoff schedule is exact; between polls the test yields the CPU briefly so that the kernel can
move the bytes. Nothing here asserts a time: bounds are counts of polls.
"""

from __future__ import annotations

import math
import shutil
import socket
import ssl
import struct
import subprocess
import threading
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import pytest

from lpc.errors import ConfigError
from lpc.link import DEFAULT_MAX_BYTES_PER_TICK, Link
from lpc.link_state import DropReason, LinkState
from protocol import COMAU_MODES, NAO_MODES, PACKET_SIZE, Mode, Packet, pack
from tests.conftest import free_port

TICK_NS = 2_000_000
# Real time given to the kernel between two polls; only lets bytes move, nothing is timed.
YIELD_S = 0.0005
MAX_TICKS = 4000


def raw(seq: int, values: Sequence[float] = (0.0,) * 6, mode: Mode | bytes = Mode.JOINTS) -> bytes:
    """57 bytes, without validation: NaN values and bad mode bytes are allowed here."""
    return pack(seq, values, mode)


def good(seq: int) -> bytes:
    return raw(seq, [0.001 * seq] * 6)


class Driver:
    """Polls a link on a synthetic 2 ms clock and plays the loop: a packet returned is applied."""

    def __init__(self, link: Link) -> None:
        self.link = link
        self.now_ns = 0
        self.packets: list[Packet] = []
        self.bytes_per_tick: list[int] = []
        self.ticks = 0

    def tick(self) -> Packet | None:
        before = self.link.counters.bytes_received
        packet = self.link.poll(self.now_ns)
        self.bytes_per_tick.append(self.link.counters.bytes_received - before)
        if packet is not None:
            self.link.mark_applied()
            self.packets.append(packet)
        self.now_ns += TICK_NS
        self.ticks += 1
        return packet

    def until(self, condition: Callable[[], bool], max_ticks: int = MAX_TICKS) -> int:
        """Poll until `condition` holds; the number of polls it took (fails beyond max_ticks)."""
        for n in range(max_ticks):
            if condition():
                return n
            self.tick()
            threading.Event().wait(YIELD_S)
        raise AssertionError(f"condition not met within {max_ticks} polls: {self.link.counters}")


class Peer:
    """A minimal ROS-PC: a loopback listener whose accepted connection the test writes to."""

    def __init__(self, port: int = 0, backlog: int = 8) -> None:
        self.listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.listener.bind(("127.0.0.1", port))
        self.listener.listen(backlog)
        self.port = int(self.listener.getsockname()[1])
        self.connections: list[socket.socket] = []

    def accept(self) -> socket.socket:
        self.listener.settimeout(5.0)
        conn, _ = self.listener.accept()
        self.connections.append(conn)
        return conn

    def close(self) -> None:
        for conn in self.connections:
            conn.close()
        self.listener.close()


@pytest.fixture
def peer() -> Iterator[Peer]:
    p = Peer()
    try:
        yield p
    finally:
        p.close()


@pytest.fixture
def link(peer: Peer) -> Iterator[Link]:
    with Link("127.0.0.1", peer.port, modes=COMAU_MODES) as lk:
        yield lk


def assert_accounted(link: Link) -> None:
    c = link.counters
    assert c.received == c.applied + c.superseded + c.stale + c.ignored + c.rejected
    assert c.outstanding == 0


def connect(driver: Driver, peer: Peer) -> socket.socket:
    driver.until(lambda: driver.link.connected)
    return peer.accept()


def test_connects_and_returns_a_packet(link: Link, peer: Peer) -> None:
    driver = Driver(link)
    assert link.state is LinkState.DISCONNECTED
    conn = connect(driver, peer)
    assert link.counters.connects == 1
    conn.sendall(good(1))
    driver.until(lambda: link.counters.received == 1)
    assert [p.seq for p in driver.packets] == [1]
    assert driver.packets[0].values == pytest.approx([0.001] * 6)
    assert_accounted(link)


def test_a_packet_one_byte_at_a_time_is_returned_only_once_complete(link: Link, peer: Peer) -> None:
    driver = Driver(link)
    conn = connect(driver, peer)
    data = good(7) + good(8)
    for index in range(len(data)):
        conn.sendall(data[index : index + 1])
        expected = index + 1
        driver.until(lambda: link.counters.bytes_received == expected)  # noqa: B023
        complete = (index + 1) // PACKET_SIZE
        assert len(driver.packets) == complete
    assert [p.seq for p in driver.packets] == [7, 8]
    assert link.counters.received == 2
    assert_accounted(link)


def test_a_burst_is_drained_in_bounded_polls_and_the_newest_wins(link: Link, peer: Peer) -> None:
    count = 5000
    driver = Driver(link)
    conn = connect(driver, peer)
    burst = b"".join(good(seq) for seq in range(1, count + 1))
    sender = threading.Thread(target=conn.sendall, args=(burst,))
    sender.start()
    try:
        driver.until(lambda: link.counters.received == count)
    finally:
        sender.join(timeout=10)
    assert max(driver.bytes_per_tick) <= DEFAULT_MAX_BYTES_PER_TICK
    busy_ticks = sum(1 for n in driver.bytes_per_tick if n)
    assert busy_ticks >= math.ceil(len(burst) / DEFAULT_MAX_BYTES_PER_TICK)
    assert driver.packets[-1].seq == count
    seqs = [p.seq for p in driver.packets]
    assert seqs == sorted(set(seqs))
    c = link.counters
    assert c.applied == len(driver.packets)
    assert c.superseded == count - c.applied
    assert (c.stale, c.rejected, c.seq_gaps, c.disconnects) == (0, 0, 0, 0)
    assert_accounted(link)


@pytest.mark.parametrize("bad_value", [math.nan, math.inf, -math.inf])
def test_a_non_finite_packet_is_rejected_and_the_link_stays_up(
    link: Link, peer: Peer, bad_value: float
) -> None:
    driver = Driver(link)
    conn = connect(driver, peer)
    conn.sendall(good(1) + raw(2, [0.0, 0.0, bad_value, 0.0, 0.0, 0.0]) + good(3))
    driver.until(lambda: link.counters.received == 3)
    assert [p.seq for p in driver.packets] == [3]
    c = link.counters
    assert (c.rejected, c.rejected_non_finite, c.superseded, c.applied) == (1, 1, 1, 1)
    assert link.connected and c.disconnects == 0
    conn.sendall(good(4))
    driver.until(lambda: link.counters.received == 4)
    assert driver.packets[-1].seq == 4
    assert_accounted(link)


@pytest.mark.parametrize("mode", [b"x", Mode.ARM_ANGLES, Mode.WALKING], ids=["x", "nao_a", "nao_w"])
def test_a_bad_mode_byte_drops_the_link_which_reconnects_to_a_new_sequence(
    link: Link, peer: Peer, mode: Mode | bytes
) -> None:
    """Another robot's mode (NAO's `a`, `w`) is a bad mode to the Comau link like any byte."""
    driver = Driver(link)
    conn = connect(driver, peer)
    conn.sendall(good(41) + raw(42, mode=mode) + good(43))
    driver.until(lambda: link.counters.disconnects == 1)
    c = link.counters
    assert [p.seq for p in driver.packets] == [41]
    assert (c.received, c.rejected, c.rejected_bad_mode) == (2, 1, 1)
    assert c.partial_bytes_dropped == PACKET_SIZE  # packet 43: after the framing was lost
    assert link.last_drop is DropReason.FRAMING_LOST
    assert not link.connected
    assert_accounted(link)
    # It reconnects after the initial backoff (50 ms = 25 polls), and seq 1 is a fresh start.
    polls = driver.until(lambda: link.counters.connects == 2)
    assert polls <= 25 + 5
    conn2 = peer.accept()
    conn2.sendall(good(1))
    driver.until(lambda: link.counters.received == 3)
    assert driver.packets[-1].seq == 1
    assert link.counters.stale == 0
    assert_accounted(link)


def test_a_nao_link_takes_nao_modes_and_drops_on_a_comau_one(peer: Peer) -> None:
    with Link("127.0.0.1", peer.port, modes=NAO_MODES) as link:
        driver = Driver(link)
        conn = connect(driver, peer)
        conn.sendall(raw(1, mode=Mode.ARM_ANGLES) + raw(2, mode=Mode.WALKING))
        driver.until(lambda: link.counters.received == 2)
        assert [p.mode for p in driver.packets][-1] is Mode.WALKING
        conn.sendall(raw(3, mode=Mode.JOINTS))
        driver.until(lambda: link.counters.disconnects == 1)
        assert link.last_drop is DropReason.FRAMING_LOST
        assert link.counters.rejected_bad_mode == 1
        assert_accounted(link)


def test_stale_packets_are_not_applied_and_gaps_are_counted(link: Link, peer: Peer) -> None:
    driver = Driver(link)
    conn = connect(driver, peer)
    conn.sendall(good(5) + good(3) + good(5) + good(6) + good(9))
    driver.until(lambda: link.counters.received == 5)
    c = link.counters
    assert [p.seq for p in driver.packets] == [9]
    assert (c.stale, c.superseded, c.applied, c.seq_gaps) == (2, 2, 1, 1)
    # A duplicate in a later tick is stale too: poll returns nothing, so the loop's watchdog
    # is not fed.
    conn.sendall(good(9))
    driver.until(lambda: link.counters.received == 6)
    assert [p.seq for p in driver.packets] == [9]
    assert c.stale == 3
    conn.sendall(good(12))
    driver.until(lambda: link.counters.received == 7)
    assert (driver.packets[-1].seq, c.seq_gaps) == (12, 2)
    assert_accounted(link)


def test_a_partial_packet_at_a_close_is_dropped_bytes_not_a_packet(link: Link, peer: Peer) -> None:
    driver = Driver(link)
    conn = connect(driver, peer)
    conn.sendall(good(1) + good(2)[:20])
    conn.close()
    driver.until(lambda: link.counters.disconnects == 1)
    c = link.counters
    assert (c.received, c.partial_bytes_dropped) == (1, 20)
    assert link.last_drop is DropReason.PEER_CLOSED
    assert [p.seq for p in driver.packets] == [1]
    assert_accounted(link)


def test_a_connection_reset_is_a_counted_disconnect(link: Link, peer: Peer) -> None:
    driver = Driver(link)
    conn = connect(driver, peer)
    conn.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    conn.close()  # linger 0: RST instead of FIN
    driver.until(lambda: link.counters.disconnects == 1)
    assert link.last_drop is DropReason.RESET
    driver.until(lambda: link.counters.connects == 2)
    assert_accounted(link)


def test_server_down_backs_off_exponentially_and_reconnects_when_it_returns() -> None:
    port = free_port()
    with Link(
        "127.0.0.1", port, modes=COMAU_MODES, backoff_initial_s=0.05, backoff_max_s=0.4
    ) as link:
        driver = Driver(link)
        # 1 s of ticks with nothing listening: attempts at ~0, 50, 150, 350, 750 ms.
        for _ in range(500):
            driver.tick()
            threading.Event().wait(YIELD_S / 5)
        assert link.counters.connect_failures == 5
        assert link.last_drop is DropReason.REFUSED
        assert (link.counters.connects, link.counters.received) == (0, 0)
        peer = Peer(port)
        try:
            # Back within one maximum backoff (0.4 s = 200 polls) and a few polls more.
            polls = driver.until(lambda: link.connected)
            assert polls <= 200 + 5
            conn = peer.accept()
            conn.sendall(good(1))
            driver.until(lambda: link.counters.received == 1)
        finally:
            peer.close()
        assert link.counters.connects == 1
        assert_accounted(link)


def test_a_connect_that_hangs_never_blocks_a_poll_and_times_out() -> None:
    """A listener with a full backlog never completes the handshake: each poll still returns,
    and the attempt is abandoned after the connect timeout (on the tick clock)."""
    peer = Peer(backlog=0)
    fillers = []
    try:
        # backlog 0 holds one connection that is never accepted; later SYNs go unanswered.
        fillers.append(socket.create_connection(("127.0.0.1", peer.port), timeout=5))
        link = Link(
            "127.0.0.1", peer.port, modes=COMAU_MODES, connect_timeout_s=0.1, backoff_initial_s=0.05
        )
        driver = Driver(link)
        done = threading.Event()

        def spin() -> None:
            for _ in range(100):  # 200 ms of ticks
                driver.tick()
            done.set()

        worker = threading.Thread(target=spin, daemon=True)
        worker.start()
        worker.join(timeout=30)
        assert done.is_set() and driver.ticks == 100
        assert link.counters.connects == 0
        assert link.counters.connect_failures >= 1
        assert link.last_drop is DropReason.CONNECT_TIMEOUT
        link.close()
    finally:
        for filler in fillers:
            filler.close()
        peer.close()


def test_backoff_is_reset_after_a_successful_connect(link: Link, peer: Peer) -> None:
    """Three drops in a row, each after a good connect: every reconnect waits the initial 50 ms
    (25 polls); without the reset the waits would double (50, 100, 200 ms)."""
    driver = Driver(link)
    connect(driver, peer).close()
    for drops in range(1, 4):
        driver.until(lambda: link.counters.disconnects == drops)  # noqa: B023
        polls = driver.until(lambda: link.counters.connects == drops + 1)  # noqa: B023
        assert polls <= 25 + 5
        peer.accept().close()
    assert link.counters.connect_failures == 0
    assert_accounted(link)


def test_configuration_errors() -> None:
    with pytest.raises(ConfigError, match="backoff"):
        Link("127.0.0.1", 1, modes=COMAU_MODES, backoff_initial_s=2.0, backoff_max_s=1.0)
    with pytest.raises(ConfigError, match="at least one packet"):
        Link("127.0.0.1", 1, modes=COMAU_MODES, max_bytes_per_tick=10)
    with pytest.raises(ConfigError, match="cannot resolve"):
        Link("no-such-host.invalid", 1, modes=COMAU_MODES)
    with pytest.raises(ConfigError, match="modes: a stream needs at least one"):
        Link("127.0.0.1", 1, modes=())


# -- optional TLS ------------------------------------------------------------------------


def _make_cert(directory: Path, name: str) -> tuple[Path, Path]:
    """A self-signed certificate for 127.0.0.1/localhost (its own CA) and its key."""
    cert, key = directory / f"{name}.pem", directory / f"{name}.key"
    subprocess.run(
        [
            "openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
            "-subj", f"/CN={name}", "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost",
            "-keyout", str(key), "-out", str(cert),
        ],
        check=True,
        capture_output=True,
    )  # fmt: skip
    return cert, key


@pytest.fixture(scope="module")
def certs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, Path]]:
    if shutil.which("openssl") is None:
        pytest.skip("openssl is needed to make a test certificate")
    directory = tmp_path_factory.mktemp("tls")
    return {name: _make_cert(directory, name) for name in ("server", "stranger")}


def _tls_serve(peer: Peer, cert: Path, key: Path, payload: bytes, done: threading.Event) -> None:
    context = ssl.create_default_context(ssl.Purpose.CLIENT_AUTH)
    context.load_cert_chain(cert, key)
    conn = peer.accept()
    conn.settimeout(5.0)
    try:
        with context.wrap_socket(conn, server_side=True) as tls:
            tls.sendall(payload)
            done.wait(10.0)
    except (OSError, ssl.SSLError):
        pass  # the client refused the handshake: what the failing test expects


def test_tls_handshake_then_packets_arrive(peer: Peer, certs: dict[str, tuple[Path, Path]]) -> None:
    cert, key = certs["server"]
    done = threading.Event()
    payload = b"".join(good(seq) for seq in range(1, 401))
    server = threading.Thread(target=_tls_serve, args=(peer, cert, key, payload, done))
    server.start()
    try:
        with Link("127.0.0.1", peer.port, modes=COMAU_MODES, tls_ca=cert) as link:
            driver = Driver(link)
            driver.until(lambda: link.counters.received == 400)
            assert driver.packets[-1].seq == 400
            assert (link.counters.connects, link.counters.connect_failures) == (1, 0)
            assert_accounted(link)
    finally:
        done.set()
        server.join(timeout=10)


def test_tls_with_an_untrusted_certificate_fails_the_connect_and_retries(
    peer: Peer, certs: dict[str, tuple[Path, Path]]
) -> None:
    cert, key = certs["server"]
    stranger_ca, _ = certs["stranger"]
    done = threading.Event()
    server = threading.Thread(target=_tls_serve, args=(peer, cert, key, good(1), done))
    server.start()
    try:
        with Link("127.0.0.1", peer.port, modes=COMAU_MODES, tls_ca=stranger_ca) as link:
            driver = Driver(link)
            driver.until(lambda: link.counters.connect_failures == 1)
            assert link.last_drop is DropReason.TLS_FAILED
            assert (link.counters.connects, link.counters.received) == (0, 0)
    finally:
        done.set()
        server.join(timeout=10)


def test_a_missing_tls_ca_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="TLS CA file"):
        Link("127.0.0.1", 1, modes=COMAU_MODES, tls_ca=tmp_path / "missing.pem")
