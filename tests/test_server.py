"""The server in a real subprocess on a free port, checked byte by byte by raw-socket clients."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path

import pytest

from protocol import PACKET_SIZE, PACKET_STRUCT, Mode, Packet, decode
from teleop_server.comau.pipeline import TargetPipeline
from teleop_server.comau.retarget import RetargetConfig
from teleop_server.config import ServerConfig
from teleop_server.sources import open_source
from tests.conftest import ProcessGroup

STARTUP_TIMEOUT_S = 20.0
"""Generous: a cold start imports numpy and pydantic on a shared, loaded machine."""
IO_TIMEOUT_S = 20.0


# --- helpers shared by the server test modules -----------------------------------------------


def start_server(
    processes: ProcessGroup, port: int, log_path: Path, *args: str
) -> subprocess.Popen[bytes]:
    """`teleop-server` on `port` with its stderr going to `log_path`."""
    with log_path.open("wb") as log:
        return processes.start(
            "teleop-server", "--port", str(port), *args, stdout=subprocess.DEVNULL, stderr=log
        )


def connect(port: int, *, rcvbuf_bytes: int | None = None) -> socket.socket:
    """A raw TCP client, retrying until the server listens."""
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    while True:
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if rcvbuf_bytes is not None:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf_bytes)
        try:
            sock.connect(("127.0.0.1", port))
        except OSError:
            sock.close()
            if time.monotonic() > deadline:
                raise
            time.sleep(0.05)
            continue
        sock.settimeout(IO_TIMEOUT_S)
        return sock


def read_until_eof(sock: socket.socket) -> bytes:
    chunks = []
    while data := sock.recv(1 << 16):
        chunks.append(data)
    return b"".join(chunks)


def read_packets(sock: socket.socket, count: int) -> bytes:
    """Exactly `count` packets' bytes (fails on EOF before them)."""
    wanted = count * PACKET_SIZE
    buffer = bytearray()
    while len(buffer) < wanted:
        data = sock.recv(wanted - len(buffer))
        if not data:
            raise AssertionError(f"EOF after {len(buffer)} of {wanted} bytes")
        buffer += data
    return bytes(buffer)


def decode_all(data: bytes) -> list[Packet]:
    """Every packet of a stream that must end on a packet boundary."""
    assert len(data) % PACKET_SIZE == 0, f"{len(data)} bytes is not a whole number of packets"
    return [decode(data[i : i + PACKET_SIZE]) for i in range(0, len(data), PACKET_SIZE)]


def wait_for_log(log_path: Path, text: str, *, count: int = 1) -> str:
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    while True:
        log = log_path.read_text(errors="replace")
        if log.count(text) >= count:
            return log
        if time.monotonic() > deadline:
            raise AssertionError(f"{text!r} not in the server log:\n{log}")
        time.sleep(0.02)


def finish(process: subprocess.Popen[bytes], log_path: Path) -> tuple[int, str]:
    """Wait for the server to exit; its exit code and log."""
    try:
        code = process.wait(timeout=IO_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        process.kill()
        raise AssertionError(f"server did not exit:\n{log_path.read_text()}") from None
    return code, log_path.read_text(errors="replace")


def frame_line(t_s: float, hand_x_m: float, *, with_hand: bool = True) -> str:
    """One JSONL frame: the operator 2.5 m from the camera, left hand moving sideways."""
    joints = {
        "head": [0.0, -0.6, 2.5],
        "neck": [0.0, -0.4, 2.5],
        "torso": [0.0, -0.1, 2.5],
        "left_shoulder": [0.2, -0.35, 2.5],
        "right_shoulder": [-0.2, -0.35, 2.5],
        "left_elbow": [0.35, -0.2, 2.45],
        "right_elbow": [-0.3, -0.1, 2.5],
        "right_hand": [-0.3, 0.15, 2.5],
        "left_wrist": [0.45 + hand_x_m, -0.1, 2.3],
        "left_fingertip": [0.5 + hand_x_m, -0.05, 2.25],
    }
    if with_hand:
        joints["left_hand"] = [0.47 + hand_x_m, -0.08, 2.28]
    return json.dumps({"t": round(t_s, 6), "joints": joints})


def write_recording(path: Path, frames: int, *, invalid: Sequence[int] = ()) -> Path:
    """A JSONL recording at 100 Hz; the frames numbered in `invalid` lack the driving hand."""
    lines = [frame_line(k * 0.01, 0.002 * k, with_hand=k not in invalid) for k in range(frames)]
    path.write_text("\n".join(lines) + "\n")
    return path


def expected_packets(recording: Path, mode: str) -> list[bytes]:
    """What the server must send for `recording`, computed in-process by the same pipeline with
    the server's default filter."""
    pipeline = TargetPipeline(RetargetConfig(mode=mode), filter=ServerConfig().filter)  # type: ignore[arg-type]
    out: list[bytes] = []
    for frame in open_source(str(recording)).frames():
        result = pipeline.process(frame)
        if result is not None:
            packet_mode, values = result
            seq = len(out) + 1
            out.append(PACKET_STRUCT.pack(seq, *values, packet_mode.byte))
    return out


# --- tests -----------------------------------------------------------------------------------


@pytest.mark.parametrize(("mode", "mode_byte"), [("joints", Mode.JOINTS), ("ik", Mode.CARTESIAN)])
def test_once_streams_every_packet_exactly_and_exits_zero(
    processes: ProcessGroup, port: int, tmp_path: Path, mode: str, mode_byte: Mode
) -> None:
    """Frames without the driving hand give no packet; the others arrive as computed in-process."""
    recording = write_recording(tmp_path / "rec.jsonl", 40, invalid=(5, 17, 30))
    expected = expected_packets(recording, mode)
    assert len(expected) == 37
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", str(recording), "--mode", mode,
        "--pace", "none", "--once", "--wait-clients", "1",
    )  # fmt: skip
    with connect(port) as sock:
        data = read_until_eof(sock)
    code, log = finish(server, log_path)
    assert code == 0, log
    packets = decode_all(data)
    assert [p.seq for p in packets] == list(range(1, 38))
    assert {p.mode for p in packets} == {mode_byte}
    assert [data[i : i + PACKET_SIZE] for i in range(0, len(data), PACKET_SIZE)] == expected
    assert "37 packets produced (3 frames without values)" in log
    # The filter the log names is the one that runs: in ik mode beta per mm/s of the flange
    # (--one-euro-beta 3 per m/s of the hand over --ik-scale 1000).
    assert ("beta=3/rad" if mode == "joints" else "beta=0.003/mm") in log
    assert "(loop uvloop" in log  # uvloop is a dependency: the default loop only without it
    assert "Traceback" not in log


def test_two_clients_get_identical_streams_only_once_both_are_connected(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    recording = write_recording(tmp_path / "rec.jsonl", 60)
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", str(recording),
        "--pace", "none", "--once", "--wait-clients", "2",
    )  # fmt: skip
    with connect(port) as first:
        wait_for_log(log_path, "(1 connected)")
        first.settimeout(0.3)
        with pytest.raises(TimeoutError):
            first.recv(1)  # the source waits for the second client
        first.settimeout(IO_TIMEOUT_S)
        with connect(port) as second:
            data_first = read_until_eof(first)
            data_second = read_until_eof(second)
    code, log = finish(server, log_path)
    assert code == 0, log
    assert data_first == data_second
    assert [p.seq for p in decode_all(data_first)] == list(range(1, 61))
    assert log.count("sent 60, dropped 0, unsent 0") == 2


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_late_client_joins_mid_stream_and_a_signal_stops_cleanly(
    processes: ProcessGroup, port: int, tmp_path: Path, signum: signal.Signals
) -> None:
    log_path = tmp_path / "server.log"
    server = start_server(processes, port, log_path, "--source", "synthetic", "--rate", "200")
    with connect(port) as early:
        early_packets = decode_all(read_packets(early, 40))
        with connect(port) as late:
            late_packets = decode_all(read_packets(late, 20))
            os.kill(server.pid, signum)
            late_rest = decode_all(read_until_eof(late))
        early_rest = decode_all(read_until_eof(early))
    code, log = finish(server, log_path)
    assert code == 0, log
    early_seqs = [p.seq for p in early_packets + early_rest]
    late_seqs = [p.seq for p in late_packets + late_rest]
    assert early_seqs == list(range(early_seqs[0], early_seqs[0] + len(early_seqs)))
    assert late_seqs[0] > early_packets[-1].seq
    assert late_seqs == list(range(late_seqs[0], late_seqs[0] + len(late_seqs)))
    assert late_seqs[-1] == early_seqs[-1]
    assert f"{signum.name} received" in log
    assert "Traceback" not in log


def test_loop_source_replays_a_finite_recording_with_seq_going_on(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    recording = write_recording(tmp_path / "rec.jsonl", 6)
    log_path = tmp_path / "server.log"
    server = start_server(
        processes,
        port,
        log_path,
        "--source",
        str(recording),
        "--loop-source",
        "--wait-clients",
        "1",
    )
    with connect(port) as sock:
        packets = decode_all(read_packets(sock, 20))
        server.send_signal(signal.SIGINT)
        packets += decode_all(read_until_eof(sock))
    code, log = finish(server, log_path)
    assert code == 0, log
    assert [p.seq for p in packets] == list(range(1, len(packets) + 1))
    assert len(packets) >= 20


def test_sigint_while_waiting_for_clients_exits_zero_without_a_packet(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    log_path = tmp_path / "server.log"
    server = start_server(processes, port, log_path, "--wait-clients", "2")
    with connect(port) as only:
        wait_for_log(log_path, "(1 connected)")
        server.send_signal(signal.SIGINT)
        assert read_until_eof(only) == b""
    code, log = finish(server, log_path)
    assert code == 0, log
    assert "0 packets produced" in log
