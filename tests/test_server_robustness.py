"""The server against clients that misbehave: never reading, sending bytes, one too many."""

from __future__ import annotations

import contextlib
import re
import signal
import socket
import threading
from pathlib import Path

from tests.conftest import ProcessGroup
from tests.test_server import (
    IO_TIMEOUT_S,
    connect,
    decode_all,
    finish,
    read_packets,
    read_until_eof,
    start_server,
    wait_for_log,
)

_DISCONNECT = re.compile(
    r"client (?P<peer>\S+) disconnected[^:]*: sent (?P<sent>\d+), dropped (?P<dropped>\d+), "
    r"unsent (?P<unsent>\d+)"
)


def _client_figures(log: str) -> dict[str, tuple[int, int, int]]:
    return {
        m["peer"]: (int(m["sent"]), int(m["dropped"]), int(m["unsent"]))
        for m in _DISCONNECT.finditer(log)
    }


def _peer(sock: socket.socket) -> str:
    host, port = sock.getsockname()[:2]
    return f"{host}:{port}"


def test_a_client_that_never_reads_loses_old_packets_and_holds_up_no_one(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    """The reader gets every packet in order; the stuck client's backlog stays bounded, drops
    are counted, and sent + dropped + unsent accounts for every packet produced."""
    packets = 1000
    queue = 32
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", "synthetic", "--rate", "1000",
        "--duration", str(packets / 1000), "--once", "--wait-clients", "2",
        "--client-queue", str(queue),
    )  # fmt: skip
    # A tiny receive buffer so that the stuck client fills up after a few hundred packets.
    stuck = connect(port, rcvbuf_bytes=4096)
    reader = connect(port)
    received = read_packets(reader, packets)
    stuck_peer, reader_peer = _peer(stuck), _peer(reader)
    stuck.close()  # lets --once finish without waiting for the stuck client
    rest = read_until_eof(reader)
    reader.close()
    code, log = finish(server, log_path)
    assert code == 0, log
    assert rest == b""
    assert [p.seq for p in decode_all(received)] == list(range(1, packets + 1))
    figures = _client_figures(log)
    assert figures[reader_peer] == (packets, 0, 0)
    sent, dropped, unsent = figures[stuck_peer]
    assert dropped > 0
    assert unsent <= queue
    assert sent + dropped + unsent == packets


def test_max_clients_refuses_the_next_and_bytes_from_a_client_are_discarded(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", "synthetic", "--rate", "200", "--max-clients", "2"
    )
    chatty = connect(port)
    quiet = connect(port)
    wait_for_log(log_path, "(2 connected)")
    junk = bytes(range(256)) * 64  # 16 KiB the server must read and throw away
    sender = threading.Thread(target=chatty.sendall, args=(junk,))
    sender.start()
    with connect(port) as refused:
        assert read_until_eof(refused) == b""  # closed at once, not a byte sent
    first = decode_all(read_packets(chatty, 30))
    second = decode_all(read_packets(quiet, 30))
    sender.join(IO_TIMEOUT_S)
    wait_for_log(log_path, "sends data on a one-way link")
    server.send_signal(signal.SIGTERM)
    first += decode_all(read_until_eof(chatty))
    second += decode_all(read_until_eof(quiet))
    chatty_peer = _peer(chatty)
    chatty.close()
    quiet.close()
    code, log = finish(server, log_path)
    assert code == 0, log
    for stream in (first, second):
        seqs = [p.seq for p in stream]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))
    assert "--max-clients 2 reached" in log
    assert "1 connections refused" in log
    assert re.search(rf"{re.escape(chatty_peer)} disconnected.*discarded {len(junk)} bytes", log)


def test_a_connection_storm_leaves_the_stream_of_a_steady_client_intact(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    storm = 300
    log_path = tmp_path / "server.log"
    server = start_server(processes, port, log_path, "--source", "synthetic", "--rate", "200")
    with connect(port) as steady:
        packets = decode_all(read_packets(steady, 10))
        for index in range(storm):
            with connect(port) as passing:
                if index % 2:
                    passing.sendall(b"hello")
        packets += decode_all(read_packets(steady, 10))
        wait_for_log(log_path, "disconnected", count=storm)
        server.send_signal(signal.SIGTERM)
        packets += decode_all(read_until_eof(steady))
    code, log = finish(server, log_path)
    assert code == 0, log
    seqs = [p.seq for p in packets]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))
    assert f"{storm + 1} clients served" in log


def test_a_stuck_client_does_not_keep_the_server_from_stopping(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    """On SIGTERM a connection that cannot flush is aborted after a bounded wait; exit 0."""
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", "synthetic", "--rate", "1000", "--pace", "none"
    )
    with connect(port, rcvbuf_bytes=4096) as stuck:
        stuck_peer = _peer(stuck)
        wait_for_log(log_path, "(1 connected)")
        with connect(port) as reader:
            read_packets(reader, 2000)  # by now the stuck client's buffers are full
        wait_for_log(log_path, "disconnected")
        server.send_signal(signal.SIGTERM)
        code, log = finish(server, log_path)
    assert code == 0, log
    _, dropped, _ = _client_figures(log)[stuck_peer]
    assert dropped > 0
    assert "Traceback" not in log


def test_allow_closes_peers_outside_the_networks_at_once(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", "synthetic", "--rate", "200",
        "--allow", "10.0.0.0/8", "--allow", "192.168.0.0/16",
    )  # fmt: skip
    with connect(port) as outsider:
        assert read_until_eof(outsider) == b""
    wait_for_log(log_path, "not in --allow")
    server.send_signal(signal.SIGINT)
    code, log = finish(server, log_path)
    assert code == 0, log
    assert "0 clients served, 1 connections refused" in log


def test_a_client_flooding_bytes_is_throttled_and_disturbs_no_one(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    log_path = tmp_path / "server.log"
    server = start_server(processes, port, log_path, "--source", "synthetic", "--rate", "200")
    with connect(port) as flooder, connect(port) as quiet:
        wait_for_log(log_path, "(2 connected)")
        flooder.setblocking(False)
        offered = 0
        chunk = b"\x00" * 65536
        with contextlib.suppress(BlockingIOError):
            while offered < 16 * len(
                chunk
            ):  # until the buffers are full: the server stopped reading
                offered += flooder.send(chunk)
        stream = decode_all(read_packets(quiet, 100))
        server.send_signal(signal.SIGTERM)
        stream += decode_all(read_until_eof(quiet))
        flooder_peer = _peer(flooder)
    code, log = finish(server, log_path)
    assert code == 0, log
    seqs = [p.seq for p in stream]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))
    discarded = re.search(rf"{re.escape(flooder_peer)} disconnected.*discarded (\d+) bytes", log)
    assert discarded is not None, log
    assert 0 < int(discarded[1]) <= offered
