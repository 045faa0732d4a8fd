"""`c5g-client` as a user meets it: flags, errors before the run, a run without a server, the
exit status of a fault, SIGTERM still writing the report."""

from __future__ import annotations

import io
import json
import os
import select
import signal
import time
import tomllib
from pathlib import Path
from typing import IO

import numpy as np
import pytest

from c5g_client.cli import (
    EXIT_FAILURE,
    EXIT_FAULT,
    EXIT_OK,
    EXIT_USAGE,
    build_parser,
    main,
)
from c5g_client.profile import load_profile
from lpc.outcome import EXIT_NEVER_CONNECTED
from lpc.session import run_loop
from lpc.status import StatusLine, format_status
from run_files.trajectory import read_trajectory
from tests.conftest import ProcessGroup, free_port
from tests.test_loop import joints, make_assembled, make_loop


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--no-such-flag"], "unrecognized arguments"),
        (["--period-ms", "3"], "invalid choice"),
        (["--interpolator", "spline"], "invalid choice"),
        (["--modality", "listen"], "invalid choice"),
        (["--port", "70000"], "port"),
        (["--fault-after-misses", "0"], "fault-after-misses"),
        (["--stale-timeout-ms", "-5"], "stale-timeout-ms"),
        (["--duration", "0"], "duration"),
        (["--priority", "100"], "priority"),
        (["--duration", "inf"], "--duration: must be a finite number > 0, got inf"),
        (["--duration", "nan"], "--duration: must be a finite number > 0, got nan"),
        (["--stale-timeout-ms", "inf"], "--stale-timeout-ms: must be a finite number > 0"),
        (["--spin-us", "-1"], "--spin-us: must be a finite number >= 0, got -1"),
        (["--cpu", "-1"], "--cpu: must be an integer >= 0, got -1"),
        (["--spin-us", "3000"], "--spin-us 3000 must be shorter than the period"),
        (["--feedforward", "kalman"], "invalid choice"),
        (["--feedforward", "velocity", "--interpolator", "pid"], "needs --interpolator ruckig"),
        (["--feedforward-window", "0"], "feedforward-window"),
        (["--feedforward-lead", "-1"], "feedforward-lead"),
        (["--feedforward-overshoot-deg", "0"], "feedforward-overshoot-deg"),
    ],
)
def test_bad_flags_give_one_line_and_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("c5g-client: error: ")
    assert message in err


def test_print_config_prints_the_file_and_flags_merged_and_exits_0(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "client.toml"
    path.write_text('port = 6000\nperiod_ms = 4\ninterpolator = "pid"\nduration_s = 100\n')
    argv = ["--config", str(path), "--interpolator", "stop-and-go", "--print-config"]
    assert main(argv) == EXIT_OK
    printed = tomllib.loads(capsys.readouterr().out)
    assert printed["port"] == 6000
    assert printed["period_ms"] == 4.0
    assert printed["interpolator"] == "stop-and-go"
    assert printed["duration_s"] == 100.0
    assert printed["realtime"] is True


def test_a_bad_configuration_file_is_one_line_naming_file_and_key_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "client.toml"
    path.write_text("period_ms = 3\n")
    assert main(["--config", str(path)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith(f"c5g-client: error: {path}: period_ms: period 3 ms is not one")


def test_a_tls_ca_file_that_does_not_load_is_a_usage_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["--tls-ca", "/nonexistent/ca.pem", "--duration", "100", "--no-realtime"]
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "TLS CA file /nonexistent/ca.pem" in err
    assert EXIT_FAILURE != EXIT_USAGE


def test_unwritable_report_is_refused_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A 100 s run: the refusal must come before it starts.
    report = tmp_path / "no" / "such" / "dir" / "report.json"
    assert main(["--duration", "100", "--report", str(report)]) == EXIT_USAGE
    assert "report" in capsys.readouterr().err
    assert main(["--duration", "100", "--trajectory", str(tmp_path)]) == EXIT_USAGE
    assert "trajectory" in capsys.readouterr().err


def test_feedforward_defaults_to_velocity_with_ruckig_only() -> None:
    from c5g_client.cli import parse_config

    assert parse_config([]).feedforward == "auto"
    assert parse_config(["--interpolator", "pid"]).interpolator == "pid"  # no feed-forward then
    assert parse_config(["--feedforward", "none"]).feedforward == "none"


def test_parser_has_every_documented_flag() -> None:
    text = build_parser().format_help()
    for flag in (
        "--host", "--port", "--period-ms", "--duration", "--report", "--trajectory",
        "--modality", "--interpolator", "--stale-timeout-ms", "--fault-after-misses",
        "--realtime", "--no-realtime", "--priority", "--cpu", "--no-mlock", "--gui",
        "--profile", "--no-dma-latency", "--feedforward", "--feedforward-window",
        "--feedforward-lead", "--feedforward-overshoot-deg",
    ):  # fmt: skip
        assert flag in text


def test_without_a_server_it_keeps_ticking_holding_the_robot(tmp_path: Path) -> None:
    report_path = tmp_path / "report.json"
    csv_path = tmp_path / "trajectory.csv"
    argv = [
        "--port", str(free_port()), "--duration", "0.5", "--no-realtime",
        "--report", str(report_path), "--trajectory", str(csv_path),
    ]  # fmt: skip
    assert main(argv) == EXIT_NEVER_CONNECTED
    report = json.loads(report_path.read_text())
    assert report["ticks"] + report["skipped_releases"] == 250
    assert report["link"]["connects"] == 0
    assert report["packets"]["received"] == 0
    assert report["scheduling"]["policy"] == "SCHED_OTHER"
    columns = read_trajectory(csv_path)
    home = load_profile().home_rad
    cmd = np.column_stack([columns[f"cmd_{i}"] for i in range(1, 7)])
    assert np.allclose(cmd, home)
    assert np.all(columns["seq"] == 0)


def test_without_report_flag_the_json_report_goes_to_stdout(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["--port", str(free_port()), "--duration", "0.1", "--no-realtime", "--no-status"]
    assert main(argv) == EXIT_NEVER_CONNECTED
    report = json.loads(capsys.readouterr().out)
    assert report["ticks"] + report["skipped_releases"] == 50


def test_a_profile_that_does_not_load_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "robot.json"
    bad.write_text("{not json")
    assert main(["--profile", str(bad), "--duration", "100", "--no-realtime"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.startswith("c5g-client: error: ") and err.count("\n") == 1
    assert str(bad) in err


def test_a_fault_gives_the_fault_exit_status() -> None:
    """The run's outcome as `lpc.run` takes it (`run_loop`): a fault is exit 1, a run without one
    and with the link up at its end is 0."""
    profile = load_profile()

    def exec_ns(tick: int) -> int:
        return 2_100_000 if tick in (10, 11) else 100_000

    faulted, _ = make_assembled(
        profile,
        ticks=50,
        exec_ns=exec_ns,
        packets=lambda tick: [joints(tick + 1, profile.home_rad)],
        fault_after_misses=2,
    )
    assert run_loop(faulted, prog="c5g-client").verdict.exit_status == EXIT_FAULT
    fine, _ = make_assembled(profile, ticks=50, exec_ns=exec_ns)
    assert run_loop(fine, prog="c5g-client").verdict.exit_status == EXIT_OK


def _wait_for_status_line(stream: IO[bytes], timeout_s: float) -> None:
    """Read the client's stderr until its status line shows it ticking."""
    seen = b""
    deadline = time.monotonic() + timeout_s
    while b"ticks=" not in seen:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise AssertionError(f"no status line within {timeout_s} s: {seen[-500:]!r}")
        ready, _, _ = select.select([stream], [], [], remaining)
        if ready:
            chunk = os.read(stream.fileno(), 4096)
            if not chunk:
                raise AssertionError(f"the client ended early: {seen[-500:]!r}")
            seen += chunk


@pytest.mark.slow
def test_sigterm_ends_the_run_and_the_report_is_written(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    report_path = tmp_path / "report.json"
    client = processes.start(
        "c5g-client", "--port", str(free_port()), "--no-realtime", "--status",
        "--report", str(report_path),
    )  # fmt: skip
    assert client.stderr is not None
    _wait_for_status_line(client.stderr, timeout_s=30.0)
    client.send_signal(signal.SIGTERM)
    client.communicate(timeout=30)
    assert client.returncode == EXIT_NEVER_CONNECTED  # no server: the outcome at the signal
    report = json.loads(report_path.read_text())
    assert report["ticks"] > 0
    assert report["duration_s"] > 0.0


class _Stream(io.StringIO):
    def __init__(self, tty: bool) -> None:
        super().__init__()
        self._tty = tty

    def isatty(self) -> bool:
        return self._tty


def test_status_line_is_off_unless_a_terminal_and_shows_the_counters() -> None:
    profile = load_profile()
    loop, _ = make_loop(
        profile, ticks=20, packets=lambda tick: [joints(tick + 1, profile.home_rad)]
    )
    loop.run()
    quiet = _Stream(tty=False)
    with StatusLine(loop, period_s=0.002, stream=quiet):
        pass
    assert quiet.getvalue() == ""
    tty = _Stream(tty=True)
    with StatusLine(loop, period_s=0.002, stream=tty):
        pass
    text = tty.getvalue()
    assert text.startswith("\r") and text.endswith("\n") and text.count("\n") == 1
    line = format_status(loop, 0.002)
    assert "ticks=20 " in line
    assert "misses=0 " in line
    assert "applied=20 " in line
    assert "link=up" in line
    assert "CRCOPEN_POS_ABSOLUTE" in line
