"""The files of a demo run, by name, in its `--out` folder.

The files the visual tools read back (the client's report and trajectory, the frame log, the
summary) are named by `visual.run_files`, which reads them; the demo writes them under the same
names.
"""

from __future__ import annotations

from visual.run_files import FRAMES as FRAME_LOG
from visual.run_files import REPORT, SUMMARY, TRAJECTORY

__all__ = [
    "CLIENT_STDERR",
    "CLIENT_STDOUT",
    "FRAME_LOG",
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
]

SERVER_STDOUT = "server.stdout.log"
SERVER_STDERR = "server.log"
CLIENT_STDOUT = "client.stdout.log"
CLIENT_STDERR = "client.log"
SEND_LOG = "send_log.txt"
PLOT_JOINTS = "joints.png"
PLOT_WAKE = "wake_latency_hist.png"
PLOT_EXEC = "exec_time_parts.png"
PLOT_LATENCY = "end_to_end_latency_hist.png"
PLOT_OVERRIDE = "override.png"
PLOT_WALK = "walk.png"
MONITOR_STDOUT = "collision.stdout.log"
MONITOR_STDERR = "collision.log"
MONITOR_REPORT = "collision.json"
