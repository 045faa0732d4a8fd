"""The demo's run: `teleop-server`, then `c5g-client` (and with a scene `c5g-collision`) as real
processes with their logs in the run folder, ended by the client's duration or a signal. What
differs by robot (its client, the server's flags for it) is its entry in
`measurement.demo.robots`."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from measurement.demo.config import BUNDLED_MOCAP as BUNDLED_MOCAP
from measurement.demo.config import DemoConfig, demo_config
from measurement.demo.config import source_spec as source_spec
from measurement.demo.robots import CLIENT_OF_ROBOT as CLIENT_OF_ROBOT
from measurement.demo.robots import DEMO_ROBOTS
from measurement.processes import ManagedProcess, console_script
from run_files import names

STARTUP_TIMEOUT_S = 60.0
"""Allowance for either process to start (imports, loading a recording, pybullet) on a busy
machine, beyond the run's duration."""
CLIENT_STOP_TIMEOUT_S = 30.0
"""How long the client may take to end after SIGINT (it writes its report and its CSV)."""
SERVER_STOP_TIMEOUT_S = 15.0
"""How long the server may take to end after SIGINT (it flushes the clients and the send log)."""
PROGRESS_POLL_S = 0.1

MONITOR_STOP_TIMEOUT_S = 15.0
"""How long the monitor may take to end once the client's stream is over."""

# ik mode: eq. 4.14's x offset (2000 mm) puts the base of the robot in front of an operator who
# stands about 1.5 m from the Kinect. The sources' virtual camera stands 2.5 m away, which would
# put the hand behind the robot's base, so the demo adds that metre (and lowers z by 0.2 m for a
# camera at chest height): the bundled recording is then reachable at every frame.
DEMO_IK_OFFSET_MM = ("3000", "0", "1000")


def _server_command(given: DemoConfig | argparse.Namespace, out: Path) -> list[str]:
    config = demo_config(given)
    command = [
        *console_script("teleop-server"),
        "--source", source_spec(config.source), "--mode", config.mode,
        "--host", "127.0.0.1", "--port", "0",
        "--wait-clients", "1", "--loop-source",
        "--send-log", str(out / names.SEND_LOG),
        "--frame-log", str(out / names.FRAME_LOG),
    ]  # fmt: skip
    if config.filter is not None:
        command += ["--filter", config.filter]
    if config.wrist is not None:
        command += ["--wrist", config.wrist]
    if config.mirror:
        command += ["--mirror"]
    command += DEMO_ROBOTS[config.robot].server_args()
    if config.mode == "ik":
        command += ["--ik-offset-mm", *DEMO_IK_OFFSET_MM]
    if config.noise_mm:
        command += ["--noise-mm", f"{config.noise_mm:g}"]
    if config.thesis:
        command += ["--filter", "moving-average"]
    return command


def _monitor_command(config: DemoConfig, out: Path, state_port: int) -> list[str]:
    return [
        *console_script("c5g-collision"),
        "--scene", str(config.scene), "--client", f"127.0.0.1:{state_port}",
        "--report", str(out / names.MONITOR_REPORT), "--no-status",
    ]  # fmt: skip


def _client_command(config: DemoConfig, out: Path, port: int, state_port: int | None) -> list[str]:
    robot = DEMO_ROBOTS[config.robot]
    command = [
        *console_script(robot.client),
        "--host", "127.0.0.1", "--port", str(port),
        "--duration", f"{config.duration_s:g}",
        "--report", str(out / names.REPORT), "--trajectory", str(out / names.TRAJECTORY),
        "--no-status",
    ]  # fmt: skip
    if robot.interpolator:
        command += ["--interpolator", config.interpolator]
    if not config.realtime:
        command.append("--no-realtime")
    if config.thesis and robot.interpolator:
        command += ["--feedforward", "none"]
    if state_port is not None:
        command += ["--state-port", str(state_port)]
    return command


def _wait_with_progress(
    client: ManagedProcess, server: ManagedProcess, duration_s: float, progress: bool
) -> int:
    """Wait for the client to end by its duration; DemoError if it or the server fails first."""
    from tqdm import tqdm

    started = time.monotonic()
    deadline = started + duration_s + STARTUP_TIMEOUT_S
    with tqdm(
        total=round(duration_s, 1),
        unit="s",
        desc="teleop-demo",
        disable=not progress,
        file=sys.stderr,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s",
    ) as bar:
        while True:
            code = client.wait(PROGRESS_POLL_S)
            bar.update(round(min(time.monotonic() - started, duration_s), 1) - bar.n)
            if code is not None:
                return code
            if server.returncode is not None:
                raise server.failure("exited during the run")
            if time.monotonic() > deadline:
                raise client.failure(f"did not finish within {duration_s + STARTUP_TIMEOUT_S:g} s")


@dataclass(frozen=True, slots=True, kw_only=True)
class PairRun:
    """What `run_pair` did: both exit codes, the steal time, and the signal (if any) that cut
    the client's run short (its report and CSV are then those of the partial run)."""

    codes: dict[str, int]
    steal: dict[str, float]
    interrupted: KeyboardInterrupt | None = None


def run_pair(config: DemoConfig, out: Path, progress: bool, state_port: int | None) -> PairRun:
    """Start the server, then the client; end the client by its duration (or, on SIGINT or
    SIGTERM, by a SIGINT of its own: it writes what it ran) and the server by SIGINT. Returns
    both exit codes and the CPUs' steal time during the client's run (%); both processes are gone
    when it returns or raises. `state_port`: the client's state stream for the collision monitor
    (with a scene)."""
    from measurement.analysis.steal import cpu_times, steal_percent

    interrupted: KeyboardInterrupt | None = None
    with ManagedProcess(
        "teleop-server",
        _server_command(config, out),
        stdout_path=out / names.SERVER_STDOUT,
        stderr_path=out / names.SERVER_STDERR,
    ) as server:
        port = server.wait_for_port(STARTUP_TIMEOUT_S)
        with contextlib.ExitStack() as monitored:
            monitor = None
            if config.scene is not None and state_port is not None:
                # Started first: it keeps trying until the client's state port opens, and the
                # server streams only once the client is connected.
                monitor = monitored.enter_context(ManagedProcess(
                    "c5g-collision",
                    _monitor_command(config, out, state_port),
                    stdout_path=out / names.MONITOR_STDOUT,
                    stderr_path=out / names.MONITOR_STDERR,
                ))  # fmt: skip
            with ManagedProcess(
                CLIENT_OF_ROBOT[config.robot],
                _client_command(config, out, port, state_port),
                stdout_path=out / names.CLIENT_STDOUT,
                stderr_path=out / names.CLIENT_STDERR,
            ) as client:
                before = cpu_times()
                try:
                    client_code = _wait_with_progress(client, server, config.duration_s, progress)
                except KeyboardInterrupt as exc:
                    interrupted = exc
                    code = client.stop(signal.SIGINT, CLIENT_STOP_TIMEOUT_S)
                    if code is None:
                        raise client.failure("did not stop after SIGINT") from None
                    client_code = code
                steal = steal_percent(before, cpu_times())
            if monitor is not None and monitor.wait(MONITOR_STOP_TIMEOUT_S) != 0:
                raise monitor.failure("failed")
        server_code = server.stop(signal.SIGINT, SERVER_STOP_TIMEOUT_S)
        if server_code is None:
            raise server.failure(f"did not stop within {SERVER_STOP_TIMEOUT_S:g} s of SIGINT")
        if client_code not in (0, 1) or not (out / names.REPORT).exists():
            raise client.failure("failed")
        if server_code != 0:
            raise server.failure("failed")
    codes = {"teleop-server": server_code, CLIENT_OF_ROBOT[config.robot]: client_code}
    return PairRun(codes=codes, steal=steal, interrupted=interrupted)
