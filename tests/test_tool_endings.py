"""How every tool ends, each case a real process: its exit status and its stderr (a closed
stdout, SIGINT and SIGTERM, warnings that say why, `teleop-faults --check`)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from measurement.processes import console_script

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
