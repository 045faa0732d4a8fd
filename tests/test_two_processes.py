"""The pair as a user runs it: `teleop-server` and `c5g-client` as two real processes on a free
loopback port, the synthetic operator paced in real time, in both packet modes."""

from __future__ import annotations

import contextlib
import json
import socket
import struct
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from c5g_client.limits import check_limits
from c5g_client.profile import load_profile
from protocol import Mode, Packet, encode
from run_files.trajectory import read_trajectory
from tests.conftest import ProcessGroup

DURATION_S = 3.0
PERIOD_S = 0.002
SERVER_START_TIMEOUT_S = 20.0


def wait_for_listener(port: int, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return
        except OSError:
            time.sleep(0.05)
    raise AssertionError(f"teleop-server did not listen on {port} within {timeout_s} s")


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["joints", "ik"])
def test_server_and_client_as_two_processes(
    processes: ProcessGroup, port: int, tmp_path: Path, mode: str
) -> None:
    # The stream starts when a client is there, so every run sees the operator's first seconds,
    # whose ik poses are mostly reachable (later in the cycle many are not: a client that joined
    # a few seconds late on a loaded machine could see no reachable pose in its 3 s).
    server = processes.start(
        "teleop-server", "--source", "synthetic", "--pace", "realtime", "--mode", mode,
        "--port", str(port), "--wait-clients", "1",
    )  # fmt: skip
    wait_for_listener(port, SERVER_START_TIMEOUT_S)
    report_path = tmp_path / "report.json"
    csv_path = tmp_path / "trajectory.csv"
    # The real-time set-up is left on (SCHED_FIFO where the test may have it, SCHED_OTHER with a
    # note where not): keeping the period on a loaded machine is what it is for.
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", str(DURATION_S), "--no-mlock",
        "--report", str(report_path), "--trajectory", str(csv_path),
    )  # fmt: skip
    _, err = client.communicate(timeout=60)
    assert client.returncode == 0, err.decode()
    assert server.poll() is None  # the server outlives its client

    report = json.loads(report_path.read_text())
    nominal = round(DURATION_S / PERIOD_S)
    # Every release is a tick or a skipped release, none run twice or in a burst. How many are
    # skipped is the machine's (a VM's pauses of 10-20 ms skip 5-10 releases each, SCHED_FIFO or
    # not): the figure is printed, the 1 % target is measured by benchmarks, not asserted here.
    assert report["ticks"] + report["skipped_releases"] == nominal
    print(f"{mode}: ticks {report['ticks']} of {nominal}, misses {report['deadline_misses']}")
    p = report["packets"]
    assert p["applied"] > 0
    assert p["received"] == (
        p["applied"] + p["superseded"] + p["stale"] + p["ignored"] + p["rejected"]
    )
    assert p["rejected"] == p["ik_unreachable"]  # nothing malformed on the wire
    assert report["link"]["connects"] == 1
    assert report["faults"] == []

    columns = read_trajectory(csv_path)
    assert len(columns["t_s"]) == report["ticks"]
    seq = columns["seq"]
    assert seq[-1] > 0 and np.all(np.diff(seq) >= 0)
    cmd = np.column_stack([columns[f"cmd_{i}"] for i in range(1, 7)])
    profile = load_profile()
    # Finite differences need one sample per period: only where no release was skipped.
    steps = np.round(np.diff(columns["t_s"]) / PERIOD_S).astype(int)
    if np.all(steps == 1):
        check = check_limits(cmd, profile, PERIOD_S)
        assert check.ok, check.violations
    else:
        assert np.all(cmd >= profile.position_min_rad - 1e-9)
        assert np.all(cmd <= profile.position_max_rad + 1e-9)
    # The robot moved towards the operator's targets.
    target = np.column_stack([columns[f"target_{i}"] for i in range(1, 7)])
    assert np.ptp(target, axis=0).max() > 0.01
    assert np.ptp(cmd, axis=0).max() > 0.01


def _bad_peer(listener: socket.socket, home: np.ndarray, stop: threading.Event) -> None:
    """First connection: valid packets, a NaN one, then a bad mode byte (framing lost).
    Second connection: a new sequence of valid packets until told to stop."""
    conn, _ = listener.accept()
    with conn:
        for seq in range(1, 51):
            conn.sendall(
                encode(Packet(seq=seq, values=tuple(home + 0.002 * seq), mode=Mode.JOINTS))
            )
            time.sleep(0.01)
        nan = bytearray(encode(Packet(seq=51, values=tuple(home), mode=Mode.JOINTS)))
        nan[8:16] = struct.pack("<d", float("nan"))
        conn.sendall(bytes(nan))
        bad = bytearray(encode(Packet(seq=52, values=tuple(home), mode=Mode.JOINTS)))
        bad[56] = ord("x")
        conn.sendall(bytes(bad))
        time.sleep(0.5)
    conn, _ = listener.accept()
    with conn, contextlib.suppress(OSError):  # the client closes when its run ends
        seq = 0
        while not stop.is_set():
            seq += 1
            conn.sendall(encode(Packet(seq=seq, values=tuple(home - 0.1), mode=Mode.JOINTS)))
            time.sleep(0.01)


@pytest.mark.slow
def test_nan_and_bad_mode_from_a_peer_are_rejected_and_the_client_reconnects(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    home = load_profile().home_rad
    stop = threading.Event()
    with socket.create_server(("127.0.0.1", 0)) as listener:
        port = listener.getsockname()[1]
        peer = threading.Thread(target=_bad_peer, args=(listener, home, stop), daemon=True)
        peer.start()
        report_path = tmp_path / "report.json"
        csv_path = tmp_path / "trajectory.csv"
        client = processes.start(
            "c5g-client", "--port", str(port), "--duration", "3", "--no-realtime",
            "--report", str(report_path), "--trajectory", str(csv_path),
        )  # fmt: skip
        _, err = client.communicate(timeout=60)
        stop.set()
        peer.join(timeout=5)
    assert client.returncode == 0, err.decode()
    report = json.loads(report_path.read_text())
    p = report["packets"]
    assert p["rejected"] == 2
    assert p["rejected_non_finite"] == 1 and p["rejected_bad_mode"] == 1
    assert p["received"] == (
        p["applied"] + p["superseded"] + p["stale"] + p["ignored"] + p["rejected"]
    )
    assert report["link"]["connects"] == 2
    assert report["link"]["disconnects"] == 1
    assert any(pm["kind"] == "link_loss" for pm in report["post_mortem"])
    columns = read_trajectory(csv_path)
    cmd = np.column_stack([columns[f"cmd_{i}"] for i in range(1, 7)])
    # The second connection's target is reached; the NaN never reached the command.
    assert np.all(np.isfinite(cmd))
    assert np.allclose(cmd[-1], home - 0.1, atol=1e-6)
