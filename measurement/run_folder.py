"""The files of a demo run, by name, in its `--out` folder.

The names are the run folder's (`run_files.names`, one constant each), the same for the demo
that writes the files and the tools that read them back.
"""

from __future__ import annotations

from run_files.names import (
    CLIENT_STDERR,
    CLIENT_STDOUT,
    FRAME_LOG,
    MCAP,
    MONITOR_REPORT,
    MONITOR_STDERR,
    MONITOR_STDOUT,
    PLOT_EXEC,
    PLOT_JOINTS,
    PLOT_LATENCY,
    PLOT_OVERRIDE,
    PLOT_WAKE,
    PLOT_WALK,
    REPORT,
    SEND_LOG,
    SERVER_STDERR,
    SERVER_STDOUT,
    SUMMARY,
    TRAJECTORY,
    VIDEO,
)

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
