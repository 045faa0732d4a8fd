"""The collision monitor as a user runs it: `c5g-client --state-port`, `c5g-collision` and
`teleop-server --source synthetic` as three real processes on loopback ports."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from c5g_client.profile import load_profile
from c5g_client.report import read_trajectory
from collision.distance import CollisionWorld
from collision.scene import Scene
from tests.conftest import ProcessGroup, free_port

PERIOD_S = 0.002
D_MIN_M = 0.05
START_TIMEOUT_S = 30.0
# The synthetic operator's first seconds: the hand goes down in front of the robot (the flange
# from 1.07 m to 0.52 m high at x = 0.8 m), then up and to the side.
TABLE = {"name": "table", "type": "box", "center_m": [1.0, 0.0, 0.2],
         "half_extents_m": [0.3, 0.45, 0.2]}  # fmt: skip
SETTLE_FRAMES = 45
FAR_AWAY = {"name": "far", "type": "sphere", "center_m": [6.0, 6.0, 6.0], "radius_m": 0.1}


def wait_for_line(process: subprocess.Popen[bytes], text: str, timeout_s: float) -> None:
    """Read `process`'s stderr until a line contains `text` (the rest stays in the pipe)."""
    assert process.stderr is not None
    deadline = time.monotonic() + timeout_s
    seen = b""
    while time.monotonic() < deadline:
        ready, _, _ = select.select([process.stderr], [], [], 0.1)
        if ready:
            line = process.stderr.readline()
            seen += line
            if text.encode() in line:
                return
            if not line and process.poll() is not None:
                break
    raise AssertionError(f"no {text!r} from the process: {seen.decode(errors='replace')}")


def start_client(
    processes: ProcessGroup, tmp: Path, name: str, duration_s: float, *, state_port: int | None
) -> tuple[subprocess.Popen[bytes], int]:
    port = free_port()
    state = ["--state-port", str(state_port)] if state_port is not None else []
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", str(duration_s), "--no-realtime",
        "--report", str(tmp / f"{name}.json"), "--trajectory", str(tmp / f"{name}.csv"), *state,
        stdout=subprocess.DEVNULL,
    )  # fmt: skip
    return client, port


def start_monitor(
    processes: ProcessGroup, tmp: Path, state_port: int, obstacles: list[dict[str, Any]]
) -> subprocess.Popen[bytes]:
    scene = tmp / "scene.json"
    scene.write_text(json.dumps({"obstacles": obstacles}))
    monitor = processes.start(
        "c5g-collision", "--scene", str(scene), "--client", f"127.0.0.1:{state_port}",
        "--d-min-m", str(D_MIN_M), "--report", str(tmp / "monitor.json"), "--no-status",
        stdout=subprocess.DEVNULL,
    )  # fmt: skip
    wait_for_line(monitor, "connected to", START_TIMEOUT_S)
    return monitor


def start_server(processes: ProcessGroup, port: int) -> subprocess.Popen[bytes]:
    return processes.start(
        "teleop-server", "--source", "synthetic", "--mode", "joints", "--port", str(port),
        "--wait-clients", "1", "--log-level", "WARNING",
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip


def finish(process: subprocess.Popen[bytes], timeout_s: float = 90.0) -> None:
    _, err = process.communicate(timeout=timeout_s)
    assert process.returncode == 0, err.decode(errors="replace")


def measured(columns: dict[str, np.ndarray]) -> np.ndarray:
    return np.stack([columns[f"meas_{i}"] for i in range(1, 7)], axis=1)


@pytest.mark.slow
def test_the_monitor_keeps_the_robot_off_an_obstacle_in_the_operators_path(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    state_port = free_port()
    client, port = start_client(processes, tmp_path, "run", 9.0, state_port=state_port)
    monitor = start_monitor(processes, tmp_path, state_port, [TABLE])
    start_server(processes, port)
    finish(client)
    finish(monitor)

    columns = read_trajectory(tmp_path / "run.csv")
    moving = columns["seq"] > 0
    override = columns["override_pct"][moving]
    # The override dropped as the hand went down towards the table, and came back up.
    low = int(np.argmax(override < 10.0))
    assert override[low] < 10.0
    assert np.any(override[low:] == 100.0)
    # The distance the test computes itself, from the measured joints, never below d_min.
    profile = load_profile()
    scene = Scene.model_validate({"obstacles": [TABLE]})
    q = measured(columns)[moving][::5]
    with CollisionWorld(profile, scene, d_max_m=1.0) as world:
        distances = np.array([world.nearest(row).distance_m for row in q])
    print(f"minimum distance {distances.min():.3f} m; override minimum {override.min():.1f} %")
    assert distances.min() >= D_MIN_M

    report = json.loads((tmp_path / "run.json").read_text())
    assert report["override"]["updates"] > 0
    assert report["override"]["timeouts"] == 0
    assert report["override"]["time_below_100_s"] > 0.0
    assert report["state_stream"]["accepted"] == 1
    summary = json.loads((tmp_path / "monitor.json").read_text())
    assert summary["cycles"] > 0
    assert summary["min_distance_obstacle"] == "table"
    assert summary["min_distance_m"] >= D_MIN_M
    assert summary["time_below_100_s"] > 0.0
    assert summary["end"] == "stream closed by the client"


def first_ticks(columns: dict[str, np.ndarray]) -> dict[int, int]:
    """The first tick that applied each seq."""
    seq = columns["seq"].astype(int)
    return {int(seq[k]): int(k) for k in np.flatnonzero(np.diff(seq, prepend=0) > 0)}


@pytest.mark.slow
def test_without_an_obstacle_the_run_is_the_unmonitored_one_and_killing_the_monitor_stops(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    monitored_dir = tmp_path / "monitored"
    plain_dir = tmp_path / "plain"
    monitored_dir.mkdir()
    plain_dir.mkdir()
    state_port = free_port()
    client, port = start_client(processes, monitored_dir, "run", 13.0, state_port=state_port)
    monitor = start_monitor(processes, monitored_dir, state_port, [FAR_AWAY])
    plain, plain_port = start_client(processes, plain_dir, "run", 10.0, state_port=None)
    start_server(processes, port)
    start_server(processes, plain_port)
    time.sleep(7.0)
    os.killpg(monitor.pid, signal.SIGKILL)
    killed_at = time.monotonic()
    finish(client)
    finish(plain)
    assert time.monotonic() - killed_at > 2.0  # the client ran on after the kill

    columns = read_trajectory(monitored_dir / "run.csv")
    reference = read_trajectory(plain_dir / "run.csv")
    # Until the kill the monitor never slowed the robot, and it moved as the unmonitored one.
    override = columns["override_pct"]
    kill_tick = int(np.argmax(override < 100.0))
    assert kill_tick > 0 and np.all(override[:kill_tick] == 100.0)
    mine, theirs = first_ticks(columns), first_ticks(reference)
    # From the operator's 46th frame on: before, the robot runs from its home pose to the
    # operator's first one at its speed limits, where one tick of arrival time is 0.016 rad.
    common = [
        s for s in sorted(set(mine) & set(theirs)) if s > SETTLE_FRAMES and mine[s] < kill_tick
    ]
    assert len(common) > 45  # one and a half seconds of the operator at 30 Hz
    # Same targets, same interpolation (exactly: test_override_loop); what differs between two
    # runs is when each packet arrived, by ticks, by tens of ticks when the shared machine is
    # loaded. So each of this run's positions is compared with the other run's within 50 ticks
    # of the same packet.
    q, q_ref = measured(columns), measured(reference)
    gaps = np.array([
        np.min(np.max(np.abs(q_ref[max(0, theirs[s] - 50) : theirs[s] + 51] - q[mine[s]]), axis=1))
        for s in common
    ])  # fmt: skip
    p50, p95 = np.percentile(gaps, [50, 95])
    print(f"{len(common)} targets; joint difference p50 {p50:.4f}, p95 {p95:.4f}, "
          f"max {gaps.max():.4f} rad")  # fmt: skip
    assert p50 < 0.02
    assert p95 < 0.1

    # After the kill: the fail-safe (the monitor's connection closed) and a smooth stop.
    report = json.loads((monitored_dir / "run.json").read_text())
    assert report["override"]["disconnects"] == 1
    assert np.all(override[kill_tick:] == 0.0)
    cmd = np.stack([columns[f"cmd_{i}"] for i in range(1, 7)], axis=1)
    velocity = np.diff(cmd[kill_tick - 2 :], axis=0) / PERIOD_S
    acceleration = np.diff(velocity, axis=0) / PERIOD_S
    profile = load_profile()
    assert np.all(np.abs(acceleration) <= profile.max_acceleration_rad_s2 * 1.02 + 1e-6)
    assert np.all(np.abs(velocity[-250:]) < 1e-6)  # standing for the last half second
    targets = np.stack([columns[f"target_{i}"] for i in range(1, 7)], axis=1)
    assert np.max(np.abs(targets[-1] - cmd[-1])) > 0.01  # while the operator went on
