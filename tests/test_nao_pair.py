"""The NAO pair as a user runs it: `teleop-server --robot nao` and `nao-client` as two real
processes; and a Comau `c5g-client` pointed at a NAO stream, which must drop the link and never
move."""

from __future__ import annotations

import json
import signal
import socket
import time
from pathlib import Path

import numpy as np
import pytest

from lpc.outcome import EXIT_LINK_LOST, EXIT_OK
from nao_client.profile import ARM_JOINTS, load_nao_profile
from protocol.state import (
    OverrideMessage,
    StateMessage,
    StateModality,
    encode_override,
    state_reader,
)
from run_files.trajectory import read_trajectory
from tests.conftest import ProcessGroup, free_port
from tests.test_two_processes import SERVER_START_TIMEOUT_S, wait_for_listener

PERIOD_S = 0.01
CLIENT_S = 8.0


def _commands(tmp_path: Path) -> Path:
    path = tmp_path / "commands.txt"
    path.write_text("0.2 altxatu\n3.0 aurrera joan\n3.5 kaixo\n", encoding="utf-8")
    return path


@pytest.mark.slow
def test_nao_server_and_client_as_two_processes(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    server = processes.start(
        "teleop-server", "--robot", "nao", "--source", "synthetic", "--pace", "realtime",
        "--port", str(port), "--wait-clients", "1", "--commands", str(_commands(tmp_path)),
    )  # fmt: skip
    wait_for_listener(port, SERVER_START_TIMEOUT_S)
    report_path = tmp_path / "report.json"
    csv_path = tmp_path / "trajectory.csv"
    client = processes.start(
        "nao-client", "--port", str(port), "--duration", str(CLIENT_S), "--no-mlock",
        "--report", str(report_path), "--trajectory", str(csv_path),
    )  # fmt: skip
    _, err = client.communicate(timeout=90)
    assert client.returncode == 0, err.decode()
    server.send_signal(signal.SIGINT)
    _, server_err = server.communicate(timeout=30)
    assert server.returncode == 0, server_err.decode()

    report = json.loads(report_path.read_text())
    p = report["packets"]
    assert p["received"] == (
        p["applied"] + p["superseded"] + p["stale"] + p["ignored"] + p["rejected"]
    )
    assert p["superseded"] == 0  # one packet a tick: every packet is applied in turn
    assert p["rejected"] == 0 and p["walk_rejected"] == 0
    assert p["applied"] > 100
    assert report["link"]["connects"] == 1
    assert report["modality"] == "NAO"
    assert report["robot"] == "nao" and report["profile"] == "NAO H25 V5"
    assert report["period_s"] == PERIOD_S
    assert report["faults"] == []

    columns = read_trajectory(csv_path)
    assert len(columns["t_s"]) == report["ticks"]
    target = np.column_stack([columns[f"target_{i}"] for i in range(1, 7)])
    cmd = np.column_stack([columns[f"cmd_{i}"] for i in range(1, 7)])
    meas = np.column_stack([columns[f"meas_{i}"] for i in range(1, 7)])
    profile = load_nao_profile()
    lower, upper = profile.arm_limits_rad()
    assert np.all(target >= lower - 1e-9) and np.all(target <= upper + 1e-9)
    # The arms moved with the operator's, at no more than their constant speed.
    assert np.ptp(meas, axis=0).max() > 0.1
    steps = np.round(np.diff(columns["t_s"]) / PERIOD_S)
    speed = np.abs(np.diff(cmd, axis=0)) / (steps[:, None] * PERIOD_S)
    assert np.all(speed <= profile.arm_speed_rad_s() * (1 + 1e-6))
    assert np.abs(meas - cmd).max() < 0.05
    # "altxatu" stood the robot up, "aurrera joan" (and the operator's steps) walked it.
    assert columns["posture"][-1] == 1.0
    assert columns["walk_vx"].max() == pytest.approx(0.05)
    # The base moved by the walk velocity in its heading, one period a tick.
    yaw = np.concatenate(([0.0], columns["base_yaw"][:-1]))
    vx, vy = columns["walk_vx"], columns["walk_vy"]
    x = np.cumsum((vx * np.cos(yaw) - vy * np.sin(yaw)) * PERIOD_S)
    y = np.cumsum((vx * np.sin(yaw) + vy * np.cos(yaw)) * PERIOD_S)
    assert columns["base_x"] == pytest.approx(x, abs=1e-6)
    assert columns["base_y"] == pytest.approx(y, abs=1e-6)
    assert np.abs(np.diff(columns["base_x"])).sum() > 0.03
    assert report["nao"]["standing"] is True
    assert len(ARM_JOINTS) == 6
    assert "answered repeat" in server_err.decode() and "nao says:" not in server_err.decode()


@pytest.mark.slow
def test_a_comau_client_on_a_nao_stream_drops_the_link_and_never_moves(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    server = processes.start(
        "teleop-server", "--robot", "nao", "--source", "synthetic", "--pace", "realtime",
        "--port", str(port),
    )  # fmt: skip
    wait_for_listener(port, SERVER_START_TIMEOUT_S)
    report_path = tmp_path / "report.json"
    csv_path = tmp_path / "trajectory.csv"
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", "3", "--no-mlock",
        "--report", str(report_path), "--trajectory", str(csv_path),
    )  # fmt: skip
    _, err = client.communicate(timeout=60)
    # Every connection ends at the first packet: the run ends with the link lost, or just back.
    assert client.returncode in (EXIT_OK, EXIT_LINK_LOST), err.decode()
    server.send_signal(signal.SIGINT)
    server.communicate(timeout=30)

    report = json.loads(report_path.read_text())
    p = report["packets"]
    assert p["applied"] == 0
    assert p["rejected_bad_mode"] >= 1
    assert report["link"]["disconnects"] >= 1
    assert report["link"]["disconnects"] == p["rejected_bad_mode"]
    columns = read_trajectory(csv_path)
    for i in range(1, 7):
        meas = columns[f"meas_{i}"]
        assert np.abs(meas - meas[0]).max() < 1e-6
        assert np.all(columns[f"target_{i}"] == columns[f"target_{i}"][0])


def _connect_when_listening(port: int, timeout_s: float) -> socket.socket:
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return socket.create_connection(("127.0.0.1", port), timeout=1.0)
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.05)


@pytest.mark.slow
def test_the_nao_client_streams_its_state_and_takes_an_override(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    """`nao-client --state-port`: the runtime's state stream, the NAO's six arm joints in it,
    at the rate asked, and an observer's override slows the arms (the report says so)."""
    server = processes.start(
        "teleop-server", "--robot", "nao", "--source", "synthetic", "--pace", "realtime",
        "--port", str(port),
    )  # fmt: skip
    wait_for_listener(port, SERVER_START_TIMEOUT_S)
    state_port = free_port()
    report_path = tmp_path / "report.json"
    client = processes.start(
        "nao-client", "--port", str(port), "--duration", "4", "--no-mlock",
        "--report", str(report_path), "--state-port", str(state_port), "--state-rate-hz", "50",
    )  # fmt: skip
    messages: list[StateMessage] = []
    with _connect_when_listening(state_port, SERVER_START_TIMEOUT_S) as observer:
        observer.settimeout(0.05)
        reader = state_reader()
        seq = 0
        while True:
            try:
                data = observer.recv(65536)
            except TimeoutError:
                data = None
            if data == b"":
                break  # the client's run is over
            if data:
                reader.feed(data)
                while (message := reader.next_message()) is not None:
                    messages.append(message)
            if len(messages) > 20:  # then 50 % until the end, well inside the 200 ms timeout
                seq += 1
                observer.sendall(encode_override(OverrideMessage(seq=seq, override_pct=50.0)))
    _, err = client.communicate(timeout=60)
    assert client.returncode == 0, err.decode()
    server.send_signal(signal.SIGINT)
    server.communicate(timeout=30)

    report = json.loads(report_path.read_text())
    stream = report["state_stream"]
    assert (stream["port"], stream["rate_hz"], stream["accepted"]) == (state_port, 50.0, 1)
    assert stream["messages_sent"] == len(messages) > 100
    assert report["override"]["min_pct"] == 50.0 and report["override"]["updates"] >= 1
    ticks = [m.tick for m in messages]
    assert set(np.diff(ticks)) == {2}  # 50 Hz at the 10 ms period: every second tick
    lower, upper = load_nao_profile().arm_limits_rad()
    measured = np.array([m.measured_rad for m in messages])
    assert np.all(measured >= lower - 1e-3) and np.all(measured <= upper + 1e-3)
    assert np.ptp(measured, axis=0).max() > 0.05  # the arms moved with the operator's
    assert messages[-1].link_up and not messages[-1].faulted
    assert messages[-1].override_pct == 50.0
    # The NAO has no C5G modality, and a floating base: version 2 messages with its floor pose.
    assert {m.modality for m in messages} == {StateModality.NONE}
    floors = [m.floor for m in messages]
    assert all(f is not None for f in floors)
    assert floors[0] is not None and floors[0].posture == 0  # crouched at start (paper V)
