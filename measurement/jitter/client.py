"""The ``project-client`` row of ``c5g-jitter``: the real ``c5g-client`` against a real
``teleop-server --source synthetic`` on a free loopback port; its report gives the counts, its
trajectory CSV the samples."""

from __future__ import annotations

import csv
import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from c5g_client.config import ALLOWED_PERIODS_MS
from measurement.jitter.rows import JitterRow, unavailable
from measurement.processes import (
    find_console_script,
    free_port,
    stop_process_group,
    wait_for_listener,
)

SERVER_START_TIMEOUT_S = 15.0
CLIENT_EXTRA_TIMEOUT_S = 60.0  # start-up (pybullet, Ruckig) and writing the report


def client_row(*, period_ms: float, duration_s: float, realtime: bool, priority: int,
               cpu: int) -> JitterRow:  # fmt: skip
    """``c5g-client`` for `duration_s` against ``teleop-server --source synthetic``."""
    name = "project-client"
    if not any(abs(period_ms - p) < 1e-9 for p in ALLOWED_PERIODS_MS):
        return unavailable(name, f"unavailable: c5g-client runs at {ALLOWED_PERIODS_MS} ms only")
    server_exe = find_console_script("teleop-server")
    client_exe = find_console_script("c5g-client")
    if server_exe is None or client_exe is None:
        return unavailable(name, "unavailable: teleop-server or c5g-client is not installed")
    port = free_port()
    with tempfile.TemporaryDirectory(prefix="c5g-jitter-") as tmp:
        report_path, csv_path = Path(tmp) / "report.json", Path(tmp) / "trajectory.csv"
        server = subprocess.Popen(
            [*server_exe, "--source", "synthetic", "--host", "127.0.0.1", "--port", str(port),
             "--log-level", "WARNING"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        )  # fmt: skip
        try:
            if not wait_for_listener(port, server, SERVER_START_TIMEOUT_S):
                return unavailable(name, "unavailable: teleop-server did not start listening")
            command = [*client_exe, "--host", "127.0.0.1", "--port", str(port),
                       "--period-ms", f"{period_ms:g}", "--duration", f"{duration_s:g}",
                       "--report", str(report_path), "--trajectory", str(csv_path),
                       "--no-status", "--realtime" if realtime else "--no-realtime",
                       "--priority", str(priority), "--cpu", str(cpu)]  # fmt: skip
            try:
                done = subprocess.run(command, capture_output=True, text=True, check=False,
                                      timeout=duration_s * 3 + CLIENT_EXTRA_TIMEOUT_S)  # fmt: skip
            except subprocess.TimeoutExpired:
                return unavailable(name, "unavailable: c5g-client did not finish in time")
            if not report_path.exists():
                why = (done.stderr.strip().splitlines() or [f"exit code {done.returncode}"])[-1]
                return unavailable(name, f"unavailable: c5g-client wrote no report: {why}")
            return _client_result(report_path, csv_path, done.returncode)
        finally:
            stop_process_group(server)


def _client_result(report_path: Path, csv_path: Path, returncode: int) -> JitterRow:
    name = "project-client"
    try:
        report = json.loads(report_path.read_text())
        with csv_path.open(newline="") as stream:
            wake_us = [float(row["wake_us"]) for row in csv.DictReader(stream)]
    except (OSError, ValueError, KeyError) as exc:
        return unavailable(name, f"unavailable: unreadable client output: {exc}")
    note = None if returncode == 0 else f"c5g-client exit code {returncode}"
    return JitterRow(
        name=name,
        latency_ns=np.round(np.asarray(wake_us, dtype=np.float64) * 1000).astype(np.int64),
        deadline_misses=int(report.get("deadline_misses", 0)),
        skipped_releases=int(report.get("skipped_releases", 0)),
        policy=str(report.get("scheduling", {}).get("policy", "?")),
        note=note,
    )
