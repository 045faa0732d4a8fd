"""A real short run (teleop-demo: server and client as processes) for the visual outputs' tests."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

VENV_BIN = Path(sys.executable).parent
RUN_TIMEOUT_S = 120


def record_run(out: Path, *extra: str, duration_s: float = 2.0) -> Path:
    """Run `teleop-demo` into `out` (no video, no plots) and return the folder."""
    done = subprocess.run(
        [
            str(VENV_BIN / "teleop-demo"),
            "--duration",
            f"{duration_s:g}",
            "--out",
            str(out),
            "--no-video",
            "--no-plots",
            "--no-realtime",
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=RUN_TIMEOUT_S,
        check=False,
    )
    if done.returncode != 0:
        raise AssertionError(f"teleop-demo failed: {done.stderr[-2000:]}")
    return out
