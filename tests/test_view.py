"""`teleop-view` against a real pair (server with the synthetic operator, client with
--state-port): it follows the state stream, poses the robot, shows the operator, and fails
clearly on a busy port or a bad address."""

from __future__ import annotations

import os
import select
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from c5g_client.kit import describe
from measurement.demo.nao_run import server_args
from tests.conftest import ProcessGroup, free_port
from visual import view_cli

START_TIMEOUT_S = 60.0
STANDING_TORSO_M = 0.3
PAIR_DURATION_S = 90.0


def _wait_listening(port: int, timeout_s: float = START_TIMEOUT_S) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return
        except OSError:
            time.sleep(0.1)
    raise AssertionError(f"nothing listens on port {port} after {timeout_s} s")


def start_pair(
    processes: ProcessGroup, tmp: Path, *, frame_log: Path | None = None, robot: str = "comau"
) -> tuple[int, int]:
    """Server (synthetic operator; the NAO's with the demo's spoken script: it stands up at 1 s
    and walks at 4 s) and client with a state stream; returns the server's port and the
    client's state port."""
    port, state_port = free_port(), free_port()
    log = ["--frame-log", str(frame_log)] if frame_log is not None else []
    nao = server_args() if robot == "nao" else []
    processes.start(
        "teleop-server",
        "--source",
        "synthetic",
        "--port",
        str(port),
        "--log-level",
        "WARNING",
        *log,
        *nao,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    _wait_listening(port)
    processes.start(
        "nao-client" if robot == "nao" else "c5g-client",
        "--port",
        str(port),
        "--state-port",
        str(state_port),
        "--duration",
        f"{PAIR_DURATION_S:g}",
        "--no-realtime",
        "--no-status",
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    _wait_listening(state_port)
    return port, state_port


def start_view(
    processes: ProcessGroup, state_port: int, view_port: int, *extra: str
) -> subprocess.Popen[bytes]:
    view = processes.start(
        "teleop-view",
        "--client",
        f"127.0.0.1:{state_port}",
        "--port",
        str(view_port),
        *extra,
        stderr=subprocess.DEVNULL,
    )
    _wait_listening(view_port)
    _wait_ready(view)
    return view


def _wait_ready(view: subprocess.Popen[bytes]) -> None:
    """Until the view says its page is served, which it does once the scene is built (the port
    listens before: a browser that loads the page then sees the scene arrive a moment later,
    which a headless screenshot's virtual clock does not wait for)."""
    assert view.stdout is not None
    fd, seen = view.stdout.fileno(), b""
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.1)
        if ready:
            chunk = os.read(fd, 65536)  # unbuffered: what is not read stays in the pipe
            if not chunk:
                break
            seen += chunk
            if b"teleop-view: http" in seen:
                return
    raise AssertionError(f"teleop-view did not say it serves the page: {seen[-500:]!r}")


@pytest.mark.slow
def test_the_view_follows_the_state_stream_and_reports_its_rate(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    _, state_port = start_pair(processes, tmp_path)
    view = start_view(processes, state_port, free_port(), "--duration", "4", "--rate-hz", "30")
    out, _ = view.communicate(timeout=60)
    assert view.returncode == 0
    (stats,) = [line for line in out.decode().splitlines() if " updates in " in line]
    # "teleop-view: N updates in S s (R Hz, ...); state stream: M messages, B bytes ..."
    updates = int(stats.split("teleop-view: ", 1)[1].split(" updates", 1)[0])
    messages = int(stats.split("state stream: ", 1)[1].split(" messages", 1)[0])
    assert updates > 10
    assert messages >= updates
    assert ", 0 errors" in stats


@pytest.mark.slow
def test_the_scene_poses_the_robot_the_target_and_the_operator(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    import viser

    from run_files.frame_tail import FrameLogTail
    from visual.view import LiveView

    frame_log = tmp_path / "frames.jsonl"
    port, state_port = start_pair(processes, tmp_path, frame_log=frame_log)
    args = view_cli.build_parser().parse_args(
        ["--client", f"127.0.0.1:{state_port}", "--server", f"127.0.0.1:{port}"]
    )
    state, packets = view_cli._feeds(args)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    frames = FrameLogTail(frame_log).start()
    state.start()
    packets.start()
    view = LiveView(
        server, state, rate_hz=30.0, description=describe(), packets=packets, frames=frames
    )
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        flange: list[np.ndarray] = []
        while time.monotonic() < deadline and (len(flange) < 2 or view._last_points is None):
            view.update()
            if state.latest is not None:
                position = np.array(view._robot.frames["flange"].position)
                if not flange or np.linalg.norm(position - flange[-1]) > 0.01:
                    flange.append(position)
            time.sleep(0.05)
        assert len(flange) >= 2, "the flange never moved in the scene"
        # The server's target (the translucent robot) is posed from its packets, which the
        # view read as an ordinary client; the operator's figure from the frame log.
        assert packets.stats().messages > 0
        assert view._ghost is not None
        assert np.linalg.norm(np.array(view._ghost.frames["flange"].position)) > 0.5
        assert view._last_points is not None
    finally:
        view.close()
        state.close()
        packets.close()
        frames.close()
        server.stop()


@pytest.mark.slow
def test_the_view_shows_the_nao_standing_and_walking(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    """`teleop-view --robot nao` against `nao-client --state-port`: its URDF posed from the
    stream's arm joints and floor pose; the torso at its standing height once the legs stand,
    and moving as it walks; the text says it has no C5G modality and where its base is."""
    import viser

    from nao_client.kit import describe as describe_nao
    from visual.view import LiveView

    _, state_port = start_pair(processes, tmp_path, robot="nao")
    view_cli_run = start_view(
        processes, state_port, free_port(), "--robot", "nao", "--duration", "2"
    )
    out, _ = view_cli_run.communicate(timeout=60)
    assert view_cli_run.returncode == 0
    assert ", 0 errors" in out.decode()
    args = view_cli.build_parser().parse_args(["--client", f"127.0.0.1:{state_port}"])
    state, _ = view_cli._feeds(args)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    state.start()
    view = LiveView(server, state, rate_hz=30.0, description=describe_nao())
    try:
        torso: list[np.ndarray] = []
        deadline = time.monotonic() + START_TIMEOUT_S

        def stood_and_walked() -> bool:
            """Standing on the floor (the torso 0.32 m up, 0.23 m crouched; 0 for a robot left
            at its URDF's origin) and walked away from where the view first saw it."""
            if len(torso) < 2:
                return False
            walked = np.linalg.norm(torso[-1][:2] - torso[0][:2])
            return bool(torso[-1][2] > STANDING_TORSO_M and walked > 0.01)

        while time.monotonic() < deadline and not stood_and_walked():
            view.update()
            if state.latest is not None:
                torso.append(np.array(view._robot.frames["torso"].position))
            time.sleep(0.05)
        assert stood_and_walked(), f"the torso went {torso[0]} -> {torso[-1]}"
        for _ in range(3):
            view.update()  # the text panel is refreshed every few updates
        text = view._text.content
        assert "no C5G modality" in text and "base x" in text and "posture **stand**" in text
    finally:
        view.close()
        state.close()
        server.stop()


def test_a_busy_port_is_a_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        code = view_cli.main(["--client", "127.0.0.1:9", "--port", str(port), "--duration", "1"])
    assert code == view_cli.EXIT_FAILURE
    err = capsys.readouterr().err
    assert f"cannot serve the page on 127.0.0.1:{port}" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "argv",
    [
        ["--client", "localhost"],
        ["--client", "h:0"],
        ["--client", "h:1", "--rate-hz", "500"],
        ["--client", "h:1", "--server", "nope"],
        ["--port", "1"],
    ],
)
def test_usage_errors_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert view_cli.main(argv) == view_cli.EXIT_USAGE
    assert "teleop-view: error:" in capsys.readouterr().err
