"""How every tool ends, each case a real process: its exit status and its stderr (a closed
stdout, SIGINT and SIGTERM, warnings that say why, `teleop-faults --check`)."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
from pathlib import Path

from measurement.processes import console_script
from protocol import PACKET_SIZE
from tests.conftest import ProcessGroup, read_until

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
