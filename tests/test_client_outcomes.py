"""The client's exit status tells the run's outcome (`lpc.outcome`), each case a real
`c5g-client` process: its exit status, its stderr, its report's ``outcome`` and ``notes``."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest

from lpc.outcome import (
    EXIT_FAULT,
    EXIT_LINK_LOST,
    EXIT_NEVER_CONNECTED,
    EXIT_OK,
    EXIT_USAGE,
)
from measurement.processes import console_script
from tests.conftest import ProcessGroup, free_port, read_until

pytestmark = pytest.mark.slow

PROCESS_TIMEOUT_S = 60.0
# Long enough that a run which ends early ended for its own reason, not its duration.
LONG_RUN_S = "60"
# A stopped process misses every release while it is stopped: far more than N cycles.
STOPPED_S = 0.3


def _report(path: Path) -> dict[str, Any]:
    document = json.loads(path.read_text())
    assert isinstance(document, dict)
    return document


def _stderr_lines(raw: bytes) -> list[str]:
    return raw.decode().splitlines()


def _serve(processes: ProcessGroup, *args: str) -> tuple[subprocess.Popen[bytes], int]:
    server = processes.start("teleop-server", "--port", "0", "--source", "synthetic", *args)
    # "listening on 127.0.0.1:PORT (loop ...": the line is written whole.
    seen = read_until(server, b" (loop ", PROCESS_TIMEOUT_S)
    port = int(seen.split(b"listening on 127.0.0.1:")[1].split(b" ")[0])
    return server, port


def _connected(server: subprocess.Popen[bytes]) -> None:
    """Returns once the server logged the client's connect: the client's loop is ticking."""
    read_until(server, b"connected (1 connected)", PROCESS_TIMEOUT_S)


def test_never_connected_exits_3_with_one_line_naming_the_server(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    port = free_port()
    report_path = tmp_path / "r.json"
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", "1", "--no-realtime",
        "--report", str(report_path),
    )  # fmt: skip
    _, err = client.communicate(timeout=PROCESS_TIMEOUT_S)
    assert client.returncode == EXIT_NEVER_CONNECTED
    report = _report(report_path)
    failures = report["link"]["connect_failures"]
    assert failures >= 1 and report["link"]["connects"] == 0
    # One line (no pybullet banner, no traceback): the server and the attempts.
    assert _stderr_lines(err) == [
        f"c5g-client: never connected to 127.0.0.1:{port}: {failures} "
        f"{'attempt' if failures == 1 else 'attempts'} failed in "
        + _stderr_lines(err)[0].split(" failed in ")[1]
    ]
    assert "last: connection refused (exit 3)" in err.decode()
    assert b"pybullet build time" not in err  # its banner stays off the terminal
    assert report["outcome"] == "never_connected"
    assert any(note.startswith("never connected to") for note in report["notes"])


def test_a_link_lost_and_not_back_exits_4(processes: ProcessGroup, tmp_path: Path) -> None:
    # The server's source ends after 0.5 s and it exits: the link goes and does not come back.
    server, port = _serve(processes, "--duration", "0.5", "--once", "--wait-clients", "1")
    report_path = tmp_path / "r.json"
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", "3", "--no-realtime",
        "--report", str(report_path),
    )  # fmt: skip
    _, err = client.communicate(timeout=PROCESS_TIMEOUT_S)
    assert client.returncode == EXIT_LINK_LOST, err.decode()
    lines = _stderr_lines(err)
    assert len(lines) == 1
    assert lines[0].startswith(f"c5g-client: the link to 127.0.0.1:{port} was lost at ")
    assert "and was not back at the end of the run" in lines[0]
    report = _report(report_path)
    assert report["outcome"] == "link_lost"
    assert report["link"]["connects"] == 1 and report["link"]["disconnects"] == 1
    assert any("was not back at the end" in note for note in report["notes"])
    server.wait(timeout=PROCESS_TIMEOUT_S)


def test_a_fault_ends_the_run_once_the_robot_stands_and_exits_1(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    server, port = _serve(processes)
    report_path = tmp_path / "r.json"
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", LONG_RUN_S, "--no-realtime",
        "--fault-after-misses", "3", "--report", str(report_path),
    )  # fmt: skip
    _connected(server)
    # Stopped, the client misses every release meanwhile: the timeout fault is certain.
    os.kill(client.pid, signal.SIGSTOP)
    time.sleep(STOPPED_S)
    os.kill(client.pid, signal.SIGCONT)
    _, err = client.communicate(timeout=PROCESS_TIMEOUT_S)
    assert client.returncode == EXIT_FAULT, err.decode()
    lines = _stderr_lines(err)
    assert len(lines) == 1
    assert lines[0].startswith("c5g-client: fault timeout at ")
    assert lines[0].endswith(
        "3 consecutive missed cycles; the run ended once the robot stood (exit 1)"
    )
    report = _report(report_path)
    assert report["outcome"] == "fault"
    assert report["faults"][0]["detail"] == "3 consecutive missed cycles"
    # It ended by the fault, long before its duration.
    assert report["duration_s"] < float(LONG_RUN_S) / 2


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_the_run_with_its_report_and_the_outcome(
    processes: ProcessGroup, tmp_path: Path, sig: signal.Signals
) -> None:
    _, port = _serve(processes)
    report_path = tmp_path / "r.json"
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", LONG_RUN_S, "--no-realtime",
        "--report", str(report_path), "--status",
    )  # fmt: skip
    # The live status line says when the client itself counts the link up.
    read_until(client, b"link=up", PROCESS_TIMEOUT_S)
    client.send_signal(sig)
    _, err = client.communicate(timeout=PROCESS_TIMEOUT_S)
    assert client.returncode == EXIT_OK, err.decode()
    status_free = err.decode().replace("\r", "\n").splitlines()
    lines = [line for line in status_free if line.strip() and not line.startswith("t=")]
    assert len(lines) == 1
    assert lines[0].startswith(f"c5g-client: stopped by {sig.name} after ")
    report = _report(report_path)
    assert report["outcome"] == "ok"
    assert report["link"]["connects"] == 1
    assert any(note.startswith("the link to") for note in report["notes"])


@pytest.mark.parametrize("value", ["inf", "nan", "-1"])
def test_duration_inf_nan_or_negative_is_a_flag_error(processes: ProcessGroup, value: str) -> None:
    client = processes.start("c5g-client", f"--duration={value}", "--no-realtime")
    out, err = client.communicate(timeout=PROCESS_TIMEOUT_S)
    assert client.returncode == EXIT_USAGE
    lines = _stderr_lines(err)
    assert len(lines) == 1 and lines[0].startswith("c5g-client: error: --duration: ")
    assert out == b""


def test_a_closed_stdout_ends_quietly_with_the_runs_status(processes: ProcessGroup) -> None:
    client = processes.start(
        "c5g-client", "--port", str(free_port()), "--duration", "0.3", "--no-realtime"
    )
    assert client.stdout is not None
    client.stdout.close()  # the reader is gone before the report is written (`| head -0`)
    _, err = client.communicate(timeout=PROCESS_TIMEOUT_S)
    assert client.returncode == EXIT_NEVER_CONNECTED
    assert _stderr_lines(err)[0].startswith("c5g-client: never connected to")
    assert b"Traceback" not in err and b"Broken pipe" not in err


def _without_realtime_privileges() -> list[str]:
    """A prefix that runs a command without the right to SCHED_FIFO and mlockall, or []."""
    if os.geteuid() != 0:
        return []
    setpriv, prlimit = shutil.which("setpriv"), shutil.which("prlimit")
    if setpriv is None or prlimit is None:
        pytest.skip("root without setpriv and prlimit: cannot drop the real-time privileges")
    caps = "-sys_nice,-ipc_lock"
    return [prlimit, "--rtprio=0:0", "--memlock=0:0", setpriv,
            "--bounding-set", caps, "--inh-caps", caps]  # fmt: skip


def test_the_realtime_line_says_what_it_did_not_get(tmp_path: Path) -> None:
    command = [
        *_without_realtime_privileges(), *console_script("c5g-client"),
        "--port", str(free_port()), "--duration", "0.2", "--priority", "80",
        "--report", str(tmp_path / "r.json"),
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, timeout=PROCESS_TIMEOUT_S, check=False)
    assert done.returncode == EXIT_NEVER_CONNECTED
    first = _stderr_lines(done.stderr)[0]
    assert first.startswith(
        "c5g-client: real-time set-up incomplete; not obtained: SCHED_FIFO 80 ("
    )
    assert "; running on SCHED_OTHER" in first


def test_help_documents_every_exit_status(processes: ProcessGroup) -> None:
    client = processes.start("c5g-client", "--help")
    out, err = client.communicate(timeout=PROCESS_TIMEOUT_S)
    assert client.returncode == 0 and err == b""
    text = " ".join(out.decode().split())
    for status in ("0 the link was up", "1 a fault", "2 a usage", "3 never connected",
                   "4 the link was lost", "5 an internal error"):  # fmt: skip
        assert status in text


def test_nao_client_never_connected_exits_3_with_the_same_line(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    port = free_port()
    report_path = tmp_path / "r.json"
    client = processes.start(
        "nao-client", "--port", str(port), "--duration", "0.5", "--report", str(report_path)
    )
    _, err = client.communicate(timeout=PROCESS_TIMEOUT_S)
    assert client.returncode == EXIT_NEVER_CONNECTED
    lines = _stderr_lines(err)
    assert len(lines) == 1  # no banner, no traceback
    assert lines[0].startswith(f"nao-client: never connected to 127.0.0.1:{port}: ")
    report = _report(report_path)
    assert report["outcome"] == "never_connected"
    assert report["link"]["connect_failures"] >= 1


def test_a_bare_socket_error_is_said_with_its_errno() -> None:
    """The link keeps the errno of its last drop; the run's ending names it for a bare socket
    error, and leaves the reasons that already say it as they are."""
    import errno
    from types import SimpleNamespace

    from lpc.session import _last_drop

    unreachable = SimpleNamespace(last_drop="socket error", last_errno=errno.EHOSTUNREACH)
    assert _last_drop(unreachable).startswith("socket error (EHOSTUNREACH: ")
    refused = SimpleNamespace(last_drop="connection refused", last_errno=errno.ECONNREFUSED)
    assert _last_drop(refused) == "connection refused"
    assert _last_drop(SimpleNamespace(last_drop="socket error", last_errno=0)) == "socket error"
