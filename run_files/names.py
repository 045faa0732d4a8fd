"""The names of a run folder's files (what `teleop-demo` writes in its ``--out`` folder and the
tools read back), one constant each."""

from __future__ import annotations

__all__ = [
    "CLIENT_STDERR",
    "CLIENT_STDOUT",
    "FRAME_LOG",
    "MCAP",
    "MONITOR_REPORT",
    "MONITOR_STDERR",
    "MONITOR_STDOUT",
    "PLOT_EXEC",
    "PLOT_JOINTS",
    "PLOT_LATENCY",
    "PLOT_OVERRIDE",
    "PLOT_WAKE",
    "PLOT_WALK",
    "REPORT",
    "SEND_LOG",
    "SERVER_STDERR",
    "SERVER_STDOUT",
    "SUMMARY",
    "TRAJECTORY",
    "VIDEO",
]

TRAJECTORY = "trajectory.csv"
"""The client's per-tick CSV (`run_files.trajectory`)."""
REPORT = "client_report.json"
"""The client's JSON report (`run_files.report`)."""
FRAME_LOG = "frames.jsonl"
"""The server's frame log (`run_files.frame_log`)."""
SEND_LOG = "send_log.txt"
"""The server's send log (`run_files.send_log`)."""
SUMMARY = "summary.json"
"""The demo's summary of the run."""
SERVER_STDOUT = "server.stdout.log"
SERVER_STDERR = "server.log"
CLIENT_STDOUT = "client.stdout.log"
CLIENT_STDERR = "client.log"
MONITOR_STDOUT = "collision.stdout.log"
MONITOR_STDERR = "collision.log"
MONITOR_REPORT = "collision.json"
"""The collision monitor's report."""
PLOT_JOINTS = "joints.png"
PLOT_WAKE = "wake_latency_hist.png"
PLOT_EXEC = "exec_time_parts.png"
PLOT_LATENCY = "end_to_end_latency_hist.png"
PLOT_OVERRIDE = "override.png"
PLOT_WALK = "walk.png"
VIDEO = "run.mp4"
"""The run rendered (`teleop-render`)."""
MCAP = "run.mcap"
"""The run exported (`teleop-export`)."""
