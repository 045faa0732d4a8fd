"""How every tool ends, each case a real process: its exit status and its stderr (a closed
stdout, SIGINT and SIGTERM, warnings that say why, `teleop-faults --check`)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from measurement.processes import console_script
from protocol import PACKET_SIZE
from tests.conftest import REPO_ROOT, ProcessGroup, free_port, read_until

TOOL_TIMEOUT_S = 120.0


def run_tool(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*console_script(args[0]), *args[1:]],
        capture_output=True,
        text=True,
        timeout=TOOL_TIMEOUT_S,
        cwd=cwd,
        check=False,
    )


# -- teleop-faults --check ---------------------------------------------------------------------
ACCEPTED = "packets.applied + packets.superseded + packets.ignored"


def _write(path: Path, document: object) -> Path:
    path.write_text(json.dumps(document), encoding="utf-8")
    return path


def test_check_passes_when_every_count_is_the_reports(tmp_path: Path) -> None:
    summary = _write(tmp_path / "s.json", {"expected": {"packets.received": 5, ACCEPTED: 4}})
    packets = {"received": 5, "applied": 3, "superseded": 1, "ignored": 0}
    report = _write(tmp_path / "r.json", {"packets": packets})
    done = run_tool("teleop-faults", "--check", str(report), "--summary", str(summary))
    assert done.returncode == 0, done.stderr
    assert f"{ACCEPTED}: expected 4, report 4  ok" in done.stdout
    assert done.stderr == ""


def test_check_exits_3_and_names_each_count_that_differs(tmp_path: Path) -> None:
    summary = _write(
        tmp_path / "s.json",
        {"expected": {"packets.received": 5, "packets.stale": 1, "link.connects": 2}},
    )
    report = _write(tmp_path / "r.json", {"packets": {"received": 5, "stale": 0}, "link": {}})
    done = run_tool("teleop-faults", "--check", str(report), "--summary", str(summary))
    assert done.returncode == 3
    assert "packets.stale: expected 1, report 0  MISMATCH" in done.stdout
    assert "link.connects: expected 2, not in the report  MISMATCH" in done.stdout
    assert done.stderr.strip() == (
        f"teleop-faults: {report} differs from what was sent: packets.stale, link.connects"
    )


def test_check_of_a_report_that_is_not_json_is_one_line(tmp_path: Path) -> None:
    summary = _write(tmp_path / "s.json", {"expected": {"packets.received": 5}})
    report = tmp_path / "r.json"
    report.write_text("{not json", encoding="utf-8")
    done = run_tool("teleop-faults", "--check", str(report), "--summary", str(summary))
    assert done.returncode == 2
    assert done.stderr.startswith(f"teleop-faults: error: the report {report} is not JSON")
    assert len(done.stderr.splitlines()) == 1


# -- teleop-server -----------------------------------------------------------------------------
def test_once_without_a_client_warns_and_suggests_wait_clients() -> None:
    done = run_tool(
        "teleop-server", "--source", "synthetic", "--duration", "0.2", "--once", "--port", "0",
        "--log-level", "WARNING",
    )  # fmt: skip
    assert done.returncode == 0
    lines = done.stderr.splitlines()
    assert len(lines) == 1
    assert "WARNING --once: no client connected, the " in lines[0]
    assert "(--wait-clients N starts the source once N clients are connected)" in lines[0]


def test_zero_packets_produced_is_a_warning_with_the_reason(tmp_path: Path) -> None:
    recording = tmp_path / "lost.jsonl"
    # The tracker saw only a head: no frame is valid, none yields a packet.
    recording.write_text(
        "".join(f'{{"t": {k / 30:.3f}, "joints": {{"head": [0, -0.5, 2.5]}}}}\n' for k in range(3))
    )
    done = run_tool(
        "teleop-server", "--source", str(recording), "--once", "--port", "0", "--wait-clients",
        "0", "--log-level", "WARNING",
    )  # fmt: skip
    assert done.returncode == 0
    assert done.stderr.splitlines()[-1].endswith(
        "WARNING 0 packets produced: none of the source's 3 frames had the neck, both shoulders "
        "and the left hand (an invalid frame yields no packet)"
    )


def test_a_client_that_leaves_is_logged_without_broken_pipe(processes: ProcessGroup) -> None:
    server = processes.start("teleop-server", "--source", "synthetic", "--port", "0")
    seen = read_until(server, b" (loop ", TOOL_TIMEOUT_S)
    port = int(seen.split(b"listening on 127.0.0.1:")[1].split(b" ")[0])
    with socket.create_connection(("127.0.0.1", port), timeout=TOOL_TIMEOUT_S) as sock:
        assert len(sock.recv(PACKET_SIZE)) > 0  # streaming to it
    # The server's next writes meet the closed socket (EPIPE or a reset): a normal exit.
    seen = read_until(server, b"unsent ", TOOL_TIMEOUT_S)  # the end of the disconnect line
    server.send_signal(signal.SIGINT)
    _, rest = server.communicate(timeout=TOOL_TIMEOUT_S)
    assert server.returncode == 0
    log = (seen + rest).decode()
    line = next(x for x in log.splitlines() if "disconnected" in x)
    assert line.split("INFO ")[1].startswith("client 127.0.0.1:")
    assert "disconnected: sent " in line
    assert "Broken pipe" not in log and "Errno" not in log


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_server_stopped_while_it_loads_its_source_says_so(
    processes: ProcessGroup, tmp_path: Path, sig: signal.Signals
) -> None:
    fifo = tmp_path / "operator.jsonl"
    os.mkfifo(fifo)
    server = processes.start("teleop-server", "--source", str(fifo), "--port", "0")
    writer = os.open(fifo, os.O_WRONLY)  # returns once the server reads it: it is loading
    try:
        server.send_signal(sig)
        _, err = server.communicate(timeout=TOOL_TIMEOUT_S)
    finally:
        os.close(writer)
    assert server.returncode == 0
    assert err.decode() == f"teleop-server: stopped by {sig.name}\n"


def test_faults_infinite_hold_is_a_flag_error() -> None:
    done = run_tool("teleop-faults", "--scenario", "silence", "--hold-s", "inf")
    assert done.returncode == 2
    assert done.stderr == "teleop-faults: error: --hold-s: must be a finite number > 0, got inf\n"


# -- teleop-demo -------------------------------------------------------------------------------
def test_demo_with_a_missing_source_leaves_no_run_folder(tmp_path: Path) -> None:
    missing = tmp_path / "missing.bvh"
    done = run_tool("teleop-demo", "--source", str(missing), "--duration", "1", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.strip() == (
        f"teleop-demo: error: --source {missing}: no such file (see --help)"
    )
    assert list(tmp_path.iterdir()) == []  # no runs/<timestamp> with only logs in it


def _wait_for_file_text(path: Path, text: str, process: subprocess.Popen[bytes]) -> None:
    deadline = time.monotonic() + TOOL_TIMEOUT_S
    while not (path.exists() and text in path.read_text(errors="replace")):
        assert process.poll() is None, f"ended before {text!r} was in {path}"
        assert time.monotonic() < deadline, f"{text!r} not in {path} within {TOOL_TIMEOUT_S} s"
        time.sleep(0.05)


@pytest.mark.slow
def test_demo_interrupted_keeps_and_analyses_the_partial_run(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    out = tmp_path / "run"
    demo = processes.start(
        "teleop-demo", "--duration", "60", "--out", str(out), "--no-plots", "--no-realtime"
    )
    # The client is connected: the server logged it.
    _wait_for_file_text(out / "server.log", "connected (1 connected)", demo)
    demo.send_signal(signal.SIGINT)
    stdout, stderr = demo.communicate(timeout=TOOL_TIMEOUT_S)
    assert demo.returncode == 128 + signal.SIGINT, stderr.decode()
    last = stderr.decode().splitlines()[-1]
    assert last.startswith("teleop-demo: stopped by SIGINT: the partial run (")
    assert last.endswith(f"s of the client's) is analysed above and kept in {out}")
    assert b"Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted_by"] == "SIGINT"
    assert summary["exit_codes"] == {"teleop-server": 0, "c5g-client": 0}
    assert 0 < summary["client"]["duration_s"] < 60
    assert (out / "client_report.json").is_file() and (out / "trajectory.csv").is_file()
    assert b"ticks" in stdout  # the table of what ran


# -- c5g-jitter, c5g-compare-interpolators -----------------------------------------------------
def _fake_cyclictest(tmp_path: Path) -> tuple[Path, Path]:
    """A stand-in for cyclictest that logs each call: the first fails at once (its row is then
    unavailable), the next ones wait (to be killed). Its log says which round has begun."""
    calls = tmp_path / "calls"
    script = tmp_path / "cyclictest"
    script.write_text(
        f"#!/bin/sh\necho call >> {calls}\n"
        f'[ "$(wc -l < {calls})" -gt 1 ] && exec sleep 600\nexit 1\n'
    )
    script.chmod(0o755)
    return script, calls


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_jitter_stopped_by_a_signal_shows_the_rounds_done(
    processes: ProcessGroup, tmp_path: Path, sig: signal.Signals
) -> None:
    script, calls = _fake_cyclictest(tmp_path)
    jitter = processes.start(
        "c5g-jitter", "--duration", "3", "--rounds", "10", "--no-realtime",
        "--cyclictest", str(script),
    )  # fmt: skip
    # Round 2 has begun (its cyclictest row waits): round 1 is complete.
    deadline = time.monotonic() + TOOL_TIMEOUT_S
    while not (calls.exists() and len(calls.read_text().splitlines()) >= 2):
        assert jitter.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    jitter.send_signal(sig)
    stdout, stderr = jitter.communicate(timeout=TOOL_TIMEOUT_S)
    assert jitter.returncode == 128 + sig, stderr.decode()
    assert b"Traceback" not in stderr
    assert stderr.decode().splitlines()[-1] == (
        f"c5g-jitter: stopped by {sig.name} after 1 of 10 rounds: the table is of those"
    )
    assert stdout.startswith(b"# period 2 ms, 0.3 s per row in 1 round(s), no load")
    assert b"\nnaive-sleep " in stdout  # a row of the table


def test_jitter_infinite_duration_is_a_flag_error() -> None:
    done = run_tool("c5g-jitter", "--duration", "inf")
    assert done.returncode == 2
    assert done.stderr == (
        "c5g-jitter: error: --duration: must be a finite number > 0, got inf (see --help)\n"
    )


@pytest.mark.slow
def test_compare_interpolators_stopped_shows_the_sources_done(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    fifo = tmp_path / "operator.jsonl"
    os.mkfifo(fifo)
    study = processes.start(
        "c5g-compare-interpolators", "--source", "synthetic", "--source", str(fifo),
        "--duration", "2", "--noise-mm", "0",
    )  # fmt: skip
    # Opening the FIFO returns once the tool reads it: the first source is done.
    writer = os.open(fifo, os.O_WRONLY)
    try:
        study.send_signal(signal.SIGINT)
        stdout, stderr = study.communicate(timeout=TOOL_TIMEOUT_S)
    finally:
        os.close(writer)
    assert study.returncode == 128 + signal.SIGINT
    assert stderr.decode() == (
        "c5g-compare-interpolators: stopped by SIGINT after 1 of 2 sources\n"
    )
    rows = [line for line in stdout.decode().splitlines() if line.startswith("| synthetic")]
    assert rows  # the rows of the source studied, and only those
    assert not any(str(fifo.name) in line for line in stdout.decode().splitlines())


# -- c5g-collision -----------------------------------------------------------------------------
def test_collision_without_a_client_is_one_line_and_no_banner() -> None:
    port = free_port()
    done = run_tool("c5g-collision", "--client", f"127.0.0.1:{port}", "--connect-timeout-s", "1")
    assert done.returncode == 1
    assert done.stderr.splitlines() == [
        f"c5g-collision: error: cannot connect to the state stream at 127.0.0.1:{port}: "
        "Connection refused"
    ]


# -- a closed stdout, every tool -----------------------------------------------------------------
def _scripts() -> list[str]:
    with (REPO_ROOT / "pyproject.toml").open("rb") as f:
        return sorted(tomllib.load(f)["project"]["scripts"])


def _with_closed_stdout(processes: ProcessGroup, *args: str) -> tuple[int, bytes]:
    process = processes.start(*args)
    assert process.stdout is not None
    process.stdout.close()  # the reader is gone (`| head -0`)
    _, err = process.communicate(timeout=TOOL_TIMEOUT_S)
    return process.returncode, err


@pytest.mark.parametrize("script", _scripts())
def test_help_to_a_closed_stdout_ends_quietly(processes: ProcessGroup, script: str) -> None:
    status, err = _with_closed_stdout(processes, script, "--help")
    assert status == 0
    assert err == b""


@pytest.mark.parametrize(
    "args",
    [
        ("teleop-faults", "--list"),
        ("teleop-server", "--print-config"),
        ("c5g-client", "--print-config"),
    ],
)
def test_output_to_a_closed_stdout_ends_quietly(
    processes: ProcessGroup, args: tuple[str, ...]
) -> None:
    status, err = _with_closed_stdout(processes, *args)
    assert status == 0
    assert err == b""


# -- packaging -----------------------------------------------------------------------------------
@pytest.mark.slow
def test_the_package_builds_without_a_licence_warning(tmp_path: Path) -> None:
    """The licence is an SPDX string: setuptools builds it without its deprecation warning."""
    source = tmp_path / "src"
    shutil.copytree(
        REPO_ROOT, source,
        ignore=shutil.ignore_patterns(".venv", ".uv", ".git", "runs", "build", "*.egg-info",
                                      "__pycache__", ".*_cache", ".hypothesis", "corpus"),
    )  # fmt: skip
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "w"),
         str(source)],
        capture_output=True, text=True, timeout=TOOL_TIMEOUT_S, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "project.license" not in done.stderr
    assert "SPDX" not in done.stderr
    assert len(list((tmp_path / "w").glob("comau_teleop-*.whl"))) == 1
