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

from c5g_client.feedforward import with_feedforward
from c5g_client.interpolators import make_interpolator
from c5g_client.kit import describe
from c5g_client.profile import load_profile
from collision.distance import CollisionWorld
from collision.scene import Scene
from run_files.trajectory import read_trajectory
from tests.conftest import ProcessGroup, free_port

PERIOD_S = 0.002
D_MIN_M = 0.05
START_TIMEOUT_S = 30.0
# The synthetic operator's first seconds: the hand goes down in front of the robot (the flange
# from 1.07 m to 0.52 m high at x = 0.8 m), then up and to the side.
TABLE = {"name": "table", "type": "box", "center_m": [1.0, 0.0, 0.2],
         "half_extents_m": [0.3, 0.45, 0.2]}  # fmt: skip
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
    processes: ProcessGroup,
    tmp: Path,
    name: str,
    duration_s: float | None,
    *,
    state_port: int | None,
) -> tuple[subprocess.Popen[bytes], int]:
    """A client on a free server port; `duration_s` None: until SIGINT."""
    port = free_port()
    state = ["--state-port", str(state_port)] if state_port is not None else []
    duration = ["--duration", str(duration_s)] if duration_s is not None else []
    client = processes.start(
        "c5g-client", "--port", str(port), *duration, "--no-realtime",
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
    # 40 s: the synthetic operator reaches down into the table at 26-29 s of its cycle (the
    # forearm along the reach, SPEC 4: unmonitored, the arm would pass 0.12 m into it) and rises
    # again from 30 s; the rest is slack for a loaded machine, where the monitor's cycles come
    # late.
    client, port = start_client(processes, tmp_path, "run", 40.0, state_port=state_port)
    monitor = start_monitor(processes, tmp_path, state_port, [TABLE])
    start_server(processes, port)
    finish(client)
    finish(monitor)

    columns = read_trajectory(tmp_path / "run.csv")
    moving = columns["seq"] > 0
    override = columns["override_pct"][moving]
    # The override dropped as the hand went down towards the table, and came back up.
    course = " ".join(f"{v:.0f}" for v in override[::250])  # every 0.5 s, for a failure
    low = int(np.argmax(override < 10.0))
    assert override[low] < 10.0, course
    assert np.any(override[low:] == 100.0), course
    # The distance the test computes itself, from the measured joints, never below d_min.
    profile = load_profile()
    scene = Scene.model_validate({"obstacles": [TABLE]})
    q = measured(columns)[moving][::5]
    with CollisionWorld(describe(profile), scene, d_max_m=1.0) as world:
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


def replay_without_monitor(columns: dict[str, np.ndarray], holds: set[int]) -> np.ndarray:
    """The commands an unmonitored client computes for the same packets at the same ticks:
    a fresh Ruckig interpolator seeded at the home pose, each newly applied target handed over
    in the tick it came, the run's watchdog holds where they were (the loop's steps 2 to 4)."""
    profile = load_profile()
    # The client's default: Ruckig with its velocity feed-forward (which counts ticks as the
    # loop steps it, so the replay is exact).
    interp = with_feedforward("auto", make_interpolator("ruckig", profile, PERIOD_S), profile,
                              PERIOD_S)  # fmt: skip
    interp.reset(profile.home_rad.copy())
    seq = columns["seq"]
    targets = np.stack([columns[f"target_{i}"] for i in range(1, 7)], axis=1)
    out = np.empty_like(targets)
    for k in range(len(seq)):
        if k > 0 and seq[k] != seq[k - 1]:
            interp.set_target(targets[k])
        if k in holds:
            interp.hold()
        interp.step()
        out[k] = interp.position
    return out


@pytest.mark.slow
def test_without_an_obstacle_the_run_is_the_unmonitored_one_and_killing_the_monitor_stops(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    state_port = free_port()
    client, port = start_client(processes, tmp_path, "run", None, state_port=state_port)
    monitor = start_monitor(processes, tmp_path, state_port, [FAR_AWAY])
    start_server(processes, port)
    time.sleep(6.0)
    os.killpg(monitor.pid, signal.SIGKILL)
    time.sleep(3.0)  # the client runs on: the fail-safe, the stop
    client.send_signal(signal.SIGINT)  # the end of its run: it writes the report and the CSV
    finish(client)

    columns = read_trajectory(tmp_path / "run.csv")
    report = json.loads((tmp_path / "run.json").read_text())
    # Until the kill the monitor never slowed the robot...
    override = columns["override_pct"]
    kill_tick = int(np.argmax(override < 100.0))
    assert kill_tick > 0 and np.all(override[:kill_tick] == 100.0)
    assert np.count_nonzero(columns["seq"][:kill_tick]) > 45  # 1.5 s of the operator at least
    # ... and the robot moved exactly as without a monitor: the same commands for the same
    # packets (two runs of two clients differ only by when each packet arrived, which on a
    # loaded machine is tens of ticks; this compares like with like).
    holds = {pm["tick"] for pm in report["post_mortem"] if pm["kind"] == "watchdog_hold"}
    cmd = np.stack([columns[f"cmd_{i}"] for i in range(1, 7)], axis=1)
    alone = replay_without_monitor(columns, holds)
    np.testing.assert_allclose(cmd[:kill_tick], alone[:kill_tick], atol=1e-6)

    # After the kill: the fail-safe (the monitor's connection closed) and a smooth stop.
    assert report["override"]["disconnects"] == 1
    assert np.all(override[kill_tick:] == 0.0)
    velocity = np.diff(cmd[kill_tick - 2 :], axis=0) / PERIOD_S
    acceleration = np.diff(velocity, axis=0) / PERIOD_S
    profile = load_profile()
    assert np.all(np.abs(acceleration) <= profile.max_acceleration_rad_s2 * 1.02 + 1e-6)
    assert np.all(np.abs(velocity[-250:]) < 1e-6)  # standing for the last half second
    targets = np.stack([columns[f"target_{i}"] for i in range(1, 7)], axis=1)
    assert np.max(np.abs(targets[-1] - cmd[-1])) > 0.01  # while the operator went on
